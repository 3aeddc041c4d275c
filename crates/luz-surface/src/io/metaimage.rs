//! MetaImage volumes (ITK's and 3D Slicer's exchange format): `.mha` with the data after
//! the header, `.mhd` with the data in a separate file (`.raw`, or `.zraw` when
//! `CompressedData = True`: zlib).
//!
//! Element types: `MET_UCHAR`, `MET_CHAR`, `MET_USHORT`, `MET_SHORT`, `MET_UINT`,
//! `MET_INT`, `MET_FLOAT`, `MET_DOUBLE`; `MET_CHAR` is kept as int16 and `MET_UINT`/`MET_INT`
//! as float64, both exactly. Geometry: `ElementSpacing` (or `ElementSize`) gives the
//! spacing, `Offset` (or `Origin`/`Position`) the world position of the centre of the first
//! voxel; `TransformMatrix` must be axis-aligned (a diagonal of ±1): the volume keeps
//! spacing and origin only, so a rotated grid is an error that names the matrix.

use super::raw::read_exact_len;
use super::voxel::{AnyVolume, ByteOrder, VoxelType, decode_any};
use crate::error::{Result, SurfaceError};
use crate::volume::Volume;
use glam::DVec3;
use ndarray::Array3;
use std::io::{BufRead, BufReader, Read};
use std::path::Path;

/// Largest MetaImage header read, in bytes (real headers are a few hundred bytes).
pub const MAX_MHA_HEADER_BYTES: usize = 64 << 10;

/// Largest `HeaderSize` of a detached data file (bytes skipped before the data; 1 TiB):
/// the bytes must exist in the file, the bound keeps the arithmetic far from overflow.
pub const MAX_MHA_HEADER_SIZE: i64 = 1 << 40;

/// Voxel types found in files, before they are kept as one of luz's [`VoxelType`]s.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum FileType {
    U8,
    I8,
    U16,
    I16,
    U32,
    I32,
    F32,
    F64,
}

impl FileType {
    /// Bytes per voxel in the file.
    pub(crate) fn size(self) -> usize {
        match self {
            FileType::U8 | FileType::I8 => 1,
            FileType::U16 | FileType::I16 => 2,
            FileType::U32 | FileType::I32 | FileType::F32 => 4,
            FileType::F64 => 8,
        }
    }

    /// The type luz keeps: the same, or the narrowest that holds every value exactly
    /// (int8 → int16, 32-bit integers → float64).
    pub(crate) fn kept(self) -> VoxelType {
        match self {
            FileType::U8 => VoxelType::U8,
            FileType::I8 | FileType::I16 => VoxelType::I16,
            FileType::U16 => VoxelType::U16,
            FileType::F32 => VoxelType::F32,
            FileType::U32 | FileType::I32 | FileType::F64 => VoxelType::F64,
        }
    }

    /// Bytes per voxel while reading: the file's bytes and the kept voxels.
    pub(crate) fn memory_per_voxel(self) -> usize {
        self.size().max(self.kept().size())
    }
}

/// Fails unless `dims` voxels of `t` (the file's bytes and the decoded voxels at once) fit
/// in memory; gives the number of data bytes.
pub(crate) fn file_bytes(dims: [usize; 3], t: FileType) -> Result<u64> {
    super::check_memory_times(dims, t.memory_per_voxel(), 2)?;
    Ok(dims.iter().map(|&d| d as u64).product::<u64>() * t.size() as u64)
}

fn widen<T: Copy, const N: usize>(
    bytes: &[u8],
    order: ByteOrder,
    from: fn([u8; N]) -> T,
    dims: [usize; 3],
) -> Result<Vec<T>> {
    let mut out = luz_io::try_with_capacity("decoded voxels", bytes.len() / N)?;
    out.extend(bytes.chunks_exact(N).map(|c| {
        let mut a = [0u8; N];
        a.copy_from_slice(c);
        if order == ByteOrder::Big {
            a.reverse();
        }
        from(a)
    }));
    if out.len() != dims.iter().product::<usize>() {
        return Err(SurfaceError::BadDims {
            dims,
            rule: format!("the data holds {} voxels", out.len()),
        });
    }
    Ok(out)
}

fn shaped<T>(v: Vec<T>, dims: [usize; 3], spacing: DVec3, origin: DVec3) -> Result<Volume<T>> {
    let [nx, ny, nz] = dims;
    let data = Array3::from_shape_vec((nz, ny, nx), v).map_err(|e| SurfaceError::BadDims {
        dims,
        rule: e.to_string(),
    })?;
    Volume::with_geometry(data, spacing, origin)
}

/// Decodes `bytes` (exactly `dims` voxels of file type `t`, x fastest) into the kept type,
/// or into float64 `slope·v + inter` when `scale` is given.
pub(crate) fn decode_file_type(
    bytes: &[u8],
    t: FileType,
    dims: [usize; 3],
    order: ByteOrder,
    spacing: DVec3,
    origin: DVec3,
    scale: Option<(f64, f64)>,
) -> Result<AnyVolume> {
    if let Some((slope, inter)) = scale {
        let v: Vec<f64> = match t {
            FileType::U8 => widen(bytes, order, |a: [u8; 1]| f64::from(a[0]), dims)?,
            FileType::I8 => widen(bytes, order, |a: [u8; 1]| f64::from(a[0] as i8), dims)?,
            FileType::U16 => widen(bytes, order, |a| f64::from(u16::from_le_bytes(a)), dims)?,
            FileType::I16 => widen(bytes, order, |a| f64::from(i16::from_le_bytes(a)), dims)?,
            FileType::U32 => widen(bytes, order, |a| f64::from(u32::from_le_bytes(a)), dims)?,
            FileType::I32 => widen(bytes, order, |a| f64::from(i32::from_le_bytes(a)), dims)?,
            FileType::F32 => widen(bytes, order, |a| f64::from(f32::from_le_bytes(a)), dims)?,
            FileType::F64 => widen(bytes, order, f64::from_le_bytes, dims)?,
        };
        let v = v.into_iter().map(|x| x * slope + inter).collect();
        return Ok(AnyVolume::F64(shaped(v, dims, spacing, origin)?));
    }
    Ok(match t {
        FileType::U8 => decode_any(bytes, VoxelType::U8, dims, order, spacing, origin)?,
        FileType::U16 => decode_any(bytes, VoxelType::U16, dims, order, spacing, origin)?,
        FileType::I16 => decode_any(bytes, VoxelType::I16, dims, order, spacing, origin)?,
        FileType::F32 => decode_any(bytes, VoxelType::F32, dims, order, spacing, origin)?,
        FileType::F64 => decode_any(bytes, VoxelType::F64, dims, order, spacing, origin)?,
        FileType::I8 => AnyVolume::I16(shaped(
            widen(bytes, order, |a: [u8; 1]| i16::from(a[0] as i8), dims)?,
            dims,
            spacing,
            origin,
        )?),
        FileType::U32 => AnyVolume::F64(shaped(
            widen(bytes, order, |a| f64::from(u32::from_le_bytes(a)), dims)?,
            dims,
            spacing,
            origin,
        )?),
        FileType::I32 => AnyVolume::F64(shaped(
            widen(bytes, order, |a| f64::from(i32::from_le_bytes(a)), dims)?,
            dims,
            spacing,
            origin,
        )?),
    })
}

/// Parses `n` numbers of a header field.
pub(crate) fn numbers<const N: usize>(value: &str, field: &str, what: &str) -> Result<[f64; N]> {
    let v: Vec<f64> = value
        .split_whitespace()
        .map(|x| x.parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .ok()
        .filter(|v: &Vec<f64>| v.len() == N && v.iter().all(|x| x.is_finite()))
        .ok_or_else(|| SurfaceError::BadHeader {
            what: what.to_string(),
            reason: format!("{field} {value:?}: expected {N} finite numbers"),
        })?;
    let mut a = [0.0; N];
    a.copy_from_slice(&v);
    Ok(a)
}

/// Checks that a 3×3 direction matrix (row-major) is axis-aligned with unit entries.
pub(crate) fn check_axis_aligned(m: &[f64; 9], field: &str, what: &str) -> Result<()> {
    for i in 0..3 {
        for j in 0..3 {
            let want_zero = i != j;
            let x = m[3 * i + j];
            let ok = if want_zero {
                x.abs() <= 1e-6
            } else {
                (x.abs() - 1.0).abs() <= 1e-6
            };
            if !ok {
                return Err(SurfaceError::BadHeader {
                    what: what.to_string(),
                    reason: format!(
                        "{field} {m:?}: only axis-aligned grids (a diagonal of ±1) are supported; \
                         the volume keeps spacing and origin only"
                    ),
                });
            }
        }
    }
    Ok(())
}

#[derive(Default)]
struct Header {
    ndims: Option<usize>,
    dims: Option<[usize; 3]>,
    dim_count: usize,
    t: Option<FileType>,
    spacing: Option<DVec3>,
    origin: DVec3,
    order: Option<ByteOrder>,
    compressed: bool,
    /// `CompressedDataSize`: bytes of the zlib stream, when the header states them.
    compressed_size: Option<u64>,
    /// How many numbers `ElementSpacing`/`ElementSize` and `Offset` gave.
    spacing_count: usize,
    origin_count: usize,
    header_size: i64,
    data_file: Option<String>,
}

fn element_type(value: &str, what: &str) -> Result<FileType> {
    Ok(match value.trim() {
        "MET_UCHAR" => FileType::U8,
        "MET_CHAR" => FileType::I8,
        "MET_USHORT" => FileType::U16,
        "MET_SHORT" => FileType::I16,
        "MET_UINT" => FileType::U32,
        "MET_INT" => FileType::I32,
        "MET_FLOAT" => FileType::F32,
        "MET_DOUBLE" => FileType::F64,
        other => {
            return Err(SurfaceError::BadHeader {
                what: what.to_string(),
                reason: format!(
                    "ElementType {other:?}: supported are MET_UCHAR, MET_CHAR, MET_USHORT, \
                     MET_SHORT, MET_UINT, MET_INT, MET_FLOAT, MET_DOUBLE"
                ),
            });
        }
    })
}

fn boolean(value: &str, field: &str, what: &str) -> Result<bool> {
    match value.trim().to_ascii_lowercase().as_str() {
        "true" | "1" => Ok(true),
        "false" | "0" => Ok(false),
        _ => Err(SurfaceError::BadHeader {
            what: what.to_string(),
            reason: format!("{field} {value:?}: expected True or False"),
        }),
    }
}

fn parse_field(h: &mut Header, key: &str, value: &str, what: &str) -> Result<()> {
    let bad = |reason: String| SurfaceError::BadHeader {
        what: what.to_string(),
        reason,
    };
    match key {
        "ObjectType" if !value.eq_ignore_ascii_case("image") => {
            return Err(bad(format!(
                "ObjectType {value:?}: only Image is supported"
            )));
        }
        "NDims" => {
            let n: usize = value
                .parse()
                .map_err(|_| bad(format!("NDims {value:?}: expected 2 or 3")))?;
            if !(n == 2 || n == 3) {
                return Err(bad(format!(
                    "NDims {n}: only 2- and 3-dimensional images are supported"
                )));
            }
            h.ndims = Some(n);
        }
        "DimSize" => {
            let s: Vec<usize> = value
                .split_whitespace()
                .map(|x| x.parse::<usize>())
                .collect::<std::result::Result<_, _>>()
                .map_err(|_| bad(format!("DimSize {value:?}: expected non-negative integers")))?;
            h.dim_count = s.len();
            h.dims = match s.as_slice() {
                [x, y] => Some([*x, *y, 1]),
                [x, y, z] => Some([*x, *y, *z]),
                _ => return Err(bad(format!("DimSize {value:?}: expected 2 or 3 sizes"))),
            };
        }
        "ElementType" => h.t = Some(element_type(value, what)?),
        "ElementSpacing" | "ElementSize" if h.spacing.is_none() || key == "ElementSpacing" => {
            h.spacing = Some(vec3(value, key, what)?);
            h.spacing_count = value.split_whitespace().count();
        }
        "Offset" | "Origin" | "Position" => {
            h.origin = vec3(value, key, what)?;
            h.origin_count = value.split_whitespace().count();
        }
        "CompressedDataSize" => {
            h.compressed_size = Some(value.parse().map_err(|_| {
                bad(format!(
                    "CompressedDataSize {value:?}: expected a non-negative integer"
                ))
            })?);
        }
        "TransformMatrix" | "Rotation" | "Orientation" => {
            let n = value.split_whitespace().count();
            if n == 4 {
                let m = numbers::<4>(value, key, what)?;
                check_axis_aligned(
                    &[m[0], m[1], 0.0, m[2], m[3], 0.0, 0.0, 0.0, 1.0],
                    key,
                    what,
                )?;
            } else {
                check_axis_aligned(&numbers::<9>(value, key, what)?, key, what)?;
            }
        }
        "BinaryData" if !boolean(value, key, what)? => {
            return Err(bad(
                "BinaryData False: ASCII MetaImage data is not supported".into(),
            ));
        }
        "BinaryDataByteOrderMSB" | "ElementByteOrderMSB" => {
            h.order = Some(if boolean(value, key, what)? {
                ByteOrder::Big
            } else {
                ByteOrder::Little
            });
        }
        "CompressedData" => h.compressed = boolean(value, key, what)?,
        "ElementNumberOfChannels" if value != "1" => {
            return Err(bad(format!(
                "ElementNumberOfChannels {value}: only scalar images (1 channel) are supported"
            )));
        }
        "HeaderSize" => {
            h.header_size = value
                .parse()
                .map_err(|_| bad(format!("HeaderSize {value:?}: expected an integer")))?;
            if h.header_size < -1 {
                return Err(bad(format!(
                    "HeaderSize {value}: must be -1 or non-negative"
                )));
            }
            if h.header_size > MAX_MHA_HEADER_SIZE {
                return Err(SurfaceError::OverLimit {
                    what: what.to_string(),
                    field: "HeaderSize",
                    value: value.to_string(),
                    limit: MAX_MHA_HEADER_SIZE.to_string(),
                    reason: "skipped bytes must exist in the file",
                });
            }
        }
        "ElementDataFile" => {
            if value.starts_with("LIST") || value.contains('%') || value.contains(' ') {
                return Err(bad(format!(
                    "ElementDataFile {value:?}: data in several files is not supported"
                )));
            }
            h.data_file = Some(value.to_string());
        }
        _ => {}
    }
    Ok(())
}

fn vec3(value: &str, field: &str, what: &str) -> Result<DVec3> {
    if value.split_whitespace().count() == 2 {
        let [x, y] = numbers::<2>(value, field, what)?;
        return Ok(DVec3::new(
            x,
            y,
            if field == "ElementSpacing" { 1.0 } else { 0.0 },
        ));
    }
    Ok(DVec3::from_array(numbers::<3>(value, field, what)?))
}

/// Reads a MetaImage volume (`.mha`, or `.mhd` with its data file; raw or zlib data).
pub fn read_metaimage(path: impl AsRef<Path>) -> Result<AnyVolume> {
    let path = path.as_ref();
    luz_io::check_input_file(path)?;
    let what = path.display().to_string();
    let mut reader = BufReader::new(luz_io::open(path)?);
    let mut h = Header::default();
    let mut read = 0usize;
    loop {
        let mut raw = Vec::new();
        let n = (&mut reader)
            .take((MAX_MHA_HEADER_BYTES - read) as u64 + 1)
            .read_until(b'\n', &mut raw)
            .map_err(|e| SurfaceError::io(path, e))?;
        read += n;
        if read > MAX_MHA_HEADER_BYTES {
            return Err(SurfaceError::OverLimit {
                what,
                field: "header size",
                value: format!("more than {MAX_MHA_HEADER_BYTES} bytes before ElementDataFile"),
                limit: format!("{MAX_MHA_HEADER_BYTES} bytes"),
                reason: "a MetaImage header holds tens of short fields",
            });
        }
        if n == 0 {
            return Err(SurfaceError::BadHeader {
                what,
                reason: "the header ends without an ElementDataFile field".into(),
            });
        }
        let line = String::from_utf8_lossy(&raw);
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let Some((key, value)) = line.split_once('=') else {
            return Err(SurfaceError::BadHeader {
                what,
                reason: format!(
                    "line {:?} is not `Field = Value`",
                    line.chars().take(80).collect::<String>()
                ),
            });
        };
        let key = key.trim();
        parse_field(&mut h, key, value.trim(), &what)?;
        if key == "ElementDataFile" {
            break;
        }
    }
    let missing = |field: &str| SurfaceError::BadHeader {
        what: what.clone(),
        reason: format!("missing {field} field"),
    };
    let dims = h.dims.ok_or_else(|| missing("DimSize"))?;
    if let Some(n) = h.ndims
        && n != h.dim_count
    {
        return Err(SurfaceError::BadHeader {
            what,
            reason: format!("NDims {n} but DimSize has {} sizes", h.dim_count),
        });
    }
    // Every per-axis field has one number per axis of DimSize.
    for (field, count) in [
        ("ElementSpacing", h.spacing_count),
        ("Offset", h.origin_count),
    ] {
        if count != 0 && count != h.dim_count {
            return Err(SurfaceError::BadHeader {
                what,
                reason: format!(
                    "{field} has {count} numbers but DimSize has {} sizes",
                    h.dim_count
                ),
            });
        }
    }
    let t = h.t.ok_or_else(|| missing("ElementType"))?;
    let spacing = h.spacing.unwrap_or(DVec3::ONE);
    crate::volume::check_spacing(spacing)?;
    crate::volume::check_origin(h.origin)?;
    let expected = file_bytes(dims, t)?;
    let file = h.data_file.unwrap_or_default();
    let (data_path, mut data): (std::path::PathBuf, Box<dyn BufRead>) = if file == "LOCAL" {
        (path.to_path_buf(), Box::new(reader))
    } else {
        let p = path.parent().unwrap_or(Path::new(".")).join(&file);
        let f = luz_io::open(&p)?;
        (p, Box::new(BufReader::new(f)))
    };
    let data_what = data_path.display().to_string();
    let order = h.order.unwrap_or(ByteOrder::Little);
    if h.header_size == -1 {
        if h.compressed {
            return Err(SurfaceError::BadHeader {
                what,
                reason: "HeaderSize -1 is not allowed with CompressedData = True".into(),
            });
        }
        let all = read_exact_tail(data, expected, &data_what, &data_path)?;
        return decode_file_type(&all, t, dims, order, spacing, h.origin, None);
    }
    if h.header_size > 0 {
        let n = h.header_size as u64;
        let skipped = std::io::copy(&mut (&mut data).take(n), &mut std::io::sink())
            .map_err(|e| SurfaceError::io(&data_path, e))?;
        if skipped < n {
            return Err(SurfaceError::Truncated {
                what: format!("{data_what}: HeaderSize {n}"),
                expected: n,
                found: skipped,
            });
        }
    }
    let bytes = if h.compressed {
        match h.compressed_size {
            None => read_exact_len(
                flate2::read::ZlibDecoder::new(data),
                expected,
                &data_what,
                &data_path,
            )?,
            Some(size) => {
                // The stream must be exactly the bytes the header declares.
                let mut z = flate2::read::ZlibDecoder::new((&mut data).take(size));
                let bytes = read_exact_len(&mut z, expected, &data_what, &data_path)?;
                if z.total_in() != size {
                    return Err(SurfaceError::BadHeader {
                        what: data_what,
                        reason: format!(
                            "CompressedDataSize {size}: the zlib stream has {} bytes",
                            z.total_in()
                        ),
                    });
                }
                bytes
            }
        }
    } else {
        read_exact_len(data, expected, &data_what, &data_path)?
    };
    decode_file_type(&bytes, t, dims, order, spacing, h.origin, None)
}

/// The last `expected` bytes of a data file (`HeaderSize = -1`: the data ends the file).
fn read_exact_tail(mut data: impl Read, expected: u64, what: &str, path: &Path) -> Result<Vec<u8>> {
    let len = usize::try_from(expected).unwrap_or(usize::MAX);
    let mut all: Vec<u8> = luz_io::try_with_capacity(&format!("{what}: voxel data"), len)?;
    let mut block = vec![0u8; 1 << 16];
    loop {
        let n = data
            .read(&mut block)
            .map_err(|e| SurfaceError::io(path, e))?;
        if n == 0 {
            break;
        }
        all.extend_from_slice(&block[..n]);
        if all.len() > len.saturating_mul(2) {
            let drop = all.len() - len;
            all.drain(..drop);
        }
    }
    if (all.len() as u64) < expected {
        return Err(SurfaceError::Truncated {
            what: what.to_string(),
            expected,
            found: all.len() as u64,
        });
    }
    Ok(all.split_off(all.len() - len))
}
