//! `luz pattern`: the Fraunhofer diffraction pattern of an aperture (docs/theory.md §6).
//!
//! The job is luz-fraunhofer's [`PatternJob`]: aperture → zero-padded real-to-complex FFT
//! → intensity → optional colour composite → display form and normalisation → layout →
//! PNG/TGA (8-bit sRGB) or EXR (float). `--json` prints `{"seconds", "aperture_s", "fft_s",
//! "bands_s", "tone_map_s", "write_s", "fft_size", "first_zero_bins", "energy_ratio", …}`,
//! `seconds` (and `total_seconds`) being the sum of the stages.

use anyhow::ensure;
use luz_fraunhofer::{FraunhoferError, PatternJob, PatternSummary, spec};
use std::path::PathBuf;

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
    /// default 31). Without it the pattern is written in grey. Also spelt `--color`.
    #[arg(long, visible_alias = "color")]
    pub colour: Option<String>,
    /// Light of the spectral composite: equal | d65 | laser:NM.
    #[arg(long, default_value = "d65")]
    pub light: String,
    /// Layout of the output: corner (zero frequency at the corners, for textures) or centred
    /// (also spelt centered).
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

/// `value` where it is a finite number; JSON has no NaN or infinity.
fn finite(value: Option<f64>) -> Option<f64> {
    value.filter(|v| v.is_finite())
}

/// The job these arguments describe; every option that does not parse is an error naming
/// it, before any work.
fn job_of(args: &Args) -> anyhow::Result<PatternJob> {
    let named =
        |option: &str, value: &str, e: FraunhoferError| anyhow::anyhow!("{option} {value}: {e}");
    let mut job = PatternJob::new(&args.aperture, args.size, args.pad, args.out.clone());
    job.form = spec::form(&args.form).map_err(|e| named("--form", &args.form, e))?;
    job.layout = spec::layout(&args.layout).map_err(|e| named("--layout", &args.layout, e))?;
    job.normalise = spec::normalisation(&args.normalise)
        .map_err(|e| named("--normalise", &args.normalise, e))?;
    if let Some(c) = &args.colour {
        job.colour = Some(spec::colour(c).map_err(|e| named("--colour", c, e))?);
        if c.starts_with("spectral") {
            job.light = spec::light(&args.light).map_err(|e| named("--light", &args.light, e))?;
        }
    }
    if let Some(p) = args.pitch_um {
        ensure!(
            p.is_finite() && p > 0.0,
            "--pitch-um {p}: must be a finite pixel pitch > 0"
        );
    }
    ensure!(
        args.wavelength_nm.is_finite() && args.wavelength_nm > 0.0,
        "--wavelength-nm {}: must be a finite wavelength > 0",
        args.wavelength_nm
    );
    if let Some(z) = args.distance_mm {
        ensure!(
            z.is_finite() && z > 0.0,
            "--distance-mm {z}: must be a finite distance > 0"
        );
    }
    job.supersample = args.supersample;
    job.pitch_um = args.pitch_um;
    job.wavelength_nm = args.wavelength_nm;
    job.distance_mm = args.distance_mm;
    Ok(job)
}

/// The `--json` object of a job's summary: the whole time, its stages and the figures.
fn summary_json(s: &PatternSummary) -> serde_json::Value {
    let mut j = serde_json::json!({
        "seconds": finite(Some(s.seconds)),
        "total_seconds": finite(Some(s.seconds)),
        "fft_size": s.fft_size,
        "first_zero_bins": finite(s.first_zero_bins),
        "energy_ratio": finite(s.energy_ratio),
        "aperture_size": s.aperture_size,
        "out": s.out.display().to_string(),
    });
    for (k, v) in s.stages.named() {
        j[k] = finite(Some(v)).into();
    }
    if let Some(n) = &s.near {
        j["on_axis"] = finite(Some(n.on_axis)).into();
        j["fresnel_number"] = finite(Some(n.fresnel_number)).into();
        j["method"] = n.method.clone().into();
        if !n.warnings.is_empty() {
            j["warnings"] = n.warnings.clone().into();
        }
    }
    j
}

/// Runs `luz pattern`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let job = job_of(&args)?;
    let (summary, _) = job.run().map_err(|e| match e {
        FraunhoferError::BadSpec { .. } => {
            anyhow::anyhow!("--aperture {}: {e}", args.aperture)
        }
        e => e.into(),
    })?;
    if args.json {
        println!("{}", summary_json(&summary));
    } else {
        let st = &summary.stages;
        eprintln!(
            "luz pattern: wrote {} ({}² FFT) in {:.3} s (aperture {:.3} s, FFT {:.3} s, bands {:.3} s, tone map {:.3} s, write {:.3} s); first dark ring {} bins; energy ratio {}",
            summary.out.display(),
            summary.fft_size,
            summary.seconds,
            st.aperture,
            st.fft,
            st.bands,
            st.tone_map,
            st.write,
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
