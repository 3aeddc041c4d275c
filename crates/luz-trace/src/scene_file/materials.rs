//! `[materials.NAME]`: the named materials, diffraction over a base included.

use super::*;

pub(super) fn one() -> f32 {
    1.0
}
pub(super) fn ones() -> [f32; 3] {
    [1.0; 3]
}

/// `[materials.NAME]`.
#[derive(Debug, Clone)]
pub enum MaterialDesc {
    /// Lambertian.
    Matte {
        /// Albedo.
        albedo: [f32; 3],
    },
    /// Diffuse + normalized Phong.
    Plastic {
        /// κ_d.
        diffuse: [f32; 3],
        /// κ_s.
        specular: [f32; 3],
        /// γ.
        exponent: f32,
    },
    /// Fresnel conductor.
    Conductor {
        /// Real index per channel.
        eta: [f32; 3],
        /// Extinction per channel.
        k: [f32; 3],
    },
    /// Ideal mirror.
    Mirror {
        /// Reflectance.
        reflectance: [f32; 3],
    },
    /// Dielectric.
    Glass {
        /// Index of refraction.
        ior: f32,
        /// Transmission colour.
        colour: [f32; 3],
    },
    /// Thin linear polarizer.
    Polarizer {
        /// Transmission axis angle from the object's reference axis, degrees.
        angle: f32,
        /// Polarized channels, a subset of "rgb" (default all).
        channels: Option<String>,
        /// Transmittance along the axis (default 1).
        transmittance: f32,
    },
    /// Diffraction material (theory §8).
    Diffraction {
        /// Name of the base (matte or plastic) material.
        base: String,
        /// The pattern.
        pattern: PatternDesc,
        /// Pattern scale.
        scale: f32,
        /// Pattern strength.
        strength: f32,
        /// Falloff start.
        inner: Option<f32>,
        /// Falloff end.
        outer: Option<f32>,
        /// Per-channel coordinate scales.
        channel_scales: [f32; 3],
        /// Stam's physical mapping: the aperture pixel pitch of the pattern in µm
        /// (implied by `grating` and `disc` patterns).
        pitch_um: Option<f32>,
        /// Wavelengths of the red, green and blue channels in nm (default 645, 526, 444).
        wavelengths_nm: Option<[f32; 3]>,
        /// Centre of circular tracks (physical mapping): the grating turns around it.
        tracks_centre: Option<[f32; 3]>,
        /// Radius of the coherently lit patch in µm: the pattern's size then changes with
        /// the light's and viewer's distances through the Fresnel number.
        fresnel_radius_um: Option<f32>,
        /// Wavelength samples over 400–700 nm summed into RGB (2 to 32) instead of one
        /// wavelength per channel: a continuous rainbow.
        spectral_samples: Option<usize>,
    },
    /// Emitter (area light).
    Emissive {
        /// Radiance.
        radiance: [f32; 3],
        /// Linear polarization `{ angle = … }`, degrees from the object's reference axis.
        polarization: Option<EmitterPolarizationDesc>,
    },
    /// Thin linear retarder (wave plate).
    Retarder {
        /// Fast axis angle from the object's reference axis, degrees.
        angle: f32,
        /// Retardance in degrees (default 90: quarter-wave; 180: half-wave).
        retardance: f32,
    },
    /// Thin linear diattenuator.
    Diattenuator {
        /// Angle of its x axis from the object's reference axis, degrees.
        angle: f32,
        /// Intensity transmittance along x.
        t_x: f32,
        /// Intensity transmittance along y.
        t_y: f32,
    },
    /// Reflective wire-grid polarizer.
    WireGrid {
        /// Wire direction from the object's reference axis in the surface, degrees.
        angle: f32,
    },
}

pub(super) fn quarter_wave() -> f32 {
    90.0
}

/// `polarization = { angle = … }` of an emitter.
#[derive(Debug, Clone)]
pub struct EmitterPolarizationDesc {
    /// Angle in degrees from the object's reference axis.
    pub angle: f32,
}

/// The material types, as `type` names them.
pub(super) const MATERIALS: [&str; 11] = [
    "matte",
    "plastic",
    "conductor",
    "mirror",
    "glass",
    "polarizer",
    "diffraction",
    "emissive",
    "retarder",
    "diattenuator",
    "wire-grid",
];

impl MaterialDesc {
    pub(super) fn read(mut k: Keys) -> Result<Self> {
        let kind = k.kind("type", &MATERIALS)?;
        let d = match kind.as_str() {
            "matte" => MaterialDesc::Matte {
                albedo: k.require("albedo")?,
            },
            "plastic" => MaterialDesc::Plastic {
                diffuse: k.require("diffuse")?,
                specular: k.require("specular")?,
                exponent: k.require("exponent")?,
            },
            "conductor" => MaterialDesc::Conductor {
                eta: k.require("eta")?,
                k: k.require("k")?,
            },
            "mirror" => MaterialDesc::Mirror {
                reflectance: k.get("reflectance")?.unwrap_or_else(ones),
            },
            "glass" => MaterialDesc::Glass {
                ior: k.require("ior")?,
                colour: k.get("colour")?.unwrap_or_else(ones),
            },
            "polarizer" => MaterialDesc::Polarizer {
                angle: k.require("angle")?,
                channels: k.get("channels")?,
                transmittance: k.get("transmittance")?.unwrap_or_else(one),
            },
            "diffraction" => {
                let field = k.path_of("pattern");
                let base = k.require("base")?;
                let pattern = match k.value("pattern") {
                    Some(v) => PatternDesc::read(v, &field)?,
                    None => {
                        return Err(schema_error(
                            field,
                            "missing (this key is required: a file name or { airy = … })",
                        ));
                    }
                };
                MaterialDesc::Diffraction {
                    base,
                    pattern,
                    scale: k.get("scale")?.unwrap_or_else(one),
                    strength: k.get("strength")?.unwrap_or_else(one),
                    inner: k.get("inner")?,
                    outer: k.get("outer")?,
                    channel_scales: k.get("channel_scales")?.unwrap_or_else(ones),
                    pitch_um: k.get("pitch_um")?,
                    wavelengths_nm: k.get("wavelengths_nm")?,
                    tracks_centre: k.get("tracks_centre")?,
                    fresnel_radius_um: k.get("fresnel_radius_um")?,
                    spectral_samples: k.get("spectral_samples")?,
                }
            }
            "emissive" => MaterialDesc::Emissive {
                radiance: k.require("radiance")?,
                polarization: match k.table("polarization")? {
                    Some(mut p) => {
                        let d = EmitterPolarizationDesc {
                            angle: p.require("angle")?,
                        };
                        p.finish()?;
                        Some(d)
                    }
                    None => None,
                },
            },
            "retarder" => MaterialDesc::Retarder {
                angle: k.require("angle")?,
                retardance: k.get("retardance")?.unwrap_or_else(quarter_wave),
            },
            "diattenuator" => MaterialDesc::Diattenuator {
                angle: k.require("angle")?,
                t_x: k.require("t_x")?,
                t_y: k.require("t_y")?,
            },
            "wire-grid" => MaterialDesc::WireGrid {
                angle: k.require("angle")?,
            },
            other => return Err(unknown_type(&k, other, &MATERIALS)),
        };
        k.finish()?;
        Ok(d)
    }
}

/// The values of a diffraction material that are converted or divided before use,
/// checked with their keys so that none becomes 0, infinite or NaN on the way.
pub(super) fn check_diffraction(m: &MaterialDesc, field: &str) -> Result<()> {
    let MaterialDesc::Diffraction {
        scale,
        strength,
        channel_scales,
        pitch_um,
        wavelengths_nm,
        fresnel_radius_um,
        ..
    } = m
    else {
        return Ok(());
    };
    let f = |key: &str| format!("{field}.{key}");
    within(&f("scale"), *scale, 1e-6, 1e6, "a pattern scale")?;
    within(&f("strength"), *strength, 0.0, 1e6, "a pattern strength")?;
    for (i, c) in channel_scales.iter().enumerate() {
        within(
            &format!("{}[{i}]", f("channel_scales")),
            *c,
            1e-6,
            1e6,
            "a scale",
        )?;
    }
    if let Some(p) = pitch_um {
        within(&f("pitch_um"), *p, 1e-3, 1e4, "a pixel pitch in µm")?;
    }
    if let Some(w) = wavelengths_nm {
        for (i, l) in w.iter().enumerate() {
            within(
                &format!("{}[{i}]", f("wavelengths_nm")),
                *l,
                100.0,
                1e4,
                "a wavelength in nm",
            )?;
        }
    }
    if let Some(a) = fresnel_radius_um {
        within(&f("fresnel_radius_um"), *a, 1e-3, 1e6, "a radius in µm")?;
    }
    Ok(())
}

pub(super) fn simple_material(m: &MaterialDesc, field: &str) -> Result<Material> {
    Ok(match m {
        MaterialDesc::Matte { albedo } => Material::Matte {
            albedo: v3(*albedo),
        },
        MaterialDesc::Plastic {
            diffuse,
            specular,
            exponent,
        } => Material::Plastic {
            diffuse: v3(*diffuse),
            specular: v3(*specular),
            exponent: *exponent,
        },
        MaterialDesc::Conductor { eta, k } => Material::Conductor {
            eta: v3(*eta),
            k: v3(*k),
        },
        MaterialDesc::Mirror { reflectance } => Material::Mirror {
            reflectance: v3(*reflectance),
        },
        MaterialDesc::Glass { ior, colour } => Material::Glass {
            ior: *ior,
            colour: v3(*colour),
        },
        MaterialDesc::Polarizer {
            angle,
            channels,
            transmittance,
        } => {
            let mask = match channels {
                None => [true; 3],
                Some(c) => {
                    if c.is_empty() || !c.chars().all(|ch| "rgb".contains(ch)) {
                        return Err(TraceError::invalid(
                            format!("{field}.channels"),
                            c,
                            "must be a non-empty subset of \"rgb\"",
                        ));
                    }
                    [c.contains('r'), c.contains('g'), c.contains('b')]
                }
            };
            Material::Polarizer {
                angle_deg: *angle,
                mask,
                transmittance: *transmittance,
            }
        }
        MaterialDesc::Emissive {
            radiance,
            polarization: None,
        } => Material::Emissive {
            radiance: v3(*radiance),
        },
        MaterialDesc::Emissive {
            radiance,
            polarization: Some(p),
        } => Material::PolarizedEmissive {
            radiance: v3(*radiance),
            angle_deg: p.angle,
        },
        MaterialDesc::Retarder { angle, retardance } => Material::Retarder {
            angle_deg: *angle,
            retardance_deg: *retardance,
        },
        MaterialDesc::Diattenuator { angle, t_x, t_y } => Material::Diattenuator {
            angle_deg: *angle,
            t_x: *t_x,
            t_y: *t_y,
        },
        MaterialDesc::WireGrid { angle } => Material::WireGrid { angle_deg: *angle },
        MaterialDesc::Diffraction { .. } => {
            return Err(TraceError::invalid(
                field,
                "diffraction",
                "cannot be used here",
            ));
        }
    })
}
