//! Lattices for blob centres: simple cubic, body-centred cubic and face-centred cubic
//! (theory §3).

use crate::error::{BlobError, positive};
use glam::{DVec3, IVec3};

/// The kind of lattice. Points are `spacing · k` for integer vectors k obeying the rule.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Grid {
    /// Simple cubic: every k ∈ Z³.
    Cubic,
    /// Body-centred cubic: k₁ ≡ k₂ ≡ k₃ (mod 2).
    Bcc,
    /// Face-centred cubic: k₁ + k₂ + k₃ even.
    Fcc,
}

impl Grid {
    /// Lower-case name ("cubic", "bcc", "fcc").
    pub fn name(self) -> &'static str {
        match self {
            Grid::Cubic => "cubic",
            Grid::Bcc => "bcc",
            Grid::Fcc => "fcc",
        }
    }

    /// The membership rule, in words.
    pub fn rule(self) -> &'static str {
        match self {
            Grid::Cubic => "every integer index",
            Grid::Bcc => "all three indices of equal parity",
            Grid::Fcc => "index sum even",
        }
    }

    /// Whether integer index `k` is a point of this kind of lattice.
    #[inline]
    pub fn contains(self, k: IVec3) -> bool {
        match self {
            Grid::Cubic => true,
            Grid::Bcc => (k.x ^ k.y) & 1 == 0 && (k.y ^ k.z) & 1 == 0,
            Grid::Fcc => (k.x ^ k.y ^ k.z) & 1 == 0,
        }
    }
}

impl std::str::FromStr for Grid {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "cubic" | "sc" => Ok(Grid::Cubic),
            "bcc" => Ok(Grid::Bcc),
            "fcc" => Ok(Grid::Fcc),
            other => Err(format!(
                "unknown grid '{other}': expected cubic, bcc or fcc"
            )),
        }
    }
}

impl std::fmt::Display for Grid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A lattice `{spacing · k : k ∈ Z³ obeying the grid's rule}` (theory §3).
///
/// ```
/// use luz_blob::{Lattice, Grid};
/// use glam::DVec3;
/// let bcc = Lattice::new(Grid::Bcc, 1.0 / 2f64.sqrt()).unwrap();
/// assert!((bcc.density() - 0.7071).abs() < 1e-4);
/// // The 8 nearest neighbours of the origin plus the origin itself.
/// assert_eq!(bcc.indices_within(DVec3::ZERO, 1.23).len(), 9);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lattice {
    grid: Grid,
    spacing: f64,
}

impl Lattice {
    /// A lattice of the given kind; `spacing` must be finite and > 0.
    pub fn new(grid: Grid, spacing: f64) -> Result<Self, BlobError> {
        Ok(Lattice {
            grid,
            spacing: positive("spacing", spacing)?,
        })
    }

    /// Simple cubic lattice of the given spacing.
    pub fn cubic(spacing: f64) -> Result<Self, BlobError> {
        Self::new(Grid::Cubic, spacing)
    }

    /// Body-centred cubic lattice of the given spacing Δβ.
    pub fn bcc(spacing: f64) -> Result<Self, BlobError> {
        Self::new(Grid::Bcc, spacing)
    }

    /// Face-centred cubic lattice of the given spacing.
    pub fn fcc(spacing: f64) -> Result<Self, BlobError> {
        Self::new(Grid::Fcc, spacing)
    }

    /// The kind of lattice.
    pub fn grid(&self) -> Grid {
        self.grid
    }

    /// The spacing (the factor applied to integer indices).
    pub fn spacing(&self) -> f64 {
        self.spacing
    }

    /// Whether `k` indexes a point of this lattice.
    #[inline]
    pub fn contains(&self, k: IVec3) -> bool {
        self.grid.contains(k)
    }

    /// Checks that `k` indexes a point of this lattice.
    pub fn check(&self, k: IVec3) -> Result<IVec3, BlobError> {
        if self.contains(k) {
            Ok(k)
        } else {
            Err(BlobError::NotALatticePoint {
                x: k.x,
                y: k.y,
                z: k.z,
                grid: self.grid.name(),
                rule: self.grid.rule(),
            })
        }
    }

    /// Position `spacing · k` of index `k` (membership is not checked).
    #[inline]
    pub fn point(&self, k: IVec3) -> DVec3 {
        k.as_dvec3() * self.spacing
    }

    /// Points per unit volume: 1/Δ³ (cubic), 1/(4Δ³) (bcc), 1/(2Δ³) (fcc).
    pub fn density(&self) -> f64 {
        let cell = self.spacing.powi(3);
        match self.grid {
            Grid::Cubic => 1.0 / cell,
            Grid::Bcc => 1.0 / (4.0 * cell),
            Grid::Fcc => 1.0 / (2.0 * cell),
        }
    }

    /// Distance between nearest neighbours: Δ (cubic), √3·Δ (bcc), √2·Δ (fcc).
    pub fn nearest_neighbour_distance(&self) -> f64 {
        match self.grid {
            Grid::Cubic => self.spacing,
            Grid::Bcc => 3f64.sqrt() * self.spacing,
            Grid::Fcc => 2f64.sqrt() * self.spacing,
        }
    }

    /// The reciprocal lattice {g : g·p ∈ Z for every lattice point p} (frequency convention,
    /// no 2π): cubic(Δ) → cubic(1/Δ), bcc(Δ) → fcc(1/(2Δ)), fcc(Δ) → bcc(1/(2Δ)).
    pub fn reciprocal(&self) -> Lattice {
        match self.grid {
            Grid::Cubic => Lattice {
                grid: Grid::Cubic,
                spacing: 1.0 / self.spacing,
            },
            Grid::Bcc => Lattice {
                grid: Grid::Fcc,
                spacing: 0.5 / self.spacing,
            },
            Grid::Fcc => Lattice {
                grid: Grid::Bcc,
                spacing: 0.5 / self.spacing,
            },
        }
    }

    /// Calls `f(k, p)` for every lattice point p = spacing·k with |x − p| ≤ `radius`.
    /// Visits only the points of the sphere's bounding rows (no scan of the lattice).
    #[inline]
    pub fn for_each_within(&self, x: DVec3, radius: f64, mut f: impl FnMut(IVec3, DVec3)) {
        if radius.is_nan() || radius < 0.0 || !x.is_finite() {
            return;
        }
        let h = self.spacing;
        let inv = 1.0 / h;
        let r2 = radius * radius;
        let lo = ((x - radius) * inv).ceil();
        let hi = ((x + radius) * inv).floor();
        let (i0, i1) = (lo.x as i32, hi.x as i32);
        let (j0, j1) = (lo.y as i32, hi.y as i32);
        for i in i0..=i1 {
            let dx = f64::from(i) * h - x.x;
            let rx = r2 - dx * dx;
            if rx < 0.0 {
                continue;
            }
            for j in j0..=j1 {
                let dy = f64::from(j) * h - x.y;
                let ry = rx - dy * dy;
                if ry < 0.0 {
                    continue;
                }
                let (step, parity) = match self.grid {
                    Grid::Cubic => (1, None),
                    Grid::Bcc => {
                        if (i ^ j) & 1 != 0 {
                            continue;
                        }
                        (2, Some(i & 1))
                    }
                    Grid::Fcc => (2, Some((i ^ j) & 1)),
                };
                let half = ry.sqrt();
                let mut k0 = ((x.z - half) * inv).ceil() as i32;
                let k1 = ((x.z + half) * inv).floor() as i32;
                if let Some(p) = parity
                    && k0 & 1 != p
                {
                    k0 += 1;
                }
                let mut k = k0;
                while k <= k1 {
                    let p = DVec3::new(f64::from(i) * h, f64::from(j) * h, f64::from(k) * h);
                    if (p - x).length_squared() <= r2 {
                        f(IVec3::new(i, j, k), p);
                    }
                    k += step;
                }
            }
        }
    }

    /// Indices of the lattice points within `radius` of `x` (see [`Self::for_each_within`]).
    pub fn indices_within(&self, x: DVec3, radius: f64) -> Vec<IVec3> {
        let mut v = Vec::new();
        self.for_each_within(x, radius, |k, _| v.push(k));
        v
    }

    /// Indices of the lattice points inside the closed box [min, max].
    pub fn indices_in_box(&self, min: DVec3, max: DVec3) -> Vec<IVec3> {
        let mut v = Vec::new();
        if !(min.is_finite() && max.is_finite()) {
            return v;
        }
        let lo = (min / self.spacing).ceil();
        let hi = (max / self.spacing).floor();
        for k in lo.z as i32..=hi.z as i32 {
            for j in lo.y as i32..=hi.y as i32 {
                for i in lo.x as i32..=hi.x as i32 {
                    let idx = IVec3::new(i, j, k);
                    if self.contains(idx) {
                        v.push(idx);
                    }
                }
            }
        }
        v
    }
}
