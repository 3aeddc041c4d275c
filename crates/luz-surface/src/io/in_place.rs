//! Volumes read in place, a region at a time: a raw file (with its JSON sidecar) holds its
//! voxels uncompressed at a known place, so a block of it can be read without reading the
//! rest, and a volume larger than memory can be tracked block by block (luz-pipeline's
//! chunked tracking). Each read opens its own handle, so blocks can be read in parallel.

use super::raw::{check_size, read_sidecar};
use super::voxel::{AnyVolume, ByteOrder, Voxel, VoxelType};
use crate::error::{Result, SurfaceError};
use crate::volume::Volume;
use glam::DVec3;
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

/// A volume file whose voxels are read in place, region by region ([`VoxelFile::open`]).
#[derive(Debug, Clone, PartialEq)]
pub struct VoxelFile {
    /// The file holding the voxels (a detached NRRD header's data file).
    pub(crate) path: PathBuf,
    /// Byte offset of voxel (0, 0, 0).
    pub(crate) offset: u64,
    /// Voxels per axis (x, y, z).
    pub(crate) dims: [usize; 3],
    pub(crate) voxel_type: VoxelType,
    pub(crate) order: ByteOrder,
    pub(crate) spacing: DVec3,
    pub(crate) origin: DVec3,
}

impl VoxelFile {
    /// The file at `path` read in place when its format allows it: a raw file with a JSON
    /// sidecar (the format [`super::read_volume`] reads for other extensions), or an NRRD
    /// file (attached `.nrrd` or detached `.nhdr`) with raw encoding and no `line skip`.
    /// `None` for what is read whole (gzip NRRD, MetaImage, VTI, NIfTI, DICOM: compressed
    /// or read as a stream). The data must be exactly what the header gives, as for
    /// [`super::read_volume`].
    pub fn open(path: impl AsRef<Path>) -> Result<Option<VoxelFile>> {
        let path = path.as_ref();
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase());
        let whole = ["mha", "mhd", "vti", "nii", "gz", "dcm", "dicom"];
        if path.is_dir() || ext.as_deref().is_some_and(|e| whole.contains(&e)) {
            return Ok(None);
        }
        let file = if matches!(ext.as_deref(), Some("nrrd" | "nhdr")) {
            match super::nrrd::in_place(path)? {
                Some(file) => file,
                None => return Ok(None),
            }
        } else {
            let (dims, voxel_type, order, spacing) = read_sidecar(path)?;
            crate::volume::check_spacing(spacing)?;
            VoxelFile {
                path: path.to_path_buf(),
                offset: 0,
                dims,
                voxel_type,
                order,
                spacing,
                origin: DVec3::ZERO,
            }
        };
        if file.dims.contains(&0) {
            return Err(SurfaceError::BadDims {
                dims: file.dims,
                rule: "every dimension must be at least 1".into(),
            });
        }
        let what = file.path.display().to_string();
        let voxels = luz_io::bytes_for(&what, &file.dims, file.voxel_type.size())?;
        check_size(&luz_io::open(&file.path)?, &file.path, file.offset + voxels)?;
        Ok(Some(file))
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Voxels per axis (x, y, z).
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// The type of its voxels.
    pub fn voxel_type(&self) -> VoxelType {
        self.voxel_type
    }

    /// Voxel size (x, y, z).
    pub fn spacing(&self) -> DVec3 {
        self.spacing
    }

    /// The world centre of voxel (0, 0, 0).
    pub fn origin(&self) -> DVec3 {
        self.origin
    }

    /// The voxels `lo ..< hi` (x, y, z) as a volume of their own (voxel (0, 0, 0) is `lo`),
    /// read with one seek and read per z slice of the rows `lo.y ..< hi.y`. A region
    /// outside the volume, or empty, is an error naming it; its memory is checked first.
    pub fn read_region(&self, lo: [usize; 3], hi: [usize; 3]) -> Result<AnyVolume> {
        if (0..3).any(|a| lo[a] >= hi[a] || hi[a] > self.dims[a]) {
            return Err(SurfaceError::BadDims {
                dims: self.dims,
                rule: format!("region {lo:?}..{hi:?} (x, y, z) is empty or outside the volume"),
            });
        }
        Ok(match self.voxel_type {
            VoxelType::U8 => AnyVolume::U8(self.region::<u8>(lo, hi)?),
            VoxelType::U16 => AnyVolume::U16(self.region::<u16>(lo, hi)?),
            VoxelType::I16 => AnyVolume::I16(self.region::<i16>(lo, hi)?),
            VoxelType::F32 => AnyVolume::F32(self.region::<f32>(lo, hi)?),
            VoxelType::F64 => AnyVolume::F64(self.region::<f64>(lo, hi)?),
        })
    }

    /// [`VoxelFile::read_region`] of the type `T` the file holds.
    fn region<T: Voxel>(&self, lo: [usize; 3], hi: [usize; 3]) -> Result<Volume<T>> {
        let size = self.voxel_type.size();
        let [nx, ny, _] = self.dims;
        let shape = [0, 1, 2].map(|a| hi[a] - lo[a]);
        crate::io::check_memory(shape, size)?;
        let span = (hi[1] - lo[1]) * nx * size;
        crate::io::check_memory([span, 1, 1], 1)?;
        let mut file = luz_io::open(&self.path)?;
        let mut rows = vec![0u8; span];
        let mut values = Vec::with_capacity(shape.iter().product());
        for z in lo[2]..hi[2] {
            let first = ((z * ny + lo[1]) * nx * size) as u64;
            file.seek(SeekFrom::Start(self.offset + first))
                .and_then(|_| file.read_exact(&mut rows))
                .map_err(|e| SurfaceError::io(&self.path, e))?;
            for row in rows.chunks_exact(nx * size) {
                values.extend(
                    row[lo[0] * size..hi[0] * size]
                        .chunks_exact(size)
                        .map(|c| T::decode(c, self.order)),
                );
            }
        }
        let data = ndarray::Array3::from_shape_vec((shape[2], shape[1], shape[0]), values)
            .map_err(|e| SurfaceError::BadDims {
                dims: shape,
                rule: e.to_string(),
            })?;
        let at = self.spacing * DVec3::new(lo[0] as f64, lo[1] as f64, lo[2] as f64);
        Volume::with_geometry(data, self.spacing, self.origin + at)
    }

    /// The smallest and largest finite value ([`crate::finite_range`]), read one z slice
    /// at a time (NaN, NaN when there is none).
    pub fn finite_range(&self) -> Result<(f64, f64)> {
        let [nx, ny, nz] = self.dims;
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for z in 0..nz {
            let slice = self.read_region([0, 0, z], [nx, ny, z + 1])?;
            let (a, b) = slice.min_max();
            if a <= b {
                lo = lo.min(a);
                hi = hi.max(b);
            }
        }
        Ok(if lo <= hi {
            (lo, hi)
        } else {
            (f64::NAN, f64::NAN)
        })
    }
}
