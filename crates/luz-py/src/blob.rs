//! `luz.blob`: Kaiser–Bessel blobs (docs/theory.md §2) evaluated over NumPy arrays.

use crate::errors::OrPy;
use luz_blob::Blob as KbBlob;
use numpy::{PyArrayDyn, PyReadonlyArrayDyn};
use pyo3::prelude::*;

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

/// Applies `f` to every element of `x` (any shape, float64) without the GIL.
fn map<'py>(
    py: Python<'py>,
    x: PyReadonlyArrayDyn<'py, f64>,
    f: impl Fn(f64) -> f64 + Send + Sync,
) -> Bound<'py, PyArrayDyn<f64>> {
    let x = x.as_array();
    let y = py.detach(|| x.mapv(&f));
    PyArrayDyn::from_owned_array(py, y)
}

#[pymethods]
impl Blob {
    #[new]
    fn new(m: u32, alpha: f64, a: f64) -> PyResult<Self> {
        Ok(Blob {
            blob: KbBlob::new(m, alpha, a).or_py()?,
        })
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
    fn value<'py>(
        &self,
        py: Python<'py>,
        r: PyReadonlyArrayDyn<'py, f64>,
    ) -> Bound<'py, PyArrayDyn<f64>> {
        map(py, r, |r| self.blob.value(r))
    }

    /// ∂b/∂r at radii `r` (of |r|, as `luz blob eval` reports it).
    fn derivative<'py>(
        &self,
        py: Python<'py>,
        r: PyReadonlyArrayDyn<'py, f64>,
    ) -> Bound<'py, PyArrayDyn<f64>> {
        map(py, r, |r| self.blob.derivative(r.abs()))
    }

    /// The 3-D Fourier transform b̂(R) at spatial frequencies `freq` (cycles per unit).
    fn fourier<'py>(
        &self,
        py: Python<'py>,
        freq: PyReadonlyArrayDyn<'py, f64>,
    ) -> Bound<'py, PyArrayDyn<f64>> {
        map(py, freq, |f| self.blob.fourier(f))
    }

    /// The X-ray transform (line integral) at distances `s` of the line from the centre.
    fn xray<'py>(
        &self,
        py: Python<'py>,
        s: PyReadonlyArrayDyn<'py, f64>,
    ) -> Bound<'py, PyArrayDyn<f64>> {
        map(py, s, |s| self.blob.xray(s))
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
pub fn blob(m: u32, alpha: f64, a: f64) -> PyResult<Blob> {
    Blob::new(m, alpha, a)
}
