//! The step every gradient method shares (theory §4): a field gradient at each vertex becomes
//! the outward unit normal `−∇v/|∇v|`, with the face average where the gradient vanishes.
//!
//! GMAN, SMAN and Sobel differ only in how they get ∇v at the vertices; they all end here.

use crate::error::NormalsError;
use crate::estimator::{Fallback, Reason, VertexNormals};
use glam::DVec3;
use luz_surface::QuadMesh;
use rayon::prelude::*;

/// Normals `−∇v/|∇v|` from gradients `gradients[i]` of a field at the mesh vertices, given
/// in **voxel** coordinates (∂v/∂i, ∂v/∂j, ∂v/∂k); they are converted to world coordinates
/// by dividing by the mesh's voxel spacing, so anisotropic volumes get correct normals.
///
/// The field is high inside the object (an indicator, a gray level, a blob expansion of
/// either), so `−∇v` points into the background. Where `|∇v| ≤ threshold` or the gradient
/// is not finite the vertex gets its face-average normal ([`Fallback::FaceAverage`]) and
/// is counted in [`VertexNormals::fallbacks`]. Pass a threshold a few orders of magnitude
/// above the rounding level of the gradient sum (e.g. 1e-10 × the kernel's total weight).
///
/// Fails with [`NormalsError::NormalCount`] unless there is one gradient per vertex.
pub fn normals_from_gradients(
    mesh: &QuadMesh,
    gradients: &[DVec3],
    threshold: f64,
) -> Result<VertexNormals, NormalsError> {
    if gradients.len() != mesh.vertices.len() {
        return Err(NormalsError::NormalCount {
            expected: mesh.vertices.len(),
            found: gradients.len(),
        });
    }
    let inv_spacing = DVec3::ONE / mesh.spacing;
    let mut normals: Vec<Option<DVec3>> = gradients
        .par_iter()
        .map(|g| {
            let w = -*g * inv_spacing;
            let len = w.length();
            (len.is_finite() && len > threshold).then(|| w / len)
        })
        .collect();
    let fallbacks = normals.iter().filter(|n| n.is_none()).count();
    let face = if fallbacks > 0 {
        mesh.face_average_normals()
    } else {
        Vec::new()
    };
    let normals = normals
        .drain(..)
        .enumerate()
        .map(|(i, n)| n.unwrap_or_else(|| face[i]))
        .collect();
    Ok(VertexNormals {
        normals,
        fallbacks,
        fallback: Fallback::FaceAverage,
        reasons: if fallbacks > 0 {
            vec![(Reason::ZeroGradient, fallbacks)]
        } else {
            Vec::new()
        },
    })
}
