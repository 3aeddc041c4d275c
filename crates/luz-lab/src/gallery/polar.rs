//! The "Polarization" part of `luz demo`: it draws the visualization legend and synthetic Stokes images of
//! light reflected off spheres (conventions: docs/polarization.md).

use std::path::Path;

use crate::Context as _;
use luz_polar::visualize::{self, DopRamp};
use luz_polar::{Complex64, Stokes, fresnel};
use plotters::prelude::*;

use super::stokes::{Sky, sphere_image};
use super::{DemoContext, Figure};
use crate::chart::{Chart, Series, Style};

/// The slug of this part (`luz demo --only polarization`).
pub const PART: &str = "polarization";

/// A titled image panel.
type Panel = (&'static str, Vec<[f32; 3]>);

/// Writes panels side by side with a title above each.
fn write_panels(path: &Path, n: usize, panels: &[Panel]) -> crate::Result<()> {
    crate::chart::register_font();
    let gap = 8;
    let title_h = 26;
    let w = panels.len() * n + (panels.len() + 1) * gap;
    let h = n + title_h + gap;
    let mut buf = vec![255u8; w * h * 3];
    for (p, (_, px)) in panels.iter().enumerate() {
        let x0 = gap + p * (n + gap);
        let rgb = visualize::to_rgb8(px);
        for y in 0..n {
            let dst = ((y + title_h) * w + x0) * 3;
            buf[dst..dst + n * 3].copy_from_slice(&rgb[y * n * 3..(y + 1) * n * 3]);
        }
    }
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w as u32, h as u32)).into_drawing_area();
        for (p, (title, _)) in panels.iter().enumerate() {
            let x0 = (gap + p * (n + gap)) as i32;
            root.draw(&Text::new(
                title.to_string(),
                (x0 + 2, 5),
                ("sans-serif", 15).into_font().color(&BLACK),
            ))
            .map_err(|e| crate::error::err!("drawing label: {e}"))?;
        }
        root.present()
            .map_err(|e| crate::error::err!("drawing labels: {e}"))?;
    }
    image::save_buffer(path, &buf, w as u32, h as u32, image::ColorType::Rgb8)
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

fn write_legend(path: &Path) -> crate::Result<()> {
    crate::chart::register_font();
    let (bar_w, band_h, left, top, label_h) = (512usize, 36usize, 200usize, 40usize, 22usize);
    let w = left + bar_w + 40;
    let h = top + 4 * (band_h + label_h) + 10;
    let bars = visualize::legend_rgb(bar_w, 4 * band_h)?;
    let rgb = visualize::to_rgb8(&bars);
    let mut buf = vec![255u8; w * h * 3];
    for band in 0..4 {
        for y in 0..band_h {
            let src_row = band * band_h + y;
            let dst = ((top + band * (band_h + label_h) + y) * w + left) * 3;
            buf[dst..dst + bar_w * 3]
                .copy_from_slice(&rgb[src_row * bar_w * 3..(src_row + 1) * bar_w * 3]);
        }
    }
    let names = [
        ("degree of polarization", ["0", "0.5", "1"]),
        ("DoP, heat ramp", ["0", "0.5", "1"]),
        ("angle of linear pol.", ["0° (x)", "90° (y)", "180°"]),
        ("circular s3/s0", ["-1 left", "0", "+1 right"]),
    ];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w as u32, h as u32)).into_drawing_area();
        let font = ("sans-serif", 15).into_font().color(&BLACK);
        let err = |e| crate::error::err!("drawing legend: {e:?}");
        root.draw(&Text::new(
            "luz-polar colour maps (masked AoLP pixels are mid grey)",
            (10, 10),
            ("sans-serif", 17).into_font().color(&BLACK),
        ))
        .map_err(err)?;
        for (b, (name, ticks)) in names.iter().enumerate() {
            let y = (top + b * (band_h + label_h)) as i32;
            root.draw(&Text::new(name.to_string(), (10, y + 10), font.clone()))
                .map_err(err)?;
            for (t, tick) in ticks.iter().enumerate() {
                let x = left as i32 + (t as i32 * (bar_w as i32 - 1)) / 2;
                let dx = match t {
                    0 => 0,
                    1 => -15,
                    _ => -45,
                };
                root.draw(&Text::new(
                    tick.to_string(),
                    (x + dx, y + band_h as i32 + 3),
                    font.clone(),
                ))
                .map_err(err)?;
            }
        }
        root.present().map_err(err)?;
    }
    image::save_buffer(path, &buf, w as u32, h as u32, image::ColorType::Rgb8)
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

fn panels_of(img: &[Stokes], n: usize) -> crate::Result<Vec<Panel>> {
    let peak = img.iter().map(|s| s.s0).fold(0.0, f64::max);
    let scale = if peak > 0.0 { 1.0 / peak } else { 1.0 };
    Ok(vec![
        ("intensity", visualize::intensity_rgb(img, n, n, scale)?),
        (
            "degree of pol.",
            visualize::dop_rgb(img, n, n, DopRamp::Heat)?,
        ),
        ("angle (hue = 2ψ)", visualize::aolp_rgb(img, n, n, 0.02)?),
        ("circular s3/s0", visualize::circular_rgb(img, n, n)?),
    ])
}

/// Figures this part contributes to `luz demo`.
pub fn demo(ctx: &DemoContext) -> crate::Result<Vec<Figure>> {
    let section = "Polarization";
    let mut figures = Vec::new();

    let legend = ctx.file("polar/legend.png")?;
    write_legend(&legend)?;
    figures.push(Figure::new(
        section,
        "polar/legend.png",
        "Colour maps of the polarization images",
        "Degree of polarization (grey and heat ramps), angle of linear polarization as hue = 2ψ \
         (0° = frame x, red; 90° = y, cyan), circular polarization s3/s0 (yellow right-handed, \
         blue left-handed). Conventions: docs/polarization.md.",
        &ctx.remake(PART),
    )
        .wide());

    let n = if ctx.quick { 160 } else { 320 };
    let glass = Complex64::new(1.5, 0.0);
    let img = sphere_image(n, glass, Sky::Unpolarized)?;
    write_panels(
        &ctx.file("polar/sphere_glass.png")?,
        n,
        &panels_of(&img, n)?,
    )?;
    // Where is the reflection most polarized? It should be at Brewster's angle.
    let (mut best, mut best_r) = (0.0, 0.0);
    for j in 0..n {
        for i in 0..n {
            let s = img[j * n + i];
            if s.s0 > 0.0 && s.dop() > best {
                let u = (i as f64 + 0.5) / n as f64 * 2.0 - 1.0;
                let v = 1.0 - (j as f64 + 0.5) / n as f64 * 2.0;
                best = s.dop();
                best_r = (u * u + v * v).sqrt();
            }
        }
    }
    // Orthographic view along −z: the incidence angle at image radius r is asin(r).
    let theta_best = best_r.asin().to_degrees();
    figures.push(
        Figure::new(
            section,
            "polar/sphere_glass.png",
            "Glass sphere (n = 1.5) under unpolarized light from all directions",
            "Stokes image of the mirror reflection, in the camera frame. The reflection is \
             polarized perpendicular to the plane of incidence (tangentially: hue follows the \
             rim) and fully polarized on the ring where the incidence angle is Brewster's \
             angle, 56.31°. No circular part: unpolarized light reflected by a dielectric \
             stays linear.",
            &ctx.remake(PART),
        )
        .wide()
        .number("max DoP", format!("{best:.4}"))
        .number("incidence at max DoP (deg)", format!("{theta_best:.2}"))
        .number(
            "Brewster angle (deg)",
            format!("{:.2}", 1.5f64.atan().to_degrees()),
        ),
    );

    let gold = Complex64::new(0.18, 3.42);
    let img = sphere_image(n, gold, Sky::LinearUp)?;
    write_panels(&ctx.file("polar/sphere_gold.png")?, n, &panels_of(&img, n)?)?;
    let max_circ = img.iter().map(|s| s.docp()).fold(0.0, f64::max);
    figures.push(
        Figure::new(
            section,
            "polar/sphere_gold.png",
            "Gold-like sphere (n = 0.18 + 3.42i) under light polarized along world up",
            "A conductor adds a phase between s and p: linear light whose direction is neither \
             s nor p comes back elliptical, right- or left-handed in alternate quadrants \
             (yellow/blue). Near the centre the mirror keeps the polarization vertical. The degree \
             of polarization stays 1: one specular reflection is a Jones element, so fully \
             polarized light stays fully polarized.",
            &ctx.remake(PART),
        )
        .wide()
        .number(
            "max degree of circular polarization",
            format!("{max_circ:.3}"),
        ),
    );

    fresnel_curves(ctx, glass, &mut figures)?;
    Ok(figures)
}

/// The Fresnel reflectance curves of glass and gold against the angle of incidence.
fn fresnel_curves(
    ctx: &DemoContext,
    glass: Complex64,
    figures: &mut Vec<Figure>,
) -> crate::Result<()> {
    let section = "Polarization";
    let gold = Complex64::new(0.18, 3.42);
    let angles: Vec<f64> = (0..=180).map(|i| i as f64 * 0.5).collect();
    let curve = |eta: Complex64, p: bool| -> crate::Result<Vec<(f64, f64)>> {
        angles
            .iter()
            .map(|&d| {
                let f = fresnel(d.to_radians().cos(), eta)?;
                Ok((d, if p { f.reflectance_p } else { f.reflectance_s }))
            })
            .collect()
    };
    let chart = Chart {
        title: "Fresnel reflectance: glass (n = 1.5) and gold (0.18 + 3.42i)".into(),
        x_label: "angle of incidence (degrees)".into(),
        y_label: "reflectance".into(),
        x_log: false,
        y_log: false,
        series: vec![
            Series::new("glass R_s", curve(glass, false)?, Style::Line),
            Series::new("glass R_p", curve(glass, true)?, Style::Line),
            Series::new("gold R_s", curve(gold, false)?, Style::Line),
            Series::new("gold R_p", curve(gold, true)?, Style::Line),
        ],
    };
    chart.write(&ctx.file("polar/fresnel")?)?;
    let brewster = fresnel(1.5f64.atan().cos(), glass)?.reflectance_p;
    figures.push(
        Figure::new(
            section,
            "polar/fresnel.png",
            "Fresnel reflectances of glass and gold",
            "R_s and R_p against the angle of incidence. Glass: R_p vanishes at Brewster's \
             angle 56.31°, both reach 1 at grazing incidence. Gold: high reflectance, R_p dips \
             near the principal angle. One angle: `luz polar fresnel --eta 1.5 --angle 56.31 --json`.",
            &ctx.remake(PART),
        )
        .number("glass R_p at Brewster", format!("{brewster:.1e}"))
        .number(
            "gold R at normal incidence",
            format!("{:.4}", fresnel(1.0, gold)?.reflectance()),
        ),
    );
    Ok(())
}
