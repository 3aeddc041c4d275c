//! `luz.track` and the `Surface` it returns (SPEC §1): the quad mesh of every connected
//! boundary surface, in voxel coordinates, with the binary volume it was tracked on.

use crate::arrays::{VolumeArray, check_voxels, segment_view};
use crate::errors::{OrPy, value_error};
use crate::with_view;
use luz_surface::{BinaryVolume, Connectivity, QuadMesh, track as track_volume};
use numpy::{PyArray1, PyArray2, ndarray::Array2};
use pyo3::prelude::*;
use std::sync::Arc;

/// Bits per axis of a packed corner in a vertex key (corners 0 ..= 2¹⁹ − 1).
pub const KEY_AXIS_BITS: u32 = 19;

/// A tracked voxel surface: quads with shared vertices, one closed surface per component.
///
/// Vertices sit at voxel corners, in voxel coordinates x, y, z (voxel (i, j, k) is centred
/// at (i, j, k), so every coordinate is a half-integer). Quads list four vertex indices
/// counter-clockwise seen from outside.
#[pyclass(module = "luz._luz", frozen)]
pub struct Surface {
    /// The mesh, in voxel coordinates (unit spacing, origin 0).
    pub mesh: Arc<QuadMesh>,
    /// The binary volume it was tracked on (`None` for a surface stitched from chunks).
    pub binary: Option<Arc<BinaryVolume>>,
    /// The threshold of the segmentation.
    pub threshold: f64,
}

/// Voxel-coordinate corner keys: `((z·2¹⁹ + y)·2¹⁹ + x)·64 + u`, where `u` = the smallest
/// `6·(bx + 2by + 4bz) + direction` over the quads at the vertex (`b` = the inside voxel's
/// place in the 2×2×2 block around the corner). `u` tells apart the vertices a surface has at
/// one corner (one per umbrella of quads), so a key names one vertex of the whole volume
/// whichever block it was tracked in. `offset` (x, y, z) moves block corners to volume ones.
pub fn vertex_keys(mesh: &QuadMesh, offset: [i64; 3]) -> Result<Vec<i64>, String> {
    let mut code = vec![u8::MAX; mesh.vertices.len()];
    for (quad, surfel) in mesh.quads.iter().zip(&mesh.surfels) {
        for &v in quad {
            let c = mesh.corners[v as usize];
            let b = |a: usize| (surfel.inside[a] - c[a] + 1) as u8;
            let u = 6 * (b(0) + 2 * b(1) + 4 * b(2)) + surfel.direction as u8;
            let slot = &mut code[v as usize];
            *slot = (*slot).min(u);
        }
    }
    let limit = 1i64 << KEY_AXIS_BITS;
    mesh.corners
        .iter()
        .zip(code)
        .map(|(c, u)| {
            let g = [0, 1, 2].map(|a| i64::from(c[a]) + offset[a]);
            if g.iter().any(|&x| !(0..limit).contains(&x)) {
                return Err(format!(
                    "vertex corner {g:?} is outside the key range 0..{limit} per axis"
                ));
            }
            Ok((((g[2] << KEY_AXIS_BITS | g[1]) << KEY_AXIS_BITS | g[0]) << 6) | i64::from(u))
        })
        .collect()
}

#[pymethods]
impl Surface {
    /// Vertex positions, V×3 float64, x y z voxel coordinates (half-integers).
    #[getter]
    fn vertices<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let m = &self.mesh;
        let a = Array2::from_shape_fn((m.vertices.len(), 3), |(i, k)| m.vertex_voxel(i)[k]);
        PyArray2::from_owned_array(py, a)
    }

    /// Quads, F×4 uint32 vertex indices, counter-clockwise seen from outside.
    #[getter]
    fn quads<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<u32>> {
        let q = &self.mesh.quads;
        PyArray2::from_owned_array(py, Array2::from_shape_fn((q.len(), 4), |(i, k)| q[i][k]))
    }

    /// Surfels, F×4 int32: the inside voxel x, y, z of each quad and its outward direction
    /// (0..6 = +x, −x, +y, −y, +z, −z).
    #[getter]
    fn surfels<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<i32>> {
        let s = &self.mesh.surfels;
        let a = Array2::from_shape_fn((s.len(), 4), |(i, k)| match k {
            3 => s[i].direction as i32,
            _ => s[i].inside[k],
        });
        PyArray2::from_owned_array(py, a)
    }

    /// Face normals, F×3 float64 (the outward axis direction of each quad).
    #[getter]
    fn face_normals<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let m = &self.mesh;
        let a = Array2::from_shape_fn((m.quads.len(), 3), |(i, k)| m.face_normal(i)[k]);
        PyArray2::from_owned_array(py, a)
    }

    /// One int64 key per vertex naming it in the whole volume (corner and umbrella), the
    /// keys by which `luz.dask` stitches chunks; sorting by key orders vertices by z, y, x.
    #[getter]
    fn vertex_keys<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<i64>>> {
        let k = vertex_keys(&self.mesh, [0; 3]).map_err(value_error)?;
        Ok(PyArray1::from_vec(py, k))
    }

    /// Euler characteristic V − E + F, summed over components (0 for a torus, 2 for a ball).
    #[getter]
    fn euler(&self) -> i64 {
        self.mesh.euler()
    }

    /// Number of connected surfaces.
    #[getter]
    fn components(&self) -> usize {
        self.mesh.components.len()
    }

    /// Euler characteristic of each component.
    #[getter]
    fn component_euler(&self) -> Vec<i64> {
        (0..self.mesh.components.len())
            .map(|c| self.mesh.component_euler(c))
            .collect()
    }

    /// Number of edges E.
    #[getter]
    fn edges(&self) -> usize {
        self.mesh.edge_count()
    }

    /// Object connectivity of the tracker: 6 or 18.
    #[getter]
    fn connectivity(&self) -> u32 {
        self.mesh.connectivity.number()
    }

    /// The threshold the volume was segmented with (object iff value ≥ threshold).
    #[getter]
    fn threshold(&self) -> f64 {
        self.threshold
    }

    /// Number of vertices.
    fn __len__(&self) -> usize {
        self.mesh.vertices.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Surface(vertices={}, quads={}, components={}, euler={})",
            self.mesh.vertices.len(),
            self.mesh.quads.len(),
            self.mesh.components.len(),
            self.mesh.euler()
        )
    }
}

/// The connectivity named by `n` (6 or 18).
pub fn connectivity(n: u32) -> PyResult<Connectivity> {
    Connectivity::from_number(n).or_py()
}

/// Tracks every connected boundary surface of `volume` (Artzy–Frieder–Herman, SPEC §1).
///
/// Parameters
/// ----------
/// volume : ndarray, shape (z, y, x)
///     bool (already segmented) or any integer / float dtype, C- or F-ordered; read in place.
/// threshold : float, optional
///     Object iff value >= threshold. Default: midway between the smallest and largest
///     finite value (a constant volume, or a threshold selecting nothing, is a ValueError).
///     Ignored for bool volumes.
/// connectivity : {6, 18}
///     Object connectivity (the background gets 18 or 6).
///
/// Returns
/// -------
/// Surface
#[pyfunction]
#[pyo3(signature = (volume, threshold=None, connectivity=6))]
pub fn track(
    py: Python<'_>,
    volume: &Bound<'_, PyAny>,
    threshold: Option<f64>,
    connectivity: u32,
) -> PyResult<Surface> {
    let conn = self::connectivity(connectivity)?;
    let array = VolumeArray::extract(volume, "volume")?;
    check_voxels("the binary volume", array.dims(), 1)?;
    let given = if array.is_bool() { None } else { threshold };
    let (binary, t, mesh) = with_view!(&array, v => py.detach(|| {
        let (binary, t) = segment_view(v, given, None, false)?;
        let mesh = track_volume(&binary, conn)?;
        Ok::<_, luz_surface::SurfaceError>((binary, t, mesh))
    }))
    .or_py()?;
    Ok(Surface {
        mesh: Arc::new(mesh),
        binary: Some(Arc::new(binary)),
        threshold: t,
    })
}
