//! Lattice smoothing of reconstructed coefficients before SMAN (docs/art.md "Why ART
//! alone makes SMAN worse").
//!
//! ART fitted to exact projections, or to voxel values, drives `v = Σ c_j b(|x − p_j|)`
//! towards the sharp indicator of the object: its gradient is then concentrated within
//! about half a voxel of the true surface, and the tracked surface's vertices, which lie
//! up to √3/2 voxel off it, see mostly the ringing of the fit (measured: inverted normals
//! 0.8 voxel from a reconstructed ball). SMAN needs level sets parallel to the surface over
//! that whole band, which a smoothed reconstruction `v ∗ K` has. On a lattice this is a
//! discrete convolution of the coefficients:
//!
//! `c′_j = Σ_k K(|p_j − p_k|) c_k / Σ_k K(|p_j − p_k|)`,
//!
//! so that `Σ_j c′_j b(x − p_j) ≈ (v ∗ K)(x) / ∫K` (the lattice sum of K is nearly constant
//! when K satisfies the bcc relation, theory eq 3.7). K is a Kaiser–Bessel blob of order 2
//! and radius R with α from eq 3.7 on the coefficients' lattice; the result is again an
//! expansion of the SMAN blob on the same lattice (theory §4), only of a smoother field.

use crate::coefficients::Coefficients;
use crate::error::ArtError;
use glam::DVec3;
use luz_blob::{Blob, BlobTable};
use rayon::prelude::*;

/// The smoothing kernel K of the module docs, for one lattice spacing.
#[derive(Debug, Clone)]
pub struct Smoothing {
    kernel: Blob,
    table: BlobTable,
}

impl Smoothing {
    /// The radius used after ART iterations (docs/art.md "Smoothing": safe for tubes down
    /// to about 3 voxels; larger radii trade detail for smoothness).
    pub const DEFAULT_RADIUS: f64 = 4.0;

    /// The kernel of radius `radius` (voxel units) for a bcc lattice of spacing `spacing`
    /// (α from theory eq 3.7; the radius must exceed x₁/(2π)·√2·Δβ, 1.11 for Δβ = 1/√2).
    pub fn new(radius: f64, spacing: f64) -> Result<Self, ArtError> {
        let alpha = luz_blob::params::alpha_for(luz_blob::Grid::Bcc, spacing, radius, 2)?;
        let kernel = Blob::new(2, alpha, radius)?;
        let table = BlobTable::new(&kernel, 4096)?;
        Ok(Smoothing { kernel, table })
    }

    /// The kernel blob K.
    pub fn kernel(&self) -> &Blob {
        &self.kernel
    }

    /// The smoothed value of coefficient `j`.
    fn at(&self, c: &Coefficients, j: usize) -> f64 {
        let grid = c.grid();
        let values = c.values();
        let (mut num, mut den) = (0.0, 0.0);
        grid.for_each_within(grid.point(j), self.kernel.a(), |k, r2| {
            let w = self.table.value_r2(r2);
            num += w * values[k];
            den += w;
        });
        if den > 0.0 { num / den } else { 0.0 }
    }

    /// Every coefficient smoothed (cost: grid size × about 0.707·(4/3)πR³ neighbours).
    pub fn apply(&self, c: &Coefficients) -> Coefficients {
        let values = (0..c.grid().len())
            .into_par_iter()
            .map(|j| self.at(c, j))
            .collect();
        Coefficients::from_values(*c.grid(), *c.blob(), values)
            .expect("weighted averages of finite values are finite")
    }

    /// The coefficients of the blobs within the SMAN blob's radius of `points` smoothed,
    /// every other coefficient 0: the same SMAN values and gradients at those points as
    /// [`Self::apply`], at the cost of the blobs near the points only.
    pub fn apply_near(&self, c: &Coefficients, points: &[DVec3]) -> Coefficients {
        let grid = c.grid();
        let keep = grid.within_any(points, c.blob().a());
        let values = keep
            .par_iter()
            .enumerate()
            .map(|(j, &k)| if k { self.at(c, j) } else { 0.0 })
            .collect();
        Coefficients::from_values(*grid, *c.blob(), values)
            .expect("weighted averages of finite values are finite")
    }
}
