//! The `luz` tool run as a user would: exit codes, messages on stderr, JSON fields on
//! stdout, files written. Each case runs the release binary of this build.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn luz(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_luz"))
        .args(args)
        .output()
        .expect("the luz binary runs")
}

fn data(file: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data")
        .join(file)
        .display()
        .to_string()
}

fn tooth() -> String {
    data("tooth_103x94x161_uint8.raw")
}

/// A fresh directory for one test's files.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("luz-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "exit {:?}: {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(text.trim()).unwrap_or_else(|e| panic!("{e}: {text}"))
}

#[test]
fn surface_counts_a_torus_and_the_tooth() {
    let j = json(&luz(&[
        "surface",
        "--phantom",
        "torus",
        "--size",
        "21",
        "--json",
    ]));
    assert_eq!(j["euler"], 0);
    assert_eq!(j["components"], 1);
    let j = json(&luz(&[
        "surface",
        "--volume",
        &tooth(),
        "--threshold",
        "120",
        "--json",
    ]));
    assert_eq!(j["vertices"], 63890);
}

#[test]
fn normals_report_errors_for_phantoms() {
    let j = json(&luz(&[
        "normals",
        "--phantom",
        "ball",
        "--size",
        "31",
        "--method",
        "gman",
        "--json",
    ]));
    let rms = j["rms"].as_f64().unwrap();
    assert!(rms > 0.0 && rms < 0.02, "{rms}");
    assert_eq!(j["source"], "binary");
    let j = json(&luz(&[
        "normals",
        "--volume",
        &tooth(),
        "--threshold",
        "120",
        "--method",
        "face-average",
        "--json",
    ]));
    assert_eq!(j["vertices"], 63890);
    assert!(
        j.get("rms").is_none(),
        "no analytic normals for a CT volume"
    );
}

#[test]
fn art_fits_and_sman_reads_the_coefficient_file() {
    let dir = scratch("art");
    let c = dir.join("c.nrrd");
    let c = c.to_str().unwrap();
    let j = json(&luz(&[
        "art",
        "--phantom",
        "torus",
        "--size",
        "15",
        "--gray",
        "--iterations",
        "1",
        "--out",
        c,
        "--json",
    ]));
    let rms_fit = j["rms"].as_f64().unwrap();
    let j = json(&luz(&[
        "normals",
        "--phantom",
        "torus",
        "--size",
        "15",
        "--gray",
        "--method",
        "sman",
        "--coefficients",
        c,
        "--json",
    ]));
    let rms_file = j["rms"].as_f64().unwrap();
    assert!((rms_fit - rms_file).abs() < 1e-9, "{rms_fit} vs {rms_file}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn render_volume_writes_one_image_or_a_labelled_panel() {
    let dir = scratch("render");
    let one = dir.join("one.png");
    let j = json(&luz(&[
        "render",
        "--volume",
        &tooth(),
        "--threshold",
        "120",
        "--normals",
        "gman",
        "--resolution",
        "64",
        "--out",
        one.to_str().unwrap(),
        "--json",
    ]));
    assert_eq!(j["quads"], 63884);
    let (w, h) = image_size(&one);
    assert_eq!((w, h), (64, 64));
    let row = dir.join("row.png");
    json(&luz(&[
        "render",
        "--phantom",
        "torus",
        "--size",
        "21",
        "--normals",
        "face-average,gman",
        "--resolution",
        "64",
        "--out",
        row.to_str().unwrap(),
        "--json",
    ]));
    assert_eq!(image_size(&row), (2 * 64 + 3 * 4, 64 + 26 + 4));
    let _ = std::fs::remove_dir_all(dir);
}

fn image_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    let be = |i: usize| u32::from_be_bytes(bytes[i..i + 4].try_into().unwrap());
    (be(16), be(20))
}

#[test]
fn scene_files_render_and_list() {
    let list = luz(&["render", "--list"]);
    assert!(list.status.success());
    let list = String::from_utf8_lossy(&list.stdout);
    for name in ["bunny", "bunny-polarized", "plane-circle"] {
        assert!(list.lines().any(|l| l.starts_with(name)), "{name} listed");
    }
    let dir = scratch("scene");
    let out = dir.join("bunny.png");
    let j = json(&luz(&[
        "render",
        "--example",
        "bunny-polarized",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]));
    assert_eq!(j["polarized"], true);
    assert!(out.is_file());
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn small_jobs_print_their_json() {
    let j = json(&luz(&[
        "blob",
        "params",
        "--grid",
        "bcc",
        "--spacing",
        "0.7071",
        "--a",
        "2.40",
        "--json",
    ]));
    assert!((j["alpha"].as_f64().unwrap() - 13.36).abs() < 0.01);
    let j = json(&luz(&[
        "polar",
        "apply",
        "--stokes",
        "1,1,0,0",
        "linear-polarizer:90",
        "--json",
    ]));
    assert_eq!(
        j["stokes"][0], 0.0,
        "a vertical polarizer blocks horizontal light: {j}"
    );
    let dir = scratch("pattern");
    let out = dir.join("p.png");
    let j = json(&luz(&[
        "pattern",
        "--aperture",
        "circle:8",
        "--size",
        "64",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]));
    assert!(j["seconds"].as_f64().is_some());
    // The near field behind a circle of radius 50 µm at N = 3 (an odd Fresnel number):
    // the on-axis intensity is near its maximum 4 (SPEC §6, issue of near-field patterns).
    let j = json(&luz(&[
        "pattern",
        "--aperture",
        "circle:50",
        "--size",
        "256",
        "--pitch-um",
        "1",
        "--wavelength-nm",
        "500",
        "--distance-mm",
        "1.6667",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]));
    assert!(
        (j["fresnel_number"].as_f64().unwrap() - 3.0).abs() < 0.01,
        "{j}"
    );
    assert!(j["on_axis"].as_f64().unwrap() > 3.8, "{j}");
    let _ = std::fs::remove_dir_all(dir);
}

/// Bad invocations: exit code 1 (the tool refused) or 2 (the arguments do not parse), a
/// message that names the offending option, field or value, and no output file.
#[test]
fn bad_invocations_fail_with_a_message_that_names_the_culprit() {
    let dir = scratch("bad");
    let out = dir.join("x.png");
    let out = out.to_str().unwrap();
    let tooth = tooth();
    let cases: &[(&[&str], i32, &str)] = &[
        (&["normals", "--phantom", "cube"], 2, "cube"),
        (
            &["normals", "--phantom", "ball", "--method", "gmann"],
            1,
            "--method",
        ),
        (
            &["normals", "--phantom", "ball", "--method", "gman:x"],
            1,
            "--method",
        ),
        (
            &["normals", "--phantom", "ball", "--method", "face-average:3"],
            1,
            "takes no parameter",
        ),
        (
            &[
                "normals",
                "--phantom",
                "ball",
                "--method",
                "gman:5",
                "--alpha",
                "7",
            ],
            1,
            "--alpha",
        ),
        (
            &[
                "normals",
                "--phantom",
                "ball",
                "--method",
                "ii",
                "--alpha",
                "7",
            ],
            1,
            "--alpha",
        ),
        (
            &["normals", "--phantom", "ball", "--coefficients", "c.nrrd"],
            1,
            "--coefficients",
        ),
        (&["normals", "--phantom", "ball", "--tube", "3"], 1, "tube"),
        (&["normals", "--phantom", "torus", "--size", "2"], 1, "size"),
        (
            &["normals", "--volume", "/nonexistent.nrrd"],
            1,
            "/nonexistent.nrrd",
        ),
        (
            &["normals", "--volume", &tooth, "--threshold", "1000"],
            1,
            "threshold",
        ),
        (
            &["surface", "--volume", &tooth, "--threshold", "nan"],
            1,
            "threshold",
        ),
        (&["surface"], 1, "--phantom"),
        (
            &["art", "--phantom", "ball", "--order", "upside-down"],
            1,
            "--order",
        ),
        (&["art", "--phantom", "ball", "--smooth=-1"], 1, "--smooth"),
        (
            &["render", "--volume", &tooth, "--out", "x.txt"],
            1,
            "--out",
        ),
        (
            &[
                "render",
                "--phantom",
                "ball",
                "--normals",
                "gman,gman",
                "--out",
                "x.exr",
            ],
            1,
            "--out",
        ),
        (
            &[
                "render",
                "--phantom",
                "ball",
                "--normals",
                "nope",
                "--out",
                out,
            ],
            1,
            "--normals",
        ),
        (
            &["render", "--example", "no-such-scene", "--out", out],
            1,
            "no-such-scene",
        ),
        (
            &["render", "--example", "bunny", "--out", "x.bmp"],
            1,
            "--out",
        ),
        (&["render"], 1, "scene"),
        (
            &["pattern", "--wavelength-nm", "0", "--out", out],
            1,
            "--wavelength-nm",
        ),
        (
            &["pattern", "--wavelength-nm=-645", "--out", out],
            1,
            "--wavelength-nm",
        ),
        (
            &["pattern", "--distance-mm", "nan", "--out", out],
            1,
            "--distance-mm",
        ),
        (
            &["art", "--phantom", "ball", "--solver", "sart"],
            1,
            "--source projections",
        ),
        (
            &["blob", "params", "--grid", "cubic", "--a", "1e300"],
            1,
            "a =",
        ),
    ];
    for (args, code, needle) in cases {
        let o = luz(args);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(*code), "{args:?}: {stderr}");
        assert!(
            stderr.contains(needle),
            "{args:?}: `{needle}` not in: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
    assert!(!Path::new(out).exists(), "no partial output");
    let _ = std::fs::remove_dir_all(dir);
}
