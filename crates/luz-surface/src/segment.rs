//! The one threshold rule of luz (theory §1): a voxel is object iff its value is ≥ t, and the
//! default t is midway between the smallest and largest finite value.
//!
//! Every command and library call that segments a gray volume goes through [`segment`], so
//! they agree on the default, on what a constant volume means (an error, not a full block),
//! and on the message when no voxel is selected.
//!
//! **Non-finite voxels.** The range is that of the finite values ([`finite_range`]): a NaN
//! or infinite voxel does not move the default threshold, and only a volume with no finite
//! value at all is an error ([`SurfaceError::NoFiniteValue`]). By the rule itself, +inf is
//! object and NaN and −inf are background. The gray levels an estimator reads
//! ([`finite_gray`]) hold each non-finite voxel at the end of the range its side of the
//! rule is on.

use crate::error::{Result, SurfaceError};
use crate::volume::{BinaryVolume, Volume};

/// The smallest and largest finite value of `values`, or `(NaN, NaN)` when none is finite:
/// the range of the threshold rule (module docs).
pub fn finite_range(values: impl IntoIterator<Item = f64>) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in values {
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if lo > hi {
        (f64::NAN, f64::NAN)
    } else {
        (lo, hi)
    }
}

/// The gray levels of `volume` as f32 for the normal estimators, which need finite values:
/// +inf becomes the largest finite value, −inf and NaN the smallest (NaN is background
/// by the rule), and values beyond f32 are held at ±`f32::MAX`. A volume with no finite
/// value is [`SurfaceError::NoFiniteValue`].
pub fn finite_gray<T>(volume: &Volume<T>) -> Result<Volume<f32>>
where
    T: Copy + Into<f64> + Sync,
{
    let (lo, hi) = volume.min_max();
    if !(lo.is_finite() && hi.is_finite()) {
        return Err(SurfaceError::NoFiniteValue);
    }
    volume.try_map(|&v| finite_f32(v.into(), (lo, hi)))
}

/// One gray level by the rule of [`finite_gray`] on a volume whose finite range is
/// `(lo, hi)`: finite values held within ±`f32::MAX`, +inf as `hi`, −inf and NaN as `lo`.
pub fn finite_f32(v: f64, (lo, hi): (f64, f64)) -> f32 {
    let f32_of = |v: f64| v.clamp(-f64::from(f32::MAX), f64::from(f32::MAX)) as f32;
    if v.is_finite() {
        f32_of(v)
    } else if v == f64::INFINITY {
        f32_of(hi)
    } else {
        f32_of(lo)
    }
}

/// The threshold [`segment`] uses: `given`, or the midpoint of `(min, max)` (theory §1).
///
/// Errors: a non-finite `given`; a volume with no finite value; the default on a constant
/// volume (its midpoint equals every value, which would make the whole block the object).
pub fn threshold_for(min_max: (f64, f64), given: Option<f64>) -> Result<f64> {
    let (lo, hi) = min_max;
    if let Some(t) = given {
        if !t.is_finite() {
            return Err(SurfaceError::BadParameter {
                name: "threshold",
                value: t.to_string(),
                rule: "must be a finite number (object iff value >= threshold)",
            });
        }
        return Ok(t);
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return Err(SurfaceError::NoFiniteValue);
    }
    if lo == hi {
        return Err(SurfaceError::ConstantVolume { value: lo });
    }
    Ok(0.5 * (lo + hi))
}

/// Segments `volume` by the luz threshold rule: object iff value ≥ t, with
/// `t = threshold_for(volume.min_max(), given)`. Returns the binary volume and t.
///
/// A threshold that selects no voxel is an error that names the value range, so an empty
/// surface never passes silently. NaN voxels are background.
pub fn segment<T>(volume: &Volume<T>, given: Option<f64>) -> Result<(BinaryVolume, f64)>
where
    T: Copy + Into<f64> + Sync,
{
    let (lo, hi) = volume.min_max();
    let t = threshold_for((lo, hi), given)?;
    let binary = volume.try_map(|&v| v.into() >= t)?;
    if binary.count() == 0 {
        return Err(SurfaceError::NoObject {
            threshold: t,
            min: lo,
            max: hi,
        });
    }
    Ok((binary, t))
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::Array3;

    fn volume(values: &[f32]) -> Volume<f32> {
        Volume::new(Array3::from_shape_vec((1, 1, values.len()), values.to_vec()).unwrap()).unwrap()
    }

    #[test]
    fn default_threshold_is_the_midpoint() {
        let (b, t) = segment(&volume(&[0.0, 1.0, 3.0]), None).unwrap();
        assert_eq!(t, 1.5);
        assert_eq!(b.count(), 1);
    }

    #[test]
    fn constant_volume_is_an_error_with_the_default() {
        let e = segment(&volume(&[2.0; 4]), None).unwrap_err();
        assert!(matches!(e, SurfaceError::ConstantVolume { value } if value == 2.0));
        assert!(e.to_string().contains("constant"));
    }

    #[test]
    fn nan_volume_and_nan_threshold_are_errors() {
        let e = segment(&volume(&[f32::NAN; 3]), None).unwrap_err();
        assert!(matches!(e, SurfaceError::NoFiniteValue));
        let e = segment(&volume(&[0.0, 1.0]), Some(f64::NAN)).unwrap_err();
        assert!(e.to_string().contains("threshold"));
    }

    #[test]
    fn threshold_above_every_value_names_the_range() {
        let e = segment(&volume(&[0.0, 1.0]), Some(5.0)).unwrap_err();
        let m = e.to_string();
        assert!(m.contains("threshold 5") && m.contains("[0, 1]"), "{m}");
    }

    #[test]
    fn infinite_voxels_do_not_move_the_default_threshold() {
        // One +inf voxel: the range is that of the finite values, +inf is object.
        let (b, t) = segment(&volume(&[0.0, 1.0, 3.0, f32::INFINITY]), None).unwrap();
        assert_eq!(t, 1.5);
        assert_eq!(b.count(), 2);
        let (b, t) = segment(&volume(&[f32::NEG_INFINITY, 0.0, 2.0]), None).unwrap();
        assert_eq!((t, b.count()), (1.0, 1));
        let e = segment(&volume(&[f32::INFINITY, f32::NEG_INFINITY, f32::NAN]), None).unwrap_err();
        assert!(matches!(e, SurfaceError::NoFiniteValue), "{e}");
        let g = finite_gray(&volume(&[0.0, f32::INFINITY, f32::NAN, 3.0])).unwrap();
        assert_eq!(g.as_slice(), &[0.0, 3.0, 0.0, 3.0]);
        assert!(finite_gray(&volume(&[f32::INFINITY])).is_err());
    }

    #[test]
    fn nan_voxels_are_background() {
        let (b, _) = segment(&volume(&[f32::NAN, 0.0, 1.0]), None).unwrap();
        assert_eq!(b.count(), 1);
    }
}
