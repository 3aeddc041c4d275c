//! Fuzzing every reader (raw + JSON sidecar, NRRD attached, detached and gzip) with mutated
//! headers and bytes: each read returns `Ok` or `Err` within a time bound and never
//! panics. Each reader also has a limit test (an over-limit header gives the named error),
//! and the mesh writers round-trip random tracked surfaces.

use glam::DVec3;
use luz_surface::io::{MAX_HEADER_LINES, MAX_LINE_SKIP, MAX_SIDECAR_BYTES};
use luz_surface::{
    ByteOrder, Connectivity, NrrdEncoding, PlyFormat, SurfaceError, Volume, read_nrrd,
    read_raw_with_sidecar, read_volume, track, write_nrrd, write_obj, write_ply,
    write_raw_with_sidecar,
};
use ndarray::Array3;
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// A hang check, not a speed target: every case reads a file of a few hundred bytes.
/// Generous so that a loaded CI machine (2 cores shared by several jobs) does not trip it:
/// unbounded work (the class this guards against) never returns at all.
const TIME_BOUND: Duration = Duration::from_secs(30);

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("luz-surface-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn sample() -> Volume<u16> {
    let (nz, ny, nx) = (2, 3, 4);
    let v: Vec<u16> = (0..nx * ny * nz).map(|i| (i * 37) as u16).collect();
    Volume::new(Array3::from_shape_vec((nz, ny, nx), v).unwrap()).unwrap()
}

/// Reads `path` with `read`, failing the test if it takes longer than [`TIME_BOUND`]; a
/// panic inside fails the test by itself.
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

/// Header values that readers must survive: huge, negative, NaN, empty, garbage.
fn evil_value() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("1000000000".to_string()),
        Just("-1".to_string()),
        Just("-2".to_string()),
        Just("0".to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("18446744073709551616".to_string()),
        Just("4 3 2".to_string()),
        Just("100000 100000 100000".to_string()),
        Just("4294967296 1 1".to_string()),
        Just("(1,0,0) (0,1,0) (0,0,1)".to_string()),
        Just("(nan,0,0) (0,1,0) (0,0,1)".to_string()),
        Just("".to_string()),
        Just("gzip".to_string()),
        Just("raw".to_string()),
        Just("big".to_string()),
        Just("/dev/null".to_string()),
        Just(".".to_string()),
        "[ -~]{0,12}",
        (0u64..2_000_000_000).prop_map(|v| v.to_string()),
    ]
}

fn nrrd_field() -> impl Strategy<Value = &'static str> {
    prop_oneof![
        Just("type"),
        Just("dimension"),
        Just("sizes"),
        Just("endian"),
        Just("encoding"),
        Just("line skip"),
        Just("byte skip"),
        Just("spacings"),
        Just("space directions"),
        Just("space origin"),
        Just("data file"),
    ]
}

/// A byte mutation: flip, truncate or insert at a relative position.
#[derive(Debug, Clone)]
enum Mutation {
    Flip(f64, u8),
    Truncate(f64),
    Insert(f64, Vec<u8>),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (0.0..1.0f64, any::<u8>()).prop_map(|(p, b)| Mutation::Flip(p, b)),
        (0.0..1.0f64).prop_map(Mutation::Truncate),
        (0.0..1.0f64, proptest::collection::vec(any::<u8>(), 1..16))
            .prop_map(|(p, b)| Mutation::Insert(p, b)),
    ]
}

fn mutate(bytes: &mut Vec<u8>, ms: &[Mutation]) {
    for m in ms {
        let at = |p: f64, n: usize| ((p * n as f64) as usize).min(n.saturating_sub(1));
        match m {
            Mutation::Flip(p, b) if !bytes.is_empty() => {
                let i = at(*p, bytes.len());
                bytes[i] ^= b | 1;
            }
            Mutation::Truncate(p) => bytes.truncate(at(*p, bytes.len())),
            Mutation::Insert(p, b) => {
                let i = at(*p, bytes.len() + 1);
                bytes.splice(i..i, b.iter().copied());
            }
            _ => {}
        }
    }
}

/// Replaces (or appends) `field: value` in an NRRD header.
fn set_field(header: &str, field: &str, value: &str) -> String {
    let mut out = String::new();
    let mut done = false;
    for line in header.lines() {
        if line.split_once(':').is_some_and(|(k, _)| k.trim() == field) && !done {
            out.push_str(&format!("{field}: {value}\n"));
            done = true;
        } else {
            out.push_str(line);
            out.push('\n');
        }
    }
    if !done {
        out.push_str(&format!("{field}: {value}\n"));
    }
    out
}

/// Files of one directory: (file name, bytes).
type Files = Vec<(String, Vec<u8>)>;

/// The files the writers make for [`sample`], written once (each write is fsynced) and
/// then copied into every case with plain writes: (file name, bytes).
fn written(kind: &str) -> Files {
    static CACHE: std::sync::Mutex<Vec<(String, Files)>> = std::sync::Mutex::new(Vec::new());
    let mut cache = CACHE.lock().unwrap();
    if let Some((_, files)) = cache.iter().find(|(k, _)| k == kind) {
        return files.clone();
    }
    let d = dir().join(format!("base-{kind}"));
    std::fs::create_dir_all(&d).unwrap();
    let v = sample();
    match kind {
        "raw.nrrd" => write_nrrd(d.join("v.nrrd"), &v, NrrdEncoding::Raw, false).unwrap(),
        "gzip.nrrd" => write_nrrd(d.join("v.nrrd"), &v, NrrdEncoding::Gzip, false).unwrap(),
        "raw.nhdr" => write_nrrd(d.join("v.nhdr"), &v, NrrdEncoding::Raw, true).unwrap(),
        "gzip.nhdr" => write_nrrd(d.join("v.nhdr"), &v, NrrdEncoding::Gzip, true).unwrap(),
        "little.raw" => write_raw_with_sidecar(d.join("v.raw"), &v, ByteOrder::Little).unwrap(),
        "big.raw" => write_raw_with_sidecar(d.join("v.raw"), &v, ByteOrder::Big).unwrap(),
        _ => unreachable!(),
    }
    let mut files: Files = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap())
        .map(|e| {
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    files.sort();
    cache.push((kind.to_string(), files.clone()));
    files
}

/// Copies the base files of `kind` into a fresh case directory; returns it.
fn case(kind: &str, n: u32) -> PathBuf {
    let d = dir().join(format!("case-{kind}-{n}"));
    std::fs::create_dir_all(&d).unwrap();
    for (name, bytes) in written(kind) {
        std::fs::write(d.join(name), bytes).unwrap();
    }
    d
}

fn attached(enc: NrrdEncoding, n: u32) -> (PathBuf, String, Vec<u8>) {
    let kind = if enc == NrrdEncoding::Gzip {
        "gzip.nrrd"
    } else {
        "raw.nrrd"
    };
    let p = case(kind, n).join("v.nrrd");
    let bytes = std::fs::read(&p).unwrap();
    let end = bytes.windows(2).position(|w| w == b"\n\n").unwrap() + 1;
    let header = String::from_utf8(bytes[..end].to_vec()).unwrap();
    (p, header, bytes[end + 1..].to_vec())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 40, ..ProptestConfig::default() })]

    #[test]
    fn nrrd_attached_headers_mutated(
        fields in proptest::collection::vec((nrrd_field(), evil_value()), 1..4),
        gzip in any::<bool>(),
        n in any::<u32>(),
    ) {
        let enc = if gzip { NrrdEncoding::Gzip } else { NrrdEncoding::Raw };
        let (p, mut header, data) = attached(enc, n);
        for (f, v) in &fields {
            header = set_field(&header, f, v);
        }
        let mut bytes = header.into_bytes();
        bytes.push(b'\n');
        bytes.extend_from_slice(&data);
        std::fs::write(&p, &bytes).unwrap();
        bounded(&p, |p| read_nrrd(p));
    }

    #[test]
    fn nrrd_attached_bytes_mutated(
        ms in proptest::collection::vec(mutation(), 1..4),
        gzip in any::<bool>(),
        n in any::<u32>(),
    ) {
        let enc = if gzip { NrrdEncoding::Gzip } else { NrrdEncoding::Raw };
        let (p, _, _) = attached(enc, n);
        let mut bytes = std::fs::read(&p).unwrap();
        mutate(&mut bytes, &ms);
        std::fs::write(&p, &bytes).unwrap();
        bounded(&p, |p| read_nrrd(p));
    }

    #[test]
    fn nrrd_detached_mutated(
        fields in proptest::collection::vec((nrrd_field(), evil_value()), 0..3),
        ms in proptest::collection::vec(mutation(), 0..3),
        gzip in any::<bool>(),
        n in any::<u32>(),
    ) {
        let p = case(if gzip { "gzip.nhdr" } else { "raw.nhdr" }, n).join("v.nhdr");
        let mut header = std::fs::read_to_string(&p).unwrap();
        for (f, v) in &fields {
            header = set_field(&header, f, v);
        }
        std::fs::write(&p, header).unwrap();
        let data = p.with_extension(if gzip { "raw.gz" } else { "raw" });
        let mut bytes = std::fs::read(&data).unwrap();
        mutate(&mut bytes, &ms);
        std::fs::write(&data, &bytes).unwrap();
        bounded(&p, |p| read_nrrd(p));
    }

    #[test]
    fn raw_sidecar_mutated(
        dims in proptest::collection::vec(
            prop_oneof![Just(serde_json::json!(4)), Just(serde_json::json!(0)),
                        Just(serde_json::json!(-1)), Just(serde_json::json!(1e300)),
                        Just(serde_json::json!(1u64 << 40)), Just(serde_json::json!("x")),
                        (0u64..10).prop_map(|v| serde_json::json!(v))],
            0..5),
        dtype in prop_oneof![Just("uint16"), Just("float64"), Just("int64"), Just("")],
        spacing in prop_oneof![Just(serde_json::json!([1, 1, 1])), Just(serde_json::json!([0, 1, 1])),
                               Just(serde_json::json!("nan")), Just(serde_json::json!([1e308, -1, 2]))],
        order in prop_oneof![Just("little"), Just("big"), Just("middle")],
        ms in proptest::collection::vec(mutation(), 0..3),
        n in any::<u32>(),
    ) {
        let p = case("little.raw", n).join("v.raw");
        let json = serde_json::json!({"dims": dims, "dtype": dtype, "spacing": spacing, "byte_order": order});
        std::fs::write(p.with_extension("json"), json.to_string()).unwrap();
        let mut bytes = std::fs::read(&p).unwrap();
        mutate(&mut bytes, &ms);
        std::fs::write(&p, &bytes).unwrap();
        bounded(&p, |p| read_raw_with_sidecar(p));
    }

    #[test]
    fn raw_sidecar_bytes_mutated(ms in proptest::collection::vec(mutation(), 1..4), n in any::<u32>()) {
        let p = case("big.raw", n).join("v.raw");
        let side = p.with_extension("json");
        let mut bytes = std::fs::read(&side).unwrap();
        mutate(&mut bytes, &ms);
        std::fs::write(&side, &bytes).unwrap();
        bounded(&p, |p| read_raw_with_sidecar(p));
    }

    #[test]
    fn mesh_writers_round_trip_random_surfaces(bits in proptest::collection::vec(any::<bool>(), 27), n in any::<u32>()) {
        let data = Array3::from_shape_vec((3, 3, 3), bits).unwrap();
        let mesh = track(&Volume::new(data).unwrap(), Connectivity::default()).unwrap();
        let obj = dir().join(format!("m{n}.obj"));
        write_obj(&obj, &mesh, None).unwrap();
        let (models, _) = tobj::load_obj(&obj, &tobj::LoadOptions::default()).unwrap();
        let vertices: usize = models.iter().map(|m| m.mesh.positions.len() / 3).sum();
        let faces: usize = models.iter().map(|m| m.mesh.face_arities.len().max(m.mesh.indices.len() / 4)).sum();
        prop_assert_eq!(vertices, if mesh.quads.is_empty() { 0 } else { mesh.vertices.len() });
        prop_assert_eq!(faces, mesh.quads.len());
        let ply = dir().join(format!("m{n}.ply"));
        write_ply(&ply, &mesh, None, PlyFormat::Ascii).unwrap();
        let text = std::fs::read_to_string(&ply).unwrap();
        let count = |e: &str| text.lines().find_map(|l| l.strip_prefix(e)).and_then(|v| v.trim().parse::<usize>().ok());
        prop_assert_eq!(count("element vertex "), Some(mesh.vertices.len()));
        prop_assert_eq!(count("element face "), Some(mesh.quads.len()));
        let body = text.split("end_header\n").nth(1).unwrap();
        prop_assert_eq!(body.lines().count(), mesh.vertices.len() + mesh.quads.len());
    }
}

fn write_header(name: &str, header: &str, data: &[u8]) -> PathBuf {
    let p = dir().join(name);
    let mut bytes = header.as_bytes().to_vec();
    bytes.extend_from_slice(data);
    std::fs::write(&p, bytes).unwrap();
    p
}

const BASE: &str = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n";

#[test]
fn a_line_skip_of_a_billion_is_over_the_limit() {
    let p = write_header(
        "skip1e9.nrrd",
        &format!("{BASE}line skip: 1000000000\n\n"),
        &[0; 8],
    );
    let e = read_nrrd(&p).unwrap_err();
    assert!(
        matches!(
            e,
            SurfaceError::OverLimit {
                field: "line skip",
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains(&MAX_LINE_SKIP.to_string()), "{e}");
}

#[test]
fn a_line_skip_past_the_end_of_the_file_is_reported_at_once() {
    let p = write_header(
        "skip-eof.nrrd",
        &format!("{BASE}line skip: 999999\n\n"),
        b"a\nb\n",
    );
    let e = read_nrrd(&p).unwrap_err();
    assert!(
        e.to_string()
            .contains("line skip 999999: the data has only 2 line(s)"),
        "{e}"
    );
}

#[test]
fn a_byte_skip_over_the_limit_or_past_the_end_is_reported() {
    let p = write_header(
        "bskip.nrrd",
        &format!("{BASE}byte skip: 2000000000000\n\n"),
        &[0; 8],
    );
    let e = read_nrrd(&p).unwrap_err();
    assert!(
        matches!(
            e,
            SurfaceError::OverLimit {
                field: "byte skip",
                ..
            }
        ),
        "{e}"
    );
    let p = write_header(
        "bskip2.nrrd",
        &format!("{BASE}byte skip: 1000\n\n"),
        &[0; 8],
    );
    let e = read_nrrd(&p).unwrap_err();
    assert!(
        matches!(
            e,
            SurfaceError::Truncated {
                expected: 1000,
                found: 8,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn huge_sizes_are_refused_with_the_memory_limit() {
    let h = "NRRD0004\ntype: double\ndimension: 3\nsizes: 4000 4000 4000\nencoding: raw\n\n";
    let p = write_header("huge.nrrd", h, &[0; 8]);
    let e = read_nrrd(&p).unwrap_err();
    assert!(matches!(e, SurfaceError::TooLarge { .. }), "{e}");
    // One copy: the reader decodes as it reads, never holding the file's bytes whole.
    assert!(e.to_string().contains("512000000000 bytes"), "{e}");
}

#[test]
fn too_many_or_too_long_header_lines_are_over_the_limit() {
    let many = format!("{BASE}{}\n", "# c\n".repeat(MAX_HEADER_LINES + 1));
    let e = read_nrrd(write_header("many.nrrd", &many, &[0; 8])).unwrap_err();
    assert!(
        matches!(
            e,
            SurfaceError::OverLimit {
                field: "header lines",
                ..
            }
        ),
        "{e}"
    );
    let long = format!("{BASE}# {}\n\n", "x".repeat(1 << 17));
    let e = read_nrrd(write_header("long.nrrd", &long, &[0; 8])).unwrap_err();
    assert!(
        matches!(
            e,
            SurfaceError::OverLimit {
                field: "header line length",
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn the_wrong_size_error_reports_the_bytes_really_found() {
    let p = write_header("extra.nrrd", &format!("{BASE}\n"), &[1; 8 + 13]);
    let e = read_nrrd(&p).unwrap_err();
    assert!(
        matches!(
            e,
            SurfaceError::WrongSize {
                expected: 8,
                found: 21,
                at_least: false,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn a_detached_data_file_that_is_a_directory_says_so() {
    let p = write_header("dirdata.nhdr", &format!("{BASE}data file: .\n\n"), &[]);
    let e = read_nrrd(&p).unwrap_err();
    assert!(e.to_string().contains("is a directory"), "{e}");
    let e = read_volume(dir()).unwrap_err();
    assert!(e.to_string().contains("is a directory"), "{e}");
}

#[test]
fn sidecar_limits_are_named() {
    let p = dir().join("bigside.raw");
    std::fs::write(&p, [0u8; 8]).unwrap();
    let pad = " ".repeat(MAX_SIDECAR_BYTES as usize + 1);
    std::fs::write(
        p.with_extension("json"),
        format!("{{\"dims\":[2,2,2]{pad}}}"),
    )
    .unwrap();
    let e = read_raw_with_sidecar(&p).unwrap_err();
    assert!(
        matches!(
            e,
            SurfaceError::OverLimit {
                field: "sidecar size",
                ..
            }
        ),
        "{e}"
    );
    std::fs::write(
        p.with_extension("json"),
        r#"{"dims":[100000,100000,100000],"dtype":"float64"}"#,
    )
    .unwrap();
    let e = read_raw_with_sidecar(&p).unwrap_err();
    assert!(matches!(e, SurfaceError::TooLarge { .. }), "{e}");
}

#[test]
fn gzip_data_longer_than_the_sizes_reports_what_it_counted() {
    let big = Volume::new(Array3::from_elem((8, 8, 8), 5u8)).unwrap();
    let p = dir().join("gzlong.nrrd");
    write_nrrd(&p, &big, NrrdEncoding::Gzip, false).unwrap();
    let text = std::fs::read(&p).unwrap();
    let at = text.windows(12).position(|w| w == b"sizes: 8 8 8").unwrap();
    let mut bytes = text.clone();
    bytes[at + 11] = b'2';
    std::fs::write(&p, &bytes).unwrap();
    let e = read_nrrd(&p).unwrap_err();
    assert!(
        matches!(
            e,
            SurfaceError::WrongSize {
                expected: 128,
                found: 512,
                ..
            }
        ),
        "{e}"
    );
    let _ = DVec3::ONE;
}
