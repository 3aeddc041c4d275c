//! SMAN (theory §4): the normal at a vertex is `−∇v/|∇v|` of a blob expansion
//! `v(x) = Σ_j c_j b(|x − p_j|)` whose coefficients come from a series-expansion
//! reconstruction — ART on a bcc lattice from projections, from gray-level voxels or from
//! binary voxels (theory §5) — rather than from the voxels directly as in GMAN.
//!
//! GMAN and SMAN are the same operation: [`Sman::estimate`] is [`crate::expansion_normals`]
//! of the given [`BlobExpansion`], the step [`crate::Gman::expansion`] also ends in. This
//! crate does not reconstruct coefficients; whoever does (the ART crate, a file) hands the
//! expansion over, in the voxel coordinates of the mesh's volume (voxel (i, j, k) centred at
//! (i, j, k)). Only blobs within a of a vertex contribute, so an expansion restricted to
//! the blobs near the surface gives the same normals.
//!
//! **Support.** Coefficients are only meaningful on the lattice they were fitted on. An
//! [`Sman`] given that lattice's box ([`Sman::with_support`], e.g. luz-art's
//! `Coefficients::extent`) refuses vertices outside it with an error instead of returning
//! normals of a zero or truncated expansion; given the voxel dimensions the coefficients
//! were fitted to ([`Sman::with_fitted_dims`]), [`Sman::grid_mismatch`] reports a surface
//! from a volume of other dimensions, which the caller shows as a warning.
//!
//! Default parameters (the thesis's): m = 2, a = 2.40, α = 13.3633 on the bcc lattice of
//! spacing Δβ = 1/√2 (they satisfy theory eq 3.7).

use crate::error::NormalsError;
use crate::estimator::{NormalEstimator, VertexNormals, check_mesh};
use crate::expansion::expansion_normals;
use crate::source::Source;
use glam::DVec3;
use luz_blob::{Blob, BlobExpansion, Lattice};
use luz_surface::QuadMesh;

/// The thesis's SMAN blob radius a (voxel units).
pub const SMAN_A: f64 = 2.40;
/// The thesis's SMAN taper α.
pub const SMAN_ALPHA: f64 = 13.3633;
/// The thesis's bcc spacing Δβ = 1/√2 (voxel units).
pub const SMAN_SPACING: f64 = std::f64::consts::FRAC_1_SQRT_2;
/// The blob order of SMAN.
pub const SMAN_ORDER: u32 = 2;

/// SMAN normals from a reconstructed blob expansion (module docs).
///
/// ```
/// use luz_normals::Sman;
/// use luz_blob::BlobExpansion;
/// use glam::IVec3;
/// let expansion = BlobExpansion::new(Sman::thesis_lattice(), Sman::thesis_blob(), [(IVec3::ZERO, 1.0)])?;
/// let sman = Sman::new(expansion)?;
/// assert!(sman.name().starts_with("sman"));
/// # use luz_normals::NormalEstimator;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct Sman {
    expansion: BlobExpansion,
    support: Option<(DVec3, DVec3)>,
    fitted_dims: Option<[usize; 3]>,
}

impl Sman {
    /// SMAN over `expansion` (voxel coordinates of the mesh's volume). Fails if every
    /// coefficient is zero: such an expansion has no gradient anywhere.
    pub fn new(expansion: BlobExpansion) -> Result<Self, NormalsError> {
        if expansion.is_empty() {
            return Err(NormalsError::BadParameter {
                name: "coefficients",
                value: "0 non-zero".into(),
                rule: "SMAN needs an expansion with at least one non-zero coefficient",
            });
        }
        Ok(Sman {
            expansion,
            support: None,
            fitted_dims: None,
        })
    }

    /// Restricts SMAN to the box `lo ..= hi` (voxel coordinates of the mesh's volume) of
    /// the lattice the coefficients live on: [`NormalEstimator::estimate`] then fails,
    /// naming the first vertex outside it. Fails if a corner is not finite or `lo > hi`.
    pub fn with_support(mut self, lo: DVec3, hi: DVec3) -> Result<Self, NormalsError> {
        if !(lo.is_finite() && hi.is_finite() && lo.cmple(hi).all()) {
            return Err(NormalsError::BadParameter {
                name: "SMAN support",
                value: format!("{lo} … {hi}"),
                rule: "the lattice box needs finite corners with min <= max on every axis",
            });
        }
        self.support = Some((lo, hi));
        Ok(self)
    }

    /// Records the voxel dimensions of the volume the coefficients were fitted to, for
    /// [`Sman::grid_mismatch`].
    pub fn with_fitted_dims(mut self, dims: [usize; 3]) -> Self {
        self.fitted_dims = Some(dims);
        self
    }

    /// The lattice box SMAN is restricted to, if any.
    pub fn support(&self) -> Option<(DVec3, DVec3)> {
        self.support
    }

    /// A warning when the coefficients were fitted to a volume whose dimensions differ
    /// from `volume_dims` (the surface's volume); `None` when they agree or nothing is
    /// recorded.
    pub fn grid_mismatch(&self, volume_dims: [usize; 3]) -> Option<String> {
        let f = self.fitted_dims?;
        (f != volume_dims).then(|| {
            format!(
                "the SMAN coefficients were fitted to a {}×{}×{} volume but the surface comes from a {}×{}×{} volume: its normals will be wrong",
                f[0], f[1], f[2], volume_dims[0], volume_dims[1], volume_dims[2]
            )
        })
    }

    /// Fails, naming the first vertex, when a vertex lies outside the support.
    fn check_support(&self, mesh: &QuadMesh) -> Result<(), NormalsError> {
        let Some((lo, hi)) = self.support else {
            return Ok(());
        };
        let tol = 1e-9 * (1.0 + lo.abs().max(hi.abs()).max_element());
        let outside = (0..mesh.vertices.len()).find(|&i| {
            let p = mesh.vertex_voxel(i);
            !(p.cmpge(lo - tol).all() && p.cmple(hi + tol).all())
        });
        match outside {
            None => Ok(()),
            Some(i) => Err(NormalsError::BadParameter {
                name: "vertex",
                value: format!(
                    "{i} at voxel {}, outside the coefficient lattice {} … {}",
                    mesh.vertex_voxel(i),
                    lo,
                    hi
                ),
                rule: "SMAN evaluates coefficients only inside the lattice they were fitted on: fit coefficients to this surface's volume",
            }),
        }
    }

    /// The thesis's blob: m = 2, α = 13.3633, a = 2.40.
    pub fn thesis_blob() -> Blob {
        Blob::new(SMAN_ORDER, SMAN_ALPHA, SMAN_A).expect("the thesis's SMAN blob is valid")
    }

    /// The thesis's lattice: bcc of spacing 1/√2.
    pub fn thesis_lattice() -> Lattice {
        Lattice::bcc(SMAN_SPACING).expect("the thesis's bcc spacing is valid")
    }

    /// The expansion.
    pub fn expansion(&self) -> &BlobExpansion {
        &self.expansion
    }
}

impl NormalEstimator for Sman {
    fn name(&self) -> String {
        let b = self.expansion.blob();
        let l = self.expansion.lattice();
        format!(
            "sman({}={:.4}, a={}, alpha={})",
            l.grid(),
            l.spacing(),
            b.a(),
            b.alpha()
        )
    }

    /// The normals of the expansion's gradient at the vertices. `source` is only checked
    /// for the mesh's extent: the coefficients already carry what SMAN reads of the data.
    fn estimate(
        &self,
        source: &Source<'_>,
        mesh: &QuadMesh,
    ) -> Result<VertexNormals, NormalsError> {
        check_mesh(mesh, source.dims())?;
        self.check_support(mesh)?;
        expansion_normals(&self.expansion, mesh)
    }
}
