//! Error of estimated normals against analytic ones (theory §4, eq 3.5) and in degrees.

use crate::error::NormalsError;
use glam::DVec3;
use luz_surface::{AnalyticShape, QuadMesh};
use rayon::prelude::*;

/// Error statistics of a set of unit normals against reference unit normals.
///
/// `ms = (1/|V|) Σ (1 − ⟨a_c, n_c⟩)²` (theory eq 3.5), `rms = √ms`; the angles are
/// `∠(a_c, n_c)` in degrees, computed as `atan2(|a × n|, a · n)` (accurate for small
/// angles, where `acos` of a rounded cosine is not). Percentiles use the nearest-rank rule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErrorStats {
    /// Number of vertices compared.
    pub count: usize,
    /// Mean squared error of eq 3.5.
    pub ms: f64,
    /// √ms.
    pub rms: f64,
    /// Mean angle (degrees).
    pub mean_deg: f64,
    /// Median angle (degrees).
    pub p50_deg: f64,
    /// 95th percentile of the angle (degrees).
    pub p95_deg: f64,
    /// 99th percentile of the angle (degrees).
    pub p99_deg: f64,
    /// Largest angle (degrees).
    pub max_deg: f64,
}

impl ErrorStats {
    /// The error figures by the names the tool's JSON and the Python stats use (all but
    /// `count`), in one place so every report lists the same fields.
    pub fn fields(&self) -> [(&'static str, f64); 7] {
        [
            ("ms", self.ms),
            ("rms", self.rms),
            ("mean_deg", self.mean_deg),
            ("p50_deg", self.p50_deg),
            ("p95_deg", self.p95_deg),
            ("p99_deg", self.p99_deg),
            ("max_deg", self.max_deg),
        ]
    }

    /// The statistics of `estimated` against `reference` (same length, at least one pair).
    /// Vectors are used as given: pass unit vectors.
    pub fn compare(estimated: &[DVec3], reference: &[DVec3]) -> Result<Self, NormalsError> {
        if estimated.len() != reference.len() {
            return Err(NormalsError::NormalCount {
                expected: reference.len(),
                found: estimated.len(),
            });
        }
        if estimated.is_empty() {
            return Err(NormalsError::BadParameter {
                name: "vertex count",
                value: "0".into(),
                rule: "error statistics need at least one vertex",
            });
        }
        let (sq, mut angles): (Vec<f64>, Vec<f64>) = estimated
            .par_iter()
            .zip(reference)
            .map(|(n, a)| {
                let c = a.dot(*n);
                let s = a.cross(*n).length();
                ((1.0 - c) * (1.0 - c), s.atan2(c).to_degrees())
            })
            .unzip();
        let count = sq.len();
        let ms = sq.iter().sum::<f64>() / count as f64;
        let mean_deg = angles.iter().sum::<f64>() / count as f64;
        angles.par_sort_unstable_by(f64::total_cmp);
        let rank = |p: f64| {
            let r = (p * count as f64).ceil() as usize;
            angles[r.clamp(1, count) - 1]
        };
        Ok(ErrorStats {
            count,
            ms,
            rms: ms.sqrt(),
            mean_deg,
            p50_deg: rank(0.50),
            p95_deg: rank(0.95),
            p99_deg: rank(0.99),
            max_deg: angles[count - 1],
        })
    }

    /// The statistics of per-vertex `normals` of `mesh` against `shape`'s analytic normals
    /// at the vertex positions (world coordinates).
    pub fn against_shape<S: AnalyticShape + ?Sized>(
        normals: &[DVec3],
        mesh: &QuadMesh,
        shape: &S,
    ) -> Result<Self, NormalsError> {
        if normals.len() != mesh.vertices.len() {
            return Err(NormalsError::NormalCount {
                expected: mesh.vertices.len(),
                found: normals.len(),
            });
        }
        ErrorStats::compare(normals, &analytic_normals(mesh, shape))
    }
}

/// The analytic outward unit normal of `shape` at every vertex of `mesh` (theory §4: ball
/// `c/|c|`, torus `(c − R(c_x, c_y, 0)/|(c_x, c_y)|)` normalised, c relative to the centre).
pub fn analytic_normals<S: AnalyticShape + ?Sized>(mesh: &QuadMesh, shape: &S) -> Vec<DVec3> {
    mesh.vertices.par_iter().map(|&p| shape.normal(p)).collect()
}
