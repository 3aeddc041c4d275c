//! `luz.read_volume` and `luz.phantom`: volumes as NumPy arrays `(z, y, x)` with their
//! spacing per array axis.

use crate::args::{Arg, Func};
use crate::errors::OrPy;
use luz_surface::{AnyVolume, Phantom, PhantomKind, Volume};
use numpy::{IntoPyArray, PyArray3};
use pyo3::prelude::*;

/// The spacing of `v` per array axis `(z, y, x)`.
fn spacing_zyx<T>(v: &Volume<T>) -> (f64, f64, f64) {
    let s = v.spacing();
    (s.z, s.y, s.x)
}

/// A volume as a NumPy array (no copy: the array takes over luz's buffer).
fn to_array<'py, T: numpy::Element>(py: Python<'py>, v: Volume<T>) -> Bound<'py, PyArray3<T>> {
    v.into_data().into_pyarray(py)
}

/// Reads a volume file in any format luz reads: raw with a JSON sidecar (NAME.json), NRRD
/// (.nrrd/.nhdr), MetaImage (.mha/.mhd), VTK ImageData (.vti), NIfTI-1/2 (.nii, .nii.gz),
/// DICOM (a file or a series directory).
///
/// Returns
/// -------
/// (array, spacing)
///     array: C-ordered ndarray indexed (z, y, x), x fastest as in raw files, of the file's
///     dtype (uint8, uint16, int16, float32 or float64); spacing: tuple of the voxel size per
///     array axis (z, y, x), in the file's units.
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
) -> PyResult<(Bound<'py, PyAny>, (f64, f64, f64))> {
    let path: std::path::PathBuf = Func("luz.read_volume").req("path", path)?;
    let v = py.detach(|| luz_surface::read_volume(&path)).or_py()?;
    Ok(match v {
        AnyVolume::U8(v) => (spacing_zyx(&v), to_array(py, v).into_any()),
        AnyVolume::U16(v) => (spacing_zyx(&v), to_array(py, v).into_any()),
        AnyVolume::I16(v) => (spacing_zyx(&v), to_array(py, v).into_any()),
        AnyVolume::F32(v) => (spacing_zyx(&v), to_array(py, v).into_any()),
        AnyVolume::F64(v) => (spacing_zyx(&v), to_array(py, v).into_any()),
    })
    .map(|(s, a)| (a, s))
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
/// world origin.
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
/// (array, spacing)
///     array indexed (z, y, x); spacing (1.0, 1.0, 1.0).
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
) -> PyResult<(Bound<'py, PyAny>, (f64, f64, f64))> {
    let f = Func("luz.phantom");
    let kind = f.req_str("kind", kind, "\"ball\" or \"torus\"")?;
    let size: usize = f.req("size", size)?;
    let gray: bool = f.get("gray", &gray, false)?;
    let margin: Option<usize> = f.get("margin", &margin, None)?;
    let tube: Option<f64> = f.get("tube", &tube, None)?;
    let p = make_phantom(&kind, size, margin, tube)?;
    if gray {
        let v = py.detach(|| p.gray()).or_py()?;
        Ok((to_array(py, v).into_any(), (1.0, 1.0, 1.0)))
    } else {
        let v = py.detach(|| p.binary()).or_py()?;
        Ok((to_array(py, v).into_any(), (1.0, 1.0, 1.0)))
    }
}
