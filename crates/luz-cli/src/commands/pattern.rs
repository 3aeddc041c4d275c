//! `luz pattern`: the Fraunhofer diffraction pattern of an aperture (docs/theory.md §6), and the
//! diffraction part of `luz demo`.
//!
//! The job: aperture → zero-padded real-to-complex FFT → intensity → optional colour
//! composite (the thesis's three scaled channels, or a spectral composite) → display form
//! and normalisation → layout → PNG/TGA (8-bit sRGB) or EXR (float). `--json` prints
//! `{"seconds", "fft_size", "first_zero_bins", "energy_ratio", …}`.

use anyhow::{Context, bail};
use luz_fraunhofer::{
    Aperture, FarField, Form, Layout, Light, Normalisation, Pattern, RgbImage, SpectralComposite,
    thesis_composite, write_pattern,
};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `luz pattern`.
#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    /// circle[:R] | hexagon[:R] | polygon:N[:R] | cd-pit | cd-tracks[:SEED] | slit[:W] |
    /// grating:N[:W[:SPACING]] | grating2d:N[:HOLE[:SPACING]] | a PNG/TGA file.
    /// R, W, HOLE and SPACING are in pixels of the N×N aperture image (default R = N/8).
    #[arg(long, default_value = "circle")]
    pub aperture: String,
    /// Aperture image size N (N × N pixels; a file keeps its own size).
    #[arg(long, default_value_t = 512)]
    pub size: usize,
    /// Zero-padding factor: the FFT is pad·N on a side.
    #[arg(long, default_value_t = 2)]
    pub pad: usize,
    /// modulus | squared | log-squared[:W] (W, the log weight, default 1000).
    #[arg(long, default_value = "log-squared")]
    pub form: String,
    /// peak | excluding-peak | energy | none.
    #[arg(long, default_value = "peak")]
    pub normalise: String,
    /// Colour: rgb3 (the thesis's 645/526/444 nm composite) or spectral[:N] (N wavelengths,
    /// default 31). Without it the pattern is written in grey.
    #[arg(long)]
    pub color: Option<String>,
    /// Light of the spectral composite: equal | d65 | laser:NM.
    #[arg(long, default_value = "d65")]
    pub light: String,
    /// Layout of the output: corner (zero frequency at the corners, for textures) or centered.
    #[arg(long, default_value = "corner")]
    pub layout: String,
    /// Supersampling of the built-in shapes' edges (s × s samples per edge pixel).
    #[arg(long, default_value_t = 4)]
    pub supersample: usize,
    /// Pixel pitch in micrometres (default 1; for cd-pit and cd-tracks, chosen so the
    /// pit is N/8 pixels long and a track patch holds 16 tracks).
    #[arg(long)]
    pub pitch_um: Option<f64>,
    /// Reference wavelength of the pattern in nm (the red channel of rgb3).
    #[arg(long, default_value_t = 645.0)]
    pub wavelength_nm: f64,
    /// Distance from the aperture to the observation plane in mm: the near-field (Fresnel)
    /// pattern there, propagated by the angular spectrum or the Fresnel impulse response
    /// (docs/fraunhofer.md). Omitted: the far field.
    #[arg(long)]
    pub distance_mm: Option<f64>,
    /// Output file: .png, .tga or .exr.
    #[arg(long, default_value = "pattern.png")]
    pub out: PathBuf,
    /// Print a JSON summary on stdout.
    #[arg(long)]
    pub json: bool,
}

impl Args {
    pub fn with(aperture: &str, size: usize, pad: usize, out: PathBuf) -> Args {
        Args {
            aperture: aperture.into(),
            size,
            pad,
            form: "log-squared".into(),
            normalise: "peak".into(),
            color: None,
            light: "d65".into(),
            layout: "centered".into(),
            supersample: 8,
            pitch_um: None,
            wavelength_nm: 645.0,
            distance_mm: None,
            out,
            json: false,
        }
    }
}

fn num(s: &str, what: &str) -> anyhow::Result<f64> {
    s.parse::<f64>()
        .ok()
        .filter(|v| v.is_finite() && *v > 0.0)
        .with_context(|| format!("{what} {s:?} must be a positive number"))
}

fn count(s: &str, what: &str) -> anyhow::Result<usize> {
    s.parse::<usize>()
        .ok()
        .filter(|v| *v > 0)
        .with_context(|| format!("{what} {s:?} must be a positive integer"))
}

/// Builds the aperture named by `--aperture` (luz_fraunhofer::spec).
fn build_aperture(args: &Args) -> anyhow::Result<Aperture> {
    Ok(luz_fraunhofer::spec::aperture(
        &args.aperture,
        args.size,
        args.pitch_um.map(|p| p * 1e-6),
        args.supersample,
    )?)
}

fn parse_form(s: &str) -> anyhow::Result<Form> {
    let (name, w) = s.split_once(':').map_or((s, None), |(a, b)| (a, Some(b)));
    if let (Some(w), "modulus" | "squared") = (w, name) {
        bail!(
            "form {s:?}: {name} takes no parameter (`:{w}` does not apply); only log-squared[:W] does"
        );
    }
    Ok(match name {
        "modulus" => Form::Modulus,
        "squared" => Form::Squared,
        "log-squared" => Form::LogSquared {
            weight: w.map_or(Ok(1000.0), |v| num(v, "log weight"))? as f32,
        },
        _ => bail!("form {s:?}: expected modulus, squared or log-squared[:W]"),
    })
}

fn parse_light(s: &str) -> anyhow::Result<Light> {
    Ok(match s {
        "equal" => Light::EqualEnergy,
        "d65" => Light::D65,
        _ => match s.strip_prefix("laser:") {
            Some(nm) => Light::Laser {
                wavelength_nm: num(nm, "laser wavelength")?,
            },
            None => bail!("light {s:?}: expected equal, d65 or laser:NM"),
        },
    })
}

fn parse_layout(s: &str) -> anyhow::Result<Layout> {
    match s {
        "corner" => Ok(Layout::Corner),
        "centered" | "centred" => Ok(Layout::Centered),
        _ => bail!("layout {s:?}: expected corner or centered"),
    }
}

fn parse_normalisation(s: &str, ring: Option<f64>) -> anyhow::Result<Normalisation> {
    Ok(match s {
        "peak" => Normalisation::Peak,
        "energy" => Normalisation::Energy,
        "none" => Normalisation::None,
        "excluding-peak" => Normalisation::ExcludingPeak {
            radius: ring.unwrap_or(1.0),
        },
        _ => bail!("normalisation {s:?}: expected peak, excluding-peak, energy or none"),
    })
}

/// What one pattern job measured.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Summary {
    /// Wall time of the whole job (aperture to file), seconds.
    pub seconds: f64,
    /// Padded FFT size (width; the FFT is square for built-in apertures).
    pub fft_size: usize,
    /// First dark ring of the azimuthally averaged intensity, bins of the padded FFT.
    pub first_zero_bins: Option<f64>,
    /// Pattern energy / aperture energy (1 by Parseval); None for an opaque aperture.
    pub energy_ratio: Option<f64>,
    /// Aperture size in pixels.
    pub aperture_size: [usize; 2],
    /// The output file.
    pub out: String,
    /// Near field: intensity on the aperture's axis relative to the incident plane wave.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub on_axis: Option<f64>,
    /// Near field: Fresnel number a²/(λz) of the aperture's open area.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fresnel_number: Option<f64>,
    /// Near field: the propagator used.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub method: Option<String>,
    /// Near field: sampling conditions that do not hold.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

/// Runs one pattern job; returns its summary (the intensity too, for the demo's numbers).
pub fn job(args: &Args) -> anyhow::Result<(Summary, Pattern)> {
    let started = Instant::now();
    let form = parse_form(&args.form).with_context(|| format!("--form {}", args.form))?;
    let layout = parse_layout(&args.layout).with_context(|| format!("--layout {}", args.layout))?;
    if let Some(c) = &args.color
        && c.starts_with("spectral")
    {
        parse_light(&args.light).with_context(|| format!("--light {}", args.light))?;
    }
    if let Some(p) = args.pitch_um {
        anyhow::ensure!(
            p.is_finite() && p > 0.0,
            "--pitch-um {p}: must be a finite pixel pitch > 0"
        );
    }
    // An aperture that is a file (anything not a built-in shape) is an input.
    let aperture_file = Path::new(&args.aperture);
    if aperture_file.exists() {
        luz_io::check_not_input(&args.out, [aperture_file])?;
    }
    anyhow::ensure!(
        args.wavelength_nm.is_finite() && args.wavelength_nm > 0.0,
        "--wavelength-nm {}: must be a finite wavelength > 0",
        args.wavelength_nm
    );
    let aperture = build_aperture(args).with_context(|| format!("--aperture {}", args.aperture))?;
    let (intensity, fft_size, near) = match args.distance_mm {
        None => {
            let far = FarField::new(aperture.width(), aperture.height(), args.pad)?;
            (far.intensity(&aperture)?, far.padded_size().0, None)
        }
        Some(z) => {
            anyhow::ensure!(
                z.is_finite() && z > 0.0,
                "--distance-mm {z}: must be a finite distance > 0"
            );
            let r = luz_fraunhofer::near_field(
                &aperture,
                args.pad,
                args.wavelength_nm * 1e-9,
                z * 1e-3,
            )?;
            let size = r.intensity.width();
            let warnings = r.warnings.iter().map(|w| w.to_string()).collect();
            let near = (
                r.on_axis,
                r.fresnel_number,
                r.method.name().to_string(),
                warnings,
            );
            (r.intensity, size, Some(near))
        }
    };
    let ring = if near.is_none() {
        intensity.first_dark_ring()
    } else {
        None
    };
    let normalisation = parse_normalisation(&args.normalise, ring.map(|r| r * 1.2))
        .with_context(|| format!("--normalise {}", args.normalise))?;
    let energy = aperture.energy();
    let energy_ratio = (energy > 0.0 && near.is_none()).then(|| intensity.total() / energy);
    match args.color.as_deref() {
        None => {
            let d = intensity.display(form, normalisation)?.to_layout(layout);
            write_pattern(&d, &args.out)?;
        }
        Some(c) => {
            let rgb: RgbImage = if c == "rgb3" {
                // The thesis scales the display-form pattern: apply the form once to the
                // single channel, then resample it for green and blue.
                thesis_composite(&intensity.display(form, normalisation)?)
            } else if let Some(rest) = c.strip_prefix("spectral") {
                let n = match rest.strip_prefix(':') {
                    Some(v) => count(v, "spectral samples")?,
                    None if rest.is_empty() => 31,
                    None => bail!("color {c:?}: expected rgb3 or spectral[:N]"),
                };
                // Spectral weights apply to intensities: compose first, then the form.
                let mut rgb =
                    SpectralComposite::new(parse_light(&args.light)?, n, args.wavelength_nm)?
                        .apply(&intensity);
                rgb.display(form, normalisation)?;
                rgb
            } else {
                bail!("color {c:?}: expected rgb3 or spectral[:N]");
            };
            rgb.to_layout(layout).write(&args.out)?;
        }
    }
    let summary = Summary {
        seconds: started.elapsed().as_secs_f64(),
        fft_size,
        first_zero_bins: ring,
        energy_ratio,
        aperture_size: [aperture.width(), aperture.height()],
        out: args.out.display().to_string(),
        on_axis: near.as_ref().map(|n| n.0),
        fresnel_number: near.as_ref().map(|n| n.1),
        method: near.as_ref().map(|n| n.2.clone()),
        warnings: near.map(|n| n.3).unwrap_or_default(),
    };
    Ok((summary, intensity))
}

/// Runs `luz pattern`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let (summary, _) = job(&args)?;
    if args.json {
        println!("{}", serde_json::to_string(&summary)?);
    } else {
        eprintln!(
            "luz pattern: wrote {} ({}² FFT) in {:.3} s; first dark ring {} bins; energy ratio {}",
            summary.out,
            summary.fft_size,
            summary.seconds,
            summary
                .first_zero_bins
                .map_or("none".into(), |r| format!("{r:.3}")),
            summary
                .energy_ratio
                .map_or("n/a".into(), |e| format!("{e:.6}")),
        );
    }
    Ok(())
}
