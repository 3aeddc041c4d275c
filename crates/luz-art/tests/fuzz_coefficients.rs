//! Fuzzing the coefficient-file reader with mutated header values and bytes: each read,
//! and the use of what it read, returns within a time bound and never panics. Limit tests
//! for the blob radius and the counts; the lattice extent and the fit record round-trip,
//! and older files without them still read.

use glam::{DVec3, IVec3};
use luz_art::coefficients::{MAX_BLOB_RADIUS_SPACINGS, MAX_HEADER_LINES};
use luz_art::{BccGrid, Coefficients, FitRecord, GridMismatch};
use luz_blob::Blob;
use proptest::prelude::*;
use std::time::{Duration, Instant};

/// A hang check, not a speed target: every case reads a file of a few hundred bytes.
/// Generous so that a loaded CI machine (2 cores shared by several jobs) does not trip it:
/// unbounded work (the class this guards against) never returns at all.
const TIME_BOUND: Duration = Duration::from_secs(30);

fn sample() -> Coefficients {
    let grid = BccGrid::new(
        std::f64::consts::FRAC_1_SQRT_2,
        IVec3::new(-2, -2, -1),
        [4, 4, 5],
    )
    .unwrap();
    let blob = Blob::new(2, 13.3633, 2.40).unwrap();
    let values = (0..grid.len()).map(|i| (i as f64 * 0.37).sin()).collect();
    Coefficients::from_values(grid, blob, values).unwrap()
}

fn bytes_of(c: &Coefficients) -> Vec<u8> {
    let mut out = Vec::new();
    c.write_to(&mut out).unwrap();
    out
}

fn split(bytes: &[u8]) -> (String, Vec<u8>) {
    let end = bytes.windows(2).position(|w| w == b"\n\n").unwrap() + 1;
    (
        String::from_utf8(bytes[..end].to_vec()).unwrap(),
        bytes[end + 1..].to_vec(),
    )
}

fn join(header: &str, data: &[u8]) -> Vec<u8> {
    let mut b = header.as_bytes().to_vec();
    b.push(b'\n');
    b.extend_from_slice(data);
    b
}

fn set_key(header: &str, key: &str, value: &str) -> String {
    let mut out = String::new();
    let mut done = false;
    for line in header.lines() {
        let k = line
            .split_once(":=")
            .or_else(|| line.split_once(": "))
            .map(|(k, _)| k.trim());
        if k == Some(key) && !done {
            let sep = if key.starts_with("luz_") { ":=" } else { ": " };
            out.push_str(&format!("{key}{sep}{value}\n"));
            done = true;
        } else {
            out.push_str(line);
            out.push('\n');
        }
    }
    if !done {
        out.push_str(&format!("{key}:={value}\n"));
    }
    out
}

/// Reads, then uses what was read (value, gradient, the expansion near a point), all
/// within the time bound.
fn bounded(bytes: &[u8]) {
    let t = Instant::now();
    if let Ok(c) = Coefficients::read_from(&mut &bytes[..]) {
        let p = DVec3::new(0.3, -0.2, 0.1);
        let _ = c.value(p) + c.gradient(p).x;
        if let Ok(e) = c.to_expansion_near(&[p]) {
            let _ = e.gradient(p);
        }
        let _ = c.grid_mismatch([4, 4, 4]);
    }
    assert!(t.elapsed() < TIME_BOUND, "took {:?}", t.elapsed());
}

fn key() -> impl Strategy<Value = &'static str> {
    prop_oneof![
        Just("sizes"),
        Just("type"),
        Just("dimension"),
        Just("endian"),
        Just("encoding"),
        Just("luz_lattice"),
        Just("luz_spacing"),
        Just("luz_first_index"),
        Just("luz_blob"),
        Just("luz_extent"),
        Just("luz_fitted_to"),
        Just("luz_fitted_source"),
    ]
}

fn evil() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("1000000000".to_string()),
        Just("1e9".to_string()),
        Just("2 13.3633 1e9".to_string()),
        Just("2 13.3633 100".to_string()),
        Just("2 1e300 2.4".to_string()),
        Just("9 13.3633 2.4".to_string()),
        Just("2 nan 2.4".to_string()),
        Just("1e-300".to_string()),
        Just("1e300".to_string()),
        Just("nan".to_string()),
        Just("-1".to_string()),
        Just("0 0 0".to_string()),
        Just("65536 65536 65536".to_string()),
        Just("4 4 5".to_string()),
        Just("268435456 0 0".to_string()),
        Just("1 2 3 4 5 6".to_string()),
        Just("".to_string()),
        "[ -~]{0,16}",
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn mutated_headers_never_panic(edits in proptest::collection::vec((key(), evil()), 1..4)) {
        let (mut header, data) = split(&bytes_of(&sample()));
        for (k, v) in &edits {
            header = set_key(&header, k, v);
        }
        bounded(&join(&header, &data));
    }

    #[test]
    fn mutated_bytes_never_panic(
        edits in proptest::collection::vec((0.0..1.0f64, any::<u8>()), 1..6),
        cut in 0.0..1.5f64,
    ) {
        let mut bytes = bytes_of(&sample());
        for (at, b) in edits {
            let i = ((at * bytes.len() as f64) as usize).min(bytes.len() - 1);
            bytes[i] = b;
        }
        if cut < 1.0 {
            bytes.truncate((cut * bytes.len() as f64) as usize);
        }
        bounded(&bytes);
    }

    /// Every lattice point lies in the extent, and the extent's corners are reached.
    #[test]
    fn extent_is_the_box_of_the_lattice_points(
        lo in (-6i32..6, -6i32..6, -6i32..6), n in (1usize..5, 1usize..5, 1usize..5),
    ) {
        let grid = BccGrid::new(0.5, IVec3::new(lo.0, lo.1, lo.2), [n.0, n.1, n.2]).unwrap();
        let c = Coefficients::zeros(grid, Blob::new(2, 10.0, 1.0).unwrap());
        let (e0, e1) = c.extent();
        let (mut min, mut max) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        for i in 0..grid.len() {
            min = min.min(grid.point(i));
            max = max.max(grid.point(i));
        }
        prop_assert!((min - e0).abs().max_element() < 1e-12, "{min} vs {e0}");
        prop_assert!((max - e1).abs().max_element() < 1e-12, "{max} vs {e1}");
    }
}

#[test]
fn a_blob_radius_of_a_billion_is_an_error_at_once() {
    for a in ["1e9", "100"] {
        let (header, data) = split(&bytes_of(&sample()));
        let header = set_key(&header, "luz_blob", &format!("2 13.3633 {a}"));
        let t = Instant::now();
        let e = Coefficients::read_from(&mut &join(&header, &data)[..])
            .unwrap_err()
            .to_string();
        assert!(t.elapsed() < TIME_BOUND);
        assert!(
            e.contains("radius")
                && e.contains(&format!("{MAX_BLOB_RADIUS_SPACINGS} lattice spacings")),
            "{e}"
        );
    }
}

#[test]
fn counts_over_their_limits_are_named() {
    let (header, data) = split(&bytes_of(&sample()));
    let e = Coefficients::read_from(
        &mut &join(&set_key(&header, "sizes", "65536 65536 65536"), &data)[..],
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("blobs, more than the limit"), "{e}");
    let e =
        Coefficients::read_from(&mut &join(&set_key(&header, "sizes", "100 100 100"), &data)[..])
            .unwrap_err()
            .to_string();
    assert!(e.contains("1000000 doubles (8000000 bytes), found"), "{e}");
    let many = header.replace("# luz", &"# c\n".repeat(MAX_HEADER_LINES + 1));
    let e = Coefficients::read_from(&mut &join(&many, &data)[..])
        .unwrap_err()
        .to_string();
    assert!(e.contains("more than the limit"), "{e}");
    let e = Coefficients::read_from(
        &mut &join(&set_key(&header, "luz_first_index", "1e12 0 0"), &data)[..],
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("luz_first_index"), "{e}");
}

#[test]
fn fit_record_and_extent_round_trip_and_old_files_still_read() {
    let c = sample().with_fitted_to(FitRecord {
        dims: [5, 5, 5],
        source: "voxels of\nball.nrrd".into(),
    });
    let bytes = bytes_of(&c);
    let back = Coefficients::read_from(&mut &bytes[..]).unwrap();
    assert_eq!(back, c);
    assert_eq!(back.fitted_to().unwrap().source, "voxels of ball.nrrd");
    assert!(back.grid_mismatch([5, 5, 5]).is_none());
    let m = back.grid_mismatch([41, 41, 41]).unwrap();
    assert!(matches!(m, GridMismatch::Dims { .. }));
    assert!(
        m.to_string().contains("5×5×5 volume (voxels of ball.nrrd)"),
        "{m}"
    );
    // An older file: no extent, no fit record.
    let (header, data) = split(&bytes);
    let old: String = header
        .lines()
        .filter(|l| !l.starts_with("luz_extent") && !l.starts_with("luz_fitted"))
        .map(|l| format!("{l}\n"))
        .collect();
    let back = Coefficients::read_from(&mut &join(&old, &data)[..]).unwrap();
    assert!(back.fitted_to().is_none());
    // Its lattice spans about -1.4 … 3.5 in x: it covers a 2³ volume, not a 41³ one.
    assert!(back.grid_mismatch([2, 2, 2]).is_none());
    assert!(matches!(
        back.grid_mismatch([41, 41, 41]),
        Some(GridMismatch::Extent { .. })
    ));
    // An extent that disagrees with the lattice is a corrupt header.
    let bad = set_key(&header, "luz_extent", "0 0 0 1 1 1");
    let e = Coefficients::read_from(&mut &join(&bad, &data)[..])
        .unwrap_err()
        .to_string();
    assert!(e.contains("luz_extent"), "{e}");
}

#[test]
fn a_directory_as_coefficient_file_says_so() {
    let e = Coefficients::read(&std::env::temp_dir())
        .unwrap_err()
        .to_string();
    assert!(e.contains("is a directory"), "{e}");
}
