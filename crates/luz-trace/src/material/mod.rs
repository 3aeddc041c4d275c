//! Materials (theory §4, §8): matte, plastic, mirror/conductor, glass, polarizing filter,
//! diffraction and emitters.

use crate::error::{Result, TraceError, check_colour, non_negative, positive};
use crate::pattern::PatternTexture;
use crate::radiance::Radiance;
use crate::ray::{orthonormal_basis, perpendicular, reflect};
use glam::Vec3;
use std::f32::consts::{FRAC_1_PI, PI};
use std::sync::Arc;

mod flags;

pub use flags::MaterialFlags;

/// How a surface scatters light.
#[derive(Debug, Clone, PartialEq)]
pub enum Material {
    /// Lambertian reflector of the given albedo (BRDF `albedo/π`); a depolarizer
    /// (theory §7: Mueller `diag(σ,0,0,0)`).
    Matte {
        /// Diffuse albedo per channel, in `[0, 1]`.
        albedo: Vec3,
    },
    /// Diffuse plus **normalized Phong** specular lobe:
    /// `f = κ_d/π + κ_s (γ+2)/(2π) ⟨r,e⟩^γ` in the whitted integrator; in the `local`
    /// integrator the thesis's unnormalised `κ_d⟨n,ℓ⟩ + κ_s⟨r,e⟩^γ` (theory §4). Depolarizing.
    Plastic {
        /// Diffuse coefficient κ_d per channel.
        diffuse: Vec3,
        /// Specular coefficient κ_s per channel.
        specular: Vec3,
        /// Phong exponent γ.
        exponent: f32,
    },
    /// Perfect specular reflector with Fresnel reflectance of a conductor of complex
    /// index `eta + i·k` per channel (gold, silver, aluminium, …).
    Conductor {
        /// Real part of the refractive index per channel.
        eta: Vec3,
        /// Extinction coefficient per channel.
        k: Vec3,
    },
    /// Ideal, non-polarizing mirror with a fixed reflectance per channel.
    Mirror {
        /// Reflectance per channel.
        reflectance: Vec3,
    },
    /// Smooth dielectric (reflection + refraction with Fresnel), optionally coloured
    /// (the transmitted part is multiplied by `colour`).
    Glass {
        /// Refractive index relative to the outside (> 0).
        ior: f32,
        /// Transmission tint per channel.
        colour: Vec3,
    },
    /// A thin, transparent ideal linear polarizer (theory §7, corrected matrix). Rays go
    /// straight through it. Its transmission axis lies at `angle_deg` from the object's
    /// reference axis (quads: their `u` edge; other shapes: their transformed x axis),
    /// measured counter-clockwise seen by an observer looking into the beam, so rotating
    /// the object rotates the filter. Channels with `mask[c] == false` pass unchanged.
    Polarizer {
        /// Transmission axis angle in degrees from the object's reference axis.
        angle_deg: f32,
        /// Which channels (red, green, blue) are polarized; others pass unchanged.
        mask: [bool; 3],
        /// Transmittance of the polarized channels along the axis (1 = ideal).
        transmittance: f32,
    },
    /// A thin, transparent linear retarder (wave plate): fast axis at `angle_deg` from the
    /// object's reference axis (measured as for [`Material::Polarizer`]), the slow axis
    /// delayed by `retardance_deg` (90: quarter-wave, 180: half-wave). luz-polar's
    /// `Mueller::linear_retarder` (Goldstein eq. 6.43, as Mitsuba 3). Rays go straight
    /// through it.
    Retarder {
        /// Fast axis angle in degrees from the object's reference axis.
        angle_deg: f32,
        /// Retardance in degrees.
        retardance_deg: f32,
    },
    /// A thin, transparent linear diattenuator: intensity transmittances `t_x` along the
    /// axis at `angle_deg` from the object's reference axis and `t_y` across it
    /// (luz-polar's `Mueller::diattenuator`; `t_y = 0` is a polarizer, `t_x = t_y` a
    /// neutral filter). Rays go straight through it.
    Diattenuator {
        /// Angle of the x axis in degrees from the object's reference axis.
        angle_deg: f32,
        /// Intensity transmittance along x, in [0, 1].
        t_x: f32,
        /// Intensity transmittance along y, in [0, 1].
        t_y: f32,
    },
    /// An ideal reflective wire-grid polarizer: the field component along the wires is
    /// reflected (as by a mirror), the one across them transmitted, so R + T = 1 for every
    /// polarization. The wires run at `angle_deg` from the object's reference axis in the
    /// surface. Like mirrors and glass it casts a shadow (the Whitted model has no
    /// caustics).
    WireGrid {
        /// Wire direction in degrees from the object's reference axis, in the surface.
        angle_deg: f32,
    },
    /// The diffraction material of theory §8: a base reflector plus a pattern placed
    /// around the specular direction of each light.
    Diffraction(Diffraction),
    /// An emitter: shapes with it are area lights, seen with this radiance.
    Emissive {
        /// Emitted radiance per channel (front side only).
        radiance: Vec3,
    },
    /// A linearly polarized emitter (a lamp behind a polarizing sheet): its field lies at
    /// `angle_deg` from the object's reference axis projected across each emitted ray,
    /// measured as for [`crate::light::LinearPolarization`].
    PolarizedEmissive {
        /// Emitted radiance per channel (front side only).
        radiance: Vec3,
        /// Polarization angle in degrees from the object's reference axis.
        angle_deg: f32,
    },
}

/// A thin element's Mueller matrix in its own frame (x = the element's axis), row-major,
/// f32: `m[i][j]` = mᵢⱼ.
pub type ElementMatrix = [[f32; 4]; 4];

fn element_matrix(m: &luz_polar::Mueller) -> ElementMatrix {
    m.rows().map(|r| r.map(|v| v as f32))
}

/// The diffraction material of theory §8.
///
/// For a light direction `ω_i` and view direction `ω_o` at a point of normal `n`:
/// `r = reflect(ω_i, n)` is the specular direction; `(v₂, v₃)` is an orthonormal pair
/// perpendicular to `r`, with `v₂` the object's reference axis projected off `r`
/// (so the pattern turns with the object — robust for every `r`, unlike the thesis's
/// component swap); the texture coordinates are `scale · (⟨ω_o,v₂⟩, ⟨ω_o,v₃⟩)` (one
/// texture width per `1/scale` of sine of the angle from `r`), channel `c` optionally
/// stretched by `channel_scales[c]` (one stored pattern sampled at three wavelengths).
/// The texel is weighted by the trapezoidal falloff `w(ρ)`, `ρ = |(⟨ω_o,v₂⟩,⟨ω_o,v₃⟩)|`:
/// 1 for `ρ ≤ inner`, linear down to 0 at `ρ = outer`, 0 behind the surface. The
/// reflected radiance under irradiance `E` is `E · (f_base + strength · T · w)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Diffraction {
    /// The material's own reflectance (matte or plastic).
    pub base: Box<Material>,
    /// The corner-centred pattern.
    pub pattern: Arc<PatternTexture>,
    /// Texture widths per unit sine of the angle from the specular direction.
    pub scale: f32,
    /// Multiplier of the pattern (1/sr).
    pub strength: f32,
    /// Falloff start (sine of the angle from the specular direction).
    pub inner: f32,
    /// Falloff end (`> inner`).
    pub outer: f32,
    /// Per-channel stretch of the texture coordinates (all 1 for a composite pattern).
    pub channel_scales: Vec3,
    /// Stam's physical mapping instead of the thesis's hand-set `scale` (then `scale`,
    /// `channel_scales`, `inner` and `outer` are unused).
    pub physical: Option<Box<PhysicalMapping>>,
}

/// The physical mapping of a pattern (J. Stam, "Diffraction shaders", SIGGRAPH 1999):
/// the texture is the far-field intensity of an aperture sampled with pixel pitch `p` on
/// a `W × H` FFT grid, so texel (kx, ky) holds the spatial frequency
/// f = (kx/(W p), ky/(H p)). A surface of that microstructure lit from `ω_i` and seen from
/// `ω_o` (both unit, away from the surface) shows, at wavelength λ, the frequency
/// f = (ω_i + ω_o)_t / λ, the tangential part in the frame (t, b = n × t). The specular
/// direction is f = 0; a grating of period d has its orders m at (ω_i + ω_o)·t = m λ/d
/// (the grating equation sin θ_m = sin θ_i + m λ/d), and a disc of diameter D its first
/// dark ring at |(ω_i + ω_o)_t| = 1.2197 λ/D (theory §6). Each channel looks the texture up
/// at its own wavelength, so one grey pattern gives the colours.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhysicalMapping {
    /// Pixel pitch of the aperture the pattern was computed from (m).
    pub pitch: f32,
    /// Wavelength of the red, green and blue channels (m).
    pub wavelengths: Vec3,
    /// Centre of circular tracks (a CD): the frame's t axis is radial from this point.
    /// `None`: t is the object's reference axis projected onto the tangent plane.
    pub tracks_centre: Option<Vec3>,
    /// Radius `a` of the coherently lit patch (m) for the pattern's size with distance;
    /// `None`: the far field at every distance.
    pub fresnel_radius: Option<f32>,
    /// Spectral rendering of the pattern: `Some` looks the (grey) pattern up at every
    /// wavelength sample and sums them into RGB (a continuous rainbow); `None` looks each
    /// channel up at its own entry of `wavelengths`.
    pub spectral: Option<SpectralSamples>,
}

/// Most wavelength samples a [`SpectralSamples`] holds.
pub const MAX_SPECTRAL_SAMPLES: usize = 32;

/// Wavelength samples across the visible range with their linear-sRGB weights: the CIE
/// 1931 colour-matching functions (the multi-lobe Gaussian fit of Wyman, Sloan & Shirley,
/// JCGT 2013) times the XYZ → linear sRGB matrix, normalised so a flat spectrum gives
/// white (1, 1, 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpectralSamples {
    n: usize,
    wavelengths: [f32; MAX_SPECTRAL_SAMPLES],
    weights: [Vec3; MAX_SPECTRAL_SAMPLES],
}

impl SpectralSamples {
    /// `n` (2 to 32) samples at the centres of equal bins over 400–700 nm.
    pub fn visible(n: usize) -> Result<Self> {
        if !(2..=MAX_SPECTRAL_SAMPLES).contains(&n) {
            return Err(TraceError::invalid(
                "spectral_samples",
                n,
                "must be between 2 and 32",
            ));
        }
        let g = |l: f32, mu: f32, s1: f32, s2: f32| {
            let t = (l - mu) / if l < mu { s1 } else { s2 };
            (-0.5 * t * t).exp()
        };
        let mut wavelengths = [0.0; MAX_SPECTRAL_SAMPLES];
        let mut weights = [Vec3::ZERO; MAX_SPECTRAL_SAMPLES];
        let mut total = Vec3::ZERO;
        for j in 0..n {
            let l = 400.0 + (j as f32 + 0.5) * 300.0 / n as f32;
            let x = 1.056 * g(l, 599.8, 37.9, 31.0) + 0.362 * g(l, 442.0, 16.0, 26.7)
                - 0.065 * g(l, 501.1, 20.4, 26.2);
            let y = 0.821 * g(l, 568.8, 46.9, 40.5) + 0.286 * g(l, 530.9, 16.3, 31.1);
            let z = 1.217 * g(l, 437.0, 11.8, 36.0) + 0.681 * g(l, 459.0, 26.0, 13.8);
            let rgb = Vec3::new(
                3.2406 * x - 1.5372 * y - 0.4986 * z,
                -0.9689 * x + 1.8758 * y + 0.0415 * z,
                0.0557 * x - 0.2040 * y + 1.0570 * z,
            );
            wavelengths[j] = l * 1e-9;
            weights[j] = rgb;
            total += rgb;
        }
        for w in &mut weights[..n] {
            *w /= total;
        }
        Ok(SpectralSamples {
            n,
            wavelengths,
            weights,
        })
    }

    /// The samples as (wavelength in m, linear-sRGB weight).
    pub fn samples(&self) -> impl Iterator<Item = (f32, Vec3)> + '_ {
        self.wavelengths[..self.n]
            .iter()
            .copied()
            .zip(self.weights[..self.n].iter().copied())
    }
}

impl PhysicalMapping {
    /// A mapping for an aperture pitch (m) at the thesis's wavelengths 645, 526, 444 nm.
    pub fn new(pitch: f32) -> Result<Self> {
        let m = PhysicalMapping {
            pitch,
            wavelengths: Vec3::new(645e-9, 526e-9, 444e-9),
            tracks_centre: None,
            fresnel_radius: None,
            spectral: None,
        };
        m.validate("material")?;
        Ok(m)
    }

    /// Checks the parameters; `field` names the material in errors.
    pub fn validate(&self, field: &str) -> Result<()> {
        positive(&format!("{field}.pitch"), self.pitch)?;
        if !(self.wavelengths.is_finite() && self.wavelengths.min_element() > 0.0) {
            return Err(TraceError::invalid(
                format!("{field}.wavelengths"),
                format!("{:?}", self.wavelengths),
                "every wavelength must be finite and > 0",
            ));
        }
        if let Some(c) = self.tracks_centre
            && !c.is_finite()
        {
            return Err(TraceError::invalid(
                format!("{field}.tracks_centre"),
                format!("{c:?}"),
                "must be finite",
            ));
        }
        if let Some(a) = self.fresnel_radius {
            positive(&format!("{field}.fresnel_radius"), a)?;
        }
        Ok(())
    }

    /// The angular stretch and intensity factor of the pattern at wavelength `l` for a
    /// light at distance `z_i` and a viewer at `z_o`: with the lens-like combined
    /// distance 1/z = 1/z_i + 1/z_o and the Fresnel number N = a²/(λ z), the pattern of a
    /// Gaussian-apodized patch of radius a widens by √(1 + π²N²) (the Gaussian beam's
    /// w(z)/z, exact for that aperture, the leading behaviour for others) and its peak
    /// falls by 1 + π²N² (the same energy over a larger solid angle). N → 0 is the far
    /// field: (1, 1).
    pub fn fresnel_stretch(&self, l: f32, z_i: f32, z_o: f32) -> (f32, f32) {
        let Some(a) = self.fresnel_radius else {
            return (1.0, 1.0);
        };
        if !(z_i > 0.0 && z_o > 0.0) {
            return (1.0, 1.0);
        }
        let z = z_i * z_o / (z_i + z_o);
        let n = a * a / (l * z);
        let g = 1.0 + PI * PI * n * n;
        (g.sqrt(), g)
    }
}

/// Where a pattern is looked up: the shading point and its distances to light and viewer
/// (used by the physical mapping only).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PatternPoint {
    /// The shading point.
    pub point: Vec3,
    /// Distance to the light.
    pub light_distance: f32,
    /// Distance to the viewer (or the last specular bounce).
    pub view_distance: f32,
}

impl Diffraction {
    /// A diffraction material over `base` with the given pattern and scale; strength 1,
    /// falloff from 0.5 to 1.0, channel scales 1.
    pub fn new(base: Material, pattern: Arc<PatternTexture>, scale: f32) -> Result<Self> {
        let d = Diffraction {
            base: Box::new(base),
            pattern,
            scale,
            strength: 1.0,
            inner: 0.5,
            outer: 1.0,
            channel_scales: Vec3::ONE,
            physical: None,
        };
        d.validate("material")?;
        Ok(d)
    }

    /// A diffraction material over `base` with Stam's physical mapping (strength 1).
    pub fn physical(
        base: Material,
        pattern: Arc<PatternTexture>,
        mapping: PhysicalMapping,
    ) -> Result<Self> {
        let mut d = Diffraction::new(base, pattern, 1.0)?;
        d.physical = Some(Box::new(mapping));
        d.validate("material")?;
        Ok(d)
    }

    /// Checks the parameters; `field` names the material in errors.
    pub fn validate(&self, field: &str) -> Result<()> {
        positive(&format!("{field}.scale"), self.scale)?;
        non_negative(&format!("{field}.strength"), self.strength)?;
        non_negative(&format!("{field}.inner"), self.inner)?;
        if !(self.outer.is_finite() && self.outer > self.inner) {
            return Err(TraceError::invalid(
                format!("{field}.outer"),
                self.outer,
                "must be finite and > inner",
            ));
        }
        if !(self.channel_scales.is_finite() && self.channel_scales.min_element() > 0.0) {
            return Err(TraceError::invalid(
                format!("{field}.channel_scales"),
                format!("{:?}", self.channel_scales),
                "every component must be finite and > 0",
            ));
        }
        if let Some(m) = &self.physical {
            m.validate(field)?;
        }
        match *self.base {
            Material::Matte { .. } | Material::Plastic { .. } => Ok(()),
            _ => Err(TraceError::invalid(
                format!("{field}.base"),
                self.base.kind(),
                "must be a matte or plastic material",
            )),
        }
    }

    /// Texture coordinates `(u, v)` (before `scale`) of the view direction `wo` in the
    /// frame around the specular direction of `wi`, or `None` behind it.
    pub fn frame_coordinates(&self, n: Vec3, wi: Vec3, wo: Vec3, axis: Vec3) -> Option<(f32, f32)> {
        let r = reflect(wi, n);
        if wo.dot(r) <= 0.0 {
            return None;
        }
        let v2 = perpendicular(axis, r);
        let v3 = r.cross(v2);
        Some((wo.dot(v2), wo.dot(v3)))
    }

    /// Trapezoidal falloff `w(ρ)`.
    pub fn falloff(&self, rho: f32) -> f32 {
        if rho <= self.inner {
            1.0
        } else if rho >= self.outer {
            0.0
        } else {
            (self.outer - rho) / (self.outer - self.inner)
        }
    }

    /// The pattern term (1/sr) for light `wi`, view `wo` at `at`: the thesis's mapping
    /// ([`Diffraction::pattern_term`]) or, with [`Diffraction::physical`], Stam's.
    #[inline]
    pub fn term(&self, n: Vec3, wi: Vec3, wo: Vec3, axis: Vec3, at: &PatternPoint) -> Vec3 {
        match &self.physical {
            None => self.pattern_term(n, wi, wo, axis),
            Some(m) => self.physical_term(m, n, wi, wo, axis, at),
        }
    }

    /// Stam's mapping (see [`PhysicalMapping`]): channel c reads the texture at
    /// p (ω_i + ω_o)_t / λ_c texture widths (0 past the texture's edge, where the
    /// pattern's sampling ends), times `strength`.
    pub fn physical_term(
        &self,
        m: &PhysicalMapping,
        n: Vec3,
        wi: Vec3,
        wo: Vec3,
        axis: Vec3,
        at: &PatternPoint,
    ) -> Vec3 {
        if wo.dot(n) <= 0.0 || wi.dot(n) <= 0.0 {
            return Vec3::ZERO;
        }
        let reference = match m.tracks_centre {
            Some(c) => {
                let r = at.point - c;
                if r.cross(n).length_squared() > 1e-12 {
                    r
                } else {
                    axis
                }
            }
            None => axis,
        };
        let t = perpendicular(reference, n);
        let b = n.cross(t);
        let h = wi + wo;
        let (ht, hb) = (h.dot(t) * m.pitch, h.dot(b) * m.pitch);
        let read = |l: f32, c: usize| -> f32 {
            let (stretch, dim) = m.fresnel_stretch(l, at.light_distance, at.view_distance);
            let k = 1.0 / (l * stretch);
            let (u, v) = (ht * k, hb * k);
            if u.abs() >= 0.5 || v.abs() >= 0.5 {
                return 0.0;
            }
            self.pattern.lookup_channel(u, v, c) / dim
        };
        if let Some(spectrum) = &m.spectral {
            let rgb = spectrum
                .samples()
                .fold(Vec3::ZERO, |acc, (l, w)| acc + w * read(l, 1));
            return rgb.max(Vec3::ZERO) * self.strength;
        }
        let mut out = [0.0f32; 3];
        for (c, o) in out.iter_mut().enumerate() {
            *o = read(m.wavelengths[c], c);
        }
        Vec3::from_array(out) * self.strength
    }

    /// The pattern term `strength · T · w` (1/sr) for light `wi`, view `wo`.
    pub fn pattern_term(&self, n: Vec3, wi: Vec3, wo: Vec3, axis: Vec3) -> Vec3 {
        let Some((a, b)) = self.frame_coordinates(n, wi, wo, axis) else {
            return Vec3::ZERO;
        };
        let w = self.falloff((a * a + b * b).sqrt());
        if w == 0.0 {
            return Vec3::ZERO;
        }
        let (u, v) = (a * self.scale, b * self.scale);
        let t = if self.channel_scales == Vec3::ONE {
            self.pattern.lookup(u, v)
        } else {
            let s = self.channel_scales;
            Vec3::new(
                self.pattern.lookup_channel(u * s.x, v * s.x, 0),
                self.pattern.lookup_channel(u * s.y, v * s.y, 1),
                self.pattern.lookup_channel(u * s.z, v * s.z, 2),
            )
        };
        t * (self.strength * w)
    }
}

impl Material {
    /// A short name of the material's kind.
    pub fn kind(&self) -> &'static str {
        match self {
            Material::Matte { .. } => "matte",
            Material::Plastic { .. } => "plastic",
            Material::Conductor { .. } => "conductor",
            Material::Mirror { .. } => "mirror",
            Material::Glass { .. } => "glass",
            Material::Polarizer { .. } => "polarizer",
            Material::Diffraction(_) => "diffraction",
            Material::Emissive { .. } => "emissive",
            Material::Retarder { .. } => "retarder",
            Material::Diattenuator { .. } => "diattenuator",
            Material::WireGrid { .. } => "wire-grid",
            Material::PolarizedEmissive { .. } => "emissive",
        }
    }

    /// Checks every parameter; `field` names the material in errors.
    pub fn validate(&self, field: &str) -> Result<()> {
        let f = |name: &str| format!("{field}.{name}");
        match self {
            Material::Matte { albedo } => {
                check_colour(&f("albedo"), *albedo)?;
            }
            Material::Plastic {
                diffuse,
                specular,
                exponent,
            } => {
                check_colour(&f("diffuse"), *diffuse)?;
                check_colour(&f("specular"), *specular)?;
                non_negative(&f("exponent"), *exponent)?;
            }
            Material::Conductor { eta, k } => {
                check_colour(&f("eta"), *eta)?;
                check_colour(&f("k"), *k)?;
                if eta.min_element() <= 0.0 && k.min_element() <= 0.0 {
                    return Err(TraceError::invalid(
                        f("eta"),
                        format!("{eta:?}"),
                        "eta or k must be > 0",
                    ));
                }
            }
            Material::Mirror { reflectance } => {
                check_colour(&f("reflectance"), *reflectance)?;
            }
            Material::Glass { ior, colour } => {
                positive(&f("ior"), *ior)?;
                check_colour(&f("colour"), *colour)?;
            }
            Material::Polarizer {
                angle_deg,
                transmittance,
                ..
            } => {
                if !angle_deg.is_finite() {
                    return Err(TraceError::invalid(f("angle"), angle_deg, "must be finite"));
                }
                non_negative(&f("transmittance"), *transmittance)?;
                if *transmittance > 1.0 {
                    return Err(TraceError::invalid(
                        f("transmittance"),
                        transmittance,
                        "must be <= 1",
                    ));
                }
            }
            Material::Diffraction(d) => d.validate(field)?,
            Material::Emissive { radiance } => {
                check_colour(&f("radiance"), *radiance)?;
            }
            Material::PolarizedEmissive {
                radiance,
                angle_deg,
            } => {
                check_colour(&f("radiance"), *radiance)?;
                angle(&f("polarization.angle"), *angle_deg)?;
            }
            Material::Retarder {
                angle_deg,
                retardance_deg,
            } => {
                angle(&f("angle"), *angle_deg)?;
                angle(&f("retardance"), *retardance_deg)?;
            }
            Material::Diattenuator {
                angle_deg,
                t_x,
                t_y,
            } => {
                angle(&f("angle"), *angle_deg)?;
                for (name, t) in [("t_x", *t_x), ("t_y", *t_y)] {
                    if !(0.0..=1.0).contains(&t) {
                        return Err(TraceError::invalid(f(name), t, "must lie in [0, 1]"));
                    }
                }
            }
            Material::WireGrid { angle_deg } => angle(&f("angle"), *angle_deg)?,
        }
        Ok(())
    }

    /// The Mueller matrix of a thin retarder or diattenuator in its own frame (luz-polar's
    /// elements at angle 0); `None` for other materials.
    pub fn element_matrix(&self) -> Option<ElementMatrix> {
        match *self {
            Material::Retarder { retardance_deg, .. } => Some(element_matrix(
                &luz_polar::Mueller::linear_retarder(0.0, f64::from(retardance_deg).to_radians()),
            )),
            Material::Diattenuator { t_x, t_y, .. } => {
                luz_polar::Mueller::diattenuator(f64::from(t_x), f64::from(t_y))
                    .ok()
                    .map(|m| element_matrix(&m))
            }
            _ => None,
        }
    }

    /// How a specular reflector reflects: a conductor by Fresnel with its complex index per
    /// channel (`eta + i·k`) and no tint; an ideal mirror with no Fresnel term and its
    /// constant reflectance as the tint. Any other material reflects nothing (zero tint).
    pub fn specular_reflector(&self) -> (Option<[num_complex::Complex64; 3]>, Vec3) {
        match self {
            Material::Conductor { eta, k } => {
                let c = |i: usize| num_complex::Complex64::new(f64::from(eta[i]), f64::from(k[i]));
                (Some([c(0), c(1), c(2)]), Vec3::ONE)
            }
            Material::Mirror { reflectance } => (None, *reflectance),
            _ => (None, Vec3::ZERO),
        }
    }

    /// True if light passes straight through (polarizers, retarders, diattenuators).
    pub fn is_filter(&self) -> bool {
        self.flags().contains(MaterialFlags::FILTER)
    }

    /// True if the material's light is its direct lighting alone (matte, plastic,
    /// diffraction): light samples and shadow rays, no secondary rays.
    pub fn is_lit_directly(&self) -> bool {
        self.flags().contains(MaterialFlags::DIRECT)
    }

    /// The BRDF if it does not depend on the directions (matte: `albedo/π`, theory §8), so
    /// that a shading point evaluates it once for all its light samples; `None` for the
    /// others. Equal to [`Material::brdf`] for every pair of directions.
    #[inline]
    pub fn constant_brdf(&self) -> Option<Vec3> {
        match self {
            Material::Matte { albedo } => Some(*albedo * FRAC_1_PI),
            _ => None,
        }
    }

    /// True if the material polarizes light (needs the polarized path to be right).
    pub fn is_polarizing(&self) -> bool {
        self.flags().contains(MaterialFlags::POLARIZING)
    }

    /// The diffuse + glossy BRDF value for light `wi`, view `wo` (both pointing away from
    /// the surface, `n` facing `wo`), as used by the whitted integrator (1/sr).
    pub fn brdf(&self, n: Vec3, wi: Vec3, wo: Vec3) -> Vec3 {
        match self {
            Material::Matte { albedo } => *albedo * FRAC_1_PI,
            Material::Plastic {
                diffuse,
                specular,
                exponent,
            } => {
                let r = reflect(wi, n);
                let c = r.dot(wo).max(0.0);
                *diffuse * FRAC_1_PI
                    + *specular * ((exponent + 2.0) / (2.0 * PI) * c.powf(*exponent))
            }
            Material::Diffraction(d) => d.base.brdf(n, wi, wo),
            _ => Vec3::ZERO,
        }
    }

    /// The thesis's local Phong model without ambient term (theory §4):
    /// `κ_d ⟨n,ℓ⟩ + κ_s ⟨r,e⟩^γ`, `r = 2⟨n,ℓ⟩n − ℓ`; 0 when the light is behind.
    pub fn phong(&self, n: Vec3, l: Vec3, e: Vec3) -> Vec3 {
        let nl = n.dot(l);
        if nl <= 0.0 {
            return Vec3::ZERO;
        }
        match self {
            Material::Matte { albedo } => *albedo * nl,
            Material::Plastic {
                diffuse,
                specular,
                exponent,
            } => {
                let r = 2.0 * nl * n - l;
                *diffuse * nl + *specular * r.dot(e).max(0.0).powf(*exponent)
            }
            Material::Diffraction(d) => d.base.phong(n, l, e),
            _ => Vec3::ZERO,
        }
    }

    /// The thesis's default Phong material: κ_d = 0.8, κ_s = 0.5, γ = 20 (theory §4).
    pub fn thesis_phong() -> Self {
        Material::Plastic {
            diffuse: Vec3::splat(0.8),
            specular: Vec3::splat(0.5),
            exponent: 20.0,
        }
    }
}

fn angle(field: &str, v: f32) -> Result<()> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(TraceError::invalid(field, v, "must be finite"))
    }
}

/// The two beams of an ideal wire-grid polarizer of wires along `wires` (a unit vector in
/// the surface) for light propagating along unit `dir`: the part polarized along the
/// wires' projection across the beam (reflected) and the part across it (transmitted).
/// Their intensities add up to the incoming one for every polarization (R + T = 1).
pub fn wire_grid_split<R: Radiance>(light: R, wires: Vec3, dir: Vec3) -> (R, R) {
    let along = perpendicular(wires, dir);
    let across = dir.cross(along);
    (
        light.polarizer(along, [true; 3], 1.0),
        light.polarizer(across, [true; 3], 1.0),
    )
}

/// An arbitrary unit vector perpendicular to `n` (for shapes without a natural tangent).
pub fn any_tangent(n: Vec3) -> Vec3 {
    orthonormal_basis(n).0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_constant_brdf_is_the_brdf_in_every_direction() {
        let matte = Material::Matte {
            albedo: Vec3::new(0.2, 0.5, 0.9),
        };
        let plastic = Material::Plastic {
            diffuse: Vec3::splat(0.5),
            specular: Vec3::splat(0.3),
            exponent: 20.0,
        };
        let n = Vec3::Z;
        for k in 0..50 {
            let a = k as f32 * 0.7;
            let wi = Vec3::new(a.cos(), a.sin(), 0.5 + 0.01 * k as f32).normalize();
            let wo = Vec3::new(-(2.0 * a).sin(), (2.0 * a).cos(), 1.0).normalize();
            assert_eq!(matte.constant_brdf(), Some(matte.brdf(n, wi, wo)));
        }
        assert_eq!(plastic.constant_brdf(), None);
    }

    fn gaussian() -> Arc<PatternTexture> {
        Arc::new(
            PatternTexture::from_fn(64, 64, |x, y| Vec3::splat((-(x * x + y * y) / 8.0).exp()))
                .unwrap(),
        )
    }

    #[test]
    fn pattern_peaks_in_the_specular_direction() {
        let d = Diffraction::new(
            Material::Matte {
                albedo: Vec3::splat(0.5),
            },
            gaussian(),
            2.0,
        )
        .unwrap();
        let n = Vec3::Y;
        for wi in [
            Vec3::new(0.3, 1.0, 0.2),
            Vec3::new(-0.7, 0.5, 0.1),
            Vec3::new(0.0, 1.0, 0.0),
        ] {
            let wi = wi.normalize();
            let r = reflect(wi, n);
            let peak = d.pattern_term(n, wi, r, Vec3::X);
            assert!((peak.x - 1.0).abs() < 1e-5, "{peak:?}");
            let off = (r + 0.2 * perpendicular(Vec3::Z, r)).normalize();
            assert!(d.pattern_term(n, wi, off, Vec3::X).x < 0.5);
        }
    }

    #[test]
    fn physical_mapping_puts_the_first_order_at_lambda_over_d() {
        // A pattern with one bright texel column at k = 64 of 1024: order 1 of a grating
        // of period 16 p. Under normal incidence the view with sin θ = λ/d reads it.
        let period = 1.6e-6;
        let tex = PatternTexture::from_fn(1024, 8, |x, _| {
            Vec3::splat((-(x - 64.0) * (x - 64.0) / 2.0).exp())
        })
        .unwrap();
        let mapping = PhysicalMapping::new(period / 16.0).unwrap();
        let d = Diffraction::physical(
            Material::Matte { albedo: Vec3::ZERO },
            Arc::new(tex),
            mapping,
        )
        .unwrap();
        let at = PatternPoint {
            point: Vec3::ZERO,
            light_distance: 1.0,
            view_distance: 1.0,
        };
        for (c, l) in [645e-9f32, 526e-9, 444e-9].into_iter().enumerate() {
            let s = l / period;
            let wo = Vec3::new(s, (1.0 - s * s).sqrt(), 0.0);
            let v = d.term(Vec3::Y, Vec3::Y, wo, Vec3::X, &at);
            assert!((v[c] - 1.0).abs() < 1e-3, "channel {c}: {v:?}");
        }
    }

    #[test]
    fn spectral_weights_sum_to_white_and_peak_in_their_colours() {
        let s = SpectralSamples::visible(30).unwrap();
        let total = s.samples().fold(Vec3::ZERO, |a, (_, w)| a + w);
        assert!((total - Vec3::ONE).abs().max_element() < 1e-5);
        let at = |nm: f32| {
            s.samples()
                .min_by(|a, b| (a.0 - nm * 1e-9).abs().total_cmp(&(b.0 - nm * 1e-9).abs()))
                .unwrap()
                .1
        };
        let (r, g, b) = (at(620.0), at(530.0), at(450.0));
        assert!(r.x > r.y && r.x > r.z && g.y > g.x && g.y > g.z && b.z > b.x && b.z > b.y);
        assert!(SpectralSamples::visible(1).is_err());
    }

    #[test]
    fn fresnel_stretch_is_one_in_the_far_field_and_grows_with_the_fresnel_number() {
        let mut m = PhysicalMapping::new(1e-6).unwrap();
        assert_eq!(m.fresnel_stretch(500e-9, 1.0, 1.0), (1.0, 1.0));
        m.fresnel_radius = Some(1e-4);
        // N = a²/(λ z), 1/z = 1/z_i + 1/z_o: z = 0.05 m gives N = 0.4.
        let (s, dim) = m.fresnel_stretch(500e-9, 0.1, 0.1);
        let g = 1.0 + (PI * 0.4f32).powi(2);
        assert!((s - g.sqrt()).abs() < 1e-4 && (dim - g).abs() < 1e-4);
        let (far, _) = m.fresnel_stretch(500e-9, 1e4, 1e4);
        assert!((far - 1.0).abs() < 1e-6);
    }

    #[test]
    fn falloff_is_trapezoidal() {
        let mut d =
            Diffraction::new(Material::Matte { albedo: Vec3::ONE }, gaussian(), 1.0).unwrap();
        d.inner = 0.2;
        d.outer = 0.6;
        assert_eq!(d.falloff(0.1), 1.0);
        assert!((d.falloff(0.4) - 0.5).abs() < 1e-6);
        assert_eq!(d.falloff(0.7), 0.0);
    }

    #[test]
    fn diffraction_rejects_bad_values_naming_them() {
        let e =
            Diffraction::new(Material::Matte { albedo: Vec3::ONE }, gaussian(), -1.0).unwrap_err();
        assert!(e.to_string().contains("material.scale"));
        let e = Diffraction::new(
            Material::Mirror {
                reflectance: Vec3::ONE,
            },
            gaussian(),
            1.0,
        )
        .unwrap_err();
        assert!(e.to_string().contains("material.base"));
    }

    #[test]
    fn normalized_phong_lobe_integrates_to_ks_at_normal_incidence() {
        // ∫ (γ+2)/(2π) cos^γ(α) cos(θ) dω with the lobe around the normal = 1.
        let m = Material::Plastic {
            diffuse: Vec3::ZERO,
            specular: Vec3::ONE,
            exponent: 20.0,
        };
        let n = Vec3::Z;
        let steps = 400;
        let mut sum = 0.0f64;
        for i in 0..steps {
            let theta = (i as f32 + 0.5) / steps as f32 * std::f32::consts::FRAC_PI_2;
            let wo = Vec3::new(theta.sin(), 0.0, theta.cos());
            let f = m.brdf(n, n, wo).x;
            sum += (f * theta.cos() * theta.sin()) as f64
                * 2.0
                * std::f64::consts::PI
                * (std::f64::consts::FRAC_PI_2 / steps as f64);
        }
        // With the lobe around the normal: ∫ (γ+2)/(2π) cos^(γ+1)θ sinθ dθ dφ = 1.
        assert!((sum - 1.0).abs() < 0.01, "{sum}");
    }

    #[test]
    fn local_phong_matches_the_thesis_formula() {
        let m = Material::thesis_phong();
        let n = Vec3::Z;
        let l = Vec3::new(0.0, 0.6, 0.8);
        let e = Vec3::new(0.0, -0.6, 0.8);
        // r = e exactly: I = 0.8·0.8 + 0.5·1.
        let v = m.phong(n, l, e);
        assert!((v.x - (0.8 * 0.8 + 0.5)).abs() < 1e-6);
        assert_eq!(m.phong(n, -l, e), Vec3::ZERO);
    }
}
