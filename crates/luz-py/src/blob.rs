//! `luz.blob`: Kaiser–Bessel blobs (docs/theory.md §2) evaluated over NumPy arrays.

use crate::args::Func;
use crate::errors::OrPy;
use luz_blob::Blob as KbBlob;
use numpy::{PyArrayDyn, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;

/// A Kaiser–Bessel blob b(r) of order m, taper α and radius a (docs/theory.md §2): value, radial
/// derivative, Fourier transform and X-ray transform, each vectorised over an array.
///
/// Parameters
/// ----------
/// m : int
///     Order, 0..=8 (the thesis uses 2).
/// alpha : float
///     Taper α > 0.
/// a : float
///     Radius a > 0, in voxels (or the unit of the radii given).
#[pyclass(module = "luz._luz", frozen, name = "Blob")]
pub struct Blob {
    blob: KbBlob,
}

/// `x` (argument `name` of `func`) as a float64 array: a Python or NumPy real number, a
/// sequence of them, or an array of any bool-free integer or float dtype (converted, no
/// other copy); complex, str, object and bool values are a `luz.ArgumentTypeError`.
fn reals<'py>(
    func: Func<'_>,
    name: &str,
    x: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    const ACCEPTS: &str = "real numbers: a float or int, a sequence of them, or an array of an \
        integer or float dtype";
    static ASARRAY: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
    let py = x.py();
    let asarray = ASARRAY.import(py, "numpy", "asarray")?;
    let refuse = || func.type_error(name, x, ACCEPTS);
    if x.is_instance_of::<pyo3::types::PyString>() || x.is_instance_of::<pyo3::types::PyBytes>() {
        return Err(refuse());
    }
    let a = asarray.call1((x,)).map_err(|_| refuse())?;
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
    Ok(a)
}

/// Applies `f` to every element of `x` (argument `name` of `func`; any shape of real
/// numbers) without the GIL.
fn map<'py>(
    func: Func<'_>,
    name: &str,
    x: &Bound<'py, PyAny>,
    f: impl Fn(f64) -> f64 + Send + Sync,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let py = x.py();
    let a = reals(func, name, x)?;
    let ro = a.readonly();
    let v = ro.as_array();
    let y = py.detach(|| v.mapv(&f));
    Ok(PyArrayDyn::from_owned_array(py, y))
}

/// A blob from the arguments `m`, `alpha`, `a` of `func`.
fn new_blob(
    func: Func<'_>,
    m: &Bound<'_, PyAny>,
    alpha: &Bound<'_, PyAny>,
    a: &Bound<'_, PyAny>,
) -> PyResult<Blob> {
    let m: u32 = func.req("m", m)?;
    let alpha: f64 = func.req("alpha", alpha)?;
    let a: f64 = func.req("a", a)?;
    Ok(Blob {
        blob: KbBlob::new(m, alpha, a).or_py()?,
    })
}

#[pymethods]
impl Blob {
    #[new]
    fn new(m: &Bound<'_, PyAny>, alpha: &Bound<'_, PyAny>, a: &Bound<'_, PyAny>) -> PyResult<Self> {
        new_blob(Func("luz.Blob"), m, alpha, a)
    }

    /// Order m.
    #[getter]
    fn m(&self) -> u32 {
        self.blob.m()
    }

    /// Taper α.
    #[getter]
    fn alpha(&self) -> f64 {
        self.blob.alpha()
    }

    /// Radius a.
    #[getter]
    fn a(&self) -> f64 {
        self.blob.a()
    }

    /// b(r) at radii `r` (array of float64; 0 for r ≥ a).
    fn value<'py>(&self, r: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        map(Func("luz.Blob.value"), "r", r, |r| self.blob.value(r))
    }

    /// ∂b/∂r at radii `r` (of |r|, as `luz blob eval` reports it).
    fn derivative<'py>(&self, r: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        map(Func("luz.Blob.derivative"), "r", r, |r| {
            self.blob.derivative(r.abs())
        })
    }

    /// The 3-D Fourier transform b̂(R) at spatial frequencies `freq` (cycles per unit).
    fn fourier<'py>(&self, freq: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        map(Func("luz.Blob.fourier"), "freq", freq, |f| {
            self.blob.fourier(f)
        })
    }

    /// The X-ray transform (line integral) at distances `s` of the line from the centre.
    fn xray<'py>(&self, s: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        map(Func("luz.Blob.xray"), "s", s, |s| self.blob.xray(s))
    }

    fn __repr__(&self) -> String {
        format!(
            "Blob(m={}, alpha={}, a={})",
            self.blob.m(),
            self.blob.alpha(),
            self.blob.a()
        )
    }
}

/// The Kaiser–Bessel blob of order `m`, taper `alpha` and radius `a` (docs/theory.md §2): a `Blob`
/// whose `value`, `derivative`, `fourier` and `xray` take arrays.
#[pyfunction]
pub fn blob(
    m: &Bound<'_, PyAny>,
    alpha: &Bound<'_, PyAny>,
    a: &Bound<'_, PyAny>,
) -> PyResult<Blob> {
    new_blob(Func("luz.blob"), m, alpha, a)
}
