//! The step GMAN and SMAN share (theory §4, DESIGN "the two data flows"): the gradient of a
//! [`BlobExpansion`] at the mesh vertices, turned into normals `−∇v/|∇v|`.
//!
//! GMAN builds its expansion from the voxels (c_j = the voxel's indicator or normalised
//! gray value on the cubic lattice of voxel centres); SMAN takes coefficients on a bcc
//! lattice from ART. Both end in [`expansion_normals`].

use crate::error::NormalsError;
use crate::estimator::VertexNormals;
use crate::gradient::normals_from_gradients;
use glam::DVec3;
use luz_blob::BlobExpansion;
use luz_surface::QuadMesh;
use rayon::prelude::*;

/// Normals `−∇v/|∇v|` of the blob expansion `v` at every vertex of `mesh` (theory §4), in
/// parallel.
///
/// **Coordinates.** The expansion lives in the *voxel* coordinates of the mesh's volume:
/// voxel (i, j, k) has its centre at (i, j, k), so a cubic lattice of spacing 1 puts one
/// blob on every voxel centre, and a bcc lattice of spacing 1/√2 is the thesis's SMAN grid
/// in voxel units. Vertex `i` is evaluated at [`QuadMesh::vertex_voxel`]`(i)`; the voxel
/// gradient is converted to world coordinates with the mesh's spacing.
///
/// Vertices where the gradient vanishes (below 10⁻¹² of the largest gradient the
/// coefficients could produce) or is not finite get the face-average normal and are
/// counted as fallbacks.
pub fn expansion_normals(
    expansion: &BlobExpansion,
    mesh: &QuadMesh,
) -> Result<VertexNormals, NormalsError> {
    let gradients: Vec<DVec3> = (0..mesh.vertices.len())
        .into_par_iter()
        .with_min_len(64)
        .map(|i| expansion.gradient(mesh.vertex_voxel(i)))
        .collect();
    normals_from_gradients(mesh, &gradients, 1e-12 * gradient_bound(expansion))
}

/// An upper bound on |∇v| for the expansion's largest coefficient magnitude: max|c| ·
/// max_r |b′(r)| · (number of lattice points within a of a point, bounded by the lattice
/// density times the volume of a ball of radius a + one nearest-neighbour distance).
pub fn gradient_bound(expansion: &BlobExpansion) -> f64 {
    let c_max = expansion
        .coefficients()
        .map(|(_, c)| c.abs())
        .fold(0.0, f64::max);
    let blob = expansion.blob();
    let a = blob.a();
    let d_max = (0..=256)
        .map(|i| blob.derivative(a * f64::from(i) / 256.0).abs())
        .fold(0.0, f64::max);
    let lattice = expansion.lattice();
    let reach = a + lattice.nearest_neighbour_distance();
    let points = lattice.density() * 4.0 / 3.0 * std::f64::consts::PI * reach.powi(3);
    c_max * d_max * points
}
