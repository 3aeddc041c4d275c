//! The MetaImage, VTK ImageData and NIfTI readers against the reference writers
//! (SimpleITK, VTK, nibabel; `scripts/make-format-test-data.py`): each file holds the same
//! known volume as a raw original with a JSON sidecar, and the reader must give its voxel
//! values bit-exact, its dims, spacing and origin, and the same tracked surface.

use glam::DVec3;
use luz_surface::io::{read_nifti_orientation, read_volume};
use luz_surface::{AnyVolume, Connectivity, track};
use std::path::PathBuf;

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/formats")
        .join(name)
}

/// The original (`ref_<name>.raw`) and its origin from the sidecar (the sidecar reader
/// keeps spacing only; the origin field is read here).
fn original(name: &str) -> (AnyVolume, DVec3) {
    let raw = data(&format!("ref_{name}.raw"));
    let v = read_volume(&raw).unwrap();
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(raw.with_extension("json")).unwrap())
            .unwrap();
    let o: Vec<f64> = json["origin"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    (v, DVec3::new(o[0], o[1], o[2]))
}

fn bits(v: &AnyVolume) -> Vec<u64> {
    v.to_f64()
        .unwrap()
        .as_slice()
        .iter()
        .map(|x| x.to_bits())
        .collect()
}

/// Surfels of the tracked surface at the midpoint threshold (what `luz surface
/// --threshold T --json` counts).
fn surface(v: &AnyVolume) -> (usize, usize, usize) {
    let (lo, hi) = v.min_max();
    let (b, _) = v.segment(Some(0.5 * (lo + hi))).unwrap();
    let m = track(&b, Connectivity::default()).unwrap();
    (m.surfels.len(), m.vertices.len(), m.components.len())
}

fn check(file: &str, reference: &str) {
    let got = read_volume(data(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
    let (want, origin) = original(reference);
    assert_eq!(got.voxel_type(), want.voxel_type(), "{file}: voxel type");
    assert_eq!(got.dims(), [20, 16, 12], "{file}: dims");
    assert_eq!(got.dims(), want.dims(), "{file}: dims");
    assert_eq!(got.spacing(), want.spacing(), "{file}: spacing");
    assert_eq!(
        got.spacing(),
        DVec3::new(0.5, 0.75, 1.25),
        "{file}: spacing"
    );
    assert_eq!(got.origin(), origin, "{file}: origin");
    assert!(bits(&got) == bits(&want), "{file}: voxel values differ");
    let s = surface(&got);
    assert!(s.0 > 0, "{file}: empty surface");
    assert_eq!(s, surface(&want), "{file}: tracked surface");
}

#[test]
fn metaimage_matches_simpleitk() {
    for (file, r) in [
        ("i8.mha", "i8"),
        ("u8.mhd", "u8"),
        ("u16.mhd", "u16"),
        ("i16.mha", "i16"),
        ("i16_z.mha", "i16"),
        ("u32.mha", "u32"),
        ("i32.mha", "i32"),
        ("f32.mha", "f32"),
        ("f64.mhd", "f64"),
    ] {
        check(file, r);
    }
}

#[test]
fn vti_matches_vtk() {
    for (file, r) in [
        ("i16_ascii.vti", "i16"),
        ("u8_binary.vti", "u8"),
        ("f64_binary_zlib.vti", "f64"),
        ("f32_appended.vti", "f32"),
        ("u16_appended_zlib.vti", "u16"),
        ("i32_appended_base64.vti", "i32"),
    ] {
        check(file, r);
    }
}

#[test]
fn nifti_matches_nibabel() {
    for (file, r) in [
        ("i16.nii", "i16"),
        ("f32.nii.gz", "f32"),
        ("u16_nifti2.nii", "u16"),
        ("u8_scaled.nii", "u8_scaled"),
    ] {
        check(file, r);
    }
}

#[test]
fn nifti_orientation_is_reported() {
    let o = read_nifti_orientation(data("f32.nii.gz")).unwrap();
    assert_eq!(o.version, 1);
    assert!(o.sform_code > 0, "{o:?}");
    assert_eq!(o.source, "sform");
    assert_eq!(o.affine[0], [0.5, 0.0, 0.0, -3.0]);
    assert_eq!(o.affine[1], [0.0, 0.75, 0.0, 2.5]);
    assert_eq!(o.affine[2], [0.0, 0.0, 1.25, 10.0]);
    let o2 = read_nifti_orientation(data("u16_nifti2.nii")).unwrap();
    assert_eq!(o2.version, 2);
    assert_eq!(o2.affine, o.affine);
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("luz-surface-formats-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

#[test]
fn nifti_qform_gives_the_same_geometry_and_oblique_is_refused() {
    let orig = std::fs::read(data("i16.nii")).unwrap();
    let mut b = orig.clone();
    b[252..254].copy_from_slice(&1i16.to_le_bytes()); // qform_code scanner
    b[254..256].copy_from_slice(&0i16.to_le_bytes()); // sform_code unknown
    let p = tmp("qform.nii");
    std::fs::write(&p, &b).unwrap();
    let o = read_nifti_orientation(&p).unwrap();
    assert_eq!(o.source, "qform");
    let (want, origin) = original("i16");
    let got = read_volume(&p).unwrap();
    assert_eq!(got.origin(), origin);
    assert_eq!(got.spacing(), want.spacing());
    assert!(bits(&got) == bits(&want));
    let mut b = orig;
    b[284..288].copy_from_slice(&0.3f32.to_le_bytes()); // srow_x[1]: a sheared grid
    let p = tmp("oblique.nii");
    std::fs::write(&p, &b).unwrap();
    let e = read_volume(&p).unwrap_err().to_string();
    assert!(e.contains("oblique.nii") && e.contains("affine"), "{e}");
}

#[test]
fn metaimage_big_endian_and_rotation() {
    let (want, _) = original("i16");
    let raw = std::fs::read(data("ref_i16.raw")).unwrap();
    let be: Vec<u8> = raw.chunks(2).flat_map(|c| [c[1], c[0]]).collect();
    let p = tmp("be.mha");
    let mut f =
        b"ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = True\n\
        TransformMatrix = 1 0 0 0 -1 0 0 0 1\nOffset = -3 2.5 10\nElementSpacing = 0.5 0.75 1.25\n\
        DimSize = 20 16 12\nElementType = MET_SHORT\nElementDataFile = LOCAL\n"
            .to_vec();
    f.extend_from_slice(&be);
    std::fs::write(&p, &f).unwrap();
    let got = read_volume(&p).unwrap();
    assert!(bits(&got) == bits(&want));
    let text = String::from_utf8_lossy(&f[..300]).replace("1 0 0 0 -1 0", "0.8 0.6 0 -0.6 0.8 0");
    let mut g = text.into_bytes();
    g.extend_from_slice(&f[300..]);
    std::fs::write(&p, &g).unwrap();
    let e = read_volume(&p).unwrap_err().to_string();
    assert!(e.contains("be.mha") && e.contains("TransformMatrix"), "{e}");
}
