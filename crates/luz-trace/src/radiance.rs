//! The radiance carried along rays, as a type parameter of the integrators.
//!
//! [`Rgb`] is plain RGB; [`crate::polarized::PolarizedRgb`] is a Stokes vector per channel
//! with its reference frame (theory §7). The scene picks the type when it is rendered
//! (`Scene::needs_polarization`), so unpolarized scenes run the plain path and pay nothing
//! for polarization.

use glam::{Vec3, Vec4};
use num_complex::Complex64;

/// Geometry of a specular interaction (reflection or refraction) at a surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Specular {
    /// Outward unit normal of the surface (pointing into the side of index 1).
    pub normal: Vec3,
    /// Propagation direction of the light arriving at the surface.
    pub dir_in: Vec3,
    /// Propagation direction of the light leaving the surface.
    pub dir_out: Vec3,
    /// Relative index inside/outside per channel (`eta + i·k`), luz-polar's convention;
    /// `None` for an ideal mirror (perfect conductor: Rₛ = Rₚ = 1, rₛrₚ* = −1).
    pub eta: Option<[Complex64; 3]>,
    /// True for the transmitted (refracted) beam, false for the reflected one.
    pub transmit: bool,
    /// Extra per-channel factor (glass colour, radiance scaling `1/η²` across the interface).
    pub tint: Vec3,
}

/// What the integrators need from a radiance value.
pub trait Radiance: Copy + Send + Sync + std::fmt::Debug + 'static {
    /// True if the type carries polarization.
    const POLARIZED: bool;
    /// No light.
    fn zero() -> Self;
    /// Unpolarized light of intensity `rgb` propagating along unit `dir`.
    fn unpolarized(rgb: Vec3, dir: Vec3) -> Self;
    /// Fully linearly polarized light with its electric field along `field` (⟂ `dir`).
    fn linear(rgb: Vec3, dir: Vec3, field: Vec3) -> Self;
    /// Total intensity s₀ per channel.
    fn intensity(&self) -> Vec3;
    /// Non-polarizing attenuation by `k` per channel (keeps the frame).
    fn scaled(self, k: Vec3) -> Self;
    /// Sum of two beams travelling the same way (the second is rotated into the first's
    /// frame when needed).
    fn plus(self, other: Self) -> Self;
    /// Through an ideal linear polarizer with transmission axis `axis` (unit, ⟂
    /// propagation) for the channels of `mask`, with transmittance `t`; other channels
    /// pass unchanged.
    fn polarizer(self, axis: Vec3, mask: [bool; 3], t: f32) -> Self;
    /// Through a thin element of Mueller matrix `m` (row-major) given in the frame whose
    /// x axis is `axis` (unit, ⟂ propagation): retarders, diattenuators.
    fn element(self, axis: Vec3, m: &[[f32; 4]; 4]) -> Self;
    /// Specular reflection or transmission with Fresnel (luz-polar), leaving along
    /// `geometry.dir_out`.
    fn specular(self, geometry: &Specular) -> Self;
    /// The Stokes vectors per channel in the frame with horizontal axis `x`
    /// (⟂ propagation; its length does not matter); RGB gives `(I, 0, 0, 0)`.
    fn stokes(&self, x: Vec3) -> [Vec4; 3];
    /// As [`Radiance::stokes`], computing the axis only if the value needs one
    /// (unpolarized light reads the same in every frame, theory §7).
    #[inline]
    fn stokes_with(&self, x: impl FnOnce() -> Vec3) -> [Vec4; 3] {
        self.stokes(x())
    }
}

/// Plain RGB radiance.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Rgb(pub Vec3);

impl Radiance for Rgb {
    const POLARIZED: bool = false;

    #[inline]
    fn zero() -> Self {
        Rgb(Vec3::ZERO)
    }

    #[inline]
    fn unpolarized(rgb: Vec3, _dir: Vec3) -> Self {
        Rgb(rgb)
    }

    #[inline]
    fn linear(rgb: Vec3, _dir: Vec3, _field: Vec3) -> Self {
        Rgb(rgb)
    }

    #[inline]
    fn intensity(&self) -> Vec3 {
        self.0
    }

    #[inline]
    fn scaled(self, k: Vec3) -> Self {
        Rgb(self.0 * k)
    }

    #[inline]
    fn plus(self, other: Self) -> Self {
        Rgb(self.0 + other.0)
    }

    /// Treats the light as unpolarized: polarized channels lose half.
    fn polarizer(self, _axis: Vec3, mask: [bool; 3], t: f32) -> Self {
        let k = Vec3::new(
            if mask[0] { 0.5 * t } else { 1.0 },
            if mask[1] { 0.5 * t } else { 1.0 },
            if mask[2] { 0.5 * t } else { 1.0 },
        );
        Rgb(self.0 * k)
    }

    /// Treats the light as unpolarized: the element passes m₀₀ of it.
    #[inline]
    fn element(self, _axis: Vec3, m: &[[f32; 4]; 4]) -> Self {
        Rgb(self.0 * m[0][0])
    }

    /// Unpolarized Fresnel factor (Rₛ+Rₚ)/2 or (Tₛ+Tₚ)/2 per channel.
    fn specular(self, g: &Specular) -> Self {
        let Some(eta) = g.eta else {
            return Rgb(self.0 * g.tint);
        };
        let cos_i = (-(g.dir_in.dot(g.normal)) as f64).clamp(-1.0, 1.0);
        let factor = |e: Complex64| match luz_polar::fresnel::fresnel(cos_i, e) {
            Ok(f) if g.transmit => f.transmittance() as f32,
            Ok(f) => f.reflectance() as f32,
            Err(_) => 0.0,
        };
        let r = factor(eta[0]);
        let gr = if eta[1] == eta[0] { r } else { factor(eta[1]) };
        let b = if eta[2] == eta[1] { gr } else { factor(eta[2]) };
        Rgb(self.0 * Vec3::new(r, gr, b) * g.tint)
    }

    fn stokes(&self, _x: Vec3) -> [Vec4; 3] {
        [
            Vec4::new(self.0.x, 0.0, 0.0, 0.0),
            Vec4::new(self.0.y, 0.0, 0.0, 0.0),
            Vec4::new(self.0.z, 0.0, 0.0, 0.0),
        ]
    }
}
