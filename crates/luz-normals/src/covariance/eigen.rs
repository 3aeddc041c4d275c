//! A closed-form eigen-solver for symmetric 3×3 matrices, specialised to what the
//! covariance estimators need: the eigenvector of the *smallest* eigenvalue, robust on
//! degenerate spectra.
//!
//! The eigenvalues come from the trigonometric solution of the characteristic cubic
//! (Smith 1961): with q = tr A / 3, p = √(tr((A − qI)²)/6) and B = (A − qI)/p,
//! det B / 2 = cos 3φ and the eigenvalues are q + 2p cos(φ + 2πk/3). The eigenvector is
//! then computed for whichever extreme eigenvalue is better separated from the middle one
//! (Eberly, "A Robust Eigensolver for 3×3 Symmetric Matrices"): if it is the smallest, as
//! the largest cross product of two rows of A − λ₁I; otherwise the eigenvector of the
//! largest eigenvalue is found that way and the smallest comes from the exact 2×2
//! problem in the plane orthogonal to it. Either way the answer never depends on a nearly
//! singular cross product, and a (near) double smallest eigenvalue is reported as such,
//! with the eigenspace vector nearest to a caller-given hint.

use glam::DVec3;
use std::f64::consts::PI;

/// Relative eigenvalue gap below which two eigenvalues are treated as equal.
pub const DEGENERACY_TOLERANCE: f64 = 1e-9;

/// A symmetric 3×3 matrix given by its upper triangle.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sym3 {
    /// Entry (0, 0).
    pub xx: f64,
    /// Entry (0, 1) = (1, 0).
    pub xy: f64,
    /// Entry (0, 2) = (2, 0).
    pub xz: f64,
    /// Entry (1, 1).
    pub yy: f64,
    /// Entry (1, 2) = (2, 1).
    pub yz: f64,
    /// Entry (2, 2).
    pub zz: f64,
}

/// The smallest eigenvalue of a [`Sym3`], a unit eigenvector for it, and how many
/// eigenvalues coincide with it (within [`DEGENERACY_TOLERANCE`] of the spectrum's scale).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmallestEigen {
    /// The smallest eigenvalue.
    pub value: f64,
    /// A unit eigenvector of it. When `multiplicity > 1` it is the unit vector of the
    /// eigenspace nearest to the hint (any unit vector of it if the hint is orthogonal).
    pub vector: DVec3,
    /// 1 (simple), 2 (double) or 3 (A is a multiple of the identity).
    pub multiplicity: u8,
}

impl Sym3 {
    /// The matrix with these six entries.
    pub fn new(xx: f64, xy: f64, xz: f64, yy: f64, yz: f64, zz: f64) -> Self {
        Sym3 {
            xx,
            xy,
            xz,
            yy,
            yz,
            zz,
        }
    }

    /// Row `i` (0..3) as a vector.
    fn row(&self, i: usize) -> DVec3 {
        match i {
            0 => DVec3::new(self.xx, self.xy, self.xz),
            1 => DVec3::new(self.xy, self.yy, self.yz),
            _ => DVec3::new(self.xz, self.yz, self.zz),
        }
    }

    /// A·v.
    pub fn mul_vec(&self, v: DVec3) -> DVec3 {
        DVec3::new(self.row(0).dot(v), self.row(1).dot(v), self.row(2).dot(v))
    }

    /// The matrix minus `s` times the identity.
    pub fn shifted(&self, s: f64) -> Sym3 {
        Sym3 {
            xx: self.xx - s,
            yy: self.yy - s,
            zz: self.zz - s,
            ..*self
        }
    }

    /// Determinant.
    pub fn determinant(&self) -> f64 {
        self.xx * (self.yy * self.zz - self.yz * self.yz)
            - self.xy * (self.xy * self.zz - self.yz * self.xz)
            + self.xz * (self.xy * self.yz - self.yy * self.xz)
    }

    /// Whether every entry is finite.
    pub fn is_finite(&self) -> bool {
        [self.xx, self.xy, self.xz, self.yy, self.yz, self.zz]
            .iter()
            .all(|v| v.is_finite())
    }

    /// The eigenvalues in ascending order (closed form, see the module docs).
    pub fn eigenvalues(&self) -> [f64; 3] {
        let q = (self.xx + self.yy + self.zz) / 3.0;
        let off = self.xy * self.xy + self.xz * self.xz + self.yz * self.yz;
        let (dx, dy, dz) = (self.xx - q, self.yy - q, self.zz - q);
        let p2 = dx * dx + dy * dy + dz * dz + 2.0 * off;
        if p2 == 0.0 {
            return [q; 3];
        }
        let p = (p2 / 6.0).sqrt();
        let b = self.shifted(q);
        let inv = 1.0 / p;
        let b = Sym3 {
            xx: b.xx * inv,
            xy: b.xy * inv,
            xz: b.xz * inv,
            yy: b.yy * inv,
            yz: b.yz * inv,
            zz: b.zz * inv,
        };
        let r = (0.5 * b.determinant()).clamp(-1.0, 1.0);
        let phi = r.acos() / 3.0;
        let largest = q + 2.0 * p * phi.cos();
        let smallest = q + 2.0 * p * (phi + 2.0 * PI / 3.0).cos();
        let middle = 3.0 * q - largest - smallest;
        let mut ev = [smallest, middle, largest];
        ev.sort_by(f64::total_cmp);
        ev
    }

    /// The smallest eigenvalue with a unit eigenvector (see the module docs for the
    /// method). `hint` picks the vector inside a degenerate eigenspace; it need not be
    /// unit. Entries must be finite (a NaN entry gives a NaN answer).
    pub fn smallest_eigen(&self, hint: DVec3) -> SmallestEigen {
        self.smallest_eigen_with_spectrum(hint).0
    }

    /// [`Self::smallest_eigen`] together with the three eigenvalues in ascending order it
    /// was computed from (the same numbers as [`Self::eigenvalues`], at no extra cost).
    pub fn smallest_eigen_with_spectrum(&self, hint: DVec3) -> (SmallestEigen, [f64; 3]) {
        let spectrum = self.eigenvalues();
        (self.smallest_eigen_of(spectrum, hint), spectrum)
    }

    fn smallest_eigen_of(&self, [l0, l1, l2]: [f64; 3], hint: DVec3) -> SmallestEigen {
        let scale = l0.abs().max(l2.abs());
        let tol = DEGENERACY_TOLERANCE * scale;
        if !exceeds(l2 - l0, tol) {
            return SmallestEigen {
                value: l0,
                vector: unit_or_any(hint),
                multiplicity: 3,
            };
        }
        if l1 - l0 >= l2 - l1 {
            // The smallest eigenvalue is the better separated one: direct cross products.
            SmallestEigen {
                value: l0,
                vector: null_vector(&self.shifted(l0)),
                multiplicity: 1,
            }
        } else {
            // The largest is better separated: find its eigenvector, then solve the 2×2
            // problem in the orthogonal plane.
            let v2 = null_vector(&self.shifted(l2));
            let (u, w) = orthonormal_pair(v2);
            let au = self.mul_vec(u);
            let aw = self.mul_vec(w);
            let (a, b, c) = (u.dot(au), u.dot(aw), w.dot(aw));
            let disc = (a - c).hypot(2.0 * b);
            if !exceeds(disc, tol) {
                let h = hint - v2 * v2.dot(hint);
                let vector = h.try_normalize().unwrap_or(u);
                return SmallestEigen {
                    value: 0.5 * (a + c),
                    vector,
                    multiplicity: 2,
                };
            }
            // Eigenvector of the larger 2×2 eigenvalue at angle θ = ½ atan2(2b, a − c);
            // the smaller one is perpendicular to it.
            let theta = 0.5 * (2.0 * b).atan2(a - c);
            let (s, co) = theta.sin_cos();
            let vector = (u * (-s) + w * co).normalize();
            SmallestEigen {
                value: 0.5 * (a + c - disc),
                vector,
                multiplicity: 1,
            }
        }
    }
}

/// `a > b`, false when either is NaN.
#[inline]
fn exceeds(a: f64, b: f64) -> bool {
    a.partial_cmp(&b) == Some(std::cmp::Ordering::Greater)
}

/// The unit vector of `v`, or +z if `v` is zero or not finite.
fn unit_or_any(v: DVec3) -> DVec3 {
    v.try_normalize().unwrap_or(DVec3::Z)
}

/// A unit vector spanning the null space of a rank-2 symmetric matrix `m`: the largest
/// of the three cross products of its rows.
fn null_vector(m: &Sym3) -> DVec3 {
    let (r0, r1, r2) = (m.row(0), m.row(1), m.row(2));
    let c = [r0.cross(r1), r0.cross(r2), r1.cross(r2)];
    let n = c.map(|v| v.length_squared());
    let i = if n[0] >= n[1] && n[0] >= n[2] {
        0
    } else if n[1] >= n[2] {
        1
    } else {
        2
    };
    if n[i] > 0.0 {
        c[i] / n[i].sqrt()
    } else {
        // Rank ≤ 1: any vector orthogonal to the largest row.
        let rows = [r0, r1, r2];
        let big = rows
            .iter()
            .copied()
            .max_by(|a, b| a.length_squared().total_cmp(&b.length_squared()))
            .unwrap_or(DVec3::X);
        orthonormal_pair(unit_or_any(big)).0
    }
}

/// Two unit vectors completing unit `n` to an orthonormal basis (Duff et al. 2017).
pub(crate) fn orthonormal_pair(n: DVec3) -> (DVec3, DVec3) {
    let sign = 1f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (
        DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        DVec3::new(b, sign + n.y * n.y * a, -n.y),
    )
}
