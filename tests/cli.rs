//! The `luz` tool run as a user would: exit codes, messages on stderr, JSON fields on
//! stdout, files written. Each case runs the release binary of this build.

mod support;

use std::path::Path;
use std::process::Command;
use support::{data, failure, json, luz, scratch, tooth};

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
fn meshes_are_written_as_obj_ply_and_glb() {
    let dir = scratch("mesh");
    for (ext, magic) in [
        ("glb", &b"glTF"[..]),
        ("ply", &b"ply"[..]),
        ("obj", &b"#"[..]),
    ] {
        let out = dir.join(format!("t.{ext}"));
        json(&luz(&[
            "normals",
            "--phantom",
            "torus",
            "--size",
            "15",
            "--method",
            "gman",
            "--out",
            out.to_str().unwrap(),
            "--json",
        ]));
        let bytes = std::fs::read(&out).unwrap();
        assert!(bytes.starts_with(magic), "{ext}");
    }
    let _ = std::fs::remove_dir_all(dir);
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
    // the on-axis intensity is near its maximum 4 (theory §6, issue of near-field patterns).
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
/// message that names the offending option, field or value, no panic and no output file.
#[test]
fn bad_invocations_fail_with_a_message_that_names_the_culprit() {
    let dir = scratch("bad");
    let out = dir.join("x.png");
    let out = out.to_str().unwrap();
    let tooth = tooth();
    #[rustfmt::skip]
    let cases: &[(&[&str], i32, &str)] = &[
        (&["normals", "--phantom", "cube"], 2, "cube"),
        (&["normals", "--phantom", "ball", "--method", "gmann"], 1, "--method"),
        (&["normals", "--phantom", "ball", "--method", "gman:x"], 1, "--method"),
        (&["normals", "--phantom", "ball", "--method", "face-average:3"], 1, "takes no parameter"),
        (&["normals", "--phantom", "ball", "--method", "gman:5", "--alpha", "7"], 1, "--alpha"),
        (&["normals", "--phantom", "ball", "--method", "ii", "--alpha", "7"], 1, "--alpha"),
        (&["normals", "--phantom", "ball", "--coefficients", "c.nrrd"], 1, "--coefficients"),
        (&["normals", "--phantom", "ball", "--tube", "3"], 1, "tube"),
        (&["normals", "--phantom", "torus", "--size", "2"], 1, "size"),
        (&["normals", "--volume", "/nonexistent.nrrd"], 1, "/nonexistent.nrrd"),
        (&["normals", "--volume", &tooth, "--threshold", "1000"], 1, "threshold"),
        (&["normals", "--phantom", "ball", "--alpha", "nan"], 2, "--alpha"),
        (&["normals", "--phantom", "ball", "--method", "ii:-2"], 1, "radius"),
        (&["normals", "--phantom", "ball", "--method", "sman:/nonexistent.nrrd"], 1, "/nonexistent.nrrd"),
        (&["normals", "--phantom", "ball", "--method", "sman:"], 1, "coefficient file"),
        (&["surface"], 1, "--phantom"),
        (&["surface", "--volume", &tooth, "--threshold", "nan"], 2, "--threshold"),
        (&["surface", "--volume", &tooth, "--threshold", "inf"], 2, "--threshold"),
        (&["surface", "--phantom", "ball", "--connectivity", "7"], 1, "connectivity"),
        (&["surface", "--phantom", "ball", "--size", "0"], 1, "size"),
        (&["surface", "--phantom", "ball", "--size", "99999999"], 1, "size"),
        (&["surface", "--phantom", "torus", "--tube", "nan"], 2, "--tube"),
        (&["surface", "--phantom", "torus", "--tube", "100"], 1, "tube"),
        (&["surface", "--volume", "/nonexistent.raw"], 1, "/nonexistent.raw"),
        (&["surface", "--volume", "/"], 1, "/"),
        (&["surface", "--phantom", "ball", "--out", "x.stl"], 1, "x.stl"),
        (&["art", "--phantom", "ball", "--order", "upside-down"], 1, "--order"),
        (&["art", "--phantom", "ball", "--smooth=-1"], 2, "--smooth"),
        (&["art", "--phantom", "ball", "--smooth", "nan"], 2, "--smooth"),
        (&["art", "--phantom", "ball", "--solver", "sart"], 1, "--source projections"),
        (&["art", "--phantom", "ball", "--lambda", "nan"], 2, "--lambda"),
        (&["art", "--phantom", "ball", "--lambda", "5"], 1, "lambda"),
        (&["art", "--phantom", "ball", "--projections", "0", "--source", "projections"], 1, "direction"),
        (&["art", "--phantom", "ball", "--source", "projections", "--iterations", "0"], 1, "iteration"),
        (&["art", "--phantom", "ball", "--source", "projections", "--solver", "sart", "--views-per-block", "0"], 1, "--views-per-block"),
        (&["art", "--phantom", "ball", "--solver", "simplex"], 2, "simplex"),
        (&["render", "--volume", &tooth, "--out", "x.txt"], 1, "--out"),
        (&["render", "--phantom", "ball", "--normals", "gman,gman", "--out", "x.exr"], 1, "--out"),
        (&["render", "--phantom", "ball", "--normals", "nope", "--out", out], 1, "--normals"),
        (&["render", "--example", "no-such-scene", "--out", out], 1, "no-such-scene"),
        (&["render", "--example", "bunny", "--out", "x.bmp"], 1, "--out"),
        (&["render"], 1, "scene"),
        (&["render", "--example", "bunny", "--exposure", "nan", "--out", out], 2, "--exposure"),
        (&["render", "--example", "bunny", "--exposure=-1", "--out", out], 2, "--exposure"),
        (&["render", "--example", "bunny", "--exposure", "inf", "--out", out], 2, "--exposure"),
        (&["render", "--example", "bunny", "--spp", "0", "--out", out], 1, "--spp"),
        (&["render", "--phantom", "ball", "--resolution", "5", "--out", out], 1, "--resolution"),
        (&["render", "/nonexistent/scene.toml", "--out", out], 1, "/nonexistent/scene.toml"),
        (&["pattern", "--wavelength-nm", "0", "--out", out], 1, "--wavelength-nm"),
        (&["pattern", "--wavelength-nm=-645", "--out", out], 1, "--wavelength-nm"),
        (&["pattern", "--wavelength-nm", "nan", "--out", out], 1, "--wavelength-nm"),
        (&["pattern", "--distance-mm", "nan", "--out", out], 1, "--distance-mm"),
        (&["pattern", "--distance-mm", "0", "--out", out], 1, "--distance-mm"),
        (&["pattern", "--light", "laser:nan", "--color", "spectral", "--out", out], 1, "--light"),
        (&["pattern", "--light", "laser:0", "--color", "spectral", "--out", out], 1, "--light"),
        (&["pattern", "--aperture", "polygon:100000000", "--out", out], 1, "polygon"),
        (&["pattern", "--aperture", "circle:nan", "--out", out], 1, "--aperture"),
        (&["pattern", "--aperture", "circle:-3", "--out", out], 1, "--aperture"),
        (&["pattern", "--aperture", "no-such-shape", "--out", out], 1, "no-such-shape"),
        (&["pattern", "--form", "cubed", "--out", out], 1, "--form"),
        (&["pattern", "--layout", "sideways", "--out", out], 1, "--layout"),
        (&["pattern", "--pitch-um", "0", "--out", out], 1, "--pitch-um"),
        (&["pattern", "--size", "0", "--out", out], 1, "size"),
        (&["blob", "params", "--grid", "cubic", "--a", "1e300"], 1, "a ="),
        (&["blob", "params", "--grid", "cubic", "--a", "nan"], 2, "--a"),
        (&["blob", "params", "--grid", "cubic", "--a", "inf"], 2, "--a"),
        (&["blob", "params", "--grid", "cubic", "--a=-1"], 2, "--a"),
        (&["blob", "params", "--grid", "cubic", "--alpha", "1e300"], 1, "alpha"),
        (&["blob", "params", "--grid", "cubic", "--spacing", "0", "--a", "2"], 2, "--spacing"),
        (&["blob", "params", "--grid", "hexagonal", "--a", "2"], 2, "hexagonal"),
        (&["blob", "eval", "--alpha", "10", "--a", "2", "--r", "nan"], 2, "--r"),
        (&["blob", "eval", "--alpha", "10", "--a", "2", "--r", "inf"], 2, "--r"),
        (&["blob", "eval", "--alpha", "10", "--a", "2", "--r=-1"], 2, "--r"),
        (&["blob", "eval", "--alpha", "1e300", "--a", "2", "--r", "0"], 1, "alpha"),
        (&["blob", "eval", "--alpha", "nan", "--a", "2", "--r", "0"], 2, "--alpha"),
        (&["blob", "eval", "--alpha", "10", "--a", "2", "--m", "12", "--r", "0"], 1, "m = 12"),
        (&["polar", "apply", "--stokes", "nan,0,0,0"], 1, "--stokes"),
        (&["polar", "apply", "--stokes", "1,inf,0,0"], 1, "--stokes"),
        (&["polar", "apply", "--stokes", "1,2,0,0"], 1, "--allow-unphysical"),
        (&["polar", "apply", "--stokes=-1,0,0,0"], 1, "--allow-unphysical"),
        (&["polar", "apply", "--stokes", "1,0,0"], 1, "--stokes"),
        (&["polar", "apply", "attenuator:-2"], 1, "attenuator"),
        (&["polar", "apply", "depolarizer:2"], 1, "depolarizer"),
        (&["polar", "apply", "depolarizer:-1"], 1, "depolarizer"),
        (&["polar", "apply", "linear-polarizer:nan"], 1, "linear-polarizer"),
        (&["polar", "apply", "linear-polarizer:inf"], 1, "linear-polarizer"),
        (&["polar", "apply", "quarter-wave"], 1, "quarter-wave"),
        (&["polar", "apply", "mirror:3"], 1, "mirror"),
        (&["polar", "apply", "diattenuator:1:7"], 1, "diattenuator"),
        (&["polar", "fresnel", "--eta", "1e300", "--angle", "45"], 1, "--eta"),
        (&["polar", "fresnel", "--eta", "nan", "--angle", "45"], 1, "--eta"),
        (&["polar", "fresnel", "--eta", "1.5-2i", "--angle", "45"], 1, "--eta"),
        (&["polar", "fresnel", "--eta", "1.5", "--angle", "nan"], 2, "--angle"),
        (&["bench", "normals", "--out", "/proc/version"], 1, "/proc/version"),
        (&["demo", "--out", "/proc/version"], 1, "/proc/version"),
        (&["no-such-command"], 2, "no-such-command"),
    ];
    assert!(cases.len() >= 80, "{} cases", cases.len());
    let mut failures = Vec::new();
    for (args, code, needle) in cases {
        let o = luz(args);
        let stderr = String::from_utf8_lossy(&o.stderr);
        if o.status.code() != Some(*code) || !stderr.contains(needle) || stderr.contains("panicked")
        {
            failures.push(format!(
                "{args:?}: exit {:?}, wanted {code} and `{needle}`: {stderr}",
                o.status.code()
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
    assert!(!Path::new(out).exists(), "no partial output");
    let _ = std::fs::remove_dir_all(dir);
}

/// An output that is one of the inputs is refused before any work, whatever the path's
/// spelling, and the input is left as it was.
#[test]
fn an_output_that_is_an_input_is_refused() {
    let dir = scratch("same");
    let ap = dir.join("ap.png");
    json(&luz(&[
        "pattern",
        "--aperture",
        "circle:8",
        "--size",
        "32",
        "--out",
        ap.to_str().unwrap(),
        "--json",
    ]));
    let before = std::fs::read(&ap).unwrap();
    let spelled = dir.join(".").join("ap.png");
    let o = luz(&[
        "pattern",
        "--aperture",
        ap.to_str().unwrap(),
        "--out",
        spelled.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("ap.png"));
    assert_eq!(
        std::fs::read(&ap).unwrap(),
        before,
        "the input is untouched"
    );
    let nrrd = dir.join("v.nrrd");
    json(&luz(&[
        "art",
        "--phantom",
        "ball",
        "--size",
        "9",
        "--iterations",
        "0",
        "--out",
        nrrd.to_str().unwrap(),
        "--json",
    ]));
    let o = luz(&[
        "art",
        "--volume",
        nrrd.to_str().unwrap(),
        "--out",
        nrrd.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// A write that fails through the file-size limit keeps the previous file and leaves no
/// temporary file behind.
#[test]
fn a_write_past_the_file_size_limit_keeps_the_previous_file() {
    let dir = scratch("fsize");
    let ply = dir.join("ball.ply");
    let exe = env!("CARGO_BIN_EXE_luz");
    let run = |limit: &str| {
        Command::new("sh")
            .arg("-c")
            .arg(format!(
                "ulimit -f {limit}; exec \"$0\" surface --phantom ball --size 41 --out \"$1\"",
            ))
            .arg(exe)
            .arg(&ply)
            .output()
            .unwrap()
    };
    assert!(run("unlimited").status.success());
    let good = std::fs::read(&ply).unwrap();
    let o = run("8");
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("ball.ply"));
    assert_eq!(
        std::fs::read(&ply).unwrap(),
        good,
        "the previous file is intact"
    );
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 1, "no temporary left: {left:?}");
    let _ = std::fs::remove_dir_all(dir);
}

// ---- apply, negative values, non-regular files, non-finite voxels, interrupts ----------

/// A FIFO at `path`, or `false` where `mkfifo` is not available.
fn mkfifo(path: &Path) -> bool {
    Command::new("mkfifo")
        .arg(path)
        .status()
        .is_ok_and(|s| s.success())
}

#[test]
fn options_that_do_not_apply_are_errors_not_dropped() {
    let head = data("headsq_64x64x93_int16.raw");
    for (args, culprit) in [
        (
            vec!["surface", "--phantom", "ball", "--threshold", "3"],
            "--threshold",
        ),
        (vec!["surface", "--volume", &head, "--gray"], "--gray"),
        (
            vec!["render", "--phantom", "ball", "--size", "9", "--spp", "0"],
            "--spp",
        ),
        (
            vec!["render", "--phantom", "ball", "--size", "9", "--seed", "3"],
            "--seed",
        ),
        (vec!["normals", "--volume", &head, "--size", "9"], "--size"),
        (
            vec!["surface", "--volume", &head, "--margin", "2"],
            "--margin",
        ),
        (
            vec!["normals", "--phantom", "ball", "--label", "1"],
            "--label",
        ),
        (
            vec![
                "art",
                "--phantom",
                "ball",
                "--size",
                "9",
                "--projections",
                "10",
            ],
            "--projections",
        ),
        (
            vec![
                "art",
                "--phantom",
                "ball",
                "--size",
                "9",
                "--detector",
                "20",
            ],
            "--detector",
        ),
        (
            vec![
                "art",
                "--phantom",
                "ball",
                "--size",
                "9",
                "--views-per-block",
                "2",
            ],
            "--views-per-block",
        ),
        (
            vec![
                "art",
                "--phantom",
                "ball",
                "--size",
                "9",
                "--solver",
                "sirt",
                "--order",
                "spread",
            ],
            "--order",
        ),
        (
            vec![
                "art",
                "--phantom",
                "ball",
                "--size",
                "9",
                "--gray",
                "--source",
                "projections",
            ],
            "--gray",
        ),
        (
            vec![
                "normals",
                "--phantom",
                "ball",
                "--size",
                "9",
                "--alpha",
                "2",
                "--method",
                "sobel-tricubic",
            ],
            "--alpha",
        ),
        (
            vec!["bench", "sman", "--only", "voxels", "--max-size", "41"],
            "--max-size",
        ),
        (
            vec![
                "art",
                "--phantom",
                "ball",
                "--size",
                "9",
                "--source",
                "projections",
                "--band",
                "3",
            ],
            "--band",
        ),
    ] {
        let e = failure(&args);
        assert!(e.contains(culprit), "{args:?}: {e}");
    }
}

#[test]
fn negative_values_are_values_for_every_numeric_option() {
    // A negative value reaches the option's own check instead of reading as an option.
    for (args, rule) in [
        (vec!["blob", "params", "--a", "-1"], "must be > 0"),
        (vec!["blob", "params", "--alpha", "-2"], "must be > 0"),
        (
            vec!["blob", "params", "--a", "2", "--spacing", "-1"],
            "must be > 0",
        ),
        (
            vec![
                "normals",
                "--phantom",
                "ball",
                "--size",
                "9",
                "--alpha",
                "-3",
            ],
            "must be > 0",
        ),
        (
            vec!["art", "--phantom", "ball", "--size", "9", "--lambda", "-1"],
            "must be > 0",
        ),
        (
            vec!["art", "--phantom", "ball", "--size", "9", "--smooth", "-1"],
            "must be >= 0",
        ),
        (vec!["bench", "sman", "--max-size", "-5"], "-5"),
        (vec!["surface", "--phantom", "ball", "--size", "-9"], "-9"),
    ] {
        let e = failure(&args);
        assert!(!e.contains("unexpected argument"), "{args:?}: {e}");
        assert!(e.contains(rule), "{args:?}: {e}");
    }
    let out = luz(&[
        "polar", "fresnel", "--eta", "1.5", "--angle", "-30", "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn non_regular_inputs_are_refused_at_once_naming_the_path() {
    let d = scratch("nonregular");
    let start = std::time::Instant::now();
    let fifo = d.join("v.nrrd");
    if mkfifo(&fifo) {
        let f = fifo.display().to_string();
        for args in [
            vec!["surface", "--volume", &f],
            vec!["normals", "--volume", &f],
            vec!["art", "--volume", &f],
            vec!["normals", "--phantom", "ball", "--size", "9", "--method"],
        ] {
            let mut args = args;
            let sman = format!("sman:{f}");
            if args.last() == Some(&"--method") {
                args.push(&sman);
            }
            let e = failure(&args);
            assert!(
                e.contains("v.nrrd") && e.contains("named pipe"),
                "{args:?}: {e}"
            );
        }
    }
    if Path::new("/dev/zero").exists() {
        for args in [
            vec!["surface", "--volume", "/dev/zero"],
            vec![
                "normals",
                "--phantom",
                "ball",
                "--size",
                "9",
                "--method",
                "sman",
                "--coefficients",
                "/dev/zero",
            ],
        ] {
            let e = failure(&args);
            assert!(
                e.contains("/dev/zero is a character device"),
                "{args:?}: {e}"
            );
            if args.contains(&"--coefficients") {
                assert!(e.contains("--coefficients"), "{e}");
            }
        }
    }
    assert!(start.elapsed().as_secs() < 20, "nothing blocked");
}

#[test]
fn outputs_in_missing_directories_are_refused_before_the_work() {
    let d = scratch("out-dirs");
    let missing = d.join("no/such/dir/mesh.ply").display().to_string();
    let dir = d.display().to_string();
    for args in [
        vec![
            "surface",
            "--phantom",
            "ball",
            "--size",
            "9",
            "--out",
            &missing,
        ],
        vec![
            "normals",
            "--phantom",
            "ball",
            "--size",
            "9",
            "--out",
            &missing,
        ],
        vec!["art", "--phantom", "ball", "--size", "9", "--out", &missing],
        vec!["surface", "--phantom", "ball", "--size", "9", "--out", &dir],
    ] {
        let e = failure(&args);
        assert!(e.contains("--out"), "{args:?}: {e}");
    }
}

#[test]
fn bench_inputs_are_checked_before_any_work() {
    let d = scratch("bench-inputs");
    let out = d.join("out").display().to_string();
    let start = std::time::Instant::now();
    let e = failure(&[
        "bench",
        "sman",
        "--quick",
        "--with",
        "/nonexistent",
        "--out",
        &out,
    ]);
    assert!(e.contains("--with") && e.contains("/nonexistent"), "{e}");
    let file = d.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let f = file.display().to_string();
    let e = failure(&["bench", "sman", "--quick", "--with", &f, "--out", &out]);
    assert!(e.contains("is not a directory"), "{e}");
    let empty = d.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let e = failure(&[
        "bench",
        "sman",
        "--quick",
        "--with",
        &empty.display().to_string(),
        "--out",
        &out,
    ]);
    assert!(e.contains("sman_projections.csv"), "{e}");
    let e = failure(&["bench", "sman", "--only", "convergence", "--with", &f]);
    assert!(e.contains("--with does not apply"), "{e}");
    assert!(start.elapsed().as_secs() < 20, "the checks come first");
    assert!(!d.join("out").exists(), "nothing was written");
}

#[cfg(unix)]
#[test]
fn an_interrupted_mesh_write_leaves_no_temporary() {
    use std::os::unix::process::ExitStatusExt;
    let d = scratch("sigint");
    let out = d.join("ball.ply");
    let temps = || {
        std::fs::read_dir(&d)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
            .count()
    };
    // Interrupt the write once its temporary exists (a few tries: the write is short).
    let mut interrupted = false;
    for _ in 0..5 {
        let mut child = Command::new(env!("CARGO_BIN_EXE_luz"))
            .args(["surface", "--phantom", "ball", "--size", "161", "--out"])
            .arg(&out)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        while temps() == 0 && child.try_wait().unwrap().is_none() {
            std::thread::yield_now();
        }
        if child.try_wait().unwrap().is_none() {
            let _ = Command::new("kill")
                .args(["-INT", &child.id().to_string()])
                .status();
        }
        let status = child.wait().unwrap();
        assert_eq!(temps(), 0, "no temporary after {status:?}");
        if status.signal() == Some(2) {
            interrupted = true;
            break;
        }
    }
    if !interrupted {
        eprintln!("the write always finished before the interrupt: nothing left to check");
    }
}
