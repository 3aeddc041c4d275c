//! The input of every estimator: the binary volume the surface was tracked on and,
//! optionally, the gray-level volume it was thresholded from (theory §1, §4).

use crate::error::NormalsError;
use luz_surface::{BinaryVolume, Volume};

/// What an estimator reads: the segmented volume, and optionally the gray levels.
///
/// The surface is always tracked on the binary volume. Gradient estimators (Sobel, GMAN)
/// read [`Source::field`]: the indicator of the object (1 inside, 0 outside) for a
/// binary-only source, or the gray values normalised to [0, 1] by the volume's minimum and
/// maximum (the c_j = normalised gray value of theory §4) when gray levels are given. Voxels
/// outside the volume count as background (normalised value 0) either way.
#[derive(Debug, Clone, Copy)]
pub struct Source<'a> {
    binary: &'a BinaryVolume,
    gray: Option<Gray<'a>>,
}

/// A gray-level volume with its normalisation `(v − lo) · scale`.
#[derive(Debug, Clone, Copy)]
struct Gray<'a> {
    volume: &'a Volume<f32>,
    lo: f32,
    scale: f32,
}

/// The scalar field a gradient estimator differentiates, as one slice indexed
/// `x + nx·(y + ny·z)`.
#[derive(Debug, Clone, Copy)]
pub enum Field<'a> {
    /// The indicator of the object: `true` = 1, `false` = 0.
    Binary(&'a [bool]),
    /// Raw gray values; the normalised value is `(v − lo) · scale`, and `lo` is the raw
    /// value of the background outside the volume.
    Gray {
        /// The raw values.
        data: &'a [f32],
        /// Raw value that normalises to 0 (the volume's minimum).
        lo: f32,
        /// Normalisation factor 1 / (max − min) (0 for a constant volume).
        scale: f32,
    },
}

impl<'a> Source<'a> {
    /// A source with only the binary volume: estimators see its 0/1 indicator.
    pub fn binary(binary: &'a BinaryVolume) -> Self {
        Source { binary, gray: None }
    }

    /// A source with the gray-level volume `gray` the binary one was segmented from (same
    /// dimensions; every value finite). Its values are normalised to [0, 1] by its minimum
    /// and maximum.
    pub fn with_gray(
        binary: &'a BinaryVolume,
        gray: &'a Volume<f32>,
    ) -> Result<Self, NormalsError> {
        if binary.dims() != gray.dims() {
            return Err(NormalsError::SourceMismatch {
                binary: binary.dims(),
                gray: gray.dims(),
            });
        }
        if let Some(i) = gray.as_slice().iter().position(|v| !v.is_finite()) {
            let [nx, ny, _] = gray.dims();
            return Err(NormalsError::NonFiniteGray {
                voxel: [i % nx, (i / nx) % ny, i / (nx * ny)],
                value: gray.as_slice()[i],
            });
        }
        Ok(Self::normalised(binary, gray, gray.min_max()))
    }

    /// A source with gray levels normalised by a given `(min, max)` instead of the volume's
    /// own: for a block cut out of a larger volume (with its halo), whose normalised values
    /// must be those of the whole volume. Same checks as [`Source::with_gray`]; `min_max`
    /// must be finite (the outside of the block then reads as `min`, the background).
    pub fn with_gray_range(
        binary: &'a BinaryVolume,
        gray: &'a Volume<f32>,
        min_max: (f64, f64),
    ) -> Result<Self, NormalsError> {
        let (lo, hi) = min_max;
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return Err(NormalsError::BadParameter {
                name: "gray range",
                value: format!("({lo}, {hi})"),
                rule: "must be finite with min <= max",
            });
        }
        Self::with_gray(binary, gray).map(|_| Self::normalised(binary, gray, min_max))
    }

    /// The gray source normalising `(v − lo) / (hi − lo)` (scale 0 for a constant range).
    fn normalised(binary: &'a BinaryVolume, gray: &'a Volume<f32>, (lo, hi): (f64, f64)) -> Self {
        let scale = if hi > lo {
            (1.0 / (hi - lo)) as f32
        } else {
            0.0
        };
        Source {
            binary,
            gray: Some(Gray {
                volume: gray,
                lo: lo as f32,
                scale,
            }),
        }
    }

    /// The binary volume (the surface's volume).
    pub fn binary_volume(&self) -> &'a BinaryVolume {
        self.binary
    }

    /// The gray-level volume, if one was given.
    pub fn gray_volume(&self) -> Option<&'a Volume<f32>> {
        self.gray.map(|g| g.volume)
    }

    /// Whether the estimators read gray levels rather than the indicator.
    pub fn is_gray(&self) -> bool {
        self.gray.is_some()
    }

    /// Dimensions `[nx, ny, nz]` of the volumes.
    pub fn dims(&self) -> [usize; 3] {
        self.binary.dims()
    }

    /// The field gradient estimators differentiate.
    pub fn field(&self) -> Field<'a> {
        match self.gray {
            None => Field::Binary(self.binary.as_slice()),
            Some(g) => Field::Gray {
                data: g.volume.as_slice(),
                lo: g.lo,
                scale: g.scale,
            },
        }
    }

    /// The normalised field value at voxel `(x, y, z)`: the indicator (0 or 1) or the
    /// normalised gray value; 0 outside the volume.
    pub fn value(&self, x: i64, y: i64, z: i64) -> f64 {
        match self.gray {
            None => f64::from(u8::from(self.binary.is_object(x, y, z))),
            Some(g) => g
                .volume
                .get(x, y, z)
                .map_or(0.0, |&v| f64::from((v - g.lo) * g.scale)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::Array3;

    fn gray(values: &[f32]) -> Volume<f32> {
        Volume::new(Array3::from_shape_vec((1, 1, values.len()), values.to_vec()).unwrap()).unwrap()
    }

    #[test]
    fn a_given_range_normalises_a_block_as_the_whole_volume() {
        let g = gray(&[2.0, 3.0]);
        let b = g.threshold(2.5);
        let s = Source::with_gray_range(&b, &g, (0.0, 4.0)).unwrap();
        match s.field() {
            Field::Gray { lo, scale, .. } => assert_eq!((lo, scale), (0.0, 0.25)),
            Field::Binary(_) => panic!("gray source expected"),
        }
        let own = Source::with_gray(&b, &g).unwrap();
        assert!(matches!(own.field(), Field::Gray { lo, scale, .. } if lo == 2.0 && scale == 1.0));
        assert!(Source::with_gray_range(&b, &g, (1.0, f64::NAN)).is_err());
        assert!(Source::with_gray_range(&b, &g, (2.0, 1.0)).is_err());
    }
}
