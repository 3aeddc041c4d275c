//! Physical axes of a pattern and the far-field validity criterion (theory §6).
//!
//! A DFT of M bins over an aperture sampled with pitch p resolves spatial frequencies in
//! steps of 1/(M p); the far field at wavelength λ sends frequency f to the direction with
//! sin θ = λ f, so one bin spans Δ(sin θ) = λ / (M p). Bins with |sin θ| > 1 are evanescent.

use crate::error::{Result, invalid};

fn positive(name: &'static str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(invalid(name, v, "must be finite and > 0"))
    }
}

/// The angle scale of a pattern for a wavelength and a pixel pitch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhysicalAxes {
    /// Wavelength in metres.
    pub wavelength: f64,
    /// Aperture pixel pitch in metres.
    pub pitch: f64,
    /// Padded (FFT) width in bins.
    pub width: usize,
    /// Padded (FFT) height in bins.
    pub height: usize,
}

impl PhysicalAxes {
    /// Axes for a wavelength (m), a pixel pitch (m) and the padded size in bins.
    pub fn new(wavelength: f64, pitch: f64, width: usize, height: usize) -> Result<Self> {
        positive("wavelength", wavelength)?;
        positive("pixel pitch", pitch)?;
        if width == 0 || height == 0 {
            return Err(invalid(
                "padded size",
                format!("{width}×{height}"),
                "must be at least 1×1",
            ));
        }
        Ok(PhysicalAxes {
            wavelength,
            pitch,
            width,
            height,
        })
    }

    /// Δ(sin θ) per bin along x: λ / (M_w p).
    pub fn sin_theta_per_bin_x(&self) -> f64 {
        self.wavelength / (self.width as f64 * self.pitch)
    }

    /// Δ(sin θ) per bin along y: λ / (M_h p).
    pub fn sin_theta_per_bin_y(&self) -> f64 {
        self.wavelength / (self.height as f64 * self.pitch)
    }

    /// Direction sines (sin θ_x, sin θ_y) of a fractional frequency (kx, ky) in bins.
    pub fn sin_theta(&self, kx: f64, ky: f64) -> (f64, f64) {
        (
            kx * self.sin_theta_per_bin_x(),
            ky * self.sin_theta_per_bin_y(),
        )
    }

    /// Frequency along x in bins of a direction sine (the inverse of [`Self::sin_theta`]).
    pub fn bin_of_sin_theta_x(&self, s: f64) -> f64 {
        s / self.sin_theta_per_bin_x()
    }

    /// Whether the bin (kx, ky) propagates (its direction sine has length ≤ 1).
    pub fn propagates(&self, kx: f64, ky: f64) -> bool {
        let (sx, sy) = self.sin_theta(kx, ky);
        sx.hypot(sy) <= 1.0
    }
}

/// The distance beyond which the Fraunhofer (far-field) approximation holds for an aperture
/// of size `b` at wavelength λ: R > b²/λ (theory §6). Lengths in metres.
pub fn fraunhofer_distance(aperture_size: f64, wavelength: f64) -> Result<f64> {
    let b = positive("aperture size", aperture_size)?;
    Ok(b * b / positive("wavelength", wavelength)?)
}

/// Fresnel number N_F = b² / (λ R) of an aperture of size b seen from distance R; the far
/// field is valid for N_F < 1, the same criterion as R > b²/λ. (With the half-size a = b/2,
/// the textbook a²/(λR) is N_F / 4.)
pub fn fresnel_number(aperture_size: f64, wavelength: f64, distance: f64) -> Result<f64> {
    let b = positive("aperture size", aperture_size)?;
    Ok(b * b / (positive("wavelength", wavelength)? * positive("distance", distance)?))
}

/// Whether the far-field approximation is valid at `distance` (N_F < 1).
pub fn is_far_field(aperture_size: f64, wavelength: f64, distance: f64) -> Result<bool> {
    Ok(fresnel_number(aperture_size, wavelength, distance)? < 1.0)
}
