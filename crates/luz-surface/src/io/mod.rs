//! Reading and writing volumes (raw with JSON sidecar, NRRD) and meshes (OBJ, PLY).

mod mesh;
mod nrrd;
mod raw;
mod voxel;

pub use mesh::{PlyFormat, write_mesh, write_obj, write_ply};
pub use nrrd::{NrrdEncoding, read_nrrd, write_nrrd};
pub use raw::{read_raw, read_raw_with_sidecar, sidecar_path, write_raw, write_raw_with_sidecar};
pub use voxel::{AnyVolume, ByteOrder, Voxel, VoxelType};

use crate::error::{Result, SurfaceError};
use std::path::Path;

/// Reads a volume by extension: `.nrrd`/`.nhdr` as NRRD, anything else as raw with a JSON
/// sidecar.
pub fn read_volume(path: impl AsRef<Path>) -> Result<AnyVolume> {
    let path = path.as_ref();
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .as_deref()
    {
        Some("nrrd") | Some("nhdr") => read_nrrd(path),
        _ => read_raw_with_sidecar(path),
    }
}

/// Fails with [`SurfaceError::TooLarge`] when a volume of `dims` voxels of `bytes_per_voxel` bytes
/// would need more memory than the machine has (or than the address space allows), and
/// with [`SurfaceError::BadDims`] when a dimension is zero.
pub fn check_memory(dims: [usize; 3], bytes_per_voxel: usize) -> Result<()> {
    if dims.contains(&0) {
        return Err(SurfaceError::BadDims {
            dims,
            rule: "every dimension must be at least 1".into(),
        });
    }
    let needed =
        (dims[0] as u128) * (dims[1] as u128) * (dims[2] as u128) * bytes_per_voxel as u128;
    let limit = memory_limit();
    if needed > limit as u128 {
        return Err(SurfaceError::TooLarge {
            dims,
            bytes_per_voxel,
            needed: u64::try_from(needed).unwrap_or(u64::MAX),
            limit,
        });
    }
    Ok(())
}

/// Physical memory from /proc/meminfo where available, else the address-space bound.
fn memory_limit() -> u64 {
    let addr = isize::MAX as u64;
    let phys = std::fs::read_to_string("/proc/meminfo").ok().and_then(|s| {
        s.lines()
            .find(|l| l.starts_with("MemTotal:"))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|kb| kb.parse::<u64>().ok())
            .map(|kb| kb.saturating_mul(1024))
    });
    phys.map_or(addr, |p| p.min(addr))
}
