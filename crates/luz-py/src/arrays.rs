//! NumPy volumes in: any integer, float or bool dtype, C- or F-ordered, read in place
//! (no copy of the input); luz's own binary volume and f32 gray levels are built from the
//! view in one pass each. NumPy arrays out, in luz's `(z, y, x)` index order.

use crate::args::Func;
use crate::errors::OrPy;
use luz_surface::{BinaryVolume, SurfaceError, Volume, threshold_for};
use ndarray::{Array3, ArrayView3, Zip};
use numpy::PyReadonlyArray3;
use pyo3::prelude::*;

/// A voxel value as f64, the type luz's threshold rule compares in.
pub trait Voxel: Copy + Send + Sync + numpy::Element {
    /// The value as f64 (bool: 0 or 1).
    fn to_f64(self) -> f64;
}

macro_rules! voxel {
    ($($t:ty),*) => {$(
        impl Voxel for $t {
            #[inline]
            fn to_f64(self) -> f64 {
                self as f64
            }
        }
    )*};
}
voxel!(u8, u16, u32, u64, i8, i16, i32, i64, f32, f64);

impl Voxel for bool {
    #[inline]
    fn to_f64(self) -> f64 {
        f64::from(u8::from(self))
    }
}

/// A borrowed 3-D NumPy array of one of the dtypes luz reads.
pub enum VolumeArray<'py> {
    /// bool: a segmented volume (object = true); estimators read its indicator.
    Bool(PyReadonlyArray3<'py, bool>),
    /// uint8
    U8(PyReadonlyArray3<'py, u8>),
    /// uint16
    U16(PyReadonlyArray3<'py, u16>),
    /// uint32
    U32(PyReadonlyArray3<'py, u32>),
    /// uint64
    U64(PyReadonlyArray3<'py, u64>),
    /// int8
    I8(PyReadonlyArray3<'py, i8>),
    /// int16
    I16(PyReadonlyArray3<'py, i16>),
    /// int32
    I32(PyReadonlyArray3<'py, i32>),
    /// int64
    I64(PyReadonlyArray3<'py, i64>),
    /// float32
    F32(PyReadonlyArray3<'py, f32>),
    /// float64
    F64(PyReadonlyArray3<'py, f64>),
}

/// Runs `$body` with `$v` bound to the `ArrayView3` of whichever dtype the array has.
#[macro_export]
macro_rules! with_view {
    ($array:expr, $v:ident => $body:expr) => {
        match $array {
            $crate::arrays::VolumeArray::Bool(a) => {
                let $v = a.as_array();
                $body
            }
            $crate::arrays::VolumeArray::U8(a) => {
                let $v = a.as_array();
                $body
            }
            $crate::arrays::VolumeArray::U16(a) => {
                let $v = a.as_array();
                $body
            }
            $crate::arrays::VolumeArray::U32(a) => {
                let $v = a.as_array();
                $body
            }
            $crate::arrays::VolumeArray::U64(a) => {
                let $v = a.as_array();
                $body
            }
            $crate::arrays::VolumeArray::I8(a) => {
                let $v = a.as_array();
                $body
            }
            $crate::arrays::VolumeArray::I16(a) => {
                let $v = a.as_array();
                $body
            }
            $crate::arrays::VolumeArray::I32(a) => {
                let $v = a.as_array();
                $body
            }
            $crate::arrays::VolumeArray::I64(a) => {
                let $v = a.as_array();
                $body
            }
            $crate::arrays::VolumeArray::F32(a) => {
                let $v = a.as_array();
                $body
            }
            $crate::arrays::VolumeArray::F64(a) => {
                let $v = a.as_array();
                $body
            }
        }
    };
}

impl<'py> VolumeArray<'py> {
    /// Borrows the argument `name` of `func`, given as `obj`, as a 3-D array of a
    /// supported dtype; anything else (another type, dtype or number of dimensions, a
    /// byte-swapped or unaligned array) is a `luz.ArgumentTypeError` naming the function,
    /// the argument, its type, dtype and shape.
    pub fn extract(func: Func<'_>, name: &str, obj: &Bound<'py, PyAny>) -> PyResult<Self> {
        const ACCEPTS: &str = "a 3-D NumPy array (z, y, x) of bool, integer or float voxels \
            in native byte order";
        let aligned = obj
            .getattr("flags")
            .and_then(|f| f.getattr("aligned"))
            .and_then(|a| a.extract::<bool>())
            .unwrap_or(true);
        if !aligned {
            return Err(func.type_error(
                name,
                obj,
                &format!("{ACCEPTS}, aligned (np.require(a, requirements=\"A\") makes it so)"),
            ));
        }
        macro_rules! try_dtype {
            ($($variant:ident: $t:ty),*) => {$(
                if let Ok(a) = obj.extract::<PyReadonlyArray3<'py, $t>>() {
                    return Ok(VolumeArray::$variant(a));
                }
            )*};
        }
        try_dtype!(Bool: bool, U8: u8, U16: u16, U32: u32, U64: u64, I8: i8, I16: i16,
            I32: i32, I64: i64, F32: f32, F64: f64);
        Err(func.type_error(name, obj, ACCEPTS))
    }

    /// Whether this is a bool (already segmented) array.
    pub fn is_bool(&self) -> bool {
        matches!(self, VolumeArray::Bool(_))
    }

    /// Dimensions `[nx, ny, nz]` of the array `(z, y, x)`.
    pub fn dims(&self) -> [usize; 3] {
        with_view!(self, v => { let (nz, ny, nx) = v.dim(); [nx, ny, nz] })
    }
}

/// Refuses a volume whose `count` voxels of `bytes` each do not fit in memory.
pub fn check_voxels(what: &str, dims: [usize; 3], bytes: usize) -> PyResult<()> {
    let needed = luz_io::bytes_for(what, &dims, bytes).or_py()?;
    luz_io::check_memory(what, needed).or_py()
}

/// The smallest and largest finite value of `v` (NaN, NaN when there is none), the range
/// luz's threshold rule and gray normalisation use.
pub fn finite_range<T: Voxel>(v: ArrayView3<'_, T>) -> (f64, f64) {
    luz_surface::finite_range(v.iter().map(|x| x.to_f64()))
}

/// Segments `v` by luz's threshold rule (docs/theory.md §1, `luz_surface::segment`): object iff value
/// ≥ t, `t = threshold_for(range, given)`; NaN voxels are background. A bool array is its
/// own segmentation (t = 0.5). With `allow_empty` false, selecting no voxel is an error.
pub fn segment_view<T: Voxel>(
    v: ArrayView3<'_, T>,
    given: Option<f64>,
    range: Option<(f64, f64)>,
    allow_empty: bool,
) -> Result<(BinaryVolume, f64), SurfaceError> {
    let (lo, hi) = range.unwrap_or_else(|| finite_range(v));
    let t = if std::any::type_name::<T>() == "bool" && given.is_none() {
        0.5
    } else {
        threshold_for((lo, hi), given)?
    };
    let mut data = Array3::from_elem(v.dim(), false);
    Zip::from(&mut data)
        .and(&v)
        .par_for_each(|b, &x| *b = x.to_f64() >= t);
    let binary = Volume::new(data)?;
    if !allow_empty && binary.count() == 0 {
        return Err(SurfaceError::NoObject {
            threshold: t,
            min: lo,
            max: hi,
        });
    }
    Ok((binary, t))
}

/// The gray levels of `v` as f32 in luz's standard layout, by luz-surface's non-finite rule
/// (`finite_gray`): +inf as the largest finite value, −inf and NaN as the smallest; a
/// volume with no finite value is `NoFiniteValue`.
pub fn gray_view<T: Voxel>(v: ArrayView3<'_, T>) -> Result<Volume<f32>, SurfaceError> {
    let range = finite_range(v);
    if !(range.0.is_finite() && range.1.is_finite()) {
        return Err(SurfaceError::NoFiniteValue);
    }
    let mut data = Array3::from_elem(v.dim(), 0f32);
    Zip::from(&mut data)
        .and(&v)
        .par_for_each(|g, &x| *g = luz_surface::finite_f32(x.to_f64(), range));
    Volume::new(data)
}
