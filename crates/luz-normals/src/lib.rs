//! # luz-normals
//!
//! Vertex normals for voxel surfaces (theory §4): every method implements
//! [`NormalEstimator`] — given a [`Source`] (the binary volume a surface was tracked on,
//! optionally with the gray levels it was thresholded from) and the tracked
//! [`QuadMesh`](luz_surface::QuadMesh), return one outward unit normal per vertex
//! ([`VertexNormals`]) with a documented [`Fallback`] where the method has no direction.
//!
//! * [`FaceAverage`] — the baseline.
//! * [`Sobel`] — 3×3×3 Sobel at voxel centres, [`Interpolation::Trilinear`] or
//!   [`Interpolation::Tricubic`] (Catmull–Rom) to the vertices.
//! * [`Gman`] — the gradient of the voxels' blob expansion (thesis default m = 2,
//!   α = 30.2523, a = 4.9416), fast through a precomputed [`VertexKernel`]; the generic
//!   path [`expansion_normals`] of any [`BlobExpansion`](luz_blob::BlobExpansion) is the
//!   one SMAN uses too.
//! * Gradient methods end in one shared step, [`normals_from_gradients`]; fixed linear
//!   gradient estimates at voxel corners are a [`VertexKernel`].
//! * [`SubVoxel`] — moves each vertex from its voxel corner onto the curvature-corrected
//!   level set of a blob expansion of the voxels ([`BlobField`]), inside its cell, with
//!   that field's normal there: the smooth surface.
//! * [`ErrorStats`] — ms and rms of theory eq 3.5 and angle statistics against a
//!   [`AnalyticShape`](luz_surface::AnalyticShape)'s analytic normals.
//!
//! ```
//! use luz_normals::{ErrorStats, FaceAverage, NormalEstimator, Sobel, Source};
//! use luz_surface::{track, voxelize, Ball, Connectivity, PhantomGrid};
//! let ball = Ball::of_size(21)?;
//! let volume = voxelize(&ball, &PhantomGrid::for_size(21, 2)?)?;
//! let mesh = track(&volume, Connectivity::Six)?;
//! let source = Source::binary(&volume);
//! let sobel = Sobel::tricubic().estimate(&source, &mesh)?;
//! let face = FaceAverage.estimate(&source, &mesh)?;
//! let e_sobel = ErrorStats::against_shape(&sobel.normals, &mesh, &ball)?;
//! let e_face = ErrorStats::against_shape(&face.normals, &mesh, &ball)?;
//! assert!(e_sobel.rms < e_face.rms);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod covariance;
mod error;
mod estimator;
mod expansion;
mod face_average;
mod field;
mod gman;
mod gradient;
mod jet;
pub mod kernel;
mod lanes;
mod metrics;
mod placement;
pub mod simd;
pub mod sman;
mod sobel;
mod source;

pub use covariance::{CovarianceBlob, IntegralInvariant};
pub use error::NormalsError;
pub use estimator::{Fallback, NormalEstimator, Reason, VertexNormals, check_mesh};
pub use expansion::{expansion_normals, gradient_bound};
pub use face_average::FaceAverage;
pub use field::{BlobField, Sample};
pub use gman::{GMAN_ORDER, Gman, THESIS_A, THESIS_ALPHA};
pub use gradient::normals_from_gradients;
pub use jet::{Jet, JetKernel};
pub use kernel::VertexKernel;
pub use metrics::{ErrorStats, analytic_normals};
pub use placement::{
    BINARY_A, BINARY_ALPHA, BINARY_WIDE_A, Competitor, FOLD_ROUNDS, GRAY_ALPHA, GRAY_THIN_ALPHA,
    HeldBack, Placement, SubVoxel, field_normals,
};
pub use simd::SimdLevel;
pub use sman::Sman;
pub use sobel::{Interpolation, Sobel, sobel_weight};
pub use source::{Field, Source};
