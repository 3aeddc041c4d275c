//! Covariance normals: the integral-invariant estimator ([`IntegralInvariant`], the method
//! DGtal ships) and its smooth-window variant ([`CovarianceBlob`]).
//!
//! At a vertex x the estimators form the weighted second moments of the object voxel
//! centres v near x, with offsets o = v − x:
//! M₀ = Σ w, M₁ = Σ w·o, M₂ = Σ w·o oᵀ, and the scatter matrix
//! C = M₂ − M₁M₁ᵀ/M₀ (M₀ times the covariance). The kernel K(x) ∩ object is, to first
//! order, a ball cut by the tangent plane; such a cap is thinnest across the plane, so the
//! normal is the eigenvector of C's **smallest** eigenvalue. The weights are the indicator
//! of the closed ball |o| ≤ r for [`IntegralInvariant`] and a Kaiser–Bessel blob
//! w = b(|o|) (SPEC §2) for [`CovarianceBlob`].
//!
//! **Orientation.** An eigenvector has no sign. It is made to point away from the centroid
//! of the kernel's object voxels (the centroid lies on the object's side of the tangent
//! plane: 3r/8 deep for a flat surface). Where the centroid lies nearly in the estimated
//! tangent plane (|n · ĝ| < [`CENTROID_SIGN_THRESHOLD`], ĝ the unit centroid offset) the
//! sign is taken from the vertex's face-average normal instead. The sign can flip where
//! the object is thinner than the kernel *and* the vertex sits mid-way through its
//! thickness (the rim of a plate, the tip of a spike): there both rules weigh the two sides
//! nearly equally, and the estimate itself is unreliable.
//!
//! **Fallback.** Where C has a double or triple smallest eigenvalue (no object voxel in
//! the kernel, a symmetric configuration such as a lone voxel or a straight rod thinner
//! than the kernel), the covariance gives no single direction and the vertex gets its
//! face-average normal, counted in [`VertexNormals::fallbacks`] with
//! [`Fallback::FaceAverage`].
//!
//! **Speed.** Vertices sit at half-integer offsets from every voxel centre, so every
//! vertex sees the same finite offset set. The kernel is stored by x-rows with prefix sums
//! of w, w·o_x, w·o_x² ([`RowKernel`]) and the volume as runs of object voxels along x
//! ([`RowRuns`]); the ten moments at a vertex then cost one pair of look-ups per (kernel
//! row, object run) overlap — about πr² rows instead of 4πr³/3 voxels, so neighbouring
//! vertices share the work of every full run they both cover — and vertices run in
//! parallel with rayon. The eigenvector comes from a closed-form symmetric 3×3 solver
//! ([`Sym3::smallest_eigen`]).
//!
//! **Gray sources.** Both estimators read the binary volume (the integral invariant is a
//! property of the segmented object); a gray-level [`Source`] is read through its binary
//! volume.
//!
//! **Spacing.** Kernels are defined in voxel units. For non-unit spacing the moments are
//! mapped to world coordinates (C_world = S C S, S = diag(spacing)) before the
//! eigen-solve, so normals are world-space normals; with anisotropic spacing the kernel is
//! an ellipsoid in world space.

mod eigen;
mod kernel;
mod runs;

pub use eigen::{DEGENERACY_TOLERANCE, SmallestEigen, Sym3};
pub use kernel::{MAX_REACH, Moments, RowKernel};
pub use runs::RowRuns;

use crate::error::NormalsError;
use crate::estimator::{Fallback, NormalEstimator, Reason, VertexNormals, check_mesh};
use crate::source::Source;
use glam::DVec3;
use luz_blob::Blob;
use luz_surface::QuadMesh;
use rayon::prelude::*;

/// The phase of mesh vertices: they sit at half-integer voxel coordinates.
pub const VERTEX_PHASE: DVec3 = DVec3::splat(0.5);

/// The integral-invariant normal estimator: the covariance of the object voxel centres in
/// the closed ball of radius `radius` (voxels) around each vertex; normal = eigenvector of
/// the smallest eigenvalue (see the module docs for orientation and fallback).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntegralInvariant {
    /// Kernel radius in voxels: finite, √3/2 < radius ≤ [`MAX_REACH`].
    pub radius: f64,
}

impl Default for IntegralInvariant {
    /// Radius [`IntegralInvariant::DEFAULT_RADIUS`].
    fn default() -> Self {
        IntegralInvariant {
            radius: Self::DEFAULT_RADIUS,
        }
    }
}

impl IntegralInvariant {
    /// 5 voxels: the kernel radius of DGtal's and the thesis's comparison.
    pub const DEFAULT_RADIUS: f64 = 5.0;

    /// The estimator with kernel radius `radius`, checked: finite, at most
    /// [`MAX_REACH`], and large enough that the ball holds a voxel centre (> √3/2).
    pub fn new(radius: f64) -> Result<Self, NormalsError> {
        let ii = IntegralInvariant { radius };
        ii.kernel(VERTEX_PHASE)?;
        Ok(ii)
    }

    /// The ball kernel (weight 1 on |o| ≤ radius) for query points of `phase`.
    pub fn kernel(&self, phase: DVec3) -> Result<RowKernel, NormalsError> {
        RowKernel::new(phase, self.radius, |_| 1.0)
    }
}

impl NormalEstimator for IntegralInvariant {
    fn name(&self) -> String {
        format!("ii(r={})", self.radius)
    }

    fn estimate(
        &self,
        source: &Source<'_>,
        mesh: &QuadMesh,
    ) -> Result<VertexNormals, NormalsError> {
        covariance_normals(&self.kernel(VERTEX_PHASE)?, source, mesh)
    }
}

/// The covariance estimator with smooth Kaiser–Bessel weights w = b(|o|) instead of the
/// ball's hard edge (support radius = the blob's a).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CovarianceBlob {
    /// The weighting blob.
    pub blob: Blob,
}

impl CovarianceBlob {
    /// Support radius of the default window: 5 voxels, the integral invariant's default,
    /// so the two compare at equal support.
    pub const DEFAULT_SUPPORT: f64 = 5.0;
    /// Taper α of the default window (m = 2): small, so the window is broad — close to
    /// its α → 0 limit (1 − r²/a²)². Larger α narrows it and raised the error in every
    /// measurement (docs/covariance.md).
    pub const DEFAULT_ALPHA: f64 = 1.0;

    /// The estimator weighting by `blob`.
    pub fn new(blob: Blob) -> Self {
        CovarianceBlob { blob }
    }

    /// The estimator with the order-2 blob of taper `alpha` and support `a` (voxels).
    pub fn with_alpha(alpha: f64, a: f64) -> Result<Self, NormalsError> {
        let blob = Blob::new(2, alpha, a).map_err(|e| NormalsError::BadParameter {
            name: "covariance-blob window",
            value: format!("alpha={alpha}, a={a}"),
            rule: blob_rule(&e),
        })?;
        let est = CovarianceBlob { blob };
        est.kernel(VERTEX_PHASE)?;
        Ok(est)
    }

    /// The blob-weighted kernel for query points of `phase`.
    pub fn kernel(&self, phase: DVec3) -> Result<RowKernel, NormalsError> {
        let blob = self.blob;
        RowKernel::new(phase, blob.a(), move |o| blob.value(o.length()))
    }
}

fn blob_rule(e: &luz_blob::BlobError) -> &'static str {
    match e {
        luz_blob::BlobError::Order(_) => "the blob order must be at most 8",
        _ => "alpha and a must be finite and > 0",
    }
}

impl Default for CovarianceBlob {
    /// m = 2, α = [`Self::DEFAULT_ALPHA`], a = [`Self::DEFAULT_SUPPORT`].
    fn default() -> Self {
        let blob = Blob::new(2, Self::DEFAULT_ALPHA, Self::DEFAULT_SUPPORT)
            .expect("the default window parameters are valid");
        CovarianceBlob { blob }
    }
}

impl NormalEstimator for CovarianceBlob {
    fn name(&self) -> String {
        format!(
            "covariance-blob(m={}, alpha={}, a={})",
            self.blob.m(),
            self.blob.alpha(),
            self.blob.a()
        )
    }

    fn estimate(
        &self,
        source: &Source<'_>,
        mesh: &QuadMesh,
    ) -> Result<VertexNormals, NormalsError> {
        covariance_normals(&self.kernel(VERTEX_PHASE)?, source, mesh)
    }
}

/// Below this |n · ĝ| (ĝ the unit centroid offset) the centroid does not decide the sign of
/// the normal and the face-average normal does.
pub const CENTROID_SIGN_THRESHOLD: f64 = 0.1;

/// What the covariance gives at one point, before the face-average normal is consulted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CovarianceNormal {
    /// A unit normal, oriented away from the centroid of the kernel's object voxels.
    Oriented(DVec3),
    /// A unit normal direction whose sign the centroid does not decide (|n · ĝ| below
    /// [`CENTROID_SIGN_THRESHOLD`]): orient it along the face-average normal.
    Unoriented(DVec3),
    /// No single direction: no object voxel in the kernel, or a double or triple smallest
    /// eigenvalue.
    Degenerate,
}

impl CovarianceNormal {
    /// The final unit normal given the vertex's face-average normal `reference` (unit):
    /// oriented normals as they are, unoriented ones flipped to a non-negative dot product
    /// with `reference`, degenerate ones replaced by `reference`. The flag tells whether
    /// the fallback was used.
    pub fn resolve(self, reference: DVec3) -> (DVec3, bool) {
        match self {
            CovarianceNormal::Oriented(n) => (n, false),
            CovarianceNormal::Unoriented(n) => (if n.dot(reference) < 0.0 { -n } else { n }, false),
            CovarianceNormal::Degenerate => (reference, true),
        }
    }

    /// Whether [`Self::resolve`] needs the face-average normal.
    pub fn needs_reference(&self) -> bool {
        !matches!(self, CovarianceNormal::Oriented(_))
    }
}

/// The normal from the kernel moments at a point (module docs): the smallest eigenvector
/// of the scatter matrix mapped to world coordinates by `spacing`, pointing away from the
/// centroid of the object voxels when that decides the sign.
pub fn normal_from_moments(moments: &Moments, spacing: DVec3) -> CovarianceNormal {
    let (Some(c), Some(g)) = (moments.scatter(), moments.centroid()) else {
        return CovarianceNormal::Degenerate;
    };
    let s = spacing;
    let c = Sym3 {
        xx: c.xx * s.x * s.x,
        xy: c.xy * s.x * s.y,
        xz: c.xz * s.x * s.z,
        yy: c.yy * s.y * s.y,
        yz: c.yz * s.y * s.z,
        zz: c.zz * s.z * s.z,
    };
    if !c.is_finite() {
        return CovarianceNormal::Degenerate;
    }
    let g = s * g;
    let e = c.smallest_eigen(-g);
    if e.multiplicity > 1 || !e.vector.is_finite() {
        return CovarianceNormal::Degenerate;
    }
    let d = e.vector.dot(g);
    let n = if d > 0.0 { -e.vector } else { e.vector };
    if d.abs() > CENTROID_SIGN_THRESHOLD * g.length() {
        CovarianceNormal::Oriented(n)
    } else {
        CovarianceNormal::Unoriented(n)
    }
}

/// Covariance normals of every vertex of `mesh` with `kernel` (of phase
/// [`VERTEX_PHASE`]), from the binary volume of `source`. The face-average normals are
/// computed only if some vertex needs them.
pub fn covariance_normals(
    kernel: &RowKernel,
    source: &Source<'_>,
    mesh: &QuadMesh,
) -> Result<VertexNormals, NormalsError> {
    if kernel.phase() != VERTEX_PHASE {
        return Err(NormalsError::BadParameter {
            name: "kernel phase",
            value: format!("{:?}", kernel.phase().to_array()),
            rule: "vertex normals need a kernel of phase (0.5, 0.5, 0.5)",
        });
    }
    let volume = source.binary_volume();
    check_mesh(mesh, volume.dims())?;
    let runs = RowRuns::new(volume);
    let spacing = mesh.spacing;
    let results: Vec<CovarianceNormal> = mesh
        .corners
        .par_iter()
        .with_min_len(256)
        .map(|k| {
            // Vertex at voxel coordinates k − ½: c = k with phase ½.
            let m = runs.moments(kernel, [k[0] as i64, k[1] as i64, k[2] as i64]);
            normal_from_moments(&m, spacing)
        })
        .collect();
    let mut fallbacks = 0;
    let normals = if results.iter().any(CovarianceNormal::needs_reference) {
        let reference = mesh.face_average_normals();
        results
            .into_iter()
            .zip(reference)
            .map(|(r, f)| {
                let (n, fell_back) = r.resolve(f);
                fallbacks += usize::from(fell_back);
                n
            })
            .collect()
    } else {
        results
            .into_iter()
            .map(|r| match r {
                CovarianceNormal::Oriented(n) | CovarianceNormal::Unoriented(n) => n,
                CovarianceNormal::Degenerate => DVec3::Z,
            })
            .collect()
    };
    Ok(VertexNormals {
        normals,
        fallbacks,
        fallback: Fallback::FaceAverage,
        reasons: if fallbacks > 0 {
            vec![(Reason::DegenerateCovariance, fallbacks)]
        } else {
            Vec::new()
        },
    })
}

/// One outward unit normal per surfel (quad) of a mesh, evaluated at the surfel centres.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfelNormals {
    /// `normals[q]` belongs to `mesh.quads[q]`.
    pub normals: Vec<DVec3>,
    /// World positions of the surfel centres.
    pub centres: Vec<DVec3>,
    /// Surfels where the covariance was degenerate and the face normal was used.
    pub fallbacks: usize,
}

/// Covariance normals at the surfel centres of `mesh` — where DGtal evaluates its
/// integral invariant — with `kernel(phase)` giving the kernel for each phase: a surfel
/// centre is half-integer along its normal axis and integer along the other two.
/// Orientation as for vertices, with the surfel's own face normal as the reference.
pub fn covariance_surfel_normals(
    kernel: impl Fn(DVec3) -> Result<RowKernel, NormalsError>,
    source: &Source<'_>,
    mesh: &QuadMesh,
) -> Result<SurfelNormals, NormalsError> {
    let volume = source.binary_volume();
    check_mesh(mesh, volume.dims())?;
    let kernels = [
        kernel(DVec3::new(0.5, 0.0, 0.0))?,
        kernel(DVec3::new(0.0, 0.5, 0.0))?,
        kernel(DVec3::new(0.0, 0.0, 0.5))?,
    ];
    let runs = RowRuns::new(volume);
    let spacing = mesh.spacing;
    let out: Vec<(DVec3, DVec3, bool)> = mesh
        .surfels
        .par_iter()
        .with_min_len(256)
        .map(|s| {
            let a = s.direction.axis();
            let v = s.inside.map(i64::from);
            // Centre p = v + n/2; along the normal axis p = c − ½ with c = v + 1 (n > 0)
            // or c = v (n < 0); along the others c = v.
            let mut c = v;
            if s.direction.is_positive() {
                c[a] += 1;
            }
            let n = s.direction.vector();
            let centre_voxel = DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64) + 0.5 * n;
            let m = runs.moments(&kernels[a], c);
            let (normal, fell_back) = normal_from_moments(&m, spacing).resolve(n);
            (normal, mesh.origin + spacing * centre_voxel, fell_back)
        })
        .collect();
    Ok(SurfelNormals {
        fallbacks: out.iter().filter(|o| o.2).count(),
        normals: out.iter().map(|o| o.0).collect(),
        centres: out.iter().map(|o| o.1).collect(),
    })
}

impl IntegralInvariant {
    /// The integral-invariant normals at the surfel centres (see
    /// [`covariance_surfel_normals`]), DGtal's sampling of the surface.
    pub fn surfel_normals(
        &self,
        source: &Source<'_>,
        mesh: &QuadMesh,
    ) -> Result<SurfelNormals, NormalsError> {
        covariance_surfel_normals(|p| self.kernel(p), source, mesh)
    }
}

impl CovarianceBlob {
    /// The blob-weighted covariance normals at the surfel centres (see
    /// [`covariance_surfel_normals`]).
    pub fn surfel_normals(
        &self,
        source: &Source<'_>,
        mesh: &QuadMesh,
    ) -> Result<SurfelNormals, NormalsError> {
        covariance_surfel_normals(|p| self.kernel(p), source, mesh)
    }
}
