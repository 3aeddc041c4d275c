//! Track the surface of a segmented volume stored as NRRD and write a PLY mesh whose
//! vertices carry GMAN normals (the gradient of the voxels' blob expansion, theory §4).
//!
//! ```sh
//! cargo run --release --example nrrd_to_ply_gman -- [volume.nrrd THRESHOLD] [out.ply]
//! ```
//!
//! Without arguments it converts the shipped "neghip" volume (data/, 64³ uint8) to NRRD
//! first, so the example runs anywhere, then reads that file back as a user's file would be.

use luz::normals::{Gman, NormalEstimator, Source};
use luz::surface::{
    Connectivity, NrrdEncoding, PlyFormat, read_nrrd, read_raw_with_sidecar, track, write_nrrd,
    write_ply,
};
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let out_dir = PathBuf::from("out/examples");
    std::fs::create_dir_all(&out_dir)?;

    // 1. The NRRD file and its threshold: given, or made from the shipped raw volume.
    let (nrrd, threshold) = match args.as_slice() {
        [file, t, ..] => (PathBuf::from(file), t.parse::<f64>()?),
        _ => {
            let raw = concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/data/neghip_64x64x64_uint8.raw"
            );
            let volume = read_raw_with_sidecar(raw)?;
            let path = out_dir.join("neghip.nrrd");
            if let luz::surface::AnyVolume::U8(v) = &volume {
                write_nrrd(&path, v, NrrdEncoding::Gzip, false)?;
            }
            (path, 88.0)
        }
    };
    let ply = args
        .get(2)
        .map_or_else(|| out_dir.join("surface_gman.ply"), PathBuf::from);

    // 2. Read, segment (value ≥ threshold is object) and track every boundary surface.
    let volume = read_nrrd(&nrrd)?;
    let binary = volume.threshold(threshold)?;
    let mesh = track(&binary, Connectivity::Six)?;
    println!(
        "{}: {} quads, {} vertices, {} components",
        nrrd.display(),
        mesh.quads.len(),
        mesh.vertices.len(),
        mesh.components.len()
    );

    // 3. GMAN normals from the gray levels the surface was thresholded from.
    let gray = volume.to_f32()?;
    let source = Source::with_gray(&binary, &gray)?;
    let normals = Gman::thesis()?.estimate(&source, &mesh)?;
    println!(
        "GMAN: {} vertices without a gradient (fallback: {:?})",
        normals.fallbacks, normals.fallback
    );

    // 4. A PLY (binary little-endian) with per-vertex normals, for any mesh viewer.
    write_ply(
        &ply,
        &mesh,
        Some(&normals.normals),
        PlyFormat::BinaryLittleEndian,
    )?;
    println!("wrote {}", ply.display());
    Ok(())
}
