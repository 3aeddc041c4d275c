//! Laser speckle: the far-field intensity of a random phase screen (theory §6).
//!
//! A rough surface of Gaussian heights h(x) = σ g(x), g ~ N(0, 1) independent per pixel,
//! lit by a disc of coherent light, delays the wave by the phase φ(x) = 2π h(x) / λ. The
//! far field of the field e^{iφ(x)} over the lit disc is the speckle pattern. For σ ≳ λ
//! the phases are uniform over 2π and the speckle is fully developed: intensity is
//! exponentially distributed, contrast std/mean = 1. For σ = 0 it is the Airy pattern of
//! the lit disc.

use crate::aperture::Aperture;
use crate::error::{Result, invalid};
use crate::farfield::FarField;
use crate::pattern::Pattern;
use crate::rng::SplitMix64;
use num_complex::Complex32;

/// Parameters of a speckle pattern.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Speckle {
    /// Size of the (square) phase screen in pixels.
    pub size: usize,
    /// Zero-padding factor of the FFT.
    pub pad: usize,
    /// Radius of the lit disc in pixels.
    pub lit_radius: f64,
    /// RMS surface roughness σ in metres.
    pub roughness: f64,
    /// Wavelength λ in metres.
    pub wavelength: f64,
    /// Seed of the height field.
    pub seed: u64,
}

impl Speckle {
    /// The corner-centred speckle intensity, normalised so Σ I = Σ |field|² (the lit area).
    pub fn pattern(&self) -> Result<Pattern> {
        if !(self.roughness.is_finite() && self.roughness >= 0.0) {
            return Err(invalid(
                "roughness",
                self.roughness,
                "must be finite and ≥ 0 (metres)",
            ));
        }
        if !(self.wavelength.is_finite() && self.wavelength > 0.0) {
            return Err(invalid(
                "wavelength",
                self.wavelength,
                "must be finite and > 0 (metres)",
            ));
        }
        let lit = Aperture::circle(self.size, self.lit_radius, 1.0, 4)?;
        let mut rng = SplitMix64::new(self.seed);
        let k = std::f64::consts::TAU * self.roughness / self.wavelength;
        let mut field = Vec::with_capacity(self.size * self.size);
        while field.len() < self.size * self.size {
            let (g0, g1) = rng.normal_pair();
            for g in [g0, g1] {
                if field.len() < self.size * self.size {
                    let phase = (k * g) as f32;
                    field.push(Complex32::from_polar(1.0, phase));
                }
            }
        }
        for (z, &a) in field.iter_mut().zip(lit.values()) {
            *z *= a;
        }
        FarField::new(self.size, self.size, self.pad)?.intensity_of_field(&field)
    }
}
