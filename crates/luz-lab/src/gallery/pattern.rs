//! The "Diffraction patterns" part of `luz demo`: patterns of every aperture, the Airy
//! validation sweep, colour composites and speckle (the jobs of `luz pattern`).

use super::{DemoContext, Figure};
use crate::Result;
use crate::chart::{Chart, Series, Style};
use luz_fraunhofer::validation::{AIRY_SECONDARY_MAXIMA, AIRY_ZEROS, airy_bins};
use luz_fraunhofer::{
    Aperture, FarField, Form, Layout, Normalisation, PatternJob, Speckle, spec, write_pattern,
};
use std::path::PathBuf;

/// The slug of this part (`luz demo --only patterns`).
pub const PART: &str = "patterns";

/// A pattern job of the gallery as the `luz pattern` options its command shows.
#[derive(Clone)]
struct Options {
    aperture: String,
    size: usize,
    pad: usize,
    form: String,
    layout: String,
    supersample: usize,
    colour: Option<String>,
    light: String,
    out: PathBuf,
}

impl Options {
    /// A centred log-squared grey pattern of `aperture`, edges supersampled 8×.
    fn new(aperture: &str, size: usize, pad: usize, out: PathBuf) -> Self {
        Options {
            aperture: aperture.into(),
            size,
            pad,
            form: "log-squared".into(),
            layout: "centred".into(),
            supersample: 8,
            colour: None,
            light: "d65".into(),
            out,
        }
    }

    /// Runs the job these options describe.
    fn run(&self) -> Result<luz_fraunhofer::PatternSummary> {
        let mut job = PatternJob::new(&self.aperture, self.size, self.pad, self.out.clone());
        job.form = spec::form(&self.form)?;
        job.layout = spec::layout(&self.layout)?;
        job.supersample = self.supersample;
        if let Some(c) = &self.colour {
            job.colour = Some(spec::colour(c)?);
            job.light = spec::light(&self.light)?;
        }
        Ok(job.run()?.0)
    }
}

fn command(args: &Options, out_name: &str) -> String {
    let mut c = format!(
        "luz pattern --aperture {} --size {} --pad {} --form {} --layout {} --supersample {}",
        args.aperture, args.size, args.pad, args.form, args.layout, args.supersample
    );
    if let Some(col) = &args.colour {
        c.push_str(&format!(" --colour {col} --light {}", args.light));
    }
    c.push_str(&format!(" --out {out_name}"));
    c
}

/// One row of the Airy sweep: radius (px), supersampling, the three ring errors and the
/// first secondary maximum's height error, in %.
type SweepRow = (f64, usize, [f64; 3], f64);

/// Airy validation sweep over aperture radius and supersampling.
fn airy_sweep(quick: bool) -> Result<Vec<SweepRow>> {
    let radii: &[f64] = if quick {
        &[4.0, 8.0, 16.0]
    } else {
        &[4.0, 8.0, 16.0, 32.0]
    };
    let mut rows = Vec::new();
    for &r in radii {
        for s in [1usize, 2, 4, 8] {
            let n = (4.0 * r) as usize;
            let m = (65.0 * r) as usize;
            let a = Aperture::circle(n, r, 1e-6, s)?;
            let p = FarField::with_padded_size(n, n, m, m)?.intensity(&a)?;
            let e = p.radial_extrema();
            let peak = f64::from(p.values()[0]);
            let mut rings = [f64::NAN; 3];
            for (i, x) in rings.iter_mut().enumerate() {
                if let Some(m_i) = e.minima.get(i) {
                    *x = 100.0 * (m_i.radius / airy_bins(AIRY_ZEROS[i], r, m) - 1.0);
                }
            }
            let h = e.maxima.first().map_or(f64::NAN, |x| {
                100.0 * (x.value / peak / AIRY_SECONDARY_MAXIMA[0] - 1.0)
            });
            rows.push((r, s, rings, h));
        }
    }
    Ok(rows)
}

/// Figures this part contributes to `luz demo`.
pub fn demo(ctx: &DemoContext) -> Result<Vec<Figure>> {
    let (n, pad) = if ctx.quick { (128, 4) } else { (256, 4) };
    let mut figs = Vec::new();
    forms(ctx, n, pad, &mut figs)?;
    colours(ctx, n, pad, &mut figs)?;
    corner(ctx, n, pad, &mut figs)?;
    speckle(ctx, n, &mut figs)?;
    airy_validation(ctx, &mut figs)?;
    Ok(figs)
}

const SECTION: &str = "Diffraction patterns";

/// What the figures of [`forms`] share (the page shows it once, above them).
const FORMS_LEAD: &str = "Far-field patterns of a circle, a hexagon and one CD pit, each in three display forms: |F|, |F|² and ln(1 + 1000 |F|²/peak). Centred layout (zero frequency in the middle), normalised by the peak; the numbers give the FFT size, the time and the energy check (Parseval).";

/// What the figures of [`colours`] share (the page shows it once, above them).
const COLOURS_LEAD: &str = "Colour composites of a CD track patch and a hexagon, each in ln(1 + 300 |F|²/peak): the thesis composite, two spectral composites and a laser. The thesis composite resamples one pattern for green and blue with equal peak heights, so the centre is white and each order shows three sharp colours; the spectral composite integrates the visible spectrum with the (λ_r/λ)² intensity factor, so orders spread into continuous rainbows and the centre takes the light's colour.";

/// The three display forms of a circle, a hexagon and a CD pit.
fn forms(ctx: &DemoContext, n: usize, pad: usize, figs: &mut Vec<Figure>) -> Result<()> {
    let r = n as f64 / 16.0;
    let forms = [
        (
            "modulus",
            "|F| (modulus)",
            "The modulus falls off as the amplitude, so several rings or fringes show.",
        ),
        (
            "squared",
            "|F|² (intensity)",
            "The intensity, what a screen would show: nearly all the light is in the central lobe.",
        ),
        (
            "log-squared:1000",
            "ln(1 + 1000 |F|²/peak)",
            "The log form lifts the faint outer orders into view.",
        ),
    ];
    let shapes = [
        (format!("circle:{r}"), "circle", "Circular aperture"),
        (format!("hexagon:{r}"), "hexagon", "Hexagonal aperture"),
        (
            "cd-pit".to_string(),
            "cd-pit",
            "One CD pit (0.5 × 0.833 µm)",
        ),
    ];
    for (aperture, stem, title) in &shapes {
        for (form, form_title, form_note) in forms {
            let name = format!(
                "pattern/{stem}-{}.png",
                form.split(':').next().unwrap_or(form)
            );
            let mut args = Options::new(aperture, n, pad, ctx.file(&name)?);
            args.form = form.into();
            if *stem == "cd-pit" {
                args.size = n / 2;
                args.pad = pad * 2;
            }
            let s = args.run()?;
            let mut f = Figure::new(
                SECTION,
                &name,
                &format!("{title}, {form_title}"),
                form_note,
                &command(&args, &name),
            )
            .lead(FORMS_LEAD)
            .number("FFT size", s.fft_size)
            .number("seconds", format!("{:.3}", s.seconds))
            .number(
                "energy ratio (Parseval)",
                s.energy_ratio.map_or("n/a".into(), |e| format!("{e:.7}")),
            );
            if let Some(ring) = s.first_zero_bins {
                f = f.number("first dark ring (bins)", format!("{ring:.3}"));
                if *stem == "circle" {
                    let want = airy_bins(AIRY_ZEROS[0], r, s.fft_size);
                    f = f
                        .number("Airy first zero (bins)", format!("{want:.3}"))
                        .number("relative error", format!("{:.2e}", ring / want - 1.0));
                }
            }
            figs.push(f);
        }
    }
    Ok(())
}

/// The thesis composite against spectral composites of a CD track patch and a hexagon.
fn colours(ctx: &DemoContext, n: usize, pad: usize, figs: &mut Vec<Figure>) -> Result<()> {
    let r = n as f64 / 16.0;
    // Thesis composite vs spectral composite.
    let colour_cases = [
        ("cd-tracks:1".to_string(), "cd-tracks", "CD track patch"),
        (format!("hexagon:{r}"), "hexagon", "Hexagon"),
    ];
    for (aperture, stem, title) in &colour_cases {
        for (colour, light, ctitle, note) in [
            (
                "rgb3",
                "d65",
                "thesis composite (645/526/444 nm, scaled copies)",
                "The red pattern and copies rescaled for 526 and 444 nm at equal peak heights: a white centre and three sharp colours in every order.",
            ),
            (
                "spectral:31",
                "d65",
                "spectral composite (31 λ, D65, CIE 1931)",
                "31 wavelengths under D65 daylight through the CIE 1931 observer: every order spreads into a continuous rainbow around a white centre.",
            ),
            (
                "spectral:31",
                "equal",
                "spectral composite (31 λ, equal energy)",
                "The same spectral composite under a light of equal power at every wavelength.",
            ),
            (
                "spectral:1",
                "laser:632.8",
                "He–Ne laser 632.8 nm",
                "One wavelength: nothing disperses, so every order is a sharp red copy of the pattern.",
            ),
        ] {
            let tag = format!(
                "{}-{}",
                colour.split(':').next().unwrap_or(colour),
                light.replace([':', '.'], "_")
            );
            let name = format!("pattern/{stem}-{tag}.png");
            let mut args = Options::new(aperture, n, pad, ctx.file(&name)?);
            args.form = "log-squared:300".into();
            args.colour = Some(colour.into());
            args.light = light.into();
            let s = args.run()?;
            figs.push(
                Figure::new(
                    SECTION,
                    &name,
                    &format!("{title}: {ctitle}"),
                    note,
                    &command(&args, &name),
                )
                .lead(COLOURS_LEAD)
                .number("FFT size", s.fft_size)
                .number("seconds", format!("{:.3}", s.seconds)),
            );
        }
    }
    Ok(())
}

/// The corner-centred texture the ray tracer samples, as EXR and PNG.
fn corner(ctx: &DemoContext, n: usize, pad: usize, figs: &mut Vec<Figure>) -> Result<()> {
    let r = n as f64 / 16.0;
    // The corner layout the renderer samples.
    let name = "pattern/hexagon-rgb3-corner.exr";
    let mut args = Options::new(&format!("hexagon:{r}"), n, pad, ctx.file(name)?);
    args.colour = Some("rgb3".into());
    args.layout = "corner".into();
    let s = args.run()?;
    figs.push(
        Figure::new(
            SECTION,
            name,
            "Corner-centred RGB texture for the ray tracer (float EXR)",
            "Zero frequency at pixel (0, 0): wrapped texture coordinates put the pattern centre at (0, 0).",
            &command(&args, name),
        )
        .number("size", format!("{0}×{0}", s.fft_size)),
    );
    let png = "pattern/hexagon-rgb3-corner.png";
    args.out = ctx.file(png)?;
    args.run()?;
    figs.push(Figure::new(
        SECTION,
        png,
        "Corner-centred RGB texture (PNG preview)",
        "The same texture as 8-bit sRGB: the four quarter-patterns at the corners are one pattern wrapped.",
        &command(&args, png),
    ));
    Ok(())
}

/// Laser speckle of a rough surface.
fn speckle(ctx: &DemoContext, n: usize, figs: &mut Vec<Figure>) -> Result<()> {
    // Speckle.
    let name = "pattern/speckle.png";
    let sp = Speckle {
        size: n,
        pad: 2,
        lit_radius: n as f64 / 4.0,
        roughness: 1e-6,
        wavelength: 632.8e-9,
        seed: 7,
    };
    let p = sp.pattern()?;
    let v: Vec<f64> = p.values().iter().map(|&x| f64::from(x)).collect();
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64).sqrt();
    let d = p
        .display(Form::Squared, Normalisation::ExcludingPeak { radius: 0.0 })?
        .to_layout(Layout::Centred);
    write_pattern(&d, &ctx.file(name)?)?;
    figs.push(
        Figure::new(
            SECTION,
            name,
            "Laser speckle of a rough surface (σ = 1 µm, λ = 632.8 nm)",
            &format!(
                "Intensity of the FFT of a Gaussian random phase screen over a lit disc ({n}² screen, padded 2×, lit radius {}, seed 7; luz_fraunhofer::Speckle); fully developed speckle has contrast 1.",
                n / 4
            ),
            &ctx.remake(PART),
        )
        .number("contrast std/mean (theory 1)", format!("{:.3}", sd / mean)),
    );
    Ok(())
}

/// The Airy validation chart: dark-ring error against radius and supersampling.
fn airy_validation(ctx: &DemoContext, figs: &mut Vec<Figure>) -> Result<()> {
    // Validation chart: dark-ring error vs radius and supersampling.
    let rows = airy_sweep(ctx.quick)?;
    let mut chart = Chart {
        title: "First dark ring vs Airy: |relative error|".into(),
        x_label: "aperture radius (pixels)".into(),
        y_label: "|error| of ring 1 position".into(),
        x_log: true,
        y_log: true,
        series: Vec::new(),
    };
    for s in [1usize, 2, 4, 8] {
        let pts: Vec<(f64, f64)> = rows
            .iter()
            .filter(|row| row.1 == s)
            .map(|row| (row.0, (row.2[0] / 100.0).abs().max(1e-6)))
            .collect();
        chart.series.push(Series::new(
            format!("supersampling {s}"),
            pts,
            Style::LineMarkers,
        ));
    }
    let stem = ctx.file("pattern/airy-ring-error")?;
    chart.write(&stem)?;
    let mut f = Figure::new(
        SECTION,
        "pattern/airy-ring-error.png",
        "Airy validation: error of the first dark ring vs radius and supersampling",
        "Disc of radius R pixels in an FFT of 65R bins (ring 1 near 40 bins), located on the azimuthal \
         average to sub-bin accuracy. The error falls with R and with edge supersampling.",
        &ctx.remake(PART),
    );
    for row in &rows {
        if row.1 == 8 || row.1 == 1 {
            f = f.number(
                &format!("R={} s={}: rings 1/2/3 %, max-1 height %", row.0, row.1),
                format!(
                    "{:+.3} / {:+.3} / {:+.3}, {:+.2}",
                    row.2[0], row.2[1], row.2[2], row.3
                ),
            );
        }
    }
    figs.push(f);
    Ok(())
}
