//! Every argument of the binding's functions is extracted here, so that a value of the
//! wrong type or out of range gives one kind of message, naming the function, the
//! argument, the value and what is accepted:
//!
//! ```text
//! luz.track: threshold = '0.5' (str): expected a real number (int, float or a NumPy real scalar) or None
//! ```
//!
//! A wrong type is a `luz.ArgumentTypeError` (also a `TypeError` and a `ValueError`), a
//! value out of the type's range a `luz.InvalidArgument` (a `ValueError`).
//!
//! Functions take their optional arguments as [`Arg`] (which accepts any object and
//! tells an argument left out from one given, even as None) and their required ones as
//! `&Bound<PyAny>`, and convert each through [`Func::get`] / [`Func::req`]. The rules:
//! numbers are Python or NumPy scalars (0-d arrays too), never str, bytes, complex, arrays
//! or bool; integers are never floats (6.0 is refused where an integer is needed); None
//! only where the function documents it; bools are `True`/`False` (or NumPy's).

use crate::errors::Class;
use pyo3::exceptions::PyOverflowError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBool, PyBytes, PyComplex, PyString, PyType};
use std::path::PathBuf;

/// One optional argument as the caller gave it: left out (the default applies), or the
/// object passed, None included.
pub struct Arg<'py>(Option<Bound<'py, PyAny>>);

impl<'py> Arg<'py> {
    /// An argument left out (the signature's default).
    pub const fn absent() -> Self {
        Arg(None)
    }

    /// The object given, if any.
    pub fn given(&self) -> Option<&Bound<'py, PyAny>> {
        self.0.as_ref()
    }
}

impl<'a, 'py> FromPyObject<'a, 'py> for Arg<'py> {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        Ok(Arg(Some(obj.to_owned())))
    }
}

/// Why a value was refused.
#[derive(Debug)]
pub enum Reject {
    /// Not of an accepted type.
    Type,
    /// Of the right type, outside the range of the Rust type: the rule it broke.
    Range(String),
}

/// A Rust type an argument converts to.
pub trait FromArg: Sized {
    /// What is accepted, for messages ("an integer >= 0").
    fn accepts() -> String;
    /// The value of `obj`, or why it is refused.
    fn from_arg(obj: &Bound<'_, PyAny>) -> Result<Self, Reject>;
}

/// The public name of a function (`luz.track`, `luz.Blob.value`), under which its
/// arguments are extracted.
#[derive(Debug, Clone, Copy)]
pub struct Func<'a>(pub &'a str);

impl Func<'_> {
    /// The value of the optional argument `name`: `default` when it was left out.
    pub fn get<T: FromArg>(self, name: &str, arg: &Arg<'_>, default: T) -> PyResult<T> {
        match arg.given() {
            None => Ok(default),
            Some(obj) => self.req(name, obj),
        }
    }

    /// The value of the argument `name`, given as `obj`.
    pub fn req<T: FromArg>(self, name: &str, obj: &Bound<'_, PyAny>) -> PyResult<T> {
        T::from_arg(obj).map_err(|r| match r {
            Reject::Type => self.type_error(name, obj, &T::accepts()),
            Reject::Range(rule) => self.range_error(name, obj, &rule),
        })
    }

    /// A string argument `name` (default `default` when left out), described as `accepts`
    /// in messages ("\"voxel\" or \"smooth\"").
    pub fn get_str(
        self,
        name: &str,
        arg: &Arg<'_>,
        default: &str,
        accepts: &str,
    ) -> PyResult<String> {
        match arg.given() {
            None => Ok(default.to_string()),
            Some(obj) => self.req_str(name, obj, accepts),
        }
    }

    /// The string argument `name` given as `obj`, described as `accepts` in messages.
    pub fn req_str(self, name: &str, obj: &Bound<'_, PyAny>, accepts: &str) -> PyResult<String> {
        match obj.cast::<PyString>() {
            Ok(s) => Ok(s.to_string()),
            Err(_) => Err(self.type_error(name, obj, &format!("a str: {accepts}"))),
        }
    }

    /// A `luz.ArgumentTypeError`: `name = obj` is not of a type that `accepts` names.
    pub fn type_error(self, name: &str, obj: &Bound<'_, PyAny>, accepts: &str) -> PyErr {
        Class::ArgumentType.err(format!(
            "{}: {name} = {}: expected {accepts}",
            self.0,
            describe(obj)
        ))
    }

    /// A `luz.InvalidArgument`: `name = obj` breaks `rule`.
    pub fn range_error(self, name: &str, obj: &Bound<'_, PyAny>, rule: &str) -> PyErr {
        Class::InvalidArgument.err(format!("{}: {name} = {}: {rule}", self.0, describe(obj)))
    }
}

/// `obj` as messages show it: its repr (shortened) and type, or for an array its type,
/// dtype and shape.
pub fn describe(obj: &Bound<'_, PyAny>) -> String {
    let type_name = obj
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into());
    let attr = |a: &str| {
        obj.getattr(a)
            .and_then(|v| v.str().map(|s| s.to_string()))
            .ok()
    };
    if !is_scalar(obj)
        && let (Some(dtype), Some(shape)) = (attr("dtype"), attr("shape"))
    {
        return format!("{type_name} of dtype {dtype} and shape {shape}");
    }
    let mut repr = obj
        .repr()
        .map(|r| r.to_string())
        .unwrap_or_else(|_| "?".into());
    if repr.chars().count() > 60 {
        repr = repr.chars().take(57).collect::<String>() + "...";
    }
    format!("{repr} ({type_name})")
}

/// Whether `obj` is a NumPy scalar or a 0-d array (it has `ndim` 0).
fn is_scalar(obj: &Bound<'_, PyAny>) -> bool {
    obj.getattr("ndim")
        .and_then(|n| n.extract::<usize>())
        .is_ok_and(|n| n == 0)
}

/// Whether `obj` is an array of one or more dimensions (anything with `ndim` > 0).
fn is_array(obj: &Bound<'_, PyAny>) -> bool {
    obj.getattr("ndim")
        .and_then(|n| n.extract::<usize>())
        .is_ok_and(|n| n > 0)
}

/// `numpy.<name>` (a type), imported once.
fn numpy_type<'py>(
    py: Python<'py>,
    cell: &'static PyOnceLock<Py<PyType>>,
    name: &str,
) -> Option<&'py Bound<'py, PyType>> {
    cell.import(py, "numpy", name).ok()
}

/// Whether `obj` is a Python or NumPy bool.
fn is_bool(obj: &Bound<'_, PyAny>) -> bool {
    static NP_BOOL: PyOnceLock<Py<PyType>> = PyOnceLock::new();
    obj.is_instance_of::<PyBool>()
        || numpy_type(obj.py(), &NP_BOOL, "bool_")
            .is_some_and(|t| obj.is_instance(t.as_any()).is_ok_and(|b| b))
}

/// Whether `obj` is complex (Python's complex or a NumPy complex scalar).
fn is_complex(obj: &Bound<'_, PyAny>) -> bool {
    static NP_COMPLEX: PyOnceLock<Py<PyType>> = PyOnceLock::new();
    obj.is_instance_of::<PyComplex>()
        || numpy_type(obj.py(), &NP_COMPLEX, "complexfloating")
            .is_some_and(|t| obj.is_instance(t.as_any()).is_ok_and(|b| b))
}

/// Whether `obj` can never be a number: str, bytes, bool, complex or an array.
fn never_a_number(obj: &Bound<'_, PyAny>) -> bool {
    obj.is_instance_of::<PyString>()
        || obj.is_instance_of::<PyBytes>()
        || is_bool(obj)
        || is_complex(obj)
        || is_array(obj)
}

impl FromArg for f64 {
    fn accepts() -> String {
        "a real number (int, float or a NumPy real scalar)".into()
    }

    fn from_arg(obj: &Bound<'_, PyAny>) -> Result<Self, Reject> {
        if never_a_number(obj) {
            return Err(Reject::Type);
        }
        obj.extract::<f64>().map_err(|e| {
            if e.is_instance_of::<PyOverflowError>(obj.py()) {
                Reject::Range("too large for a float".into())
            } else {
                Reject::Type
            }
        })
    }
}

impl FromArg for f32 {
    fn accepts() -> String {
        f64::accepts()
    }

    fn from_arg(obj: &Bound<'_, PyAny>) -> Result<Self, Reject> {
        let v = f64::from_arg(obj)?;
        if v.is_finite() && v.abs() > f64::from(f32::MAX) {
            return Err(Reject::Range(format!(
                "out of the range of a 32-bit float (|value| <= {:e})",
                f32::MAX
            )));
        }
        Ok(v as f32)
    }
}

macro_rules! integer_arg {
    ($($t:ty: $what:expr),* $(,)?) => {$(
        impl FromArg for $t {
            fn accepts() -> String {
                format!("{} (a Python or NumPy integer, not a float or bool)", $what)
            }

            fn from_arg(obj: &Bound<'_, PyAny>) -> Result<Self, Reject> {
                let low = || Reject::Range(format!("must be >= {}", <$t>::MIN));
                let high = || Reject::Range(format!("must be <= {}", <$t>::MAX));
                if never_a_number(obj) {
                    return Err(Reject::Type);
                }
                let v = obj.extract::<i128>().map_err(|e| {
                    if !e.is_instance_of::<PyOverflowError>(obj.py()) {
                        Reject::Type
                    } else if obj.lt(0).unwrap_or(false) {
                        low()
                    } else {
                        high()
                    }
                })?;
                <$t>::try_from(v).map_err(|_| if v < 0 { low() } else { high() })
            }
        }
    )*};
}
integer_arg!(
    u32: "an integer >= 0",
    u64: "an integer >= 0",
    usize: "an integer >= 0",
    i64: "an integer",
);

impl FromArg for bool {
    fn accepts() -> String {
        "True or False".into()
    }

    fn from_arg(obj: &Bound<'_, PyAny>) -> Result<Self, Reject> {
        if !is_bool(obj) {
            return Err(Reject::Type);
        }
        obj.is_truthy().map_err(|_| Reject::Type)
    }
}

impl FromArg for String {
    fn accepts() -> String {
        "a str".into()
    }

    fn from_arg(obj: &Bound<'_, PyAny>) -> Result<Self, Reject> {
        obj.cast::<PyString>()
            .map(|s| s.to_string())
            .map_err(|_| Reject::Type)
    }
}

impl FromArg for PathBuf {
    fn accepts() -> String {
        "a path (str or os.PathLike)".into()
    }

    fn from_arg(obj: &Bound<'_, PyAny>) -> Result<Self, Reject> {
        if obj.is_none() || obj.is_instance_of::<PyBytes>() {
            return Err(Reject::Type);
        }
        obj.extract::<PathBuf>().map_err(|_| Reject::Type)
    }
}

impl<T: FromArg> FromArg for Option<T> {
    fn accepts() -> String {
        format!("{} or None", T::accepts())
    }

    fn from_arg(obj: &Bound<'_, PyAny>) -> Result<Self, Reject> {
        if obj.is_none() {
            Ok(None)
        } else {
            T::from_arg(obj).map(Some)
        }
    }
}

impl<T: FromArg, const N: usize> FromArg for [T; N] {
    fn accepts() -> String {
        format!("a sequence of {N} values, each {}", T::accepts())
    }

    fn from_arg(obj: &Bound<'_, PyAny>) -> Result<Self, Reject> {
        if obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyBytes>() {
            return Err(Reject::Type);
        }
        let items: Vec<Bound<'_, PyAny>> = obj
            .try_iter()
            .map_err(|_| Reject::Type)?
            .collect::<PyResult<_>>()
            .map_err(|_| Reject::Type)?;
        if items.len() != N {
            return Err(Reject::Type);
        }
        let values = items
            .iter()
            .map(T::from_arg)
            .collect::<Result<Vec<T>, Reject>>()?;
        values.try_into().map_err(|_| Reject::Type)
    }
}

/// The argument kinds `_arg` converts (the Python half of the package uses them).
fn convert<'py>(
    func: Func<'_>,
    name: &str,
    value: &Bound<'py, PyAny>,
    kind: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let py = value.py();
    let (optional, kind) = match kind.strip_suffix('?') {
        Some(k) => (true, k),
        None => (false, kind),
    };
    if optional && value.is_none() {
        return Ok(py.None().into_bound(py));
    }
    Ok(match kind {
        "real" => func.req::<f64>(name, value)?.into_pyobject(py)?.into_any(),
        "int" => func.req::<i64>(name, value)?.into_pyobject(py)?.into_any(),
        "count" => func.req::<u64>(name, value)?.into_pyobject(py)?.into_any(),
        "str" => func
            .req::<String>(name, value)?
            .into_pyobject(py)?
            .into_any(),
        "bool" => func
            .req::<bool>(name, value)?
            .into_pyobject(py)?
            .to_owned()
            .into_any(),
        _ => {
            return Err(Class::InvalidArgument.err(format!(
                "_arg: kind = {kind:?}: expected real, int, count, str or bool (with ? for None)"
            )));
        }
    })
}

/// The value of the argument `name` of the function `func` converted as `kind` ("real",
/// "int", "count" (an integer >= 0), "str", "bool", each with a trailing "?" to allow
/// None), with the messages of the compiled functions: the Python half of the package
/// (`luz.dask`) checks its arguments through this.
#[pyfunction]
pub fn _arg<'py>(
    func: &Bound<'py, PyAny>,
    name: &Bound<'py, PyAny>,
    value: &Bound<'py, PyAny>,
    kind: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let me = Func("luz._luz._arg");
    let func: String = me.req("func", func)?;
    let name: String = me.req("name", name)?;
    let kind: String = me.req("kind", kind)?;
    convert(Func(&func), &name, value, &kind)
}
