//! The whole job of `luz pattern`: aperture → zero-padded FFT (or a near-field
//! propagation) → intensity → optional colour composite (the thesis's three scaled
//! channels, or a spectral composite) → display form and normalisation → layout →
//! PNG/TGA (8-bit sRGB) or EXR (float), timed stage by stage.
//!
//! The options written as text parse with [`crate::spec`].

use crate::aperture::Aperture;
use crate::colour::{Illuminant, SpectralComposite, thesis_composite};
use crate::error::{Result, invalid};
use crate::farfield::FarField;
use crate::nearfield::near_field;
use crate::pattern::{Form, Layout, Normalisation, Pattern};
use crate::rgb::{RgbImage, write_pattern};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The colour of a job's output.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Colour {
    /// The thesis's composite: the display-form pattern resampled for 645/526/444 nm.
    Thesis,
    /// A spectral composite of `samples` wavelengths under the job's light.
    Spectral {
        /// Wavelengths sampled across the visible range.
        samples: usize,
    },
}

/// How a job scales the display values ([`Normalisation`], with the excluded disc chosen
/// from the pattern).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NormaliseBy {
    /// The peak becomes 1.
    Peak,
    /// The largest value outside 1.2 first dark rings (1 bin when there is no ring)
    /// becomes 1, so the central lobe saturates.
    ExcludingPeak,
    /// The values sum to 1.
    Energy,
    /// The values as they are.
    None,
}

/// One pattern job (the options of `luz pattern`).
#[derive(Debug, Clone)]
pub struct PatternJob {
    /// The aperture as text ([`crate::spec::aperture`]): a built-in shape or an image file.
    pub aperture: String,
    /// Aperture image side N (a file keeps its own size).
    pub size: usize,
    /// Zero-padding factor: the FFT is pad·N on a side.
    pub pad: usize,
    /// Display form.
    pub form: Form,
    /// Normalisation of the display values.
    pub normalise: NormaliseBy,
    /// Colour composite; `None` writes the pattern in grey.
    pub colour: Option<Colour>,
    /// Illuminant of a spectral composite.
    pub light: Illuminant,
    /// Layout of the output.
    pub layout: Layout,
    /// Supersampling of the built-in shapes' edges (s × s samples per edge pixel).
    pub supersample: usize,
    /// Pixel pitch in micrometres (`None`: the shape's own default).
    pub pitch_um: Option<f64>,
    /// Reference wavelength in nm (the red channel of the thesis composite).
    pub wavelength_nm: f64,
    /// Distance to the observation plane in mm for a near-field pattern; `None`: the far
    /// field.
    pub distance_mm: Option<f64>,
    /// Output file: .png, .tga or .exr.
    pub out: PathBuf,
}

/// Seconds of each stage of a job; they add up to [`PatternSummary::seconds`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PatternStages {
    /// Checking the options and building (or reading) the aperture.
    pub aperture: f64,
    /// The FFT (or the near-field propagation) to intensity, with its dark ring and energy.
    pub fft: f64,
    /// The colour bands of a composite (0 for a grey pattern).
    pub bands: f64,
    /// The display form and normalisation.
    pub tone_map: f64,
    /// The layout, encoding and writing the file.
    pub write: f64,
}

impl PatternStages {
    /// The stages as `(name, seconds)` pairs, in the order they run.
    pub fn named(&self) -> [(&'static str, f64); 5] {
        [
            ("aperture_s", self.aperture),
            ("fft_s", self.fft),
            ("bands_s", self.bands),
            ("tone_map_s", self.tone_map),
            ("write_s", self.write),
        ]
    }

    /// Their sum.
    pub fn total(&self) -> f64 {
        self.named().iter().map(|(_, s)| s).sum()
    }
}

/// What a near-field job measured.
#[derive(Debug, Clone, PartialEq)]
pub struct NearSummary {
    /// Intensity on the aperture's axis relative to the incident plane wave.
    pub on_axis: f64,
    /// Fresnel number a²/(λz) of the aperture's open area.
    pub fresnel_number: f64,
    /// The propagator used.
    pub method: String,
    /// Sampling conditions that do not hold.
    pub warnings: Vec<String>,
}

/// What one pattern job measured.
#[derive(Debug, Clone, PartialEq)]
pub struct PatternSummary {
    /// Wall time of the whole job (aperture to file), the sum of the stages.
    pub seconds: f64,
    /// Each stage's seconds.
    pub stages: PatternStages,
    /// Padded FFT size (width; the FFT is square for built-in apertures).
    pub fft_size: usize,
    /// First dark ring of the azimuthally averaged intensity, bins of the padded FFT.
    pub first_zero_bins: Option<f64>,
    /// Pattern energy / aperture energy (1 by Parseval); `None` for an opaque aperture
    /// or a near field.
    pub energy_ratio: Option<f64>,
    /// Aperture size in pixels.
    pub aperture_size: [usize; 2],
    /// The output file.
    pub out: PathBuf,
    /// The near-field figures, for a job with a distance.
    pub near: Option<NearSummary>,
}

/// Seconds between successive calls.
struct Lap(Instant);

impl Lap {
    fn split(&mut self) -> f64 {
        let now = Instant::now();
        let s = now.duration_since(self.0).as_secs_f64();
        self.0 = now;
        s
    }
}

impl PatternJob {
    /// A job with the defaults of `luz pattern` (log-squared form, peak normalisation,
    /// grey, corner layout, 4× supersampling, 645 nm, far field, D65 light).
    pub fn new(aperture: &str, size: usize, pad: usize, out: impl Into<PathBuf>) -> Self {
        PatternJob {
            aperture: aperture.into(),
            size,
            pad,
            form: Form::LogSquared { weight: 1000.0 },
            normalise: NormaliseBy::Peak,
            colour: None,
            light: Illuminant::D65,
            layout: Layout::Corner,
            supersample: 4,
            pitch_um: None,
            wavelength_nm: 645.0,
            distance_mm: None,
            out: out.into(),
        }
    }

    /// Checks the numbers a job needs before any work.
    fn check(&self) -> Result<()> {
        if let Some(p) = self.pitch_um
            && !(p.is_finite() && p > 0.0)
        {
            return Err(invalid("pitch (µm)", p, "must be a finite pixel pitch > 0"));
        }
        if !(self.wavelength_nm.is_finite() && self.wavelength_nm > 0.0) {
            return Err(invalid(
                "wavelength (nm)",
                self.wavelength_nm,
                "must be a finite wavelength > 0",
            ));
        }
        if let Some(z) = self.distance_mm
            && !(z.is_finite() && z > 0.0)
        {
            return Err(invalid("distance (mm)", z, "must be a finite distance > 0"));
        }
        // An aperture that is a file (anything not a built-in shape) is an input.
        let aperture_file = Path::new(&self.aperture);
        if aperture_file.exists() {
            luz_io::check_not_input(&self.out, [aperture_file])?;
        }
        Ok(())
    }

    /// Runs the job: writes [`PatternJob::out`] and returns the summary with the
    /// intensity (corner-centred, before the display form).
    pub fn run(&self) -> Result<(PatternSummary, Pattern)> {
        let mut lap = Lap(Instant::now());
        let mut stages = PatternStages::default();
        self.check()?;
        let aperture = crate::spec::aperture(
            &self.aperture,
            self.size,
            self.pitch_um.map(|p| p * 1e-6),
            self.supersample,
        )?;
        stages.aperture = lap.split();
        let (intensity, fft_size, near) = self.intensity(&aperture)?;
        let ring = if near.is_none() {
            intensity.first_dark_ring()
        } else {
            None
        };
        let energy = aperture.energy();
        let energy_ratio = (energy > 0.0 && near.is_none()).then(|| intensity.total() / energy);
        stages.fft = lap.split();
        let normalisation = match self.normalise {
            NormaliseBy::Peak => Normalisation::Peak,
            NormaliseBy::Energy => Normalisation::Energy,
            NormaliseBy::None => Normalisation::None,
            NormaliseBy::ExcludingPeak => Normalisation::ExcludingPeak {
                radius: ring.map_or(1.0, |r| r * 1.2),
            },
        };
        self.write(&intensity, normalisation, &mut stages, &mut lap)?;
        let summary = PatternSummary {
            seconds: stages.total(),
            stages,
            fft_size,
            first_zero_bins: ring,
            energy_ratio,
            aperture_size: [aperture.width(), aperture.height()],
            out: self.out.clone(),
            near,
        };
        Ok((summary, intensity))
    }

    /// The intensity of `aperture` in the far field or at the job's distance, its width
    /// and, for a near field, what the propagation measured.
    fn intensity(&self, aperture: &Aperture) -> Result<(Pattern, usize, Option<NearSummary>)> {
        match self.distance_mm {
            None => {
                let far = FarField::new(aperture.width(), aperture.height(), self.pad)?;
                Ok((far.intensity(aperture)?, far.padded_size().0, None))
            }
            Some(z) => {
                let r = near_field(aperture, self.pad, self.wavelength_nm * 1e-9, z * 1e-3)?;
                let size = r.intensity.width();
                let near = NearSummary {
                    on_axis: r.on_axis,
                    fresnel_number: r.fresnel_number,
                    method: r.method.name().to_string(),
                    warnings: r.warnings.iter().map(|w| w.to_string()).collect(),
                };
                Ok((r.intensity, size, Some(near)))
            }
        }
    }

    /// Colour, display form, layout and file, timed into `stages`.
    fn write(
        &self,
        intensity: &Pattern,
        normalisation: Normalisation,
        stages: &mut PatternStages,
        lap: &mut Lap,
    ) -> Result<()> {
        let form = self.form;
        match self.colour {
            None => {
                let d = intensity.display(form, normalisation)?;
                stages.tone_map = lap.split();
                write_pattern(&d.to_layout(self.layout), &self.out)?;
            }
            Some(Colour::Thesis) => {
                // The thesis scales the display-form pattern: apply the form once to the
                // single channel, then resample it for green and blue.
                let d = intensity.display(form, normalisation)?;
                stages.tone_map = lap.split();
                let rgb = thesis_composite(&d);
                stages.bands = lap.split();
                rgb.to_layout(self.layout).write(&self.out)?;
            }
            Some(Colour::Spectral { samples }) => {
                // Spectral weights apply to intensities: compose first, then the form.
                let mut rgb: RgbImage =
                    SpectralComposite::new(self.light, samples, self.wavelength_nm)?
                        .apply(intensity);
                stages.bands = lap.split();
                rgb.display(form, normalisation)?;
                stages.tone_map = lap.split();
                rgb.to_layout(self.layout).write(&self.out)?;
            }
        }
        stages.write = lap.split();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_job_writes_its_file_and_its_stages_add_up() {
        let dir = std::env::temp_dir().join(format!("luz-pattern-job-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut job = PatternJob::new("circle:4", 32, 2, dir.join("p.png"));
        job.colour = Some(Colour::Thesis);
        let (s, intensity) = job.run().unwrap();
        assert!(dir.join("p.png").is_file());
        assert_eq!(s.fft_size, 64);
        assert_eq!(intensity.width(), 64);
        assert!((s.seconds - s.stages.total()).abs() < 1e-12);
        assert!(
            s.stages
                .named()
                .iter()
                .all(|(_, t)| t.is_finite() && *t >= 0.0)
        );
        assert!((s.energy_ratio.unwrap() - 1.0).abs() < 1e-3);
        job.wavelength_nm = f64::NAN;
        assert!(job.run().unwrap_err().to_string().contains("wavelength"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
