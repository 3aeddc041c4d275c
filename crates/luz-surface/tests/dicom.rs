//! The DICOM reader against the test data of tests/data/dicom/ (written by pydicom with
//! scripts/make-dicom-test-data.py): the series and the multi-frame file give the raw
//! reference volume bit-exact in Hounsfield units with its spacing; mixed series, uneven
//! spacing and missing tags are errors naming the file and the tag; a real file from
//! pydicom's test set reads; mutated bytes of a slice never panic; limits hold.

use luz_surface::io::{read_dicom_file, read_dicom_series};
use luz_surface::{AnyVolume, SurfaceError, read_raw_with_sidecar, read_volume};
use proptest::prelude::*;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// A hang check, not a speed target: every case reads a file of a few hundred bytes.
/// Generous so that a loaded CI machine (2 cores shared by several jobs) does not trip it:
/// unbounded work (the class this guards against) never returns at all.
const TIME_BOUND: Duration = Duration::from_secs(30);

fn data(p: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/dicom")
        .join(p)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir()
        .join(format!("luz-surface-dicom-{}", std::process::id()))
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn f32_volume(v: AnyVolume) -> luz_surface::Volume<f32> {
    match v {
        AnyVolume::F32(v) => v,
        other => panic!("expected an f32 volume, got {:?}", other.voxel_type()),
    }
}

fn assert_matches_reference(v: AnyVolume) {
    let reference = read_raw_with_sidecar(data("series.raw")).unwrap();
    assert_eq!(reference.dims(), [16, 12, 8]);
    assert_eq!(v.dims(), reference.dims());
    let v = f32_volume(v);
    let r = reference.to_f32().unwrap();
    for (a, b) in v.as_slice().iter().zip(r.as_slice()) {
        assert_eq!(a.to_bits(), b.to_bits());
    }
    let s = v.spacing();
    assert!(
        (s.x - 0.7).abs() < 1e-9 && (s.y - 0.7).abs() < 1e-9,
        "{s:?}"
    );
    assert!((s.z - 1.5).abs() < 1e-9, "{s:?}");
    let o = v.origin();
    assert!(
        (o - glam::DVec3::new(-5.25, -3.85, -20.0)).length() < 1e-9,
        "{o:?}"
    );
}

#[test]
fn series_sorted_by_position_equals_the_reference() {
    assert_matches_reference(read_dicom_series(data("series")).unwrap());
    // Through the dispatch: a directory is a series.
    assert_matches_reference(read_volume(data("series")).unwrap());
}

#[test]
fn multi_frame_file_equals_the_reference() {
    assert_matches_reference(read_dicom_file(data("multiframe.dcm")).unwrap());
    assert_matches_reference(read_volume(data("multiframe.dcm")).unwrap());
}

#[test]
fn the_hu_values_are_rescaled() {
    let v = read_volume(data("series")).unwrap();
    let (min, max) = v.min_max();
    // Air is -1000 ± 20 HU, bone 700 ± 20 HU (stored values are HU + 1024).
    assert!((-1020.0..=-980.0).contains(&min), "{min}");
    assert!((680.0..=720.0).contains(&max), "{max}");
}

#[test]
fn real_ct_slice_from_pydicoms_test_files() {
    let v = read_volume(data("CT_small.dcm")).unwrap();
    assert_eq!(v.dims(), [128, 128, 1]);
    let s = v.spacing();
    assert!(
        (s.x - 0.661468).abs() < 1e-9 && (s.y - 0.661468).abs() < 1e-9,
        "{s:?}"
    );
    // Stored values 128..2191, Rescale Intercept -1024, slope 1.
    assert_eq!(v.min_max(), (128.0 - 1024.0, 2191.0 - 1024.0));
}

fn err_text(r: Result<AnyVolume, SurfaceError>) -> String {
    match r {
        Ok(v) => panic!("expected an error, read {:?}", v.dims()),
        Err(e) => e.to_string(),
    }
}

#[test]
fn mixed_series_names_the_file_and_the_tag() {
    let e = err_text(read_dicom_series(data("mixed_series")));
    assert!(
        e.contains("s3.dcm") && e.contains("Series Instance UID (0020,000E)"),
        "{e}"
    );
    assert!(e.contains("mixed series"), "{e}");
    let e = err_text(read_dicom_series(data("mixed_size")));
    assert!(
        e.contains("s3.dcm") && e.contains("Rows (0028,0010)"),
        "{e}"
    );
}

#[test]
fn uneven_spacing_names_the_file_and_the_tag() {
    let e = err_text(read_dicom_series(data("uneven")));
    assert!(e.contains("uneven slice spacing"), "{e}");
    assert!(
        e.contains("s3.dcm") && e.contains("Image Position (Patient)"),
        "{e}"
    );
}

#[test]
fn missing_tag_names_the_file_and_the_tag() {
    let e = err_text(read_dicom_series(data("missing_tag")));
    assert!(
        e.contains("s1.dcm") && e.contains("missing tag Image Position (Patient) (0020,0032)"),
        "{e}"
    );
}

#[test]
fn empty_directory_is_an_error_and_stray_files_are_skipped() {
    let d = tmp("empty");
    std::fs::write(d.join("notes.txt"), b"not dicom").unwrap();
    let e = err_text(read_dicom_series(&d));
    assert!(e.contains("no DICOM file"), "{e}");
    std::fs::copy(data("series/IM0000.dcm"), d.join("a.dcm")).unwrap();
    let v = read_dicom_series(&d).unwrap();
    assert_eq!(v.dims(), [16, 12, 1]);
    // One slice: the gap is its Slice Thickness.
    assert!((v.spacing().z - 1.5).abs() < 1e-9);
}

#[test]
fn limit_rows_over_the_bound_is_named() {
    // Rows (0028,0010) is a US element: find its bytes in the explicit-VR file and set
    // it to 65535, over MAX_DICOM_ROWS.
    let mut bytes = std::fs::read(data("series/IM0000.dcm")).unwrap();
    let tag = [0x28, 0x00, 0x10, 0x00, b'U', b'S', 0x02, 0x00];
    let at = bytes.windows(8).position(|w| w == tag).unwrap() + 8;
    bytes[at..at + 2].copy_from_slice(&65535u16.to_le_bytes());
    let d = tmp("limit");
    let f = d.join("big.dcm");
    std::fs::write(&f, &bytes).unwrap();
    match read_dicom_file(&f) {
        Err(SurfaceError::OverLimit { field, value, .. }) => {
            assert_eq!(field, "Rows (0028,0010)");
            assert_eq!(value, "65535");
        }
        other => panic!("expected OverLimit, got {other:?}"),
    }
}

#[test]
fn short_pixel_data_is_truncated_not_a_panic() {
    let bytes = std::fs::read(data("series/IM0000.dcm")).unwrap();
    let d = tmp("short");
    let f = d.join("short.dcm");
    std::fs::write(&f, &bytes[..bytes.len() - 100]).unwrap();
    assert!(read_dicom_file(&f).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    /// Mutated bytes of one slice (overwritten, truncated) give `Ok` or `Err`, never a
    /// panic or a hang.
    #[test]
    fn mutated_slice_never_panics(
        edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..12),
        cut in proptest::option::of(any::<prop::sample::Index>()),
    ) {
        let mut bytes = std::fs::read(data("series/IM0003.dcm")).unwrap();
        // Mutations land after the 128-byte preamble, in the meta group and the data set.
        for (i, b) in edits {
            let k = 128 + i.index(bytes.len() - 128);
            bytes[k] = b;
        }
        if let Some(c) = cut {
            bytes.truncate(c.index(bytes.len()));
        }
        let d = std::env::temp_dir().join(format!("luz-surface-dicom-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let f = d.join("m.dcm");
        std::fs::write(&f, &bytes).unwrap();
        let t = Instant::now();
        let _ = read_dicom_file(&f);
        prop_assert!(t.elapsed() < TIME_BOUND);
    }
}
