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
//! w = b(|o|) (theory §2) for [`CovarianceBlob`].
//!
//! **Orientation.** An eigenvector has no sign. It is made to point away from the centroid
//! of the kernel's object voxels (the centroid lies on the object's side of the tangent
//! plane: 3r/8 deep for a flat surface). Where the centroid lies nearly in the estimated
//! tangent plane (|n · ĝ| < [`CENTROID_SIGN_THRESHOLD`], ĝ the unit centroid offset) the
//! sign is taken from the vertex's face-average normal instead (in the estimators such a
//! vertex is, for the ball kernels always, flagged by the thin-part test below, whose depth
//! ratio is then small).
//!
//! **Fallback.** Where C has a double or triple smallest eigenvalue (no object voxel in
//! the kernel, a symmetric configuration such as a lone voxel or a straight rod thinner
//! than the kernel), the covariance gives no single direction and the vertex gets its
//! face-average normal, counted in [`VertexNormals::fallbacks`] with
//! [`Fallback::FaceAverage`] and in [`VertexNormals::reasons`] as
//! [`Reason::DegenerateCovariance`].
//!
//! **Thin parts.** Where the kernel reaches the far side of a part thinner than itself (a
//! tube, a rod, a plate much thinner than the kernel) or across a narrow gap, the cap
//! model fails without any degeneracy: on a tube of radius 1.5 the smallest eigenvector
//! is as often the tube's binormal as its normal (mean error 27° at r = 3). The estimators
//! compare each vertex's moments with the kernel's own [`FlatCap`] (its moments on a flat
//! surface) and flag the vertex ([`Reason::ThinPart`], [`ThinPartRatios`]) when
//!
//! * the object's spread along the narrower tangent direction (the middle eigenvalue of
//!   the covariance) is below [`THIN_TANGENT_RATIO`] of the flat cap's, or
//! * the centroid's depth along the estimated normal is below [`THIN_DEPTH_RATIO`] of the
//!   flat cap's (3r/8 for the ball): object on the far side pulls it to the tangent plane.
//!
//! Both numbers come from the moments and the eigenvalues already computed. A flagged
//! vertex gets its **centroid normal** −ō/|ō| (mapped to world coordinates as a gradient,
//! −S⁻¹ō): M₁ is the gradient of the object smoothed with the kernel's integrated weight
//! (a parabolic window for the ball), a normal that needs no half-filled ball — on the
//! thin tube its mean error is 3.0° at r = 3 against 15° for the face average — and falls
//! back to the face-average normal only where the centroid is too close to the vertex
//! ([`CENTROID_NORMAL_MIN_DEPTH`]) or disagrees with the face average in sign. Flagged
//! vertices count in `fallbacks`. The test runs only for kernels of
//! [`FlatCap::equivalent_radius`] ≥ [`THIN_TEST_MIN_RADIUS`]; on thick balls and tori it
//! flags nothing (docs/covariance.md has the measurements).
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
pub use kernel::{FlatCap, MAX_REACH, Moments, RowKernel};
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

/// Thin-part test, tangent spread: a vertex is flagged when the middle eigenvalue of the
/// object's covariance in the kernel (its spread along the narrower tangent direction) is
/// below this fraction of the [`FlatCap`]'s tangent variance — the object is a rod or
/// tube narrower than the kernel. Measured (docs/covariance.md): 0.61 or more at every
/// vertex of thick balls and tori (D = 11…101) for r = 3 and 5 and the default blob
/// window (0.51 for the D = 11 ball under r = 7, a kernel that reaches most of the way
/// through it), at most 0.36 on a tube of radius 1.5 at r = 3.
pub const THIN_TANGENT_RATIO: f64 = 0.5;

/// Thin-part test, depth: a vertex is flagged when the depth of the object's centroid
/// along the estimated normal is below this fraction of the [`FlatCap`]'s depth (3r/8 for
/// a ball): the kernel holds object on the far side of a part thinner than the kernel, or
/// across a gap, and the centroid is pulled to (or past) the tangent plane. Measured: 0.62
/// or more on thick balls and tori.
pub const THIN_DEPTH_RATIO: f64 = 0.3;

/// The thin-part test runs only for kernels whose [`FlatCap::equivalent_radius`] is at
/// least this (voxels): the digital balls of radius ≥ 2.96 (the r = 3 kernel) and blob
/// windows at least as wide. In smaller kernels the staircase of a thick surface alone
/// moves the tangent ratio down to 0.33 (ball r = 2) or 0.38 (r = 2.5) and the test could
/// not tell it from a thin part.
pub const THIN_TEST_MIN_RADIUS: f64 = 2.9;

/// Below this fraction of the [`FlatCap`]'s depth the centroid is too close to the point to
/// give a direction, and a thin-part vertex gets its face-average normal.
pub const CENTROID_NORMAL_MIN_DEPTH: f64 = 0.1;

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
    /// The kernel reached the far side of a part thinner than itself ([`ThinPartRatios`]):
    /// the covariance direction is not trusted. The field is the centroid normal, the unit
    /// vector from the centroid of the kernel's object voxels towards the point (in world
    /// coordinates: the gradient direction of the object smoothed with the kernel's
    /// integrated weight), `None` where the centroid is closer to the point than
    /// [`CENTROID_NORMAL_MIN_DEPTH`] times the flat cap's depth.
    ThinPart(Option<DVec3>),
}

impl CovarianceNormal {
    /// The final unit normal given the vertex's face-average normal `reference` (unit):
    /// oriented normals as they are, unoriented ones flipped to a non-negative dot product
    /// with `reference`, degenerate ones replaced by `reference`, thin-part ones replaced
    /// by their centroid normal if it has a positive dot product with `reference` and by
    /// `reference` otherwise. The flag tells whether a fallback was used (degenerate and
    /// thin-part points).
    pub fn resolve(self, reference: DVec3) -> (DVec3, bool) {
        match self {
            CovarianceNormal::Oriented(n) => (n, false),
            CovarianceNormal::Unoriented(n) => (if n.dot(reference) < 0.0 { -n } else { n }, false),
            CovarianceNormal::Degenerate => (reference, true),
            CovarianceNormal::ThinPart(c) => match c {
                Some(c) if c.dot(reference) > 0.0 => (c, true),
                _ => (reference, true),
            },
        }
    }

    /// Whether [`Self::resolve`] needs the face-average normal.
    pub fn needs_reference(&self) -> bool {
        !matches!(self, CovarianceNormal::Oriented(_))
    }

    /// Why the covariance direction was not used: [`Reason::DegenerateCovariance`],
    /// [`Reason::ThinPart`], or `None`.
    pub fn reason(&self) -> Option<Reason> {
        match self {
            CovarianceNormal::Degenerate => Some(Reason::DegenerateCovariance),
            CovarianceNormal::ThinPart(_) => Some(Reason::ThinPart),
            _ => None,
        }
    }
}

/// The two numbers of the thin-part test at a point, in voxel units, relative to the
/// kernel's [`FlatCap`] (both 1 on a flat surface through the point).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThinPartRatios {
    /// Middle eigenvalue of the object's covariance (λ₂ / M₀) over the cap's tangent
    /// variance.
    pub tangent: f64,
    /// Depth of the object's centroid along the oriented covariance normal (−n · ō) over
    /// the cap's depth.
    pub depth: f64,
}

impl ThinPartRatios {
    /// Whether the point is flagged: `tangent` below [`THIN_TANGENT_RATIO`] or `depth`
    /// below [`THIN_DEPTH_RATIO`] (false if either is NaN and the other passes).
    pub fn is_thin(&self) -> bool {
        self.tangent < THIN_TANGENT_RATIO || self.depth < THIN_DEPTH_RATIO
    }
}

/// The eigen-solve shared by the covariance normals and the thin-part test.
struct Solved {
    /// The unit smallest eigenvector in world coordinates, oriented away from the
    /// centroid.
    normal: DVec3,
    /// Whether the centroid decided the sign.
    oriented: bool,
    /// Eigenvalues of the world scatter matrix, ascending.
    spectrum: [f64; 3],
    /// The voxel-unit scatter matrix and centroid.
    scatter: Sym3,
    centroid: DVec3,
}

fn solve(moments: &Moments, spacing: DVec3) -> Option<Solved> {
    let (c, g) = (moments.scatter()?, moments.centroid()?);
    let s = spacing;
    let cw = Sym3 {
        xx: c.xx * s.x * s.x,
        xy: c.xy * s.x * s.y,
        xz: c.xz * s.x * s.z,
        yy: c.yy * s.y * s.y,
        yz: c.yz * s.y * s.z,
        zz: c.zz * s.z * s.z,
    };
    if !cw.is_finite() {
        return None;
    }
    let gw = s * g;
    let (e, spectrum) = cw.smallest_eigen_with_spectrum(-gw);
    if e.multiplicity > 1 || !e.vector.is_finite() {
        return None;
    }
    let d = e.vector.dot(gw);
    Some(Solved {
        normal: if d > 0.0 { -e.vector } else { e.vector },
        oriented: d.abs() > CENTROID_SIGN_THRESHOLD * gw.length(),
        spectrum,
        scatter: c,
        centroid: g,
    })
}

impl Solved {
    fn plain(&self) -> CovarianceNormal {
        if self.oriented {
            CovarianceNormal::Oriented(self.normal)
        } else {
            CovarianceNormal::Unoriented(self.normal)
        }
    }

    /// The middle eigenvalue of the voxel-unit scatter matrix and the centroid depth (in
    /// voxels) along the oriented normal. `uniform` = 1/s² for uniform spacing s: the
    /// world solve is then reused; otherwise the voxel-unit matrix is solved again and the
    /// normal mapped to voxel coordinates (a plane's normal maps by S).
    #[inline]
    fn middle_and_depth(&self, uniform: Option<f64>, spacing: DVec3) -> (f64, f64) {
        match uniform {
            Some(k) => (self.spectrum[1] * k, -self.normal.dot(self.centroid)),
            None => (
                self.scatter.eigenvalues()[1],
                -(spacing * self.normal).normalize().dot(self.centroid),
            ),
        }
    }

    /// The thin-part ratios.
    fn ratios(&self, m0: f64, spacing: DVec3, cap: &FlatCap) -> ThinPartRatios {
        let (middle, depth) = self.middle_and_depth(uniform_scale(spacing), spacing);
        ThinPartRatios {
            tangent: middle / (m0 * cap.tangent_variance),
            depth: depth / cap.depth,
        }
    }

    /// The centroid normal in world coordinates: −S⁻¹ ō (the gradient direction of the
    /// smoothed object), `None` if ō is shorter than [`CENTROID_NORMAL_MIN_DEPTH`] times
    /// the cap's depth.
    fn centroid_normal(&self, spacing: DVec3, cap: &FlatCap) -> Option<DVec3> {
        let g = self.centroid;
        if g.length() < CENTROID_NORMAL_MIN_DEPTH * cap.depth {
            return None;
        }
        (-g / spacing).try_normalize()
    }
}

/// The normal from the kernel moments at a point (module docs): the smallest eigenvector
/// of the scatter matrix mapped to world coordinates by `spacing`, pointing away from the
/// centroid of the object voxels when that decides the sign. No thin-part test (see
/// [`normal_from_moments_checked`]).
pub fn normal_from_moments(moments: &Moments, spacing: DVec3) -> CovarianceNormal {
    match solve(moments, spacing) {
        Some(s) => s.plain(),
        None => CovarianceNormal::Degenerate,
    }
}

/// [`normal_from_moments`] followed by the thin-part test against the kernel's flat cap
/// `cap` ([`ThinPartRatios::is_thin`], skipped for kernels smaller than
/// [`THIN_TEST_MIN_RADIUS`]): a flagged point gives [`CovarianceNormal::ThinPart`] with
/// its centroid normal. Degenerate points stay [`CovarianceNormal::Degenerate`] (their
/// first reason). With uniform spacing this costs two multiplications and comparisons
/// more than [`normal_from_moments`] (the spectrum of the eigen-solve is reused); with
/// anisotropic spacing one eigenvalue solve more.
pub fn normal_from_moments_checked(
    moments: &Moments,
    spacing: DVec3,
    cap: &FlatCap,
) -> CovarianceNormal {
    ThinTest::new(cap, spacing).normal(moments, spacing, cap)
}

/// The thin-part test with its thresholds scaled by the flat cap once per kernel.
#[derive(Debug, Clone, Copy)]
struct ThinTest {
    enabled: bool,
    /// THIN_TANGENT_RATIO × the cap's tangent variance (compared with λ₂ / M₀).
    tangent_min: f64,
    /// THIN_DEPTH_RATIO × the cap's depth (compared with −n · ō, voxels).
    depth_min: f64,
    /// 1/s² for uniform spacing s (the world spectrum is then reused), `None` otherwise.
    uniform: Option<f64>,
}

/// 1/s² if `spacing` is uniform (s, s, s), else `None`.
fn uniform_scale(s: DVec3) -> Option<f64> {
    (s.x == s.y && s.y == s.z).then(|| 1.0 / (s.x * s.x))
}

impl ThinTest {
    fn new(cap: &FlatCap, spacing: DVec3) -> Self {
        let s = spacing;
        ThinTest {
            enabled: cap.depth > 0.0 && cap.equivalent_radius() >= THIN_TEST_MIN_RADIUS,
            tangent_min: THIN_TANGENT_RATIO * cap.tangent_variance,
            depth_min: THIN_DEPTH_RATIO * cap.depth,
            uniform: uniform_scale(s),
        }
    }

    /// The covariance normal at a point with `moments`, tested (see
    /// [`normal_from_moments_checked`]).
    #[inline]
    fn normal(&self, moments: &Moments, spacing: DVec3, cap: &FlatCap) -> CovarianceNormal {
        let Some(s) = solve(moments, spacing) else {
            return CovarianceNormal::Degenerate;
        };
        if self.enabled {
            let (middle, depth) = s.middle_and_depth(self.uniform, spacing);
            if middle < self.tangent_min * moments.m0 || depth < self.depth_min {
                return CovarianceNormal::ThinPart(s.centroid_normal(spacing, cap));
            }
        }
        s.plain()
    }
}

/// The thin-part ratios at a point with `moments` under a kernel with flat cap `cap`;
/// `None` where the covariance is degenerate (for measurements and tests; the estimators
/// use [`normal_from_moments_checked`]).
pub fn thin_part_ratios(
    moments: &Moments,
    spacing: DVec3,
    cap: &FlatCap,
) -> Option<ThinPartRatios> {
    solve(moments, spacing).map(|s| s.ratios(moments.m0, spacing, cap))
}

/// Covariance normals of every vertex of `mesh` with `kernel` (of phase
/// [`VERTEX_PHASE`]), from the binary volume of `source`, with the thin-part test
/// ([`normal_from_moments_checked`]). The face-average normals are computed only if some
/// vertex needs them. Degenerate vertices get the face-average normal, thin-part vertices
/// their centroid normal (or the face-average normal, see [`CovarianceNormal::resolve`]);
/// both count in `fallbacks` and, by reason, in `reasons`.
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
    let cap = *kernel.flat_cap();
    let test = ThinTest::new(&cap, spacing);
    let results: Vec<CovarianceNormal> = mesh
        .corners
        .par_iter()
        .with_min_len(256)
        .map(|k| {
            // Vertex at voxel coordinates k − ½: c = k with phase ½.
            let m = runs.moments(kernel, [k[0] as i64, k[1] as i64, k[2] as i64]);
            test.normal(&m, spacing, &cap)
        })
        .collect();
    let mut counts = [0usize; 2];
    for r in &results {
        match r.reason() {
            Some(Reason::DegenerateCovariance) => counts[0] += 1,
            Some(Reason::ThinPart) => counts[1] += 1,
            _ => {}
        }
    }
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
                // Unreachable: every variant but `Oriented` needs the reference.
                CovarianceNormal::Degenerate | CovarianceNormal::ThinPart(_) => DVec3::Z,
            })
            .collect()
    };
    let reasons = [Reason::DegenerateCovariance, Reason::ThinPart]
        .into_iter()
        .zip(counts)
        .filter(|&(_, n)| n > 0)
        .collect();
    Ok(VertexNormals {
        normals,
        fallbacks,
        fallback: Fallback::CentroidOrFaceAverage,
        reasons,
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
