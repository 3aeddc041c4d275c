//! Fuzzing the MetaImage, VTK ImageData and NIfTI readers with mutated headers and bytes
//! of the reference files: each read returns `Ok` or `Err` within a time bound and never
//! panics. Each reader also has limit tests (an over-limit header gives the named error).

use luz_surface::SurfaceError;
use luz_surface::io::{
    MAX_MHA_HEADER_BYTES, MAX_NIFTI_VOX_OFFSET, read_metaimage, read_nifti, read_vti,
};
use proptest::prelude::*;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// A hang check, not a speed target: every case reads a file of a few KB.
/// Generous so that a loaded CI machine (2 cores shared by several jobs) does not trip it:
/// unbounded work (the class this guards against) never returns at all.
const TIME_BOUND: Duration = Duration::from_secs(30);

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/formats")
        .join(name)
}

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("luz-surface-formats-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn bounded<T>(path: &Path, read: impl Fn(&Path) -> Result<T, SurfaceError>) {
    let t = Instant::now();
    let r = read(path);
    assert!(
        t.elapsed() < TIME_BOUND,
        "reading {} took {:?} ({:?})",
        path.display(),
        t.elapsed(),
        r.err()
    );
}

fn evil_value() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("1000000000".to_string()),
        Just("-1".to_string()),
        Just("0".to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("18446744073709551616".to_string()),
        Just("100000 100000 100000".to_string()),
        Just("4294967296".to_string()),
        Just("".to_string()),
        Just("\"".to_string()),
        Just("<".to_string()),
        "[ -~]{0,12}",
        (0u64..5_000_000_000).prop_map(|v| v.to_string()),
    ]
}

/// Replaces the `k`-th run of digits in the first `within` bytes of `bytes` by `value`.
fn replace_number(bytes: &[u8], within: usize, k: usize, value: &str) -> Vec<u8> {
    let end = within.min(bytes.len());
    let mut runs = Vec::new();
    let mut i = 0;
    while i < end {
        if bytes[i].is_ascii_digit() {
            let s = i;
            while i < end && bytes[i].is_ascii_digit() {
                i += 1;
            }
            runs.push((s, i));
        } else {
            i += 1;
        }
    }
    if runs.is_empty() {
        return bytes.to_vec();
    }
    let (s, e) = runs[k % runs.len()];
    let mut out = bytes[..s].to_vec();
    out.extend_from_slice(value.as_bytes());
    out.extend_from_slice(&bytes[e..]);
    out
}

/// Flips bytes at the given positions (modulo the length) and truncates at `cut` (a
/// fraction of the length; 1 keeps everything).
fn mutate_bytes(bytes: &[u8], flips: &[(usize, u8)], cut: f64) -> Vec<u8> {
    let mut out = bytes.to_vec();
    for &(p, x) in flips {
        if !out.is_empty() {
            let n = out.len();
            out[p % n] ^= x;
        }
    }
    out.truncate((out.len() as f64 * cut) as usize);
    out
}

fn header_end(bytes: &[u8], marker: &[u8]) -> usize {
    bytes
        .windows(marker.len())
        .position(|w| w == marker)
        .map(|p| p + marker.len())
        .unwrap_or(bytes.len())
        .min(4096)
}

const MHA: [&str; 4] = ["i16.mha", "i16_z.mha", "u8.mhd", "f64.mhd"];
const VTI: [&str; 6] = [
    "i16_ascii.vti",
    "u8_binary.vti",
    "f64_binary_zlib.vti",
    "f32_appended.vti",
    "u16_appended_zlib.vti",
    "i32_appended_base64.vti",
];
const NII: [&str; 3] = ["i16.nii", "u16_nifti2.nii", "u8_scaled.nii"];

/// Writes a mutated copy of a MetaImage file (with the data file of a `.mhd` beside it).
fn write_mha(case: &str, name: &str, bytes: &[u8]) -> PathBuf {
    let d = dir().join(case);
    std::fs::create_dir_all(&d).unwrap();
    for side in ["u8.raw", "f64.zraw"] {
        let p = d.join(side);
        if !p.exists() {
            std::fs::copy(data(side), p).unwrap();
        }
    }
    let p = d.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn metaimage_mutated_header(f in 0usize..MHA.len(), k in 0usize..64, value in evil_value()) {
        let bytes = std::fs::read(data(MHA[f])).unwrap();
        let end = header_end(&bytes, b"ElementDataFile");
        let p = write_mha("mha-header", MHA[f], &replace_number(&bytes, end, k, &value));
        bounded(&p, |p| read_metaimage(p));
    }

    #[test]
    fn metaimage_mutated_bytes(
        f in 0usize..MHA.len(),
        flips in proptest::collection::vec((0usize..100_000, 1u8..=255), 0..8),
        cut in prop_oneof![Just(1.0), 0.0f64..1.0],
    ) {
        let bytes = std::fs::read(data(MHA[f])).unwrap();
        let p = write_mha("mha-bytes", MHA[f], &mutate_bytes(&bytes, &flips, cut));
        bounded(&p, |p| read_metaimage(p));
    }

    #[test]
    fn vti_mutated_header(f in 0usize..VTI.len(), k in 0usize..64, value in evil_value()) {
        let bytes = std::fs::read(data(VTI[f])).unwrap();
        let end = header_end(&bytes, b"</PointData>");
        let p = dir().join(format!("vti-header-{}", VTI[f]));
        std::fs::write(&p, replace_number(&bytes, end, k, &value)).unwrap();
        bounded(&p, |p| read_vti(p));
    }

    #[test]
    fn vti_mutated_bytes(
        f in 0usize..VTI.len(),
        flips in proptest::collection::vec((0usize..100_000, 1u8..=255), 0..8),
        cut in prop_oneof![Just(1.0), 0.0f64..1.0],
    ) {
        let bytes = std::fs::read(data(VTI[f])).unwrap();
        let p = dir().join(format!("vti-bytes-{}", VTI[f]));
        std::fs::write(&p, mutate_bytes(&bytes, &flips, cut)).unwrap();
        bounded(&p, |p| read_vti(p));
    }

    #[test]
    fn nifti_mutated_header(
        f in 0usize..NII.len(),
        fields in proptest::collection::vec((0usize..540, prop_oneof![
            Just(vec![0xffu8; 8]),
            Just(vec![0x7f, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x7f]),
            Just(f32::NAN.to_le_bytes().to_vec()),
            Just(f64::INFINITY.to_le_bytes().to_vec()),
            Just(vec![0u8; 8]),
            Just(1.0e9f32.to_le_bytes().to_vec()),
            Just((-5i64).to_le_bytes().to_vec()),
        ]), 1..4),
        gz in any::<bool>(),
    ) {
        let mut bytes = std::fs::read(data(NII[f])).unwrap();
        for (at, v) in &fields {
            for (i, b) in v.iter().enumerate() {
                if at + i < bytes.len() {
                    bytes[at + i] = *b;
                }
            }
        }
        let p = dir().join(format!("nii-header-{}{}", NII[f], if gz { ".gz" } else { "" }));
        if gz {
            let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
            e.write_all(&bytes).unwrap();
            std::fs::write(&p, e.finish().unwrap()).unwrap();
        } else {
            std::fs::write(&p, &bytes).unwrap();
        }
        bounded(&p, |p| read_nifti(p));
    }

    #[test]
    fn nifti_mutated_bytes(
        f in 0usize..NII.len() + 1,
        flips in proptest::collection::vec((0usize..100_000, 1u8..=255), 0..8),
        cut in prop_oneof![Just(1.0), 0.0f64..1.0],
    ) {
        let name = if f == NII.len() { "f32.nii.gz" } else { NII[f] };
        let bytes = std::fs::read(data(name)).unwrap();
        let p = dir().join(format!("nii-bytes-{name}"));
        std::fs::write(&p, mutate_bytes(&bytes, &flips, cut)).unwrap();
        bounded(&p, |p| read_nifti(p));
    }
}

#[test]
fn metaimage_limits() {
    let d = dir().join("mha-limits");
    std::fs::create_dir_all(&d).unwrap();
    let p = d.join("long.mha");
    let mut text = String::from("ObjectType = Image\nNDims = 3\n");
    while text.len() <= MAX_MHA_HEADER_BYTES {
        text.push_str("Comment = padding padding padding padding padding\n");
    }
    std::fs::write(&p, text).unwrap();
    match read_metaimage(&p) {
        Err(SurfaceError::OverLimit { field, .. }) => assert_eq!(field, "header size"),
        other => panic!("expected OverLimit, got {other:?}"),
    }
    let p = d.join("huge.mha");
    std::fs::write(
        &p,
        "NDims = 3\nDimSize = 100000 100000 100000\nElementType = MET_FLOAT\nElementDataFile = LOCAL\n",
    )
    .unwrap();
    assert!(matches!(
        read_metaimage(&p),
        Err(SurfaceError::TooLarge { .. })
    ));
    let p = d.join("skip.mhd");
    std::fs::write(
        &p,
        "NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\nHeaderSize = 99999999999999\nElementDataFile = x.raw\n",
    )
    .unwrap();
    match read_metaimage(&p) {
        Err(SurfaceError::OverLimit { field, what, .. }) => {
            assert_eq!(field, "HeaderSize");
            assert!(what.contains("skip.mhd"));
        }
        other => panic!("expected OverLimit, got {other:?}"),
    }
}

#[test]
fn vti_limits() {
    let d = dir().join("vti-limits");
    std::fs::create_dir_all(&d).unwrap();
    let bytes = std::fs::read_to_string(data("u8_binary.vti")).unwrap();
    let p = d.join("huge.vti");
    std::fs::write(
        &p,
        bytes
            .replace(
                "WholeExtent=\"0 19 0 15 0 11\"",
                "WholeExtent=\"0 99999 0 99999 0 99999\"",
            )
            .replace(
                "Extent=\"0 19 0 15 0 11\"",
                "Extent=\"0 99999 0 99999 0 99999\"",
            ),
    )
    .unwrap();
    assert!(
        matches!(read_vti(&p), Err(SurfaceError::TooLarge { .. })),
        "{:?}",
        read_vti(&p)
    );
    // A compressed array whose block header claims 2^33 blocks.
    let mut b = std::fs::read(data("u16_appended_zlib.vti")).unwrap();
    let tag = b.windows(13).position(|w| w == b"<AppendedData").unwrap();
    let us = tag + b[tag..].iter().position(|&c| c == b'_').unwrap() + 1;
    b[us..us + 8].copy_from_slice(&(1u64 << 33).to_le_bytes());
    let p = d.join("blocks.vti");
    std::fs::write(&p, &b).unwrap();
    match read_vti(&p) {
        Err(SurfaceError::OverLimit { field, .. }) => assert_eq!(field, "compressed block count"),
        other => panic!("expected OverLimit, got {other:?}"),
    }
}

#[test]
fn nifti_limits() {
    let d = dir().join("nii-limits");
    std::fs::create_dir_all(&d).unwrap();
    let orig = std::fs::read(data("i16.nii")).unwrap();
    let mut b = orig.clone();
    b[108..112].copy_from_slice(&((MAX_NIFTI_VOX_OFFSET as f32) * 2.0).to_le_bytes());
    let p = d.join("offset.nii");
    std::fs::write(&p, &b).unwrap();
    match read_nifti(&p) {
        Err(SurfaceError::OverLimit { field, what, .. }) => {
            assert_eq!(field, "vox_offset");
            assert!(what.contains("offset.nii"));
        }
        other => panic!("expected OverLimit, got {other:?}"),
    }
    let mut b = orig;
    for i in 1..4 {
        b[40 + 2 * i..42 + 2 * i].copy_from_slice(&30000i16.to_le_bytes());
    }
    b[70..72].copy_from_slice(&64i16.to_le_bytes()); // float64
    b[72..74].copy_from_slice(&64i16.to_le_bytes()); // its bitpix
    let p = d.join("huge.nii");
    std::fs::write(&p, &b).unwrap();
    assert!(
        matches!(read_nifti(&p), Err(SurfaceError::TooLarge { .. })),
        "{:?}",
        read_nifti(&p)
    );
}
