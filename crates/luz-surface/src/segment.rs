//! The one threshold rule of luz (theory §1): a voxel is object iff its value is ≥ t, and the
//! default t is midway between the smallest and largest finite value.
//!
//! Every command and library call that segments a gray volume goes through [`segment`], so
//! they agree on the default, on what a constant volume means (an error, not a full block),
//! and on the message when no voxel is selected.

use crate::error::{Result, SurfaceError};
use crate::volume::{BinaryVolume, Volume};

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
    let binary = volume.map(|&v| v.into() >= t);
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
    fn nan_voxels_are_background() {
        let (b, _) = segment(&volume(&[f32::NAN, 0.0, 1.0]), None).unwrap();
        assert_eq!(b.count(), 1);
    }
}
