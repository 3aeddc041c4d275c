//! The "Rendering" part of `luz demo`: the built-in scenes (diffraction, polarization filter
//! scenes and their polarization visualizations, the bunny scenes).

use super::{DemoContext, Figure};
use crate::Context as _;
use crate::scenes;
use luz_polar::Stokes;
use luz_polar::visualize::{DopRamp, aolp_rgb, dop_rgb, to_rgb8};
use luz_trace::{Image, ToneMap};
use std::path::Path;

/// The slug of this part (`luz demo --only rendering`).
pub const PART: &str = "rendering";

fn stokes_channel(image: &Image, c: usize) -> Vec<Stokes> {
    image
        .stokes
        .as_ref()
        .map(|st| {
            st.iter()
                .map(|p| Stokes::new(p[c].x as f64, p[c].y as f64, p[c].z as f64, p[c].w as f64))
                .collect()
        })
        .unwrap_or_default()
}

fn write_rgb(path: &Path, w: u32, h: u32, rgb: &[[f32; 3]]) -> crate::Result<()> {
    let img = image::RgbImage::from_raw(w, h, to_rgb8(rgb)).context("image size")?;
    crate::paths::write_png(path, &img)
}

/// Figures this part contributes to `luz demo`.
pub fn demo(ctx: &DemoContext) -> crate::Result<Vec<Figure>> {
    let section = "Rendering";
    let mut figures = Vec::new();
    // Every built-in scene, by name; captions come from the scene files' [about].
    let list: Vec<(String, String)> = scenes::list()?
        .into_iter()
        .map(|s| (s.name, s.caption))
        .collect();
    // sphere-hexagon stays in quick mode: its light and camera variants are compared with it.
    let quick_skip = ["bunny-area", "bunny-polarizer-90"];
    let mut timings = Vec::new();
    for (name, caption) in &list {
        if ctx.quick && quick_skip.contains(&name.as_str()) {
            continue;
        }
        let mut scene = scenes::load(name)?;
        // The tool's own command remakes the image unless the gallery changed its size.
        let mut command = format!("luz render --example {name} --out {name}.png");
        if ctx.quick && !scene.area_lights.is_empty() {
            command = ctx.remake(PART);
            // Area lights cost `area_samples` shadow rays per shading point: in quick mode
            // render a quarter of the pixels.
            scene.camera.width /= 2;
            scene.camera.height /= 2;
        }
        let (image, stats) = luz_trace::render(&scene);
        let file = format!("render/{name}.png");
        image.write_png(&ctx.file(&file)?, ToneMap::Clamp { exposure: 1.0 })?;
        timings.push((name.to_string(), stats));
        figures.push(
            Figure::new(section, &file, name, caption, &command)
                .number("size", format!("{}x{}", image.width, image.height))
                .number("seconds", format!("{:.3}", stats.seconds))
                .number("Mrays/s", format!("{:.2}", stats.mrays_per_s()))
                .number("polarized path", stats.polarized),
        );
        if name == "bunny-polarized" {
            // Polarization visualizations of the plate scene (luz-polar's colour maps).
            let w = image.width as usize;
            let h = image.height as usize;
            let st = stokes_channel(&image, 1);
            let dop = dop_rgb(&st, w, h, DopRamp::Heat)?;
            let aolp = aolp_rgb(&st, w, h, 0.05)?;
            for (kind, rgb, cap) in [
                (
                    "dop",
                    &dop,
                    "Degree of polarization (green channel, heat ramp): the plate's half is fully polarized, the rest unpolarized. The Stokes layers it is drawn from: `luz render --example bunny-polarized --out bunny.exr`.",
                ),
                (
                    "aolp",
                    &aolp,
                    "Angle of linear polarization as hue (grey where unpolarized): 90° (cyan) behind the plate. The Stokes layers it is drawn from: `luz render --example bunny-polarized --out bunny.exr`.",
                ),
            ] {
                let file = format!("render/bunny-polarized-{kind}.png");
                write_rgb(&ctx.file(&file)?, image.width, image.height, rgb)?;
                figures.push(Figure::new(
                    section,
                    &file,
                    &format!("bunny-polarized: {kind}"),
                    cap,
                    &ctx.remake(PART),
                ));
            }
            let exr = "render/bunny-polarized.exr";
            image.write_exr(&ctx.file(exr)?)?;
            figures.push(Figure::new(
                section,
                exr,
                "bunny-polarized: linear EXR with Stokes layers",
                "R, G, B plus s0.R … s3.B in the camera frame (x = image right, y = image up).",
                "luz render --example bunny-polarized --out bunny-polarized.exr",
            ));
        }
    }
    Ok(figures)
}
