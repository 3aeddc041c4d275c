//! The one interface of every normal estimator, and what it returns.

use crate::error::NormalsError;
use crate::source::Source;
use glam::DVec3;
use luz_surface::QuadMesh;

/// A method that assigns an outward unit normal to every vertex of a tracked surface
/// (theory §4): face average, Sobel, GMAN, SMAN, covariance estimators.
///
/// Implementations must return exactly one finite unit vector per mesh vertex, pointing
/// into the background, and report in [`VertexNormals::fallbacks`] how many vertices got
/// the documented fallback because the method itself had no direction there.
pub trait NormalEstimator: Sync {
    /// A short name with the parameters that matter, e.g. `gman(alpha=30.2523)`.
    fn name(&self) -> String;

    /// The normals of `mesh`'s vertices, computed from `source` (the volume `mesh` was
    /// tracked on, optionally with gray levels). Fails if the mesh does not belong to the
    /// source's grid.
    fn estimate(&self, source: &Source<'_>, mesh: &QuadMesh)
    -> Result<VertexNormals, NormalsError>;
}

impl<T: NormalEstimator + ?Sized> NormalEstimator for Box<T> {
    fn name(&self) -> String {
        (**self).name()
    }

    fn estimate(
        &self,
        source: &Source<'_>,
        mesh: &QuadMesh,
    ) -> Result<VertexNormals, NormalsError> {
        (**self).estimate(source, mesh)
    }
}

/// What an estimator does at a vertex where it has no direction of its own (a zero or
/// non-finite gradient, a degenerate covariance).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Fallback {
    /// The method never lacks a direction (the face average itself).
    None,
    /// The face-average normal of the vertex ([`QuadMesh::face_average_normals`]), which
    /// is always defined.
    FaceAverage,
    /// For a part thinner than the kernel (II, covariance blob): the direction from the
    /// kernel's object centroid to the vertex, or the face average where that direction
    /// is too short or disagrees with it; the face average for a degenerate covariance.
    CentroidOrFaceAverage,
}

/// Why an estimator's own assumptions broke at a vertex.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Reason {
    /// The field's gradient vanished or was not finite (Sobel, GMAN, SMAN).
    ZeroGradient,
    /// The covariance had no single smallest direction (II, covariance blob).
    DegenerateCovariance,
    /// The kernel ball reached the far side of a part thinner than the ball (II,
    /// covariance blob): the object is on both sides of the vertex's tangent plane.
    ThinPart,
}

impl Reason {
    /// A short name for reports and JSON: `zero_gradient`, `degenerate_covariance`,
    /// `thin_part`.
    pub fn name(self) -> &'static str {
        match self {
            Reason::ZeroGradient => "zero_gradient",
            Reason::DegenerateCovariance => "degenerate_covariance",
            Reason::ThinPart => "thin_part",
        }
    }
}

/// One outward unit normal per mesh vertex, with the count of vertices that got the
/// fallback and, by reason, the vertices where the method's assumptions broke.
#[derive(Debug, Clone, PartialEq)]
pub struct VertexNormals {
    /// `normals[i]` is the unit normal of `mesh.vertices[i]`, in world coordinates.
    pub normals: Vec<DVec3>,
    /// Number of vertices where the method had no direction, or had one it could not
    /// trust, and [`Self::fallback`] was used.
    pub fallbacks: usize,
    /// The fallback rule of the method.
    pub fallback: Fallback,
    /// Vertices where the method's assumptions broke, by reason (each vertex counted once,
    /// under its first reason); the counts add up to at least [`Self::fallbacks`].
    pub reasons: Vec<(Reason, usize)>,
}

impl VertexNormals {
    /// The count for `reason` (0 if it never occurred).
    pub fn count(&self, reason: Reason) -> usize {
        self.reasons
            .iter()
            .filter(|(r, _)| *r == reason)
            .map(|(_, n)| n)
            .sum()
    }
}

/// Fails with [`NormalsError::MeshOutsideVolume`] unless every vertex corner of `mesh` lies
/// in `0..=n` on each axis of a volume of dimensions `dims` (true for every mesh tracked on
/// that volume).
pub fn check_mesh(mesh: &QuadMesh, dims: [usize; 3]) -> Result<(), NormalsError> {
    let bad = mesh
        .corners
        .iter()
        .position(|c| (0..3).any(|a| c[a] < 0 || c[a] as i64 > dims[a] as i64));
    match bad {
        None => Ok(()),
        Some(vertex) => Err(NormalsError::MeshOutsideVolume {
            vertex,
            corner: mesh.corners[vertex],
            dims,
        }),
    }
}
