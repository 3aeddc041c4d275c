//! Analytic reference values for checking patterns against optics (theory §6).

use std::f64::consts::PI;

/// First three positive zeros of J₁ (the Airy dark rings, x = k a sin θ).
pub const AIRY_ZEROS: [f64; 3] = [3.831_705_97, 7.015_586_67, 10.173_468_14];

/// Positions x of the first two secondary maxima of the Airy pattern (2 J₁(x)/x)².
pub const AIRY_SECONDARY_MAXIMA_X: [f64; 2] = [5.135_622_30, 8.417_244_14];

/// Heights of the first two secondary maxima relative to the central peak.
pub const AIRY_SECONDARY_MAXIMA: [f64; 2] = [0.017_497_5, 0.004_158_1];

/// Radius in bins of an Airy feature at x for a disc of `radius` pixels in an FFT of `m`
/// bins: x = 2π R k / M, so k = x M / (2π R).
pub fn airy_bins(x: f64, radius: f64, m: usize) -> f64 {
    x * m as f64 / (2.0 * PI * radius)
}

/// sin(x)/x with the limit 1 at 0.
pub fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-8 {
        1.0 - x * x / 6.0
    } else {
        x.sin() / x
    }
}

/// Single slit of width b (pixels), bin k of an M-bin FFT: (sin β / β)², β = π b k / M
/// (theory §6: β = (k b/2) sin θ with sin θ = λ k / (M p)).
pub fn single_slit(k: f64, b: f64, m: usize) -> f64 {
    sinc(PI * b * k / m as f64).powi(2)
}

/// N slits of width b, spacing a (pixels), relative to the peak at k = 0:
/// (sin β / β)² (sin Nα' / (N sin α'))², α' = π a k / M (theory §6).
pub fn grating(k: f64, n: usize, b: f64, a: f64, m: usize) -> f64 {
    let al = PI * a * k / m as f64;
    let s = al.sin();
    let array = if s.abs() < 1e-12 {
        1.0
    } else {
        ((n as f64 * al).sin() / (n as f64 * s)).powi(2)
    };
    single_slit(k, b, m) * array
}
