//! Dense storage of coefficients on a box of a body-centred cubic lattice (theory §3).
//!
//! The bcc lattice `{Δβ·k : k₁ ≡ k₂ ≡ k₃ (mod 2)}` is stored layer by layer in k₃: in layer
//! k₃ the points have k₁ ≡ k₂ ≡ k₃ (mod 2), a square grid of step 2Δβ. With the box's first
//! indices `k₁⁰, k₂⁰` even, point k has the dense index
//! `((k₃ − k₃⁰)·n₂ + m₂)·n₁ + m₁`, `mᵢ = (kᵢ − kᵢ⁰ − (k₃ mod 2)) / 2`, so every layer is one
//! contiguous run of memory and consecutive layers are consecutive runs.

use crate::error::{ArtError, positive};
use glam::{DVec3, IVec3};
use luz_blob::Lattice;

/// Largest number of blobs a grid may hold.
pub const MAX_BLOBS: u128 = 1 << 31;

/// A box of a bcc lattice of spacing Δβ, with a dense index for each of its points.
///
/// ```
/// use luz_art::BccGrid;
/// use glam::DVec3;
/// let grid = BccGrid::covering(DVec3::splat(-2.0), DVec3::splat(2.0), 1.0 / 2f64.sqrt()).unwrap();
/// let k = grid.key(0);
/// assert_eq!(grid.index(k), Some(0));
/// // about 0.707 points per unit volume
/// assert!(grid.len() as f64 > 0.7 * 64.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BccGrid {
    spacing: f64,
    /// First indices (k₁⁰, k₂⁰ even).
    lo: IVec3,
    /// Points per layer row, rows per layer, layers.
    n: [usize; 3],
}

impl BccGrid {
    /// The grid of spacing `spacing` (Δβ) with `n = [n₁, n₂, n₃]` points per row, rows per
    /// layer and layers, starting at index `lo` (`lo.x`, `lo.y` are rounded down to even).
    pub fn new(spacing: f64, lo: IVec3, n: [usize; 3]) -> Result<Self, ArtError> {
        let spacing = positive("bcc spacing", spacing)?;
        let count = n.iter().map(|&v| v as u128).product::<u128>();
        if count == 0 {
            return Err(ArtError::Empty("the bcc grid has a zero dimension"));
        }
        if count > MAX_BLOBS || n.iter().any(|&v| v > (i32::MAX / 4) as usize) {
            return Err(ArtError::TooLarge {
                count,
                limit: MAX_BLOBS,
            });
        }
        let even = |v: i32| v - v.rem_euclid(2);
        Ok(BccGrid {
            spacing,
            lo: IVec3::new(even(lo.x), even(lo.y), lo.z),
            n,
        })
    }

    /// The smallest such grid whose points cover the world box `[min, max]` (every lattice
    /// point inside the box belongs to the grid).
    pub fn covering(min: DVec3, max: DVec3, spacing: f64) -> Result<Self, ArtError> {
        let spacing = positive("bcc spacing", spacing)?;
        if !(min.is_finite() && max.is_finite()) || (max - min).min_element() < 0.0 {
            return Err(ArtError::BadParameter {
                name: "box",
                value: format!("{min} .. {max}"),
                rule: "corners must be finite with min <= max on every axis",
            });
        }
        let lo = (min / spacing).floor();
        let hi = (max / spacing).ceil();
        let limit = f64::from(i32::MAX / 4);
        if lo.abs().max_element() > limit || hi.abs().max_element() > limit {
            return Err(ArtError::TooLarge {
                count: u128::MAX,
                limit: MAX_BLOBS,
            });
        }
        let lo = lo.as_ivec3();
        let hi = hi.as_ivec3();
        let even = |v: i32| v - v.rem_euclid(2);
        let lox = even(lo.x);
        let loy = even(lo.y);
        let n = [
            ((hi.x - lox) / 2 + 1) as usize,
            ((hi.y - loy) / 2 + 1) as usize,
            (hi.z - lo.z + 1) as usize,
        ];
        BccGrid::new(spacing, IVec3::new(lox, loy, lo.z), n)
    }

    /// Lattice spacing Δβ.
    pub fn spacing(&self) -> f64 {
        self.spacing
    }

    /// The lattice as a [`luz_blob::Lattice`].
    pub fn lattice(&self) -> Lattice {
        Lattice::bcc(self.spacing).expect("spacing was checked at construction")
    }

    /// First index of the box (k₁⁰, k₂⁰ even).
    pub fn lo(&self) -> IVec3 {
        self.lo
    }

    /// `[n₁, n₂, n₃]`: points per row, rows per layer, layers.
    pub fn dims(&self) -> [usize; 3] {
        self.n
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.n[0] * self.n[1] * self.n[2]
    }

    /// Always false: a grid has at least one point.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Points per layer.
    pub fn layer_len(&self) -> usize {
        self.n[0] * self.n[1]
    }

    /// Dense index of lattice index `k`, or `None` if k is not a bcc point of the box.
    pub fn index(&self, k: IVec3) -> Option<usize> {
        if !luz_blob::Grid::Bcc.contains(k) {
            return None;
        }
        let p = k.z.rem_euclid(2);
        let l = k.z - self.lo.z;
        let mx = k.x - self.lo.x - p;
        let my = k.y - self.lo.y - p;
        if l < 0 || mx < 0 || my < 0 {
            return None;
        }
        let (l, mx, my) = (l as usize, (mx / 2) as usize, (my / 2) as usize);
        (l < self.n[2] && mx < self.n[0] && my < self.n[1])
            .then(|| (l * self.n[1] + my) * self.n[0] + mx)
    }

    /// Lattice index of dense index `i` (< len).
    pub fn key(&self, i: usize) -> IVec3 {
        let mx = i % self.n[0];
        let my = (i / self.n[0]) % self.n[1];
        let l = i / self.layer_len();
        let kz = self.lo.z + l as i32;
        let p = kz.rem_euclid(2);
        IVec3::new(
            self.lo.x + p + 2 * mx as i32,
            self.lo.y + p + 2 * my as i32,
            kz,
        )
    }

    /// World position of dense index `i`.
    pub fn point(&self, i: usize) -> DVec3 {
        self.key(i).as_dvec3() * self.spacing
    }

    /// The layer (0-based) holding dense index `i`.
    pub fn layer_of(&self, i: usize) -> usize {
        i / self.layer_len()
    }

    /// The range of layers (0-based, clamped to the box) with points at world height z
    /// in `[z0, z1]`.
    pub fn layers_between(&self, z0: f64, z1: f64) -> std::ops::Range<usize> {
        let a = ((z0 / self.spacing).ceil() - f64::from(self.lo.z)).max(0.0);
        let b = ((z1 / self.spacing).floor() - f64::from(self.lo.z) + 1.0).max(0.0);
        let n = self.n[2] as f64;
        (a.min(n) as usize)..(b.min(n) as usize)
    }

    /// For every grid point, whether it lies within `radius` of at least one of `points`
    /// (the blobs that can contribute at those points, theory §4); the points are visited
    /// in parallel.
    pub fn within_any(&self, points: &[DVec3], radius: f64) -> Vec<bool> {
        use rayon::prelude::*;
        use std::sync::atomic::{AtomicBool, Ordering};
        let marks: Vec<AtomicBool> = (0..self.len()).map(|_| AtomicBool::new(false)).collect();
        points.par_iter().with_min_len(256).for_each(|&p| {
            self.for_each_within(p, radius, |i, _| marks[i].store(true, Ordering::Relaxed));
        });
        marks.into_iter().map(AtomicBool::into_inner).collect()
    }

    /// Calls `f(i, r²)` for every grid point i within distance `radius` of `x` (r² its
    /// squared distance), layer by layer with consecutive indices inside a row.
    #[inline]
    pub fn for_each_within(&self, x: DVec3, radius: f64, mut f: impl FnMut(usize, f64)) {
        if !(x.is_finite() && radius >= 0.0) {
            return;
        }
        let h = self.spacing;
        let inv = 1.0 / h;
        let r2 = radius * radius;
        let [n0, n1, n2] = self.n;
        let kz0 = (((x.z - radius) * inv).ceil() as i64).max(i64::from(self.lo.z));
        let kz1 = (((x.z + radius) * inv).floor() as i64).min(i64::from(self.lo.z) + n2 as i64 - 1);
        for kz in kz0..=kz1 {
            let dz = kz as f64 * h - x.z;
            let rz = r2 - dz * dz;
            if rz < 0.0 {
                continue;
            }
            let p = kz.rem_euclid(2);
            let l = (kz - i64::from(self.lo.z)) as usize;
            let hy = rz.sqrt();
            // ky = lo.y + p + 2 my
            let base_y = i64::from(self.lo.y) + p;
            let my0 = ((((x.y - hy) * inv).ceil() as i64 - base_y) as f64 / 2.0).ceil() as i64;
            let my1 = ((((x.y + hy) * inv).floor() as i64 - base_y) as f64 / 2.0).floor() as i64;
            let my0 = my0.max(0);
            let my1 = my1.min(n1 as i64 - 1);
            let base_x = i64::from(self.lo.x) + p;
            for my in my0..=my1 {
                let ky = base_y + 2 * my;
                let dy = ky as f64 * h - x.y;
                let ry = rz - dy * dy;
                if ry < 0.0 {
                    continue;
                }
                let hx = ry.sqrt();
                let mx0 = ((((x.x - hx) * inv).ceil() as i64 - base_x) as f64 / 2.0).ceil() as i64;
                let mx1 =
                    ((((x.x + hx) * inv).floor() as i64 - base_x) as f64 / 2.0).floor() as i64;
                let mx0 = mx0.max(0);
                let mx1 = mx1.min(n0 as i64 - 1);
                let row = (l * n1 + my as usize) * n0;
                let dyz = dy * dy + dz * dz;
                for mx in mx0..=mx1 {
                    let kx = base_x + 2 * mx;
                    let dx = kx as f64 * h - x.x;
                    let d2 = dx * dx + dyz;
                    if d2 <= r2 {
                        f(row + mx as usize, d2);
                    }
                }
            }
        }
    }
}
