//! The baseline: the normalised average of the face normals around each vertex (theory §1, §4).

use crate::error::NormalsError;
use crate::estimator::{Fallback, NormalEstimator, VertexNormals, check_mesh};
use crate::source::Source;
use luz_surface::QuadMesh;

/// Face-average normals: at each vertex, the normalised sum of the outward axis normals of
/// the quads around it ([`QuadMesh::face_average_normals`]). Only 26 directions occur on a
/// 6-connected surface, so the error does not shrink with resolution. Needs no fallback:
/// where the sum vanishes (a surface touching itself at a corner) the mesh method already
/// takes the first quad's normal.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FaceAverage;

impl NormalEstimator for FaceAverage {
    fn name(&self) -> String {
        "face-average".into()
    }

    fn estimate(
        &self,
        source: &Source<'_>,
        mesh: &QuadMesh,
    ) -> Result<VertexNormals, NormalsError> {
        check_mesh(mesh, source.dims())?;
        Ok(VertexNormals {
            normals: mesh.face_average_normals(),
            fallbacks: 0,
            fallback: Fallback::None,
            reasons: Vec::new(),
        })
    }
}
