//! luz's errors as Python exceptions: `OSError` when a file could not be read or written
//! (an `std::io::Error` anywhere in the chain), `ValueError` otherwise, with luz's message.

use pyo3::PyErr;
use pyo3::exceptions::{PyOSError, PyValueError};
use std::error::Error;

/// Whether `e` itself is a file error: an `std::io::Error` or one of luz's variants that
/// wrap one.
fn is_io(e: &(dyn Error + 'static)) -> bool {
    use luz_pipeline::PipelineError as P;
    use luz_surface::SurfaceError as S;
    e.is::<std::io::Error>()
        || matches!(e.downcast_ref::<S>(), Some(S::Io { .. }))
        || matches!(
            e.downcast_ref::<P>(),
            Some(P::Io { .. } | P::Surface(S::Io { .. }))
        )
        || matches!(
            e.downcast_ref::<luz_trace::TraceError>(),
            Some(luz_trace::TraceError::Io { .. })
        )
}

/// The Python exception of a luz error.
pub fn to_py(e: &(dyn Error + 'static)) -> PyErr {
    let mut level: Option<&(dyn Error + 'static)> = Some(e);
    let mut io = false;
    while let Some(s) = level {
        io |= is_io(s);
        level = s.source();
    }
    if io {
        PyOSError::new_err(e.to_string())
    } else {
        PyValueError::new_err(e.to_string())
    }
}

/// `?`-friendly conversion of a luz result.
pub trait OrPy<T> {
    /// The value, or the Python exception of the error.
    fn or_py(self) -> pyo3::PyResult<T>;
}

impl<T, E: Error + 'static> OrPy<T> for Result<T, E> {
    fn or_py(self) -> pyo3::PyResult<T> {
        self.map_err(|e| to_py(&e))
    }
}

/// A `ValueError` with `message`.
pub fn value_error(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}
