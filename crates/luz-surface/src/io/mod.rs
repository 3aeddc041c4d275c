//! Reading and writing volumes (raw with JSON sidecar, NRRD; MetaImage, VTK ImageData,
//! NIfTI and DICOM read) and meshes (OBJ, PLY, binary glTF).

mod dicom;
mod gltf;
mod in_place;
mod mesh;
mod metaimage;
mod nifti;
mod nrrd;
mod raw;
mod voxel;
mod vti;

pub use dicom::{
    MAX_DICOM_FILES, MAX_DICOM_ROWS, SLICE_GAP_TOLERANCE, read_dicom_file, read_dicom_series,
};
pub use gltf::write_glb;
pub use in_place::VoxelFile;
pub use mesh::{PlyFormat, write_mesh, write_obj, write_ply};
pub use metaimage::{MAX_MHA_HEADER_BYTES, MAX_MHA_HEADER_SIZE, read_metaimage};
pub use nifti::{MAX_NIFTI_VOX_OFFSET, NiftiOrientation, read_nifti, read_nifti_orientation};
pub use nrrd::{
    MAX_BYTE_SKIP, MAX_HEADER_LINE_BYTES, MAX_HEADER_LINES, MAX_LINE_SKIP, NrrdEncoding, read_nrrd,
    write_nrrd,
};
pub use raw::{
    MAX_SIDECAR_BYTES, MAX_TRAILING_COUNT, read_raw, read_raw_with_sidecar, sidecar_path,
    write_raw, write_raw_with_sidecar,
};
pub use voxel::{AnyVolume, ByteOrder, Voxel, VoxelType};
pub use vti::{MAX_VTI_BYTES, read_vti};

use crate::error::{Result, SurfaceError};
use std::path::Path;

/// The volume formats [`read_volume`] reads, in words, for help texts and documentation:
/// the one list the tool's `--help` and the README quote.
pub const VOLUME_FORMATS: &str = "NRRD (.nrrd, .nhdr), MetaImage (.mha, .mhd), VTK ImageData \
(.vti), NIfTI-1/2 (.nii, .nii.gz), DICOM (a .dcm/.dicom file, single or multi-frame, or a \
folder holding one series), or raw voxels with a JSON sidecar (NAME.json)";

/// Reads a volume by extension: `.nrrd`/`.nhdr` as NRRD, `.mha`/`.mhd` as MetaImage,
/// `.vti` as VTK ImageData, `.nii`/`.nii.gz` as NIfTI, `.dcm`/`.dicom` as one DICOM file
/// (single or multi-frame), a directory as a DICOM series, anything else as raw with a
/// JSON sidecar.
pub fn read_volume(path: impl AsRef<Path>) -> Result<AnyVolume> {
    let path = path.as_ref();
    if path.is_dir() {
        return read_dicom_series(path);
    }
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .as_deref()
    {
        Some("nrrd") | Some("nhdr") => read_nrrd(path),
        Some("mha") | Some("mhd") => read_metaimage(path),
        Some("vti") => read_vti(path),
        Some("nii") => read_nifti(path),
        Some("gz")
            if path
                .to_string_lossy()
                .to_ascii_lowercase()
                .ends_with(".nii.gz") =>
        {
            read_nifti(path)
        }
        Some("dcm") | Some("dicom") => read_dicom_file(path),
        _ => read_raw_with_sidecar(path),
    }
}

/// Fails with [`SurfaceError::TooLarge`] when a volume of `dims` voxels of `bytes_per_voxel` bytes
/// would need more memory than is available (`MemAvailable`, the address-space limit;
/// [`luz_io::available_memory`]), and with [`SurfaceError::BadDims`] when a dimension is zero.
pub fn check_memory(dims: [usize; 3], bytes_per_voxel: usize) -> Result<()> {
    check_memory_times(dims, bytes_per_voxel, 1)
}

/// [`check_memory`] for `copies` buffers of the volume's size alive at once (a reader holds
/// the file's bytes and the decoded voxels).
pub(crate) fn check_memory_times(
    dims: [usize; 3],
    bytes_per_voxel: usize,
    copies: usize,
) -> Result<()> {
    if dims.contains(&0) {
        return Err(SurfaceError::BadDims {
            dims,
            rule: "every dimension must be at least 1".into(),
        });
    }
    let needed = (dims[0] as u128)
        * (dims[1] as u128)
        * (dims[2] as u128)
        * bytes_per_voxel as u128
        * copies as u128;
    let limit = luz_io::available_memory();
    if needed > limit.bytes as u128 {
        return Err(SurfaceError::TooLarge {
            dims,
            bytes_per_voxel,
            needed: u64::try_from(needed).unwrap_or(u64::MAX),
            limit: limit.bytes,
            kind: limit.kind,
        });
    }
    Ok(())
}
