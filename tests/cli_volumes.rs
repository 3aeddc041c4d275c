//! The tool on volume files as a user would run it: smooth surfaces, label maps, negative
//! thresholds, non-finite voxels and volumes tracked in blocks. Each case runs the release
//! binary of this build.

mod support;

use std::path::{Path, PathBuf};
use support::{data, failure, json, luz, scratch, tooth};

/// Writes a raw uint8 label map with its JSON sidecar: label 1 is the lower half of a
/// ball, label 2 the upper half (they share a flat boundary), label 7 a separate block.
fn label_map(dir: &Path) -> PathBuf {
    let n = 28usize;
    let mut v = vec![0u8; n * n * n];
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                let p = [x as f64 - 11.3, y as f64 - 12.1, z as f64 - 12.6];
                let inside = p.iter().map(|c| c * c).sum::<f64>() < 81.0;
                let i = x + n * (y + n * z);
                if inside {
                    v[i] = if z < 12 { 1 } else { 2 };
                } else if x >= 23 && y >= 22 && (3..8).contains(&z) {
                    v[i] = 7;
                }
            }
        }
    }
    let raw = dir.join("labels.raw");
    std::fs::write(&raw, &v).unwrap();
    std::fs::write(
        dir.join("labels.json"),
        format!(r#"{{"dims": [{n}, {n}, {n}], "dtype": "uint8"}}"#),
    )
    .unwrap();
    raw
}

#[test]
fn smooth_surfaces_keep_the_topology_and_report_their_step() {
    for gray in [true, false] {
        let mut args = vec!["surface", "--phantom", "torus", "--size", "31"];
        if gray {
            args.push("--gray");
        }
        let voxel = json(&luz(&[args.as_slice(), &["--json"]].concat()));
        let smooth = json(&luz(
            &[args.as_slice(), &["--surface", "smooth", "--json"]].concat()
        ));
        for k in ["vertices", "faces", "edges", "components", "euler"] {
            assert_eq!(voxel[k], smooth[k], "{k}");
        }
        assert_eq!(smooth["surface"], "smooth");
        assert!(smooth["surface_seconds"].as_f64().unwrap() > 0.0);
        assert!(smooth["held_off_level"].is_u64());
        assert_eq!(voxel["surface_seconds"], 0.0);
    }
    let j = json(&luz(&[
        "normals",
        "--phantom",
        "torus",
        "--size",
        "41",
        "--gray",
        "--surface",
        "smooth",
        "--json",
    ]));
    assert!(j["mean_deg"].as_f64().unwrap() < 0.6, "{j}");
    assert!(j["total_seconds"].as_f64().unwrap() >= j["surface_seconds"].as_f64().unwrap());
    assert!(j["reasons"].is_object());
    let out = luz(&["surface", "--phantom", "ball", "--surface", "smoothed"]);
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("--surface") && e.contains("smooth"), "{e}");
}

#[test]
fn label_maps_give_one_surface_per_label() {
    let dir = scratch("labels");
    let raw = label_map(&dir);
    let raw = raw.to_str().unwrap();
    let one = json(&luz(&[
        "surface", "--volume", raw, "--label", "2", "--json",
    ]));
    assert_eq!(one["label"], serde_json::Value::Null);
    assert_eq!(one["threshold"], 2.0);
    assert_eq!(one["euler"], 2);
    let out = dir.join("labels.ply");
    let all = json(&luz(&[
        "normals",
        "--volume",
        raw,
        "--label",
        "all",
        "--surface",
        "smooth",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]));
    let labels = all["labels"].as_array().unwrap();
    let names: Vec<i64> = labels
        .iter()
        .map(|l| l["label"].as_i64().unwrap())
        .collect();
    assert_eq!(names, [1, 2, 7]);
    for l in labels {
        assert_eq!(l["source"], "binary");
        let f = dir.join(format!("labels_label{}.ply", l["label"]));
        assert!(f.is_file(), "{}", f.display());
    }
    // `luz surface` places a label against its neighbours as `luz normals` does.
    let placed = json(&luz(&[
        "surface",
        "--volume",
        raw,
        "--label",
        "1",
        "--surface",
        "smooth",
        "--json",
    ]));
    assert_eq!(placed["held_off_level"], labels[0]["held_off_level"]);
    assert_eq!(placed["held_folds"], labels[0]["held_folds"]);
    let out = luz(&["surface", "--volume", raw, "--label", "3"]);
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("label 3") && e.contains("1, 2, 7"), "{e}");
    let out = luz(&[
        "surface",
        "--volume",
        raw,
        "--label",
        "2",
        "--threshold",
        "1",
    ]);
    assert!(!out.status.success());
    let out = luz(&[
        "render", "--volume", raw, "--label", "all", "--out", "x.png",
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--label N"));
}

#[test]
fn every_volume_command_lists_the_formats_the_readers_take() {
    for command in ["surface", "normals", "render", "art"] {
        let out = luz(&[command, "--help"]);
        assert!(out.status.success());
        let help = String::from_utf8_lossy(&out.stdout)
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ");
        assert!(
            help.contains(luz_surface::io::VOLUME_FORMATS),
            "luz {command} --help does not list the volume formats: {help}"
        );
    }
}

#[test]
fn negative_thresholds_need_no_equals_sign() {
    // Hounsfield thresholds are often negative: `--threshold -5` is a value, not an option.
    let head = data("headsq_64x64x93_int16.raw");
    let spaced = json(&luz(&[
        "surface",
        "--volume",
        &head,
        "--threshold",
        "-5",
        "--json",
    ]));
    let joined = json(&luz(&[
        "surface",
        "--volume",
        &head,
        "--threshold=-5",
        "--json",
    ]));
    assert_eq!(spaced["threshold"], -5.0);
    assert_eq!(spaced["faces"], joined["faces"]);
    let out = luz(&["normals", "--volume", &head, "--threshold", "-5", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

// ---- Reliability, second round: inputs checked before the work, options that do not

/// A 9³ float32 raw volume (with its sidecar) of a ball of 100 in 0, one voxel `odd`.
fn ball_with(dir: &Path, odd: f32) -> String {
    let mut bytes = Vec::new();
    for z in 0..9i32 {
        for y in 0..9i32 {
            for x in 0..9i32 {
                let r2 = (x - 4).pow(2) + (y - 4).pow(2) + (z - 4).pow(2);
                let v = if (x, y, z) == (0, 0, 0) {
                    odd
                } else if r2 <= 9 {
                    100.0
                } else {
                    0.0
                };
                bytes.extend_from_slice(&v.to_le_bytes());
            }
        }
    }
    let raw = dir.join("ball.raw");
    std::fs::write(&raw, bytes).unwrap();
    std::fs::write(
        dir.join("ball.json"),
        r#"{"dims":[9,9,9],"dtype":"float32"}"#,
    )
    .unwrap();
    raw.display().to_string()
}

#[test]
fn one_infinite_voxel_keeps_the_finite_midpoint() {
    let d = scratch("inf-voxel");
    let ball = ball_with(&d, f32::INFINITY);
    let j = json(&luz(&["surface", "--volume", &ball, "--json"]));
    assert_eq!(j["threshold"], 50.0);
    let j = json(&luz(&["normals", "--volume", &ball, "--json"]));
    assert_eq!(j["threshold"], 50.0);
    let j = json(&luz(&[
        "normals",
        "--volume",
        &ball,
        "--surface",
        "smooth",
        "--json",
    ]));
    assert_eq!(j["threshold"], 50.0);
}

/// `--chunk`: a volume file tracked in blocks gives the surface of the whole-volume run
/// (counts, topology, the threshold), for `luz surface` on both surfaces and `luz normals`
/// with a local method; the mesh written holds the same vertices.
#[test]
fn volumes_tracked_in_blocks_give_the_whole_volumes_surface() {
    let dir = scratch("chunk");
    let tooth = tooth();
    for surface in ["voxel", "smooth"] {
        let whole = json(&luz(&[
            "surface",
            "--volume",
            &tooth,
            "--surface",
            surface,
            "--chunk",
            "0",
            "--json",
        ]));
        let blocks = json(&luz(&[
            "surface",
            "--volume",
            &tooth,
            "--surface",
            surface,
            "--chunk",
            "24",
            "--json",
        ]));
        for key in [
            "vertices",
            "faces",
            "edges",
            "components",
            "euler",
            "threshold",
        ] {
            assert_eq!(whole[key], blocks[key], "{surface}: {key}");
        }
        assert!(whole.get("blocks").is_none());
        assert!(blocks["blocks"].as_u64().unwrap() > 8, "{blocks}");
    }
    let (a, b) = (dir.join("whole.obj"), dir.join("blocks.obj"));
    for (chunk, out) in [("0", &a), ("20", &b)] {
        let j = json(&luz(&[
            "normals",
            "--volume",
            &tooth,
            "--method",
            "gman",
            "--chunk",
            chunk,
            "--out",
            out.to_str().unwrap(),
            "--json",
        ]));
        assert!(j["total_seconds"].as_f64().unwrap() > 0.0);
    }
    let vertices = |p: &Path| {
        let mut v: Vec<String> = std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .filter(|l| l.starts_with("v "))
            .map(str::to_string)
            .collect();
        v.sort();
        v
    };
    assert_eq!(vertices(&a), vertices(&b));
    let e = failure(&["surface", "--volume", &tooth, "--chunk", "big"]);
    assert!(e.contains("--chunk"), "{e}");
}
