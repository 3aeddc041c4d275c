//! Scalar and binary voxel volumes over `ndarray`.
//!
//! **Index order.** The array is indexed `data[[z, y, x]]` (standard C layout), so `x`
//! varies fastest in memory — the byte order of raw files and NRRD. Everything else in the
//! API (dims, spacing, origin, voxel coordinates) is given in `(x, y, z)` order.
//!
//! **Coordinates.** Voxel `(x, y, z)` (integers) is the cube of edge `spacing` centred on the
//! world point `origin + spacing * (x, y, z)` (component-wise). Surface vertices sit at the
//! voxel corners, i.e. at half-integer *voxel* coordinates.

use crate::error::{Result, SurfaceError};
use glam::DVec3;
use ndarray::{Array3, ArrayView3, Zip};

/// A voxel volume: values on a simple cubic (or rectangular) grid with spacing and origin.
#[derive(Debug, Clone, PartialEq)]
pub struct Volume<T> {
    data: Array3<T>,
    spacing: DVec3,
    origin: DVec3,
}

/// A binary (segmented) volume: `true` = object voxel (the set I of theory §1), `false` =
/// background (E). Voxels outside the array count as background.
pub type BinaryVolume = Volume<bool>;

pub(crate) fn check_spacing(spacing: DVec3) -> Result<()> {
    if spacing.is_finite() && spacing.min_element() > 0.0 {
        Ok(())
    } else {
        Err(SurfaceError::BadSpacing {
            spacing: spacing.to_array(),
        })
    }
}

pub(crate) fn check_origin(origin: DVec3) -> Result<()> {
    if origin.is_finite() {
        Ok(())
    } else {
        Err(SurfaceError::BadOrigin {
            origin: origin.to_array(),
        })
    }
}

impl<T> Volume<T> {
    /// A volume over `data` (indexed `[z, y, x]`) with unit spacing and the origin at the
    /// centre of voxel (0, 0, 0). Fails if an axis is empty.
    pub fn new(data: Array3<T>) -> Result<Self> {
        Self::with_geometry(data, DVec3::ONE, DVec3::ZERO)
    }

    /// A volume over `data` (indexed `[z, y, x]`) with the given spacing (x, y, z; finite
    /// and > 0) and origin (world position of the centre of voxel (0, 0, 0)).
    pub fn with_geometry(data: Array3<T>, spacing: DVec3, origin: DVec3) -> Result<Self> {
        let (nz, ny, nx) = data.dim();
        if nx == 0 || ny == 0 || nz == 0 {
            return Err(SurfaceError::BadDims {
                dims: [nx, ny, nz],
                rule: "every dimension must be at least 1".into(),
            });
        }
        check_spacing(spacing)?;
        check_origin(origin)?;
        let data = if data.is_standard_layout() {
            data
        } else {
            let dim = data.dim();
            let mut v: Vec<T> = luz_io::try_with_capacity("volume copy", data.len())?;
            v.extend(data);
            Array3::from_shape_vec(dim, v).map_err(|e| SurfaceError::BadDims {
                dims: [nx, ny, nz],
                rule: e.to_string(),
            })?
        };
        Ok(Volume {
            data,
            spacing,
            origin,
        })
    }

    /// Dimensions `[nx, ny, nz]`.
    pub fn dims(&self) -> [usize; 3] {
        let (nz, ny, nx) = self.data.dim();
        [nx, ny, nz]
    }

    /// Number of voxels.
    pub fn len(&self) -> usize {
        self.data.len()
    }

    /// Always false: a volume has at least one voxel.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Voxel spacing (x, y, z).
    pub fn spacing(&self) -> DVec3 {
        self.spacing
    }

    /// World position of the centre of voxel (0, 0, 0).
    pub fn origin(&self) -> DVec3 {
        self.origin
    }

    /// Sets the spacing (finite, > 0).
    pub fn set_spacing(&mut self, spacing: DVec3) -> Result<()> {
        check_spacing(spacing)?;
        self.spacing = spacing;
        Ok(())
    }

    /// Sets the origin (finite).
    pub fn set_origin(&mut self, origin: DVec3) -> Result<()> {
        check_origin(origin)?;
        self.origin = origin;
        Ok(())
    }

    /// The values, indexed `[z, y, x]`, standard (C) layout.
    pub fn data(&self) -> ArrayView3<'_, T> {
        self.data.view()
    }

    /// The values as one slice, x fastest: index `x + nx * (y + ny * z)`.
    pub fn as_slice(&self) -> &[T] {
        // The constructor guarantees standard layout.
        self.data
            .as_slice()
            .expect("volume data is kept in standard layout")
    }

    /// Mutable access to the values, indexed `[z, y, x]`.
    pub fn data_mut(&mut self) -> ndarray::ArrayViewMut3<'_, T> {
        self.data.view_mut()
    }

    /// The underlying array, indexed `[z, y, x]`.
    pub fn into_data(self) -> Array3<T> {
        self.data
    }

    /// The value at voxel `(x, y, z)`, or `None` outside the volume.
    pub fn get(&self, x: i64, y: i64, z: i64) -> Option<&T> {
        if x < 0 || y < 0 || z < 0 {
            return None;
        }
        self.data.get([z as usize, y as usize, x as usize])
    }

    /// World position of the centre of voxel `(x, y, z)` (any real voxel coordinates).
    pub fn voxel_to_world(&self, voxel: DVec3) -> DVec3 {
        self.origin + self.spacing * voxel
    }

    /// Voxel coordinates of a world point (inverse of [`Volume::voxel_to_world`]).
    pub fn world_to_voxel(&self, world: DVec3) -> DVec3 {
        (world - self.origin) / self.spacing
    }

    /// [`Volume::map`] checked first against the memory available
    /// ([`crate::io::check_memory`]): the conversion every reader-facing path uses, so a
    /// volume that fits and its converted copy that does not is a clear error, never an
    /// abort in the allocator.
    pub fn try_map<U, F>(&self, f: F) -> Result<Volume<U>>
    where
        T: Sync,
        U: Send,
        F: Fn(&T) -> U + Sync + Send,
    {
        crate::io::check_memory(self.dims(), std::mem::size_of::<U>().max(1))?;
        Ok(self.map(f))
    }

    /// A volume of the same geometry with every value mapped by `f`.
    pub fn map<U, F>(&self, f: F) -> Volume<U>
    where
        T: Sync,
        U: Send,
        F: Fn(&T) -> U + Sync + Send,
    {
        Volume {
            data: Zip::from(&self.data).par_map_collect(f),
            spacing: self.spacing,
            origin: self.origin,
        }
    }
}

impl<T: PartialOrd + Sync> Volume<T> {
    /// Segmentation by threshold (theory §1): a voxel is object iff its value is `>= t`.
    pub fn threshold(&self, t: T) -> BinaryVolume {
        self.map(|v| *v >= t)
    }
}

impl<T: Copy + Into<f64> + Sync> Volume<T> {
    /// The smallest and largest finite value ([`crate::finite_range`]: NaN and ±inf voxels
    /// are skipped, the one rule every threshold default uses); a volume with no finite
    /// value gives `(NaN, NaN)`.
    pub fn min_max(&self) -> (f64, f64) {
        crate::finite_range(self.as_slice().iter().map(|&v| v.into()))
    }

    /// The volume scaled linearly to [0, 1]: `(v − min) / (max − min)` over the finite
    /// range (a constant volume maps to all zeros; +inf maps to 1, −inf to 0, NaN stays
    /// NaN), as the thesis scaled values before thresholding (theory §1).
    pub fn normalized(&self) -> Volume<f32> {
        let (lo, hi) = self.min_max();
        let range = hi - lo;
        let scale = if range > 0.0 { 1.0 / range } else { 0.0 };
        self.map(|&v| ((v.into() - lo) * scale).clamp(0.0, 1.0) as f32)
    }
}

impl BinaryVolume {
    /// Whether voxel `(x, y, z)` is object; voxels outside the volume are background.
    #[inline]
    pub fn is_object(&self, x: i64, y: i64, z: i64) -> bool {
        self.get(x, y, z).copied().unwrap_or(false)
    }

    /// Number of object voxels.
    pub fn count(&self) -> usize {
        self.as_slice().iter().filter(|&&b| b).count()
    }

    /// Number of surfels: (object, background) face-adjacent voxel pairs, counting the
    /// outside of the volume as background — a brute-force count the tracker must match.
    pub fn count_surfels(&self) -> usize {
        let [nx, ny, nz] = self.dims();
        let mut n = 0usize;
        for z in 0..nz as i64 {
            for y in 0..ny as i64 {
                for x in 0..nx as i64 {
                    if self.is_object(x, y, z) {
                        for (dx, dy, dz) in [
                            (1, 0, 0),
                            (-1, 0, 0),
                            (0, 1, 0),
                            (0, -1, 0),
                            (0, 0, 1),
                            (0, 0, -1),
                        ] {
                            if !self.is_object(x + dx, y + dy, z + dz) {
                                n += 1;
                            }
                        }
                    }
                }
            }
        }
        n
    }
}

impl<T: Clone + Default> Volume<T> {
    /// A volume of dimensions `[nx, ny, nz]` filled with `T::default()`, unit spacing.
    pub fn zeros(dims: [usize; 3]) -> Result<Self> {
        let [nx, ny, nz] = dims;
        crate::io::check_memory(dims, std::mem::size_of::<T>().max(1))?;
        Volume::new(Array3::from_elem((nz, ny, nx), T::default()))
    }
}
