//! Voxel types of files: [`VoxelType`], [`ByteOrder`], the [`Voxel`] trait and
//! [`AnyVolume`], a volume of whichever type a file held.

use crate::error::{Result, SurfaceError};
use crate::volume::{BinaryVolume, Volume};
use glam::DVec3;
use ndarray::Array3;

/// Scalar voxel types of raw and NRRD files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VoxelType {
    /// Unsigned 8-bit.
    U8,
    /// Unsigned 16-bit.
    U16,
    /// Signed 16-bit.
    I16,
    /// 32-bit float.
    F32,
    /// 64-bit float.
    F64,
}

impl VoxelType {
    /// Bytes per voxel.
    pub fn size(self) -> usize {
        match self {
            VoxelType::U8 => 1,
            VoxelType::U16 | VoxelType::I16 => 2,
            VoxelType::F32 => 4,
            VoxelType::F64 => 8,
        }
    }

    /// Parses a type name: the sidecar spellings (`uint8`, `uint16`, `int16`, `float32`,
    /// `float64`), numpy codes (`u1`, `<u2`, `>i2`, `f4`, …), and the NRRD spellings
    /// (`uchar`, `unsigned char`, `ushort`, `short`, `float`, `double`, …).
    pub fn parse(name: &str) -> Result<Self> {
        let n = name.trim().to_ascii_lowercase();
        let n = n.trim_start_matches(['<', '>', '=', '|']);
        Ok(match n {
            "uint8" | "u8" | "u1" | "uchar" | "unsigned char" | "uint8_t" => VoxelType::U8,
            "uint16" | "u16" | "u2" | "ushort" | "unsigned short" | "unsigned short int"
            | "uint16_t" => VoxelType::U16,
            "int16" | "i16" | "i2" | "short" | "short int" | "signed short"
            | "signed short int" | "int16_t" => VoxelType::I16,
            "float32" | "f32" | "f4" | "float" => VoxelType::F32,
            "float64" | "f64" | "f8" | "double" => VoxelType::F64,
            _ => {
                return Err(SurfaceError::UnknownType {
                    name: name.to_string(),
                });
            }
        })
    }

    /// The sidecar / numpy-style name (`uint8`, `uint16`, `int16`, `float32`, `float64`).
    pub fn name(self) -> &'static str {
        match self {
            VoxelType::U8 => "uint8",
            VoxelType::U16 => "uint16",
            VoxelType::I16 => "int16",
            VoxelType::F32 => "float32",
            VoxelType::F64 => "float64",
        }
    }

    /// The NRRD `type:` spelling.
    pub fn nrrd_name(self) -> &'static str {
        match self {
            VoxelType::U8 => "uint8",
            VoxelType::U16 => "uint16",
            VoxelType::I16 => "int16",
            VoxelType::F32 => "float",
            VoxelType::F64 => "double",
        }
    }
}

/// Byte order of multi-byte voxels in a file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum ByteOrder {
    /// Least significant byte first (x86, the default).
    #[default]
    Little,
    /// Most significant byte first.
    Big,
}

impl ByteOrder {
    /// Parses `little`/`big` (also `le`/`be`); `n/a` (single-byte data) means little.
    pub fn parse(s: &str) -> Result<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "little" | "le" | "n/a" | "" => Ok(ByteOrder::Little),
            "big" | "be" => Ok(ByteOrder::Big),
            other => Err(SurfaceError::BadParameter {
                name: "byte order",
                value: other.to_string(),
                rule: "must be little or big",
            }),
        }
    }
}

/// A scalar type that can be read from and written to files.
pub trait Voxel: Copy + Send + Sync + PartialOrd + Into<f64> + 'static {
    /// Its file type.
    const TYPE: VoxelType;
    /// Decodes one voxel from `TYPE.size()` bytes.
    fn decode(bytes: &[u8], order: ByteOrder) -> Self;
    /// Appends the voxel's bytes.
    fn encode(self, order: ByteOrder, out: &mut Vec<u8>);
    /// Wraps a volume of this type.
    fn wrap(v: Volume<Self>) -> AnyVolume;
}

macro_rules! voxel_impl {
    ($t:ty, $vt:ident, $n:expr) => {
        impl Voxel for $t {
            const TYPE: VoxelType = VoxelType::$vt;
            fn decode(bytes: &[u8], order: ByteOrder) -> Self {
                let mut b = [0u8; $n];
                b.copy_from_slice(&bytes[..$n]);
                match order {
                    ByteOrder::Little => <$t>::from_le_bytes(b),
                    ByteOrder::Big => <$t>::from_be_bytes(b),
                }
            }
            fn encode(self, order: ByteOrder, out: &mut Vec<u8>) {
                match order {
                    ByteOrder::Little => out.extend_from_slice(&self.to_le_bytes()),
                    ByteOrder::Big => out.extend_from_slice(&self.to_be_bytes()),
                }
            }
            fn wrap(v: Volume<Self>) -> AnyVolume {
                AnyVolume::$vt(v)
            }
        }
    };
}
voxel_impl!(u8, U8, 1);
voxel_impl!(u16, U16, 2);
voxel_impl!(i16, I16, 2);
voxel_impl!(f32, F32, 4);
voxel_impl!(f64, F64, 8);

/// A volume of the voxel type a file held.
#[derive(Debug, Clone, PartialEq)]
pub enum AnyVolume {
    /// uint8 voxels.
    U8(Volume<u8>),
    /// uint16 voxels.
    U16(Volume<u16>),
    /// int16 voxels.
    I16(Volume<i16>),
    /// float32 voxels.
    F32(Volume<f32>),
    /// float64 voxels.
    F64(Volume<f64>),
}

macro_rules! each {
    ($self:expr, $v:ident => $e:expr) => {
        match $self {
            AnyVolume::U8($v) => $e,
            AnyVolume::U16($v) => $e,
            AnyVolume::I16($v) => $e,
            AnyVolume::F32($v) => $e,
            AnyVolume::F64($v) => $e,
        }
    };
}

/// A voxel value as f64 (exact for every file type).
fn as_f64<T: Voxel>(x: T) -> f64 {
    x.into()
}

impl AnyVolume {
    /// The voxel type.
    pub fn voxel_type(&self) -> VoxelType {
        match self {
            AnyVolume::U8(_) => VoxelType::U8,
            AnyVolume::U16(_) => VoxelType::U16,
            AnyVolume::I16(_) => VoxelType::I16,
            AnyVolume::F32(_) => VoxelType::F32,
            AnyVolume::F64(_) => VoxelType::F64,
        }
    }

    /// Dimensions `[nx, ny, nz]`.
    pub fn dims(&self) -> [usize; 3] {
        each!(self, v => v.dims())
    }

    /// Spacing (x, y, z).
    pub fn spacing(&self) -> DVec3 {
        each!(self, v => v.spacing())
    }

    /// Origin (world centre of voxel (0, 0, 0)).
    pub fn origin(&self) -> DVec3 {
        each!(self, v => v.origin())
    }

    /// The value of voxel (x, y, z) as f64, or `None` outside the volume.
    pub fn value_at(&self, x: i64, y: i64, z: i64) -> Option<f64> {
        each!(self, v => v.get(x, y, z).map(|&a| as_f64(a)))
    }

    /// Values converted to f64; the copy is checked against the memory available first.
    pub fn to_f64(&self) -> Result<Volume<f64>> {
        each!(self, v => v.try_map(|&x| as_f64(x)))
    }

    /// Values converted to f32 (f64 volumes are rounded); the copy is checked against the
    /// memory available first.
    pub fn to_f32(&self) -> Result<Volume<f32>> {
        each!(self, v => v.try_map(|&x| as_f64(x) as f32))
    }

    /// Thresholding (theory §1): object iff value ≥ `t` (compared in f64); the binary
    /// volume is checked against the memory available first.
    pub fn threshold(&self, t: f64) -> Result<BinaryVolume> {
        each!(self, v => v.try_map(|&x| as_f64(x) >= t))
    }

    /// Segmentation by the luz threshold rule ([`crate::segment`]): object iff value ≥ t,
    /// t = `given` or midway between min and max; returns the binary volume and t.
    pub fn segment(&self, given: Option<f64>) -> Result<(BinaryVolume, f64)> {
        each!(self, v => crate::segment(v, given))
    }

    /// The gray levels normal estimators read, all finite ([`crate::finite_gray`]).
    pub fn finite_gray(&self) -> Result<Volume<f32>> {
        each!(self, v => crate::finite_gray(v))
    }

    /// The smallest and largest finite value ([`crate::finite_range`]).
    pub fn min_max(&self) -> (f64, f64) {
        each!(self, v => v.min_max())
    }

    /// Values scaled linearly to [0, 1] ([`Volume::normalized`]); the copy is checked
    /// against the memory available first.
    pub fn normalized(&self) -> Result<Volume<f32>> {
        crate::io::check_memory(self.dims(), 4)?;
        Ok(each!(self, v => v.normalized()))
    }
}

/// Decodes `bytes` (exactly `dims` voxels of `T`) into a volume.
pub(crate) fn decode_volume<T: Voxel>(
    bytes: &[u8],
    dims: [usize; 3],
    order: ByteOrder,
    spacing: DVec3,
    origin: DVec3,
) -> Result<Volume<T>> {
    let size = T::TYPE.size();
    let mut values: Vec<T> = luz_io::try_with_capacity("decoded voxels", bytes.len() / size)?;
    values.extend(bytes.chunks_exact(size).map(|c| T::decode(c, order)));
    let [nx, ny, nz] = dims;
    let data = Array3::from_shape_vec((nz, ny, nx), values).map_err(|e| SurfaceError::BadDims {
        dims,
        rule: e.to_string(),
    })?;
    Volume::with_geometry(data, spacing, origin)
}

/// Decodes bytes of voxel type `t` into an [`AnyVolume`].
pub(crate) fn decode_any(
    bytes: &[u8],
    t: VoxelType,
    dims: [usize; 3],
    order: ByteOrder,
    spacing: DVec3,
    origin: DVec3,
) -> Result<AnyVolume> {
    Ok(match t {
        VoxelType::U8 => AnyVolume::U8(decode_volume(bytes, dims, order, spacing, origin)?),
        VoxelType::U16 => AnyVolume::U16(decode_volume(bytes, dims, order, spacing, origin)?),
        VoxelType::I16 => AnyVolume::I16(decode_volume(bytes, dims, order, spacing, origin)?),
        VoxelType::F32 => AnyVolume::F32(decode_volume(bytes, dims, order, spacing, origin)?),
        VoxelType::F64 => AnyVolume::F64(decode_volume(bytes, dims, order, spacing, origin)?),
    })
}
