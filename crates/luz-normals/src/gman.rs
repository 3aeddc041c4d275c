//! GMAN (theory §4): the normal at a vertex is `−∇v/|∇v|` of the blob expansion
//! `v(x) = Σ_j c_j b(|x − p_j|)` with one blob on every voxel centre p_j and c_j the voxel's
//! indicator (1 object, 0 background) or, with a gray-level source, its normalised gray
//! value.
//!
//! **As written** ([`Gman::expansion`] + [`crate::expansion_normals`]): build the
//! [`BlobExpansion`] and evaluate its gradient at every vertex — the path SMAN shares.
//!
//! **Fast** ([`NormalEstimator::estimate`]): every vertex sits at the same half-integer
//! offsets o = d + ½ from the voxel centres around it, so ∇v(vertex) = Σ_d c(k + d) W(d)
//! with the fixed weights `W(d) = −o · (∂b/∂r)(|o|)/|o|` (the blob gradient, tabulated
//! once; no Bessel function in the loop). The [`VertexKernel`] applies them as odd pairs:
//! a pair counts only where one voxel is object and the other background, which is the
//! thesis's "count only the inside or the outside voxels" rule without choosing.
//! The two paths agree to rounding (tests/gman.rs).
//!
//! Parameters: the thesis's blob m = 2, α = 30.2523, a = 4.9416 ([`Gman::thesis`]); any α
//! with a from the cubic relation (theory eq 3.4, [`Gman::with_alpha`]); or any blob.

use crate::error::NormalsError;
use crate::estimator::{NormalEstimator, VertexNormals, check_mesh};
use crate::gradient::normals_from_gradients;
use crate::kernel::VertexKernel;
use crate::source::Source;
use glam::{DVec3, IVec3};
use luz_blob::{Blob, BlobExpansion, Grid, Lattice, params};
use luz_surface::QuadMesh;

/// The thesis's GMAN taper α.
pub const THESIS_ALPHA: f64 = 30.2523;
/// The thesis's GMAN blob radius a (voxel units).
pub const THESIS_A: f64 = 4.9416;
/// The blob order of GMAN.
pub const GMAN_ORDER: u32 = 2;

/// GMAN normals from a blob on every voxel centre (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Gman {
    blob: Blob,
    kernel: VertexKernel,
}

impl Gman {
    /// GMAN with `blob` (radius and taper in voxel units). Fails if the blob's support
    /// needs a reach above [`crate::kernel::MAX_REACH`] voxels.
    pub fn new(blob: Blob) -> Result<Self, NormalsError> {
        if blob.a() > f64::from(crate::kernel::MAX_REACH) {
            return Err(NormalsError::BadParameter {
                name: "a",
                value: blob.a().to_string(),
                rule: "GMAN blob radius must be at most 64 voxels",
            });
        }
        // Offsets |d + ½| ≤ a on each axis: d ∈ [−R, R − 1] with R = ⌊a + ½⌋.
        let reach = ((blob.a() + 0.5).floor() as i32).clamp(1, crate::kernel::MAX_REACH);
        let kernel = VertexKernel::from_fn(reach, |d: IVec3| {
            let o = d.as_dvec3() + DVec3::splat(0.5);
            // ∇_x b(|x − p|) at x − p = −o.
            -o * blob.derivative_over_r(o.length_squared())
        })?;
        Ok(Gman { blob, kernel })
    }

    /// The thesis's parameters: m = 2, α = 30.2523, a = 4.9416.
    pub fn thesis() -> Result<Self, NormalsError> {
        Gman::new(Blob::new(GMAN_ORDER, THESIS_ALPHA, THESIS_A)?)
    }

    /// m = 2 and taper `alpha`, with the radius from the cubic relation (theory eq 3.4,
    /// Δγ = 1): `a = √(α² + x₁²) / 2π`.
    pub fn with_alpha(alpha: f64) -> Result<Self, NormalsError> {
        let a = params::a_for(Grid::Cubic, 1.0, alpha, GMAN_ORDER)?;
        Gman::new(Blob::new(GMAN_ORDER, alpha, a)?)
    }

    /// The blob.
    pub fn blob(&self) -> &Blob {
        &self.blob
    }

    /// The precomputed vertex kernel of blob-gradient weights.
    pub fn kernel(&self) -> &VertexKernel {
        &self.kernel
    }

    /// The blob expansion GMAN differentiates, as written in theory §4: one blob per voxel
    /// centre on the unit cubic lattice of voxel coordinates, coefficient = the source's
    /// normalised value (zero coefficients omitted). Memory grows with the object's voxel
    /// count: this is the reference path, not the fast one.
    pub fn expansion(&self, source: &Source<'_>) -> Result<BlobExpansion, NormalsError> {
        let [nx, ny, nz] = source.dims();
        let mut coefficients = Vec::new();
        for z in 0..nz {
            for y in 0..ny {
                for x in 0..nx {
                    let c = source.value(x as i64, y as i64, z as i64);
                    if c != 0.0 {
                        coefficients.push((IVec3::new(x as i32, y as i32, z as i32), c));
                    }
                }
            }
        }
        Ok(BlobExpansion::new(
            Lattice::cubic(1.0)?,
            self.blob,
            coefficients,
        )?)
    }
}

impl NormalEstimator for Gman {
    fn name(&self) -> String {
        format!(
            "gman(alpha={:.4}, a={:.4})",
            self.blob.alpha(),
            self.blob.a()
        )
    }

    fn estimate(
        &self,
        source: &Source<'_>,
        mesh: &QuadMesh,
    ) -> Result<VertexNormals, NormalsError> {
        check_mesh(mesh, source.dims())?;
        let g = self.kernel.gradients(source.field(), source.dims(), mesh)?;
        normals_from_gradients(mesh, &g, 1e-10 * self.kernel.total_weight())
    }
}
