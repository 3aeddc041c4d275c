//! Headerless raw volumes, with the geometry given by the caller or by a JSON sidecar
//! (`name.raw` + `name.json`: `{"dims":[x,y,z],"dtype":"uint8","spacing":[..],
//! "byte_order":"little"}`, x varying fastest).

use super::voxel::{AnyVolume, ByteOrder, Voxel, VoxelType};
use crate::error::{Result, SurfaceError};
use crate::volume::Volume;
use glam::DVec3;
use std::io::Read;
use std::path::{Path, PathBuf};

/// Bytes after the data that a reader counts to report a wrong size, at most: past this
/// the error says "at least" (a stream such as `/dev/zero` or a gzip bomb never ends).
pub const MAX_TRAILING_COUNT: u64 = 64 << 20;

/// Largest JSON sidecar read, in bytes: a sidecar holds four short fields.
pub const MAX_SIDECAR_BYTES: u64 = 1 << 20;

/// Reads exactly `expected` bytes from `r` into a fallibly allocated buffer: fewer is
/// [`SurfaceError::Truncated`], more is [`SurfaceError::WrongSize`] with the bytes really
/// found (counted up to [`MAX_TRAILING_COUNT`] past the data).
pub(crate) fn read_exact_len(
    mut r: impl Read,
    expected: u64,
    what: &str,
    path: &Path,
) -> Result<Vec<u8>> {
    let len = usize::try_from(expected).map_err(|_| {
        SurfaceError::Resource(luz_io::IoError::SizeOverflow {
            what: what.to_string(),
            count: expected as u128,
            element_bytes: 1,
        })
    })?;
    let mut buf = luz_io::try_with_capacity(&format!("{what}: voxel data"), len)?;
    (&mut r)
        .take(expected)
        .read_to_end(&mut buf)
        .map_err(|e| SurfaceError::io(path, e))?;
    if (buf.len() as u64) < expected {
        return Err(SurfaceError::Truncated {
            what: what.to_string(),
            expected,
            found: buf.len() as u64,
        });
    }
    let extra = std::io::copy(&mut r.take(MAX_TRAILING_COUNT + 1), &mut std::io::sink())
        .map_err(|e| SurfaceError::io(path, e))?;
    if extra > 0 {
        let at_least = extra > MAX_TRAILING_COUNT;
        return Err(SurfaceError::WrongSize {
            what: what.to_string(),
            expected,
            found: expected + extra.min(MAX_TRAILING_COUNT),
            at_least,
        });
    }
    Ok(buf)
}

/// Bytes needed by `dims` voxels of type `t`, after the memory check for a reader that
/// holds `copies` buffers of them at once (2: the file's bytes and the decoded voxels; 1:
/// [`read_voxels`], which decodes as it reads).
pub(crate) fn volume_bytes(dims: [usize; 3], t: VoxelType, copies: usize) -> Result<u64> {
    super::check_memory_times(dims, t.size(), copies)?;
    Ok(dims.iter().map(|&d| d as u64).product::<u64>() * t.size() as u64)
}

/// Bytes a streaming read decodes at a time.
const STREAM_BLOCK: usize = 1 << 20;

/// Reads exactly the voxels of `dims` (type `T`, byte order `order`, x fastest) from `r`,
/// decoding them block by block as they come, so the file's bytes are never held whole:
/// the reader's peak is the volume plus one block. Fewer bytes is
/// [`SurfaceError::Truncated`], more is [`SurfaceError::WrongSize`] (as [`read_exact_len`]).
pub(crate) fn read_voxels<T: Voxel>(
    mut r: impl Read,
    dims: [usize; 3],
    order: ByteOrder,
    (spacing, origin): (DVec3, DVec3),
    what: &str,
    path: &Path,
) -> Result<Volume<T>> {
    let size = T::TYPE.size();
    let expected = volume_bytes(dims, T::TYPE, 1)?;
    let count = (expected / size as u64) as usize;
    let mut values: Vec<T> = luz_io::try_with_capacity(&format!("{what}: voxels"), count)?;
    let mut block = vec![0u8; STREAM_BLOCK - STREAM_BLOCK % size];
    let mut filled = 0usize;
    while values.len() < count {
        let want = ((count - values.len()) * size).min(block.len());
        let n = r
            .read(&mut block[filled..want])
            .map_err(|e| SurfaceError::io(path, e))?;
        if n == 0 {
            return Err(SurfaceError::Truncated {
                what: what.to_string(),
                expected,
                found: (values.len() * size + filled) as u64,
            });
        }
        filled += n;
        let whole = filled - filled % size;
        values.extend(
            block[..whole]
                .chunks_exact(size)
                .map(|c| T::decode(c, order)),
        );
        block.copy_within(whole..filled, 0);
        filled -= whole;
    }
    let extra = std::io::copy(&mut r.take(MAX_TRAILING_COUNT + 1), &mut std::io::sink())
        .map_err(|e| SurfaceError::io(path, e))?;
    if extra > 0 {
        return Err(SurfaceError::WrongSize {
            what: what.to_string(),
            expected,
            found: expected + extra.min(MAX_TRAILING_COUNT),
            at_least: extra > MAX_TRAILING_COUNT,
        });
    }
    let [nx, ny, nz] = dims;
    let data = ndarray::Array3::from_shape_vec((nz, ny, nx), values).map_err(|e| {
        SurfaceError::BadDims {
            dims,
            rule: e.to_string(),
        }
    })?;
    Volume::with_geometry(data, spacing, origin)
}

/// [`read_voxels`] for the voxel type `t`.
pub(crate) fn read_any(
    r: impl Read,
    t: VoxelType,
    dims: [usize; 3],
    order: ByteOrder,
    geometry: (DVec3, DVec3),
    what: &str,
    path: &Path,
) -> Result<AnyVolume> {
    Ok(match t {
        VoxelType::U8 => AnyVolume::U8(read_voxels(r, dims, order, geometry, what, path)?),
        VoxelType::U16 => AnyVolume::U16(read_voxels(r, dims, order, geometry, what, path)?),
        VoxelType::I16 => AnyVolume::I16(read_voxels(r, dims, order, geometry, what, path)?),
        VoxelType::F32 => AnyVolume::F32(read_voxels(r, dims, order, geometry, what, path)?),
        VoxelType::F64 => AnyVolume::F64(read_voxels(r, dims, order, geometry, what, path)?),
    })
}

/// Reads a headerless raw volume of `dims` voxels of type `t` (x fastest) with the given
/// byte order and spacing; the origin is the centre of voxel (0, 0, 0) at world zero. The
/// file size must be exactly `nx·ny·nz·size`.
pub fn read_raw(
    path: impl AsRef<Path>,
    dims: [usize; 3],
    t: VoxelType,
    order: ByteOrder,
    spacing: DVec3,
) -> Result<AnyVolume> {
    let path = path.as_ref();
    crate::volume::check_spacing(spacing)?;
    let expected = volume_bytes(dims, t, 1)?;
    let f = luz_io::open(path)?;
    check_size(&f, path, expected)?;
    let what = path.display().to_string();
    read_any(f, t, dims, order, (spacing, DVec3::ZERO), &what, path)
}

/// The open raw file `f` at `path` holds exactly `expected` bytes: fewer is
/// [`SurfaceError::Truncated`], more is [`SurfaceError::WrongSize`].
pub(crate) fn check_size(f: &std::fs::File, path: &Path, expected: u64) -> Result<()> {
    let found = f.metadata().map_err(|e| SurfaceError::io(path, e))?.len();
    let what = path.display().to_string();
    if found < expected {
        return Err(SurfaceError::Truncated {
            what,
            expected,
            found,
        });
    }
    if found > expected {
        return Err(SurfaceError::WrongSize {
            what,
            expected,
            found,
            at_least: false,
        });
    }
    Ok(())
}

/// The sidecar path of a raw file: same base name, `.json` extension.
pub fn sidecar_path(raw: impl AsRef<Path>) -> PathBuf {
    raw.as_ref().with_extension("json")
}

/// Reads a raw volume whose geometry is in the JSON sidecar next to it (module docs).
/// `spacing` defaults to 1, `byte_order` to little.
pub fn read_raw_with_sidecar(path: impl AsRef<Path>) -> Result<AnyVolume> {
    let path = path.as_ref();
    let (dims, t, order, spacing) = read_sidecar(path)?;
    read_raw(path, dims, t, order, spacing)
}

/// What the JSON sidecar of the raw file `path` says: dims (x, y, z), voxel type, byte
/// order and spacing (module docs).
pub(crate) fn read_sidecar(path: &Path) -> Result<([usize; 3], VoxelType, ByteOrder, DVec3)> {
    luz_io::check_input_file(path)?;
    let side = sidecar_path(path);
    let what = side.display().to_string();
    let mut text = String::new();
    luz_io::open(&side)?
        .take(MAX_SIDECAR_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(|e| SurfaceError::io(&side, e))?;
    if text.len() as u64 > MAX_SIDECAR_BYTES {
        return Err(SurfaceError::OverLimit {
            what: what.clone(),
            field: "sidecar size",
            value: format!("more than {MAX_SIDECAR_BYTES} bytes"),
            limit: format!("{MAX_SIDECAR_BYTES} bytes"),
            reason: "a sidecar holds dims, dtype, spacing and byte_order only",
        });
    }
    let json: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| SurfaceError::BadHeader {
            what: what.clone(),
            reason: e.to_string(),
        })?;
    let bad = |reason: &str| SurfaceError::BadHeader {
        what: what.clone(),
        reason: reason.to_string(),
    };
    let dims_v = json
        .get("dims")
        .and_then(|d| d.as_array())
        .ok_or_else(|| bad("missing \"dims\": [x, y, z]"))?;
    if dims_v.len() != 3 {
        return Err(bad("\"dims\" must have 3 entries"));
    }
    let mut dims = [0usize; 3];
    for (d, v) in dims.iter_mut().zip(dims_v) {
        *d = v
            .as_u64()
            .and_then(|x| usize::try_from(x).ok())
            .ok_or_else(|| bad("\"dims\" entries must be non-negative integers"))?;
    }
    let t = VoxelType::parse(
        json.get("dtype")
            .and_then(|d| d.as_str())
            .ok_or_else(|| bad("missing \"dtype\" string"))?,
    )?;
    let spacing = match json.get("spacing") {
        None => DVec3::ONE,
        Some(s) => {
            let a = s
                .as_array()
                .filter(|a| a.len() == 3)
                .ok_or_else(|| bad("\"spacing\" must be [sx, sy, sz]"))?;
            let f: Vec<f64> = a.iter().filter_map(|x| x.as_f64()).collect();
            if f.len() != 3 {
                return Err(bad("\"spacing\" entries must be numbers"));
            }
            DVec3::new(f[0], f[1], f[2])
        }
    };
    let order = match json.get("byte_order").and_then(|b| b.as_str()) {
        None => ByteOrder::Little,
        Some(s) => ByteOrder::parse(s)?,
    };
    Ok((dims, t, order, spacing))
}

/// Writes a volume's values as headerless raw data (x fastest), atomically.
pub fn write_raw<T: Voxel>(path: impl AsRef<Path>, v: &Volume<T>, order: ByteOrder) -> Result<()> {
    let path = path.as_ref();
    Ok(luz_io::write_with(path, |w| write_voxels(w, v, order))?)
}

/// Writes raw data plus its JSON sidecar (dims, dtype, spacing, byte_order), each
/// atomically; the data first, so a sidecar never describes missing data.
pub fn write_raw_with_sidecar<T: Voxel>(
    path: impl AsRef<Path>,
    v: &Volume<T>,
    order: ByteOrder,
) -> Result<()> {
    let path = path.as_ref();
    write_raw(path, v, order)?;
    let s = v.spacing();
    let json = serde_json::json!({
        "dims": v.dims(),
        "dtype": T::TYPE.name(),
        "spacing": [s.x, s.y, s.z],
        "byte_order": match order { ByteOrder::Little => "little", ByteOrder::Big => "big" },
    });
    let side = sidecar_path(path);
    Ok(luz_io::write_bytes(&side, format!("{json}\n").as_bytes())?)
}

/// Streams a volume's values (x fastest) to `w` in blocks, without a copy of the volume.
pub(crate) fn write_voxels<T: Voxel>(
    w: &mut impl std::io::Write,
    v: &Volume<T>,
    order: ByteOrder,
) -> std::io::Result<()> {
    let mut block = Vec::with_capacity(1 << 16);
    for chunk in v.as_slice().chunks((1 << 16) / T::TYPE.size()) {
        block.clear();
        for &x in chunk {
            x.encode(order, &mut block);
        }
        w.write_all(&block)?;
    }
    Ok(())
}
