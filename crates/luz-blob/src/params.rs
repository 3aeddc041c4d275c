//! Parameter relations between blob radius a, taper α and lattice spacing (theory §2,
//! eqs 3.4 and 3.7): a blob expansion of constant coefficients approximates a constant best
//! when the first zero of b̂ falls on the nearest non-zero reciprocal lattice point.
//!
//! With x₁ the first positive zero of J_(m+3/2) and ρ the distance of that reciprocal point,
//! b̂(ρ) = 0 means √((2πaρ)² − α²) = x₁, so `α = √(4π²a²ρ² − x₁²)` and
//! `a = √(α² + x₁²) / (2πρ)`. ρ = 1/Δ (cubic, eq 3.4), 1/(√2 Δ) (bcc, eq 3.7),
//! √3/(2Δ) (fcc).

use crate::error::{BlobError, positive};
use crate::lattice::{Grid, Lattice};
use crate::zeros::first_j_half_zero;
use std::f64::consts::PI;

/// First positive zero x₁ of J_(m+3/2): 5.763459… (m = 1), 6.987932… (m = 2),
/// 8.182561… (m = 3).
pub fn first_zero(m: u32) -> f64 {
    first_j_half_zero(m + 1)
}

/// Distance ρ of the nearest non-zero point of the reciprocal lattice.
pub fn nearest_reciprocal_distance(grid: Grid, spacing: f64) -> f64 {
    match grid {
        Grid::Cubic => 1.0 / spacing,
        Grid::Bcc => 1.0 / (2f64.sqrt() * spacing),
        Grid::Fcc => 3f64.sqrt() / (2.0 * spacing),
    }
}

/// α for blob radius `a` and order `m` on a `grid` of `spacing`.
///
/// ```
/// use luz_blob::{params, Grid};
/// let alpha = params::alpha_for(Grid::Bcc, 1.0 / 2f64.sqrt(), 2.40, 2).unwrap();
/// assert!((alpha - 13.363).abs() < 0.01);
/// ```
pub fn alpha_for(grid: Grid, spacing: f64, a: f64, m: u32) -> Result<f64, BlobError> {
    let spacing = positive("spacing", spacing)?;
    let a = positive("a", a)?;
    if m > crate::blob::MAX_ORDER {
        return Err(BlobError::Order(m));
    }
    let rho = nearest_reciprocal_distance(grid, spacing);
    let x1 = first_zero(m);
    let u = 2.0 * PI * a * rho;
    if u <= x1 {
        return Err(BlobError::RadiusTooSmall {
            grid: grid.name(),
            spacing,
            a,
            m,
            first_zero: x1,
            rho,
        });
    }
    let alpha = ((u - x1) * (u + x1)).sqrt();
    if alpha > crate::blob::MAX_ALPHA {
        return Err(BlobError::TooLarge {
            name: "a",
            value: a,
            max: crate::blob::MAX_ALPHA.hypot(x1) / (2.0 * PI * rho),
            reason: "the taper α the relation gives would exceed the largest blob taper",
        });
    }
    Ok(alpha)
}

/// Blob radius a for taper `alpha` and order `m` on a `grid` of `spacing` (inverse of
/// [`alpha_for`]).
pub fn a_for(grid: Grid, spacing: f64, alpha: f64, m: u32) -> Result<f64, BlobError> {
    let spacing = positive("spacing", spacing)?;
    let alpha = positive("alpha", alpha)?;
    if m > crate::blob::MAX_ORDER {
        return Err(BlobError::Order(m));
    }
    if alpha > crate::blob::MAX_ALPHA {
        return Err(BlobError::TooLarge {
            name: "alpha",
            value: alpha,
            max: crate::blob::MAX_ALPHA,
            reason: "a larger taper leaves a blob narrower than 1 % of its radius",
        });
    }
    let rho = nearest_reciprocal_distance(grid, spacing);
    let x1 = first_zero(m);
    Ok(alpha.hypot(x1) / (2.0 * PI * rho))
}

impl Lattice {
    /// α satisfying this lattice's parameter relation for radius `a` and order `m`
    /// (see [`alpha_for`]).
    pub fn alpha_for(&self, a: f64, m: u32) -> Result<f64, BlobError> {
        alpha_for(self.grid(), self.spacing(), a, m)
    }

    /// Radius a satisfying this lattice's parameter relation for `alpha` and order `m`.
    pub fn a_for(&self, alpha: f64, m: u32) -> Result<f64, BlobError> {
        a_for(self.grid(), self.spacing(), alpha, m)
    }
}
