//! `luz.read_volume` and `luz.phantom`: volumes as NumPy arrays `(z, y, x)` with their
//! [`Geometry`] (origin and spacing), which places their voxel coordinates in the world
//! as the tool's `.glb`, `.obj` and `.ply` files place them.

use crate::args::{Arg, Func};
use crate::errors::{OrPy, invalid};
use crate::surface::Surface;
use glam::DVec3;
use luz_surface::{AnyVolume, Phantom, PhantomKind, Volume};
use numpy::ndarray::{Array2, ArrayD, Axis};
use numpy::{IntoPyArray, PyArray2, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBytes, PyString};

/// Where a volume's voxels are in the world: luz's geometry of a volume, the origin (the
/// world position of the centre of voxel (0, 0, 0)) and the spacing, the grid's axes along
/// the world's. A point at voxel coordinates `v` (x, y, z) is at `origin + spacing · v`,
/// which is where the tool writes the vertices of `.glb`, `.obj` and `.ply` files.
///
/// Parameters
/// ----------
/// spacing : sequence of 3 floats
///     Voxel size per array axis (z, y, x), as `read_volume` returns it; each > 0.
/// origin : sequence of 3 floats
///     World position (x, y, z) of the centre of voxel (0, 0, 0).
#[pyclass(module = "luz._luz", frozen, eq, name = "Geometry")]
#[derive(Debug, Clone, PartialEq)]
pub struct Geometry {
    /// World position of the centre of voxel (0, 0, 0), (x, y, z).
    pub origin: DVec3,
    /// Voxel size (x, y, z).
    pub spacing: DVec3,
}

impl Geometry {
    /// The geometry of `v`.
    pub fn of<T>(v: &Volume<T>) -> Self {
        Geometry {
            origin: v.origin(),
            spacing: v.spacing(),
        }
    }

    /// World coordinates of the voxel coordinates `p` (x, y, z): the arithmetic of
    /// luz-surface's `Volume::voxel_to_world` and of the tracker's vertices.
    pub fn world(&self, p: DVec3) -> DVec3 {
        self.origin + self.spacing * p
    }

    /// Voxel coordinates of the world point `w` (`Volume::world_to_voxel`).
    pub fn voxel(&self, w: DVec3) -> DVec3 {
        (w - self.origin) / self.spacing
    }
}

/// `points` (argument `name` of `func`) as a float64 array of shape (..., 3): a `Surface`
/// (its vertices), a sequence of 3 numbers, a sequence of them or an array of an integer
/// or float dtype whose last axis has length 3.
fn points<'py>(
    func: Func<'_>,
    name: &str,
    points: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    const ACCEPTS: &str = "a Surface, or points (x, y, z): a sequence of 3 real numbers, a \
        sequence of them, or an array of an integer or float dtype of shape (..., 3)";
    static ASARRAY: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
    let py = points.py();
    if let Ok(s) = points.cast::<Surface>() {
        let m = &s.get().mesh;
        let a = Array2::from_shape_fn((m.vertices.len(), 3), |(i, k)| m.vertex_voxel(i)[k]);
        return Ok(PyArrayDyn::from_owned_array(py, a.into_dyn()));
    }
    let refuse = || func.type_error(name, points, ACCEPTS);
    if points.is_instance_of::<PyString>() || points.is_instance_of::<PyBytes>() {
        return Err(refuse());
    }
    let a = ASARRAY
        .import(py, "numpy", "asarray")?
        .call1((points,))
        .map_err(|_| refuse())?;
    let kind: String = a
        .getattr("dtype")
        .and_then(|d| d.getattr("kind"))
        .and_then(|k| k.extract())
        .map_err(|_| refuse())?;
    if !matches!(kind.as_str(), "i" | "u" | "f") {
        return Err(refuse());
    }
    let a = a
        .call_method1("astype", ("float64",))
        .and_then(|a| Ok(a.cast_into::<PyArrayDyn<f64>>()?))
        .map_err(|_| refuse())?;
    if a.shape().last() != Some(&3) {
        return Err(func.range_error(
            name,
            points,
            "points must have a last axis of length 3 (x, y, z)",
        ));
    }
    Ok(a)
}

/// Applies `f` to every point (x, y, z) along the last axis of `p`.
fn map_points(p: &Bound<'_, PyArrayDyn<f64>>, f: impl Fn(DVec3) -> DVec3) -> ArrayD<f64> {
    let mut out = p.readonly().as_array().to_owned();
    let last = Axis(out.ndim() - 1);
    for mut lane in out.lanes_mut(last) {
        let q = f(DVec3::new(lane[0], lane[1], lane[2]));
        lane[0] = q.x;
        lane[1] = q.y;
        lane[2] = q.z;
    }
    out
}

/// `v` (argument `name` of `func`) as a vector (x, y, z) whose every component is finite
/// and, with `positive`, greater than zero.
fn vector(
    func: Func<'_>,
    name: &str,
    v: &Arg<'_>,
    default: [f64; 3],
    positive: bool,
) -> PyResult<[f64; 3]> {
    let v: [f64; 3] = func.get(name, v, default)?;
    if v.iter().all(|x| x.is_finite() && (!positive || *x > 0.0)) {
        Ok(v)
    } else {
        let rule = if positive { "finite and > 0" } else { "finite" };
        Err(invalid(format!(
            "{}: {name} = {v:?}: every component must be {rule}",
            func.0
        )))
    }
}

#[pymethods]
impl Geometry {
    #[new]
    #[pyo3(signature = (spacing=Arg::absent(), origin=Arg::absent()),
        text_signature = "(spacing=(1.0, 1.0, 1.0), origin=(0.0, 0.0, 0.0))")]
    fn new(spacing: Arg<'_>, origin: Arg<'_>) -> PyResult<Self> {
        let f = Func("luz.Geometry");
        let [sz, sy, sx] = vector(f, "spacing", &spacing, [1.0; 3], true)?;
        let origin = vector(f, "origin", &origin, [0.0; 3], false)?;
        Ok(Geometry {
            origin: DVec3::from_array(origin),
            spacing: DVec3::new(sx, sy, sz),
        })
    }

    /// World position (x, y, z) of the centre of voxel (0, 0, 0) (array index [0, 0, 0]).
    #[getter]
    fn origin(&self) -> (f64, f64, f64) {
        self.origin.into()
    }

    /// Voxel size per array axis (z, y, x), as `read_volume` returns it.
    #[getter]
    fn spacing(&self) -> (f64, f64, f64) {
        (self.spacing.z, self.spacing.y, self.spacing.x)
    }

    /// The 4×4 float64 affine from voxel coordinates (x, y, z, 1) to world (x, y, z, 1):
    /// the spacing (x, y, z) on the diagonal, the origin in the last column.
    #[getter]
    fn affine<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let (s, o) = (self.spacing, self.origin);
        let a = Array2::from_shape_fn((4, 4), |(i, j)| match (i, j) {
            (3, 3) => 1.0,
            (3, _) => 0.0,
            (i, 3) => o[i],
            (i, j) if i == j => s[i],
            _ => 0.0,
        });
        PyArray2::from_owned_array(py, a)
    }

    /// World coordinates of `points` in voxel coordinates (x, y, z): a `Surface` (its
    /// `vertices`: the tool's vertices of the same volume file, in the same order), or an
    /// array of shape (..., 3); a float64 array of the same shape.
    fn to_world<'py>(&self, points: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let p = self::points(Func("luz.Geometry.to_world"), "points", points)?;
        Ok(PyArrayDyn::from_owned_array(
            points.py(),
            map_points(&p, |v| self.world(v)),
        ))
    }

    /// Voxel coordinates (x, y, z) of world `points` (shape (..., 3)): the inverse of
    /// `to_world`.
    fn to_voxel<'py>(&self, points: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let p = self::points(Func("luz.Geometry.to_voxel"), "points", points)?;
        Ok(PyArrayDyn::from_owned_array(
            points.py(),
            map_points(&p, |w| self.voxel(w)),
        ))
    }

    fn __getnewargs__(&self) -> ((f64, f64, f64), (f64, f64, f64)) {
        (self.spacing(), self.origin())
    }

    fn __repr__(&self) -> String {
        let (s, o) = (self.spacing(), self.origin);
        format!(
            "Geometry(spacing=({}, {}, {}), origin=({}, {}, {}))",
            s.0, s.1, s.2, o.x, o.y, o.z
        )
    }
}

/// A volume as a NumPy array (no copy: the array takes over luz's buffer) and its geometry.
fn to_array<'py, T: numpy::Element>(
    py: Python<'py>,
    v: Volume<T>,
) -> (Bound<'py, PyAny>, Geometry) {
    let g = Geometry::of(&v);
    (v.into_data().into_pyarray(py).into_any(), g)
}

/// Reads a volume file in any format luz reads: raw with a JSON sidecar (NAME.json), NRRD
/// (.nrrd/.nhdr), MetaImage (.mha/.mhd), VTK ImageData (.vti), NIfTI-1/2 (.nii, .nii.gz),
/// DICOM (a file or a series directory). `luz.read_volume` makes a `luz.Volume` of it.
///
/// Returns
/// -------
/// (array, geometry)
///     array: C-ordered ndarray indexed (z, y, x), x fastest as in raw files, of the file's
///     dtype (uint8, uint16, int16, float32 or float64); geometry: its `Geometry`, the
///     file's spacing and origin in the file's units.
///
/// Raises
/// ------
/// luz.FileError (OSError)
///     The file cannot be read, or is not a regular file (a FIFO, a device).
/// luz.FormatError (ValueError)
///     The file is malformed.
/// luz.LimitExceeded, luz.MemoryLimit (ValueError)
///     Its sizes exceed luz's limits or the available memory.
/// luz.ArgumentTypeError (TypeError)
///     `path` is not a str or os.PathLike.
#[pyfunction]
pub fn read_volume<'py>(
    py: Python<'py>,
    path: &Bound<'py, PyAny>,
) -> PyResult<(Bound<'py, PyAny>, Geometry)> {
    let path: std::path::PathBuf = Func("luz.read_volume").req("path", path)?;
    let v = py.detach(|| luz_surface::read_volume(&path)).or_py()?;
    Ok(match v {
        AnyVolume::U8(v) => to_array(py, v),
        AnyVolume::U16(v) => to_array(py, v),
        AnyVolume::I16(v) => to_array(py, v),
        AnyVolume::F32(v) => to_array(py, v),
        AnyVolume::F64(v) => to_array(py, v),
    })
}

/// The phantom `kind` of size `size` with `margin` and `tube` (None: luz's defaults).
pub fn make_phantom(
    kind: &str,
    size: usize,
    margin: Option<usize>,
    tube: Option<f64>,
) -> PyResult<Phantom> {
    let kind: PhantomKind = kind.parse().or_py()?;
    let mut p = Phantom::new(kind, size).or_py()?;
    if let Some(m) = margin {
        p = p.with_margin(m).or_py()?;
    }
    if let Some(t) = tube {
        p = p.with_tube(t).or_py()?;
    }
    Ok(p)
}

/// luz's analytic phantoms (docs/theory.md §1): a ball of diameter D, or a torus (axis z, R = D/3,
/// r = D/6 unless `tube` gives r) in a grid of D + 2·margin unit voxels centred on the
/// world origin. `luz.phantom` makes a `luz.Volume` of it.
///
/// Parameters
/// ----------
/// kind : {"ball", "torus"}
/// size : int
///     D, lattice points along the outer diameter.
/// gray : bool
///     False: the binary phantom (a voxel is object iff its centre is in the solid) as a
///     bool array. True: the partial-volume fraction of each voxel (8³ samples) as float32.
/// margin : int
///     Background voxels on each side.
/// tube : float, optional
///     Torus tube radius r in voxels (then R = D/2 − r).
///
/// Returns
/// -------
/// (array, geometry)
///     array indexed (z, y, x); geometry: spacing (1.0, 1.0, 1.0), the origin where the
///     tool puts the phantom (the solid's centre at the world origin).
///
/// Notes
/// -----
/// `luz normals --phantom torus --size D --gray` tracks the binary phantom and reads the
/// gray one: ``s = luz.track(phantom(k, D)[0]); luz.normals(phantom(k, D, gray=True)[0], s)``.
#[pyfunction]
#[pyo3(signature = (kind, size, gray=Arg::absent(), margin=Arg::absent(), tube=Arg::absent()),
    text_signature = "(kind, size, gray=False, margin=None, tube=None)")]
pub fn phantom<'py>(
    py: Python<'py>,
    kind: &Bound<'py, PyAny>,
    size: &Bound<'py, PyAny>,
    gray: Arg<'py>,
    margin: Arg<'py>,
    tube: Arg<'py>,
) -> PyResult<(Bound<'py, PyAny>, Geometry)> {
    let f = Func("luz.phantom");
    let kind = f.req_str("kind", kind, "\"ball\" or \"torus\"")?;
    let size: usize = f.req("size", size)?;
    let gray: bool = f.get("gray", &gray, false)?;
    let margin: Option<usize> = f.get("margin", &margin, None)?;
    let tube: Option<f64> = f.get("tube", &tube, None)?;
    let p = make_phantom(&kind, size, margin, tube)?;
    if gray {
        let v = py.detach(|| p.gray()).or_py()?;
        Ok(to_array(py, v))
    } else {
        let v = py.detach(|| p.binary()).or_py()?;
        Ok(to_array(py, v))
    }
}
