//! `[render]`: the integrator, depth, samples, seed and polarization mode.

use super::*;

/// `[render]`.
#[derive(Debug, Clone, Default)]
pub struct RenderDesc {
    /// `"whitted"` (default) or `"local"`.
    pub integrator: Option<String>,
    /// Maximum specular depth.
    pub max_depth: Option<u32>,
    /// Samples per pixel.
    pub spp: Option<u32>,
    /// Samples per area light.
    pub area_samples: Option<u32>,
    /// Shadow rays in the local integrator.
    pub shadows: Option<bool>,
    /// Sampler seed.
    pub seed: Option<u64>,
    /// Background radiance.
    pub background: Option<[f32; 3]>,
    /// `"auto"`, `"on"` or `"off"`.
    pub polarization: Option<String>,
}

impl RenderDesc {
    pub(super) fn read(mut k: Keys) -> Result<Self> {
        let d = RenderDesc {
            integrator: k.get("integrator")?,
            max_depth: k.get("max_depth")?,
            spp: k.get("spp")?,
            area_samples: k.get("area_samples")?,
            shadows: k.get("shadows")?,
            seed: k.get("seed")?,
            background: k.get("background")?,
            polarization: k.get("polarization")?,
        };
        k.finish()?;
        Ok(d)
    }
}

impl RenderDesc {
    /// The settings, with defaults for missing values.
    pub fn settings(&self) -> Result<RenderSettings> {
        let mut s = RenderSettings::default();
        if let Some(i) = &self.integrator {
            s.integrator = match i.as_str() {
                "local" => IntegratorKind::Local,
                "whitted" => IntegratorKind::Whitted,
                other => {
                    return Err(TraceError::invalid(
                        "render.integrator",
                        other,
                        "must be \"local\" or \"whitted\"",
                    ));
                }
            };
        }
        if let Some(p) = &self.polarization {
            s.polarization = match p.as_str() {
                "auto" => PolarizationMode::Auto,
                "on" => PolarizationMode::On,
                "off" => PolarizationMode::Off,
                other => {
                    return Err(TraceError::invalid(
                        "render.polarization",
                        other,
                        "must be \"auto\", \"on\" or \"off\"",
                    ));
                }
            };
        }
        if let Some(d) = self.max_depth {
            s.max_depth = d;
        }
        if let Some(n) = self.spp {
            if n == 0 {
                return Err(TraceError::invalid("render.spp", n, "must be >= 1"));
            }
            s.spp = n;
        }
        if let Some(n) = self.area_samples {
            if n == 0 {
                return Err(TraceError::invalid(
                    "render.area_samples",
                    n,
                    "must be >= 1",
                ));
            }
            s.area_samples = n;
        }
        if let Some(b) = self.shadows {
            s.shadows = b;
        }
        if let Some(seed) = self.seed {
            s.seed = seed;
        }
        if let Some(bg) = self.background {
            s.background = crate::error::check_colour("render.background", v3(bg))?;
        }
        s.validate("render")?;
        Ok(s)
    }
}
