//! `luz.track` and the `Surface` it returns (docs/theory.md §1): the quad mesh of every connected
//! boundary surface, in voxel coordinates, with the binary volume it was tracked on; for
//! `surface="smooth"` its vertices moved inside their cells onto the smooth surface of the
//! voxels (luz-normals' [`SubVoxel`], docs/theory.md §4.6).

use crate::args::{Arg, Func};
use crate::arrays::{VolumeArray, Voxel, check_voxels, gray_view, segment_view};
use crate::errors::{OrPy, invalid};
use crate::with_view;
use luz_normals::{HeldBack, Placement, Source};
use luz_pipeline::{PipelineError, SurfaceKind};
use luz_surface::{BinaryVolume, Connectivity, QuadMesh, threshold_for, track as track_volume};
use ndarray::ArrayView3;
use numpy::{PyArray1, PyArray2, ndarray::Array2};
use pyo3::prelude::*;
use std::sync::Arc;

/// A tracked surface: quads with shared vertices, one closed surface per component.
///
/// On the voxel surface vertices sit at voxel corners, in voxel coordinates x, y, z (voxel
/// (i, j, k) is centred at (i, j, k), so every coordinate is a half-integer); on the smooth
/// surface each vertex has moved inside its cell (at most ½ voxel per axis from its
/// corner), the quads unchanged. Quads list four vertex indices counter-clockwise seen
/// from outside.
#[pyclass(module = "luz._luz", frozen)]
pub struct Surface {
    /// The mesh, in voxel coordinates (unit spacing, origin 0).
    pub mesh: Arc<QuadMesh>,
    /// The binary volume it was tracked on (`None` for a surface stitched from chunks).
    pub binary: Option<Arc<BinaryVolume>>,
    /// The threshold of the segmentation.
    pub threshold: f64,
    /// The voxel surface, or the smooth one.
    pub kind: SurfaceKind,
    /// Seconds the placement of a smooth surface took (0 for the voxel surface).
    pub surface_seconds: f64,
    /// What the placement held back (`None` for the voxel surface, and for a smooth surface
    /// stitched from chunks, whose chunks count their halos' vertices too).
    pub held: Option<HeldBack>,
}

impl Surface {
    /// A voxel surface as tracked.
    pub fn voxel(mesh: QuadMesh, binary: Option<Arc<BinaryVolume>>, threshold: f64) -> Self {
        Surface {
            mesh: Arc::new(mesh),
            binary,
            threshold,
            kind: SurfaceKind::Voxel,
            surface_seconds: 0.0,
            held: None,
        }
    }
}

/// The surface kind named by `surface` (`"voxel"` or `"smooth"`); anything else is a
/// `luz.InvalidArgument` naming the argument and both values.
pub fn surface_kind(surface: &str) -> PyResult<SurfaceKind> {
    SurfaceKind::parse(surface, "surface").or_py()
}

pub use luz_pipeline::{normalised_level, place_on as place};

/// Places `mesh` (tracked on `binary`) on the values `v`: a bool array's indicator
/// (`own`: `v` is the array `binary` was segmented from) at level ½, or gray levels
/// normalised by their range at `threshold` (given, or luz's rule on their range).
fn place_on<T: Voxel>(
    v: ArrayView3<'_, T>,
    is_bool: bool,
    own: bool,
    binary: &BinaryVolume,
    threshold: Option<f64>,
    mesh: &mut QuadMesh,
) -> Result<(Placement, f64), PipelineError> {
    if is_bool {
        let segmented;
        let b = if own {
            binary
        } else {
            segmented = segment_view(v, None, None, true)?.0;
            &segmented
        };
        Ok(place(&Source::binary(b), mesh, 0.5)?)
    } else {
        let gray = gray_view(v)?;
        let source = Source::with_gray(binary, &gray)?;
        let range = gray.min_max();
        let t = threshold_for(range, threshold)?;
        Ok(place(&source, mesh, normalised_level(t, range))?)
    }
}

#[pymethods]
impl Surface {
    /// Vertex positions, V×3 float64, x y z voxel coordinates: the voxel corners
    /// (half-integers) on the voxel surface, the placed positions on the smooth one.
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
        let k = luz_pipeline::chunks::vertex_keys(&self.mesh, [0; 3]).or_py()?;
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

    /// `"voxel"` (vertices at voxel corners) or `"smooth"` (vertices placed on the
    /// smooth surface of the voxels).
    #[getter]
    fn kind(&self) -> &'static str {
        self.kind.name()
    }

    /// Seconds the placement of the smooth surface took (0.0 for the voxel surface; for a
    /// surface stitched from chunks, summed over the chunks).
    #[getter]
    fn surface_seconds(&self) -> f64 {
        self.surface_seconds
    }

    /// Vertices whose cell the level set of the placement's field does not meet (placed
    /// as luz-normals' `SubVoxel` places them then); None for the voxel surface and for a
    /// surface stitched from chunks.
    #[getter]
    fn held_off_level(&self) -> Option<usize> {
        self.held.map(|h| h.off_level)
    }

    /// Vertices the placement pulled back towards their corner so that no quad turns
    /// over; None for the voxel surface and for a surface stitched from chunks.
    #[getter]
    fn held_folds(&self) -> Option<usize> {
        self.held.map(|h| h.folds)
    }

    /// The largest distance of a vertex from its corner on any axis, in voxels: 0 on the
    /// voxel surface, at most 0.5 on the smooth one.
    #[getter]
    fn max_offset(&self) -> f64 {
        self.mesh.max_corner_offset()
    }

    /// Number of vertices.
    fn __len__(&self) -> usize {
        self.mesh.vertices.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Surface(vertices={}, quads={}, components={}, euler={}, kind={:?})",
            self.mesh.vertices.len(),
            self.mesh.quads.len(),
            self.mesh.components.len(),
            self.mesh.euler(),
            self.kind.name()
        )
    }
}

/// The connectivity named by `n` (6 or 18).
pub fn connectivity(n: u32) -> PyResult<Connectivity> {
    Connectivity::from_number(n).or_py()
}

/// Tracks every connected boundary surface of `volume` (Artzy–Frieder–Herman, docs/theory.md §1).
///
/// Parameters
/// ----------
/// volume : ndarray, shape (z, y, x)
///     bool (already segmented) or any integer / float dtype, C- or F-ordered; read in place.
/// threshold : float, optional
///     Object iff value >= threshold. Default: midway between the smallest and largest
///     finite value (a constant volume, or a threshold selecting nothing, is a
///     luz.NoSurface, a ValueError).
///     Ignored for bool volumes (but see `values`).
/// connectivity : {6, 18}
///     Object connectivity (the background gets 18 or 6).
/// surface : {"voxel", "smooth"}
///     "voxel": the tracked quads, vertices at voxel corners. "smooth": the same quads and
///     topology, each vertex moved inside its cell onto the level set of the voxels' blob
///     expansion, corrected for curvature (as `luz surface --surface smooth`).
/// values : ndarray, shape (z, y, x), optional
///     What the smooth surface is placed on; default `volume`. A bool array: its
///     indicator, at level ½. Any other dtype: gray levels normalised by their range
///     (every value finite), at `threshold` (default midway) — e.g. the gray levels of a
///     phantom whose binary volume is tracked (as `luz normals --phantom torus --gray
///     --surface smooth` places them). Only for surface="smooth".
///
/// Returns
/// -------
/// Surface
#[pyfunction]
#[pyo3(signature = (volume, threshold=Arg::absent(), connectivity=Arg::absent(),
    surface=Arg::absent(), *, values=Arg::absent()),
    text_signature = "(volume, threshold=None, connectivity=6, surface='voxel', *, values=None)")]
pub fn track<'py>(
    py: Python<'py>,
    volume: &Bound<'py, PyAny>,
    threshold: Arg<'py>,
    connectivity: Arg<'py>,
    surface: Arg<'py>,
    values: Arg<'py>,
) -> PyResult<Surface> {
    let f = Func("luz.track");
    let threshold: Option<f64> = f.get("threshold", &threshold, None)?;
    let connectivity: u32 = f.get("connectivity", &connectivity, 6)?;
    let surface = f.get_str("surface", &surface, "voxel", SURFACE_KINDS)?;
    let values = values.given().filter(|v| !v.is_none());
    track_with(f, py, volume, threshold, connectivity, &surface, values)
}

/// What `surface` accepts, for messages.
pub const SURFACE_KINDS: &str = "\"voxel\" or \"smooth\"";

/// `luz.track` on converted arguments (`func` names the caller in messages).
pub fn track_with(
    func: Func<'_>,
    py: Python<'_>,
    volume: &Bound<'_, PyAny>,
    threshold: Option<f64>,
    connectivity: u32,
    surface: &str,
    values: Option<&Bound<'_, PyAny>>,
) -> PyResult<Surface> {
    let kind = surface_kind(surface)?;
    let conn = self::connectivity(connectivity)?;
    let array = VolumeArray::extract(func, "volume", volume)?;
    check_voxels("the binary volume", array.dims(), 1)?;
    let values = values
        .map(|v| VolumeArray::extract(func, "values", v))
        .transpose()?;
    if let Some(v) = &values {
        if kind != SurfaceKind::Smooth {
            return Err(invalid(format!(
                "{}: values: only the smooth surface is placed on values (surface=\"smooth\")",
                func.0
            )));
        }
        if v.dims() != array.dims() {
            return Err(invalid(format!(
                "{}: values has dimensions {:?} (x, y, z) but the volume {:?}",
                func.0,
                v.dims(),
                array.dims()
            )));
        }
    }
    let given = if array.is_bool() { None } else { threshold };
    let (binary, t, mut mesh) = with_view!(&array, v => py.detach(|| {
        let (binary, t) = segment_view(v, given, None, false)?;
        let mesh = track_volume(&binary, conn)?;
        Ok::<_, luz_surface::SurfaceError>((binary, t, mesh))
    }))
    .or_py()?;
    let placed = match (kind, &values) {
        (SurfaceKind::Voxel, _) => None,
        (SurfaceKind::Smooth, None) => {
            let is_bool = array.is_bool();
            if !is_bool {
                check_voxels("the gray levels", array.dims(), 4)?;
            }
            let r = with_view!(&array, v => py.detach(|| {
                place_on(v, is_bool, true, &binary, Some(t), &mut mesh)
            }));
            Some(r.or_py()?)
        }
        (SurfaceKind::Smooth, Some(values)) => {
            let is_bool = values.is_bool();
            check_voxels(
                "the placement's values",
                values.dims(),
                if is_bool { 1 } else { 4 },
            )?;
            let given = if is_bool { None } else { threshold };
            let r = with_view!(values, v => py.detach(|| {
                place_on(v, is_bool, false, &binary, given, &mut mesh)
            }));
            Some(r.or_py()?)
        }
    };
    let mut s = Surface::voxel(mesh, Some(Arc::new(binary)), t);
    if let Some((placement, seconds)) = placed {
        s.kind = SurfaceKind::Smooth;
        s.surface_seconds = seconds;
        s.held = Some(placement.held);
    }
    Ok(s)
}
