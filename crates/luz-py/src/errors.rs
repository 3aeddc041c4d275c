//! luz's errors as Python exceptions of the hierarchy in `luz.errors` (rooted at
//! `luz.LuzError`, each class also a `ValueError`, `TypeError`, `MemoryError` or `OSError`
//! as before the hierarchy existed), with luz's own message.
//!
//! [`kind_of`] maps every error kind of the crates the binding calls to its class: a file
//! that cannot be read (any `std::io::Error` in the chain) is a `FileError`, a malformed
//! file a `FormatError`, a volume without a surface `NoSurface`, a request over memory
//! `MemoryLimit`, a size over a documented limit `LimitExceeded`, and every other kind (a
//! bad parameter, an unknown name, arrays that do not match) an `InvalidArgument`.

use pyo3::exceptions::{PyOSError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyType;
use std::error::Error;
use std::path::{Path, PathBuf};

/// A class of the exception hierarchy (`luz.errors`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Class {
    /// `luz.InvalidArgument` (a `ValueError`).
    InvalidArgument,
    /// `luz.ArgumentTypeError` (an `InvalidArgument` and a `TypeError`).
    ArgumentType,
    /// `luz.FormatError` (a `ValueError`).
    Format,
    /// `luz.NoSurface` (a `ValueError`).
    NoSurface,
    /// `luz.LimitExceeded` (a `ValueError`).
    Limit,
    /// `luz.MemoryLimit` (a `LimitExceeded` and a `MemoryError`).
    Memory,
    /// `luz.FileError` (an `OSError`).
    File,
}

impl Class {
    /// The class's name in `luz.errors`.
    pub fn name(self) -> &'static str {
        match self {
            Class::InvalidArgument => "InvalidArgument",
            Class::ArgumentType => "ArgumentTypeError",
            Class::Format => "FormatError",
            Class::NoSurface => "NoSurface",
            Class::Limit => "LimitExceeded",
            Class::Memory => "MemoryLimit",
            Class::File => "FileError",
        }
    }

    /// The built-in exception raised if `luz.errors` cannot be imported (the extension
    /// used without its package).
    fn fallback(self, message: String) -> PyErr {
        match self {
            Class::File => PyOSError::new_err(message),
            Class::ArgumentType => PyTypeError::new_err(message),
            _ => PyValueError::new_err(message),
        }
    }

    /// The exception of this class with `message`.
    pub fn err(self, message: impl Into<String>) -> PyErr {
        raise(self, message.into(), None, None)
    }
}

/// The classes of `luz.errors`, imported once.
static CLASSES: [PyOnceLock<Py<PyType>>; 7] = [const { PyOnceLock::new() }; 7];

/// The Python class of `class`.
fn class_object<'py>(py: Python<'py>, class: Class) -> PyResult<&'py Bound<'py, PyType>> {
    let slot = &CLASSES[class as usize];
    slot.import(py, "luz.errors", class.name())
}

/// The exception `class(message)` (a `FileError` with its `filename` and `errno`).
fn raise(class: Class, message: String, path: Option<&Path>, errno: Option<i32>) -> PyErr {
    Python::attach(|py| {
        let Ok(cls) = class_object(py, class) else {
            return class.fallback(message);
        };
        let made = if class == Class::File {
            let filename = path.map(|p| p.to_string_lossy().into_owned());
            cls.call1((message.as_str(), filename, errno))
        } else {
            cls.call1((message.as_str(),))
        };
        match made {
            Ok(e) => PyErr::from_value(e),
            Err(_) => class.fallback(message),
        }
    })
}

/// What [`kind_of`] found: the class, and for file errors the file.
#[derive(Debug, Clone, PartialEq)]
pub struct Kind {
    /// The exception class.
    pub class: Class,
    /// The file a file error names.
    pub path: Option<PathBuf>,
}

impl Kind {
    fn of(class: Class) -> Self {
        Kind { class, path: None }
    }

    fn file(path: &Path) -> Self {
        Kind {
            class: Class::File,
            path: Some(path.to_path_buf()),
        }
    }
}

/// The class of luz-io's error `e`.
fn io_kind(e: &luz_io::IoError) -> Kind {
    use luz_io::IoError as I;
    // Every kind luz-io has today is listed; one added later is an invalid argument until
    // it is listed here.
    #[allow(unreachable_patterns)]
    match e {
        I::Io { path, .. }
        | I::IsDirectory { path }
        | I::NotARegularFile { path, .. }
        | I::TooLong { path, .. }
        | I::NotADirectory { path } => Kind::file(path),
        I::OutputIsInput { output, .. } => Kind::file(output),
        I::OutOfMemory { .. } | I::AllocationFailed { .. } | I::SizeOverflow { .. } => {
            Kind::of(Class::Memory)
        }
        _ => Kind::of(Class::InvalidArgument),
    }
}

/// The class of luz-surface's error `e`.
fn surface_kind(e: &luz_surface::SurfaceError) -> Kind {
    use luz_surface::SurfaceError as S;
    match e {
        S::Io { path, .. } => Kind::file(path),
        S::Resource(io) => io_kind(io),
        S::TooLarge { .. } => Kind::of(Class::Memory),
        S::OverLimit { .. } => Kind::of(Class::Limit),
        S::Truncated { .. } | S::WrongSize { .. } | S::BadHeader { .. } | S::UnknownType { .. } => {
            Kind::of(Class::Format)
        }
        S::ConstantVolume { .. } | S::NoFiniteValue | S::NoObject { .. } => {
            Kind::of(Class::NoSurface)
        }
        // Dimensions, spacing, origin, parameters, labels, normal counts: what was asked.
        _ => Kind::of(Class::InvalidArgument),
    }
}

/// The class of luz-trace's error `e`.
fn trace_kind(e: &luz_trace::TraceError) -> Kind {
    use luz_trace::TraceError as T;
    match e {
        // A file refused by luz-io's readers (not a regular file, too long, out of memory).
        T::Io { path, .. } | T::Read { path, .. } => Kind::file(path),
        T::Parse { .. } | T::Mesh { .. } | T::Image { .. } => Kind::of(Class::Format),
        // A scene value breaking a rule, an unknown name, an extension's refusal.
        _ => Kind::of(Class::InvalidArgument),
    }
}

/// The class of luz-pipeline's error `e` (its wrapped errors by their own class).
fn pipeline_kind(e: &luz_pipeline::PipelineError) -> Kind {
    use luz_pipeline::PipelineError as P;
    match e {
        P::Surface(s) => surface_kind(s),
        P::Trace(t) => trace_kind(t),
        P::Art(a) => art_kind(a),
        P::Io { path, .. } => Kind::file(path),
        P::NoSurface { .. } => Kind::of(Class::NoSurface),
        P::OverLimit { .. } => Kind::of(Class::Limit),
        _ => Kind::of(Class::InvalidArgument),
    }
}

/// The class of luz-art's error `e`.
fn art_kind(e: &luz_art::ArtError) -> Kind {
    use luz_art::ArtError as A;
    match e {
        A::TooLarge { .. } => Kind::of(Class::Limit),
        A::File { .. } => Kind::of(Class::Format),
        _ => Kind::of(Class::InvalidArgument),
    }
}

/// The class of luz-fraunhofer's error `e`.
fn fraunhofer_kind(e: &luz_fraunhofer::FraunhoferError) -> Kind {
    use luz_fraunhofer::FraunhoferError as F;
    match e {
        F::Resource(io) => io_kind(io),
        F::Image { .. } | F::Exr { .. } => Kind::of(Class::Format),
        _ => Kind::of(Class::InvalidArgument),
    }
}

/// The class of one error (not its sources): luz's error types by their kind, an
/// `std::io::Error` a file error, anything else an invalid argument. Normals and blob
/// errors (a bad parameter, a gray value that is not finite, a mesh that does not fit the
/// volume) are invalid arguments.
fn own_kind(e: &(dyn Error + 'static)) -> Kind {
    if let Some(e) = e.downcast_ref::<luz_pipeline::PipelineError>() {
        pipeline_kind(e)
    } else if let Some(e) = e.downcast_ref::<luz_surface::SurfaceError>() {
        surface_kind(e)
    } else if let Some(e) = e.downcast_ref::<luz_io::IoError>() {
        io_kind(e)
    } else if let Some(e) = e.downcast_ref::<luz_trace::TraceError>() {
        trace_kind(e)
    } else if let Some(e) = e.downcast_ref::<luz_art::ArtError>() {
        art_kind(e)
    } else if let Some(e) = e.downcast_ref::<luz_fraunhofer::FraunhoferError>() {
        fraunhofer_kind(e)
    } else if e.is::<std::io::Error>() {
        Kind::of(Class::File)
    } else {
        Kind::of(Class::InvalidArgument)
    }
}

/// The exception class of a luz error: its own kind, or a file error when an
/// `std::io::Error` lies anywhere in its chain (an image or mesh that could not be read).
pub fn kind_of(e: &(dyn Error + 'static)) -> Kind {
    let mut kind = own_kind(e);
    let mut level = e.source();
    while let Some(s) = level {
        if kind.class != Class::File && s.is::<std::io::Error>() {
            kind.class = Class::File;
        }
        level = s.source();
    }
    kind
}

/// The `std::io::Error` that `e` itself holds: luz's file variants keep it in a field
/// that is not always their `source()`.
fn own_io<'a>(e: &'a (dyn Error + 'static)) -> Option<&'a std::io::Error> {
    use luz_pipeline::PipelineError as P;
    use luz_surface::SurfaceError as S;
    if let Some(io) = e.downcast_ref::<std::io::Error>() {
        return Some(io);
    }
    match e.downcast_ref::<S>() {
        Some(S::Io { error, .. }) => return Some(error),
        Some(S::Resource(luz_io::IoError::Io { source, .. })) => return Some(source),
        _ => {}
    }
    match e.downcast_ref::<P>() {
        Some(P::Io { source, .. }) => return Some(source),
        Some(P::Surface(S::Io { error, .. })) => return Some(error),
        Some(P::Trace(luz_trace::TraceError::Io { source, .. })) => return Some(source),
        _ => {}
    }
    if let Some(luz_io::IoError::Io { source, .. }) = e.downcast_ref::<luz_io::IoError>() {
        return Some(source);
    }
    if let Some(luz_trace::TraceError::Io { source, .. }) =
        e.downcast_ref::<luz_trace::TraceError>()
    {
        return Some(source);
    }
    None
}

/// The operating system's error number of the first `std::io::Error` in `e`'s chain.
fn errno_of(e: &(dyn Error + 'static)) -> Option<i32> {
    let mut level: Option<&(dyn Error + 'static)> = Some(e);
    while let Some(s) = level {
        if let Some(io) = own_io(s) {
            return io.raw_os_error();
        }
        level = s.source();
    }
    None
}

/// The Python exception of a luz error.
pub fn to_py(e: &(dyn Error + 'static)) -> PyErr {
    to_py_in(e, None)
}

/// The Python exception of a luz error, its message led by `func` (the Python function
/// the error happened in) when given.
fn to_py_in(e: &(dyn Error + 'static), func: Option<&str>) -> PyErr {
    let kind = kind_of(e);
    let errno = (kind.class == Class::File).then(|| errno_of(e)).flatten();
    let message = match func {
        Some(f) => format!("{f}: {e}"),
        None => e.to_string(),
    };
    raise(kind.class, message, kind.path.as_deref(), errno)
}

/// `?`-friendly conversion of a luz result.
pub trait OrPy<T> {
    /// The value, or the Python exception of the error.
    fn or_py(self) -> PyResult<T>;
    /// The value, or the Python exception of the error with `func: ` before its message.
    fn or_py_in(self, func: &str) -> PyResult<T>;
}

impl<T, E: Error + 'static> OrPy<T> for Result<T, E> {
    fn or_py(self) -> PyResult<T> {
        self.map_err(|e| to_py(&e))
    }
    fn or_py_in(self, func: &str) -> PyResult<T> {
        self.map_err(|e| to_py_in(&e, Some(func)))
    }
}

/// A `luz.InvalidArgument` (a `ValueError`) with `message`.
pub fn invalid(message: impl Into<String>) -> PyErr {
    Class::InvalidArgument.err(message)
}

/// A `luz.LimitExceeded` (a `ValueError`) with `message`.
pub fn limit(message: impl Into<String>) -> PyErr {
    Class::Limit.err(message)
}
