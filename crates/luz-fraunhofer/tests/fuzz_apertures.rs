//! Fuzzing the image-aperture reader with mutated PNG and TGA files (each read returns
//! `Ok` or `Err` within a time bound, never panics), the limits of apertures and
//! transforms, and atomic image output under a file-size limit.

use luz_fraunhofer::{
    Aperture, ApertureShape, FarField, FraunhoferError, Layout, MAX_POLYGON_SIDES, RgbImage,
};
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// A hang check, not a speed target: every case decodes an image of a few hundred bytes.
/// Generous so that a loaded CI machine (2 cores shared by several jobs) does not trip it:
/// unbounded work (the class this guards against) never returns at all.
const TIME_BOUND: Duration = Duration::from_secs(30);
const CHILD_ENV: &str = "LUZ_FRAUNHOFER_TEST_CHILD";
const FILE_ENV: &str = "LUZ_FRAUNHOFER_TEST_FILE";

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("luz-fraunhofer-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn base_image(ext: &str) -> Vec<u8> {
    let p = dir().join(format!("base.{ext}"));
    let img = image::GrayImage::from_fn(9, 7, |x, y| image::Luma([(x * 29 + y * 13) as u8]));
    img.save(&p).unwrap();
    std::fs::read(&p).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn mutated_image_apertures_never_panic(
        tga in any::<bool>(),
        edits in proptest::collection::vec((0.0..1.0f64, any::<u8>()), 1..6),
        cut in 0.0..1.2f64,
        n in any::<u32>(),
    ) {
        let ext = if tga { "tga" } else { "png" };
        let mut bytes = base_image(ext);
        for (at, b) in edits {
            let i = ((at * bytes.len() as f64) as usize).min(bytes.len() - 1);
            bytes[i] = b;
        }
        if cut < 1.0 {
            bytes.truncate((cut * bytes.len() as f64) as usize);
        }
        let p = dir().join(format!("m{n}.{ext}"));
        std::fs::write(&p, &bytes).unwrap();
        let t = Instant::now();
        let r = Aperture::from_image_file(&p, 1e-6);
        prop_assert!(t.elapsed() < TIME_BOUND, "{:?}", r.err());
        if let Ok(a) = r {
            prop_assert!(a.values().iter().all(|v| (0.0..=1.0).contains(v)));
        }
    }

    /// The O(1) polygon distance equals the minimum over every edge.
    #[test]
    fn polygon_distance_is_the_minimum_over_edges(
        n in 3usize..200, r in 1.0..50.0f64, rot in -7.0..7.0f64,
        x in -80.0..80.0f64, y in -80.0..80.0f64,
    ) {
        let shape = ApertureShape::Polygon { cx: 1.5, cy: -2.0, r, n, rotation: rot };
        let apothem = r * (std::f64::consts::PI / n as f64).cos();
        let brute = (0..n)
            .map(|k| {
                let a = rot + std::f64::consts::PI * (2 * k + 1) as f64 / n as f64;
                apothem - ((x - 1.5) * a.cos() + (y + 2.0) * a.sin())
            })
            .fold(f64::INFINITY, f64::min);
        prop_assert!((shape.signed_distance(x, y) - brute).abs() < 1e-9 * (1.0 + r));
    }
}

#[test]
fn an_image_over_the_side_limit_is_refused_before_decoding() {
    // A TGA header (no checksum) claiming 40000 × 10 grey pixels, and no pixel data.
    let mut tga = vec![0u8; 18];
    tga[2] = 3; // uncompressed greyscale
    tga[12..14].copy_from_slice(&40000u16.to_le_bytes());
    tga[14..16].copy_from_slice(&10u16.to_le_bytes());
    tga[16] = 8;
    let p = dir().join("wide.tga");
    std::fs::write(&p, &tga).unwrap();
    let e = Aperture::from_image_file(&p, 1e-6).unwrap_err();
    assert!(
        matches!(
            e,
            FraunhoferError::BadParameter {
                name: "aperture image size",
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("40000×10"), "{e}");
}

#[test]
fn a_directory_as_aperture_image_says_so() {
    let e = Aperture::from_image_file(&dir(), 1e-6).unwrap_err();
    assert!(e.to_string().contains("is a directory"), "{e}");
}

#[test]
fn polygon_sides_are_bounded_and_cheap() {
    let e = Aperture::polygon(64, 100_000_000, 20.0, 1e-6, 4).unwrap_err();
    assert!(
        matches!(
            e,
            FraunhoferError::BadParameter {
                name: "polygon sides",
                ..
            }
        ),
        "{e}"
    );
    // A million sides costs what a hexagon costs (the distance is O(1) in n) and is a
    // disc to far below a pixel.
    let a = Aperture::polygon(64, MAX_POLYGON_SIDES, 20.0, 1e-6, 4).unwrap();
    let disc = Aperture::circle(64, 20.0, 1e-6, 4).unwrap();
    assert!((a.energy() - disc.energy()).abs() < 1e-3 * disc.energy());
}

#[test]
fn transforms_over_the_bin_limit_are_refused() {
    let e = FarField::new(1 << 15, 1 << 15, 2).unwrap_err();
    assert!(e.to_string().contains("2^30 frequency bins"), "{e}");
    let e = FarField::new(16, 16, 65).unwrap_err();
    assert!(e.to_string().contains("between 1 and 64"), "{e}");
}

fn run_child(child: &str, limit: &str, file: &Path) -> std::process::Output {
    let exe = std::env::current_exe().unwrap();
    Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit {limit} && exec \"$0\" --exact {child} --nocapture --test-threads=1"
        ))
        .arg(exe)
        .env(CHILD_ENV, child)
        .env(FILE_ENV, file)
        .output()
        .expect("sh runs")
}

/// Child of `a_huge_padded_transform_under_ulimit_v_is_an_error`.
#[test]
fn child_pattern_512_pad_64() {
    if std::env::var(CHILD_ENV).as_deref() != Ok("child_pattern_512_pad_64") {
        return;
    }
    let e = FarField::new(512, 512, 64).unwrap_err();
    eprintln!("CHILD-ERROR: {e}");
    std::process::exit(5);
}

#[test]
fn a_huge_padded_transform_under_ulimit_v_is_an_error() {
    let out = run_child("child_pattern_512_pad_64", "-v 1048576", &dir());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(5), "{stderr}");
    assert!(
        stderr.contains(
            "CHILD-ERROR: far field of a 512 × 512 aperture padded to 32768 × 32768 needs"
        ) && stderr.contains("RLIMIT_AS"),
        "{stderr}"
    );
}

/// Child of `a_png_cut_by_the_file_size_limit_keeps_the_old_file`: 256² of noise.
#[test]
fn child_png_write() {
    if std::env::var(CHILD_ENV).as_deref() != Ok("child_png_write") {
        return;
    }
    let path = PathBuf::from(std::env::var(FILE_ENV).unwrap());
    let mut state = 12345u32;
    let px: Vec<[f32; 3]> = (0..256 * 256)
        .map(|_| {
            let mut c = [0.0; 3];
            for v in &mut c {
                state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                *v = (state >> 8) as f32 / (1u32 << 24) as f32;
            }
            c
        })
        .collect();
    let img = RgbImage::from_pixels(256, 256, Layout::Corner, px).unwrap();
    let e = img.write(&path).unwrap_err();
    eprintln!("CHILD-ERROR: {e}");
    std::process::exit(6);
}

#[test]
fn a_png_cut_by_the_file_size_limit_keeps_the_old_file() {
    let d = dir().join("fsize");
    std::fs::create_dir_all(&d).unwrap();
    let path = d.join("pattern.png");
    std::fs::write(&path, b"previous pattern").unwrap();
    let out = run_child("child_png_write", "-f 64", &path);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(6), "{stderr}");
    assert!(stderr.contains("pattern.png"), "{stderr}");
    assert_eq!(std::fs::read(&path).unwrap(), b"previous pattern");
    let left: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 1, "no temporary left: {left:?}");
}
