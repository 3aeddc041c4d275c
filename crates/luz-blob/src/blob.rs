//! The generalised Kaiser–Bessel window function ("blob") and its transforms (theory §2).

use crate::bessel::{i_half_scaled, i_n_scaled, reduced_half_scaled};
use crate::error::{BlobError, positive};
use glam::DVec3;
use std::f64::consts::PI;

/// Largest supported blob order m.
pub const MAX_ORDER: u32 = 8;

/// Largest taper α accepted (docs/limits.md): the blob's width is about a/√α, so beyond
/// 10⁴ it is below 1 % of its support radius.
pub const MAX_ALPHA: f64 = 1e4;

/// Largest support radius a accepted, in grid units (docs/limits.md).
pub const MAX_RADIUS: f64 = 1e4;

/// A Kaiser–Bessel blob `b(m, α, a; r) = I_m(α w)/I_m(α) · w^m`, `w = √(1 − (r/a)²)` for
/// `0 ≤ r ≤ a`, zero beyond (theory §2).
///
/// All evaluations use exponentially scaled Bessel functions, `I_m(αw)/I_m(α) =
/// e^(α(w−1)) · Î_m(αw)/Î_m(α)` with `w − 1 = −(r/a)²/(1 + w)`, so nothing overflows for
/// large α and nothing cancels near r = 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Blob {
    m: u32,
    alpha: f64,
    a: f64,
    /// e^(−α) I_m(α).
    scaled_im: f64,
    /// 1 / (e^(−α) I_m(α)).
    inv_scaled_im: f64,
}

impl Blob {
    /// A blob of order `m` (integer in 0..=8), taper `alpha` (> 0) and radius `a` (> 0),
    /// both finite.
    ///
    /// ```
    /// assert!(luz_blob::Blob::new(2, 10.0, 2.0).is_ok());
    /// assert!(luz_blob::Blob::new(9, 10.0, 2.0).is_err());
    /// assert!(luz_blob::Blob::new(2, f64::NAN, 2.0).is_err());
    /// ```
    ///
    /// Errors: `m` above [`MAX_ORDER`]; `alpha` or `a` not finite and positive, or above
    /// [`MAX_ALPHA`] / [`MAX_RADIUS`].
    pub fn new(m: u32, alpha: f64, a: f64) -> Result<Self, BlobError> {
        if m > MAX_ORDER {
            return Err(BlobError::Order(m));
        }
        let alpha = positive("alpha", alpha)?;
        let a = positive("a", a)?;
        if alpha > MAX_ALPHA {
            return Err(BlobError::TooLarge {
                name: "alpha",
                value: alpha,
                max: MAX_ALPHA,
                reason: "a larger taper leaves a blob narrower than 1 % of its radius, a numerical delta",
            });
        }
        if a > MAX_RADIUS {
            return Err(BlobError::TooLarge {
                name: "a",
                value: a,
                max: MAX_RADIUS,
                reason: "blob radii are in grid units; a sum over such a support would never end",
            });
        }
        let scaled_im = i_n_scaled(m, alpha);
        Ok(Blob {
            m,
            alpha,
            a,
            scaled_im,
            inv_scaled_im: 1.0 / scaled_im,
        })
    }

    /// Order m.
    pub fn m(&self) -> u32 {
        self.m
    }

    /// Taper parameter α.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// Radius of the support, a.
    pub fn a(&self) -> f64 {
        self.a
    }

    /// `(w, e^(α(w−1)))` for squared radius `r2 ≤ a²`.
    #[inline]
    fn taper(&self, r2: f64) -> (f64, f64) {
        let t = r2 / (self.a * self.a);
        let w = (1.0 - t).max(0.0).sqrt();
        let decay = (-self.alpha * t / (1.0 + w)).exp();
        (w, decay)
    }

    /// Value b(r) at distance `r` from the centre (|r| is used; zero for |r| > a).
    pub fn value(&self, r: f64) -> f64 {
        self.value_r2(r * r)
    }

    /// Value at squared distance `r2` from the centre (zero for r2 > a², NaN for NaN).
    #[inline]
    pub fn value_r2(&self, r2: f64) -> f64 {
        if r2.is_nan() {
            return r2;
        }
        if r2 > self.a * self.a {
            return 0.0;
        }
        let (w, decay) = self.taper(r2);
        // Division (not the cached inverse) makes b(0) = 1 exactly.
        i_n_scaled(self.m, self.alpha * w) / self.scaled_im * decay * w.powi(self.m as i32)
    }

    /// Radial derivative ∂b/∂r at distance `r` ≥ 0 (theory §2, corrected form, z = αw):
    /// `∂b/∂r = −r z^(m−1) I_(m−1)(z) / (a² α^(m−2) I_m(α)) = −(r α/a²) w^(m−1)
    /// I_(m−1)(αw)/I_m(α)`, with I_(−1) = I_1. Zero for r > a; at r = a it is the
    /// derivative from inside.
    pub fn derivative(&self, r: f64) -> f64 {
        r * self.derivative_over_r(r * r)
    }

    /// `(∂b/∂r)/r` as a function of the squared distance `r2` (finite at r = 0, zero for
    /// r2 > a², NaN for NaN). The gradient of a blob is this factor times the offset.
    #[inline]
    pub fn derivative_over_r(&self, r2: f64) -> f64 {
        if r2.is_nan() {
            return r2;
        }
        if r2 > self.a * self.a {
            return 0.0;
        }
        let (w, decay) = self.taper(r2);
        let z = self.alpha * w;
        // w^(m−1) I_(m−1)(z) in scaled form (e^(−z) absorbed in `decay`).
        let radial = if self.m == 0 {
            // I_(−1) = I_1 and w^(−1) I_1(αw) → α/2 as w → 0.
            if w > 0.0 {
                i_n_scaled(1, z) / w
            } else {
                0.5 * self.alpha
            }
        } else {
            i_n_scaled(self.m - 1, z) * w.powi(self.m as i32 - 1)
        };
        -self.alpha / (self.a * self.a) * radial * self.inv_scaled_im * decay
    }

    /// Gradient at `x` of this blob centred at `centre`:
    /// `∂b/∂r(|x−c|) · (x−c)/|x−c|` (zero at the centre and outside the support).
    #[inline]
    pub fn gradient(&self, x: DVec3, centre: DVec3) -> DVec3 {
        let d = x - centre;
        d * self.derivative_over_r(d.length_squared())
    }

    /// 3D Fourier transform b̂(R) at spatial frequency |R| = `freq` (theory §2), with
    /// u = 2πaR and ν = m + 3/2:
    /// `b̂ = (2π)^(3/2) a³ α^m / I_m(α) · I_ν(√(α²−u²)) / √(α²−u²)^ν` for u ≤ α and the same
    /// with J_ν(√(u²−α²)) / √(u²−α²)^ν for u ≥ α. Both branches are evaluated through one
    /// entire function of s = α² − u² ([`reduced_half_scaled`]), so the removable
    /// singularity at u = α needs no special case and b̂ is continuous across it.
    pub fn fourier(&self, freq: f64) -> f64 {
        let u = 2.0 * PI * self.a * freq.abs();
        let s = (self.alpha - u) * (self.alpha + u);
        let exponent = if s >= 0.0 {
            // σ − α with σ = √s, written without cancellation.
            -(u * u) / (s.sqrt() + self.alpha)
        } else {
            -self.alpha
        };
        let prefactor = (2.0 * PI).powf(1.5)
            * self.a.powi(3)
            * self.alpha.powi(self.m as i32)
            * self.inv_scaled_im;
        prefactor * exponent.exp() * reduced_half_scaled(self.m + 1, s)
    }

    /// Volume integral ∫ b over R³ = b̂(0) = (2π/α)^(3/2) a³ I_(m+3/2)(α)/I_m(α) (theory §2).
    pub fn integral(&self) -> f64 {
        (2.0 * PI / self.alpha).powf(1.5)
            * self.a.powi(3)
            * i_half_scaled(self.m + 1, self.alpha)
            * self.inv_scaled_im
    }

    /// X-ray transform: the integral of the 3D blob along a line at distance `s` from its
    /// centre (theory §2): `p(s) = (a/I_m(α)) √(2π/α) w^(m+½) I_(m+½)(αw)`,
    /// w = √(1 − (s/a)²); zero for |s| > a.
    pub fn xray(&self, s: f64) -> f64 {
        let s2 = s * s;
        if s2.is_nan() {
            return s2;
        }
        if s2 > self.a * self.a {
            return 0.0;
        }
        let (w, decay) = self.taper(s2);
        self.a
            * (2.0 * PI / self.alpha).sqrt()
            * w.powi(self.m as i32)
            * w.sqrt()
            * i_half_scaled(self.m, self.alpha * w)
            * self.inv_scaled_im
            * decay
    }
}
