//! Modified Bessel functions I_n of integer order, and I_ν, J_ν of half-integer order
//! ν = n + ½, in plain and exponentially scaled forms (theory §2, "Bessel functions needed").
//!
//! Algorithms, chosen per argument so that no branch cancels catastrophically:
//!
//! * **Power series** `I_ν(x) = (x/2)^ν Σ_k (x²/4)^k / (k! Γ(ν+k+1))`: every term is
//!   positive, so the sum is accurate to a few ulp. `x²/4` is split into a rounded part and
//!   its exact rounding error (with a fused multiply-add) and the series is corrected to
//!   first order in that error, so the error does not grow with the number of terms.
//!   Used for `x < asymptotic_threshold(ν)`.
//! * **Hankel asymptotic expansion** `e^(−x) I_ν(x) = (2πx)^(−½) Σ_k (−1)^k a_k(ν) / x^k`,
//!   `a_k = Π_{j≤k} (4ν² − (2j−1)²) / (8j)`, for `x ≥ asymptotic_threshold(ν) =
//!   max(X₀, 0.75 ν²)`: past `0.75 ν²` the alternating sum loses less than one bit, and past
//!   X₀ the truncation error is below 10⁻¹⁷. For half-integer ν the expansion terminates and,
//!   with the `e^(−x)` companion term, is exact.
//! * **Spherical Bessel j_n** for `J_(n+½)(x) = √(2x/π) j_n(x)`: the power series while
//!   `x² ≤ n + 3/2` (the alternating series then loses less than a bit); forward recurrence
//!   from `j₀ = sin x / x`, `j₁` for `x ≥ n` (where it is stable); Miller's backward recurrence
//!   normalised by `Σ (2k+1) j_k² = 1` (a sum of positive terms) in between.
//!
//! Accuracy (tested against 50-digit references, see `tests/reference.rs`): relative error
//! ≤ 1e-14 for I_n, e^(−x)I_n, I_(n+½) and e^(−x)I_(n+½) over x ∈ [1e-8, 700]; for J_(n+½)
//! the error divided by max(|J|, M), M = √(J² + Y²) the modulus (envelope) of the
//! oscillation, is ≤ 1e-14. Negative arguments: `I_n(−x) = (−1)^n I_n(x)`; the half-integer
//! functions are complex there and return NaN.

use std::f64::consts::PI;

/// √π.
const SQRT_PI: f64 = 1.772_453_850_905_516_f64;

/// Smallest argument at which the Hankel expansion replaces the power series for small
/// orders; the expansion's truncation error there is below 1e-17.
const ASYMPTOTIC_X0: f64 = 25.0;

/// Argument from which the Hankel expansion is used for order `nu` (see module docs).
pub fn asymptotic_threshold(nu: f64) -> f64 {
    ASYMPTOTIC_X0.max(0.75 * nu * nu)
}

/// Sum of the normalised power series `Σ_k q^k / (k! (ν+1)_k)` with `q = x²/4`, corrected
/// for the rounding error of `q`. Returns the sum (first term 1).
fn series_sum(nu: f64, x: f64) -> f64 {
    let xx = x * x;
    let xx_err = x.mul_add(x, -xx);
    let q = 0.25 * xx;
    if q == 0.0 {
        return 1.0;
    }
    let q_err = 0.25 * xx_err;
    let mut term = 1.0_f64;
    let mut sum = 1.0_f64;
    // Σ k t_k, for the first-order correction dS/dq · δq = (δq/q) Σ k t_k.
    let mut weighted = 0.0_f64;
    let mut k = 1.0_f64;
    loop {
        term *= q / (k * (nu + k));
        sum += term;
        weighted += k * term;
        if term <= 1e-17 * sum && k * (nu + k) > q {
            break;
        }
        k += 1.0;
    }
    sum + (q_err / q) * weighted
}

/// `(x/2)^n / n!` for integer n, in one pass of multiplications by x/(2k).
fn leading_term_int(n: u32, x: f64) -> f64 {
    let half = 0.5 * x;
    let mut p = 1.0_f64;
    for k in 1..=n {
        p *= half / f64::from(k);
    }
    p
}

/// Γ(n + 3/2) = Γ(ν + 1) for ν = n + ½.
pub fn gamma_half_plus_one(n: u32) -> f64 {
    let mut g = 0.5 * SQRT_PI;
    for k in 1..=n {
        g *= f64::from(k) + 0.5;
    }
    g
}

/// Hankel expansion sums for order ν at x: (Σ (−1)^k a_k/x^k, Σ a_k/x^k). Terminates
/// exactly for half-integer ν.
fn hankel_sums(nu: f64, x: f64) -> (f64, f64) {
    let mu = 4.0 * nu * nu;
    let mut term = 1.0_f64;
    let mut alternating = 1.0_f64;
    let mut plain = 1.0_f64;
    let mut k = 1.0_f64;
    loop {
        let odd = 2.0 * k - 1.0;
        let factor = (mu - odd * odd) / (8.0 * k * x);
        if factor == 0.0 {
            break;
        }
        let next = term * factor;
        if next.abs() > term.abs() && k > 1.0 {
            // Terms started growing: the expansion is at its best here.
            break;
        }
        term = next;
        if (k as u64) % 2 == 1 {
            alternating -= term;
        } else {
            alternating += term;
        }
        plain += term;
        if term.abs() <= 1e-17 * alternating.abs() {
            break;
        }
        k += 1.0;
    }
    (alternating, plain)
}

/// Exponentially scaled modified Bessel function of the first kind of integer order,
/// `e^(−|x|) I_n(x)`. Finite for every finite x.
///
/// ```
/// let v = luz_blob::bessel::i_n_scaled(2, 1000.0);
/// assert!((v - 0.012_592_018_595_377_399).abs() < 1e-16);
/// ```
pub fn i_n_scaled(n: u32, x: f64) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    let sign = if x < 0.0 && n % 2 == 1 { -1.0 } else { 1.0 };
    let ax = x.abs();
    if ax.is_infinite() {
        return 0.0;
    }
    let nu = f64::from(n);
    let v = if ax < asymptotic_threshold(nu) {
        branches::i_n_scaled_series(n, ax)
    } else {
        branches::i_n_scaled_hankel(n, ax)
    };
    sign * v
}

/// Modified Bessel function of the first kind of integer order, `I_n(x)`. Overflows to
/// infinity past x ≈ 713; use [`i_n_scaled`] there.
///
/// ```
/// assert!((luz_blob::bessel::i_n(0, 1.0) - 1.266_065_877_752_008_4).abs() < 1e-15);
/// ```
pub fn i_n(n: u32, x: f64) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    let sign = if x < 0.0 && n % 2 == 1 { -1.0 } else { 1.0 };
    let ax = x.abs();
    let nu = f64::from(n);
    let v = if ax < asymptotic_threshold(nu) {
        leading_term_int(n, ax) * series_sum(nu, ax)
    } else {
        // e^x / √(2πx) split as (e^(x/2))² / √(2πx) to delay overflow.
        let h = (0.5 * ax).exp();
        hankel_sums(nu, ax).0 / (2.0 * PI * ax).sqrt() * h * h
    };
    sign * v
}

/// `Π_(k=1..n) (x/2)/(k+½) = x^n / (2n+1)!!`.
fn double_factorial_term(n: u32, x: f64) -> f64 {
    let half = 0.5 * x;
    let mut p = 1.0_f64;
    for k in 1..=n {
        p *= half / (f64::from(k) + 0.5);
    }
    p
}

/// `(x/2)^ν / Γ(ν+1)` for ν = n + ½, using Γ(n+3/2) = (√π/2) Π_(k=1..n) (k+½).
fn leading_term_half(n: u32, x: f64) -> f64 {
    (0.5 * x).sqrt() * std::f64::consts::FRAC_2_SQRT_PI * double_factorial_term(n, x)
}

/// Exponentially scaled modified Bessel function of half-integer order,
/// `e^(−x) I_(n+½)(x)` for x ≥ 0 (NaN for x < 0).
///
/// ```
/// // I_(1/2)(x) = √(2/(πx)) sinh x
/// let x = 3.0_f64;
/// let exact = (2.0 / (std::f64::consts::PI * x)).sqrt() * x.sinh() * (-x).exp();
/// assert!((luz_blob::bessel::i_half_scaled(0, x) - exact).abs() < 1e-15);
/// ```
pub fn i_half_scaled(n: u32, x: f64) -> f64 {
    if x.is_nan() || x < 0.0 {
        return f64::NAN;
    }
    if x.is_infinite() {
        return 0.0;
    }
    let nu = f64::from(n) + 0.5;
    if x < half_threshold(nu) {
        branches::i_half_scaled_series(n, x)
    } else {
        branches::i_half_scaled_closed(n, x)
    }
}

/// Modified Bessel function of half-integer order `I_(n+½)(x)` for x ≥ 0 (NaN for x < 0).
pub fn i_half(n: u32, x: f64) -> f64 {
    if x.is_nan() || x < 0.0 {
        return f64::NAN;
    }
    let nu = f64::from(n) + 0.5;
    if x < half_threshold(nu) {
        leading_term_half(n, x) * series_sum(nu, x)
    } else {
        let h = (0.5 * x).exp();
        i_half_scaled(n, x) * h * h
    }
}

/// The terminating expansion for half-integer orders is exact, so it can start at smaller
/// arguments than the integer-order one; below 2 the `e^(−2x)` companion term would cancel.
fn half_threshold(nu: f64) -> f64 {
    2.0_f64.max(0.75 * nu * nu)
}

/// Spherical Bessel function of the first kind j_n(x), x ≥ 0 (NaN for x < 0).
pub fn spherical_j(n: u32, x: f64) -> f64 {
    if x.is_nan() || x < 0.0 {
        return f64::NAN;
    }
    if x.is_infinite() {
        return 0.0;
    }
    let nu = f64::from(n) + 0.5;
    if x * x <= nu + 1.0 {
        // j_n(x) = √(π/(2x)) J_ν(x), J_ν = (x/2)^ν/Γ(ν+1) Σ (−x²/4)^k/(k!(ν+1)_k), and
        // √(π/(2x)) (x/2)^ν / Γ(ν+1) = x^n / (2n+1)!!.
        return double_factorial_term(n, x) * alternating_series_sum(nu, x);
    }
    if x >= f64::from(n) {
        forward_j(n, x)
    } else {
        miller_j(n, x)
    }
}

/// `Σ_k (−x²/4)^k / (k! (ν+1)_k)` (first term 1), for small x only.
fn alternating_series_sum(nu: f64, x: f64) -> f64 {
    let q = -0.25 * x * x;
    let mut term = 1.0_f64;
    let mut sum = 1.0_f64;
    let mut k = 1.0_f64;
    loop {
        term *= q / (k * (nu + k));
        sum += term;
        if term.abs() <= 1e-17 * sum.abs() && k * (nu + k) > q.abs() {
            break;
        }
        k += 1.0;
    }
    sum
}

/// Forward recurrence j_(k+1) = (2k+1)/x j_k − j_(k−1), stable for k ≤ x.
fn forward_j(n: u32, x: f64) -> f64 {
    let (s, c) = x.sin_cos();
    let j0 = s / x;
    if n == 0 {
        return j0;
    }
    let mut prev = j0;
    let mut cur = (j0 - c) / x;
    for k in 1..n {
        let next = f64::from(2 * k + 1) / x * cur - prev;
        prev = cur;
        cur = next;
    }
    cur
}

/// Miller's backward recurrence for j_n, normalised with Σ (2k+1) j_k² = 1. Used for
/// √(n + 3/2) < x < n, where j_n > 0.
fn miller_j(n: u32, x: f64) -> f64 {
    let start = n + 20 + x.ceil() as u32;
    let mut next = 0.0_f64;
    let mut cur = 1e-30_f64;
    let mut at_n = 0.0_f64;
    let mut norm = 0.0_f64;
    let mut k = start;
    while k > 0 {
        // cur = f_k, next = f_(k+1); f_(k−1) = (2k+1)/x f_k − f_(k+1).
        norm += f64::from(2 * k + 1) * cur * cur;
        if k == n {
            at_n = cur;
        }
        let prev = f64::from(2 * k + 1) / x * cur - next;
        next = cur;
        cur = prev;
        if cur.abs() > 1e100 {
            let s = 1e-100;
            cur *= s;
            next *= s;
            at_n *= s;
            norm *= s * s;
        }
        k -= 1;
    }
    norm += cur * cur;
    if n == 0 {
        at_n = cur;
    }
    // j_n > 0 for x below its first zero (which exceeds n), so the sign is known.
    at_n.abs() / norm.sqrt()
}

/// Bessel function of the first kind of half-integer order `J_(n+½)(x)` for x ≥ 0 (NaN for
/// x < 0).
///
/// ```
/// // J_(1/2)(x) = √(2/(πx)) sin x
/// let x = 2.0_f64;
/// let exact = (2.0 / (std::f64::consts::PI * x)).sqrt() * x.sin();
/// assert!((luz_blob::bessel::j_half(0, x) - exact).abs() < 1e-15);
/// ```
pub fn j_half(n: u32, x: f64) -> f64 {
    if x.is_nan() || x < 0.0 {
        return f64::NAN;
    }
    (x * (2.0 / PI)).sqrt() * spherical_j(n, x)
}

/// The entire function `F_ν(s) = 2^(−ν) Σ_k (s/4)^k / (k! Γ(ν+k+1))` for ν = n + ½, scaled
/// by `e^(−√max(s,0))` (theory §2, Fourier transform). For s > 0 it equals
/// `e^(−σ) I_ν(σ)/σ^ν` with σ = √s; for s < 0 it equals `J_ν(q)/q^ν` with q = √(−s); at
/// s = 0 both tend to `1/(2^ν Γ(ν+1))`. Evaluating through s keeps the Fourier transform
/// of a blob continuous across its branch point.
pub fn reduced_half_scaled(n: u32, s: f64) -> f64 {
    if s.is_nan() {
        return f64::NAN;
    }
    let nu = f64::from(n) + 0.5;
    let at_zero = 1.0 / (2.0_f64.powf(nu) * gamma_half_plus_one(n));
    if s >= 0.0 {
        let sigma = s.sqrt();
        if sigma < half_threshold(nu) {
            at_zero * series_sum(nu, sigma) * (-sigma).exp()
        } else {
            i_half_scaled(n, sigma) / pow_half(n, sigma)
        }
    } else {
        let q = (-s).sqrt();
        if q * q <= nu + 1.0 {
            at_zero * alternating_series_sum(nu, q)
        } else {
            j_half(n, q) / pow_half(n, q)
        }
    }
}

/// x^(n+½).
fn pow_half(n: u32, x: f64) -> f64 {
    x.powi(n as i32) * x.sqrt()
}

/// The individual algorithms behind the functions above, exposed so that the agreement of
/// neighbouring algorithms at every switch point can be tested. Each is accurate only in
/// the range where the dispatching function uses it (and somewhat beyond).
pub mod branches {
    use super::*;

    /// e^(−x) I_n(x) by the power series (used below [`asymptotic_threshold`]).
    pub fn i_n_scaled_series(n: u32, x: f64) -> f64 {
        leading_term_int(n, x) * series_sum(f64::from(n), x) * (-x).exp()
    }

    /// e^(−x) I_n(x) by the Hankel expansion (used from [`asymptotic_threshold`] on).
    pub fn i_n_scaled_hankel(n: u32, x: f64) -> f64 {
        hankel_sums(f64::from(n), x).0 / (2.0 * PI * x).sqrt()
    }

    /// Argument at which [`super::i_half_scaled`] switches from series to the terminating
    /// expansion.
    pub fn half_switch(n: u32) -> f64 {
        half_threshold(f64::from(n) + 0.5)
    }

    /// e^(−x) I_(n+½)(x) by the power series.
    pub fn i_half_scaled_series(n: u32, x: f64) -> f64 {
        leading_term_half(n, x) * series_sum(f64::from(n) + 0.5, x) * (-x).exp()
    }

    /// e^(−x) I_(n+½)(x) by the terminating expansion with its e^(−x) companion.
    pub fn i_half_scaled_closed(n: u32, x: f64) -> f64 {
        let (alt, plain) = hankel_sums(f64::from(n) + 0.5, x);
        let companion = if n.is_multiple_of(2) { -plain } else { plain };
        (alt + companion * (-2.0 * x).exp()) / (2.0 * PI * x).sqrt()
    }

    /// Argument √(n + 3/2) below which j_n uses its power series.
    pub fn j_series_switch(n: u32) -> f64 {
        (f64::from(n) + 1.5).sqrt()
    }

    /// j_n(x) by the power series.
    pub fn spherical_j_series(n: u32, x: f64) -> f64 {
        double_factorial_term(n, x) * alternating_series_sum(f64::from(n) + 0.5, x)
    }

    /// j_n(x) by forward recurrence from j₀, j₁ (used for x ≥ n).
    pub fn spherical_j_forward(n: u32, x: f64) -> f64 {
        forward_j(n, x)
    }

    /// j_n(x) by Miller's normalised backward recurrence (used for √(n+3/2) < x < n).
    pub fn spherical_j_miller(n: u32, x: f64) -> f64 {
        miller_j(n, x)
    }
}
