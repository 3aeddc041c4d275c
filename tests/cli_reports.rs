//! What the tool reports about a run and its figures: the whole time with its stages in
//! every command's `--json`, what it wrote, and the gallery captions whose commands remake
//! their figures alone. Each case runs the release binary of this build.

mod support;

use std::process::Command;
use support::{json, luz, scratch};

/// The `stages` of a `--json` report are finite and not negative and add up to
/// `total_seconds`, the whole time of the run; every number in it is finite.
fn assert_stages_add_up(j: &serde_json::Value, what: &str, stages: &[&str]) {
    let mut sum = 0.0;
    for key in stages {
        let s = j[key]
            .as_f64()
            .unwrap_or_else(|| panic!("{what}: no stage {key} in {j}"));
        assert!(s.is_finite() && s >= 0.0, "{what}: {key} = {s}");
        sum += s;
    }
    let total = j["total_seconds"]
        .as_f64()
        .unwrap_or_else(|| panic!("{what}: no total_seconds in {j}"));
    assert!(
        (sum - total).abs() <= 1e-9 * total.max(1.0),
        "{what}: stages {stages:?} add up to {sum}, total {total}"
    );
    // Only finite numbers anywhere in the report (JSON has no NaN or infinity).
    fn finite(v: &serde_json::Value) -> bool {
        match v {
            serde_json::Value::Number(n) => n.as_f64().is_some_and(f64::is_finite),
            serde_json::Value::Array(a) => a.iter().all(finite),
            serde_json::Value::Object(o) => o.values().all(finite),
            _ => true,
        }
    }
    assert!(finite(j), "{what}: {j}");
}

#[test]
fn every_command_reports_the_whole_time_with_its_stages() {
    let dir = scratch("stages");
    let out = |f: &str| dir.join(f).display().to_string();
    let (png, ply, glb, pattern) = (out("r.png"), out("s.ply"), out("n.glb"), out("p.png"));
    let scene = json(&luz(&[
        "render",
        "--example",
        "bunny",
        "--out",
        &png,
        "--json",
    ]));
    let render = ["load_s", "build_s", "render_s", "write_s"];
    assert_stages_add_up(&scene, "render --example", &render);
    assert_eq!(scene["seconds"], scene["total_seconds"]);
    let volume = json(&luz(&[
        "render",
        "--phantom",
        "torus",
        "--size",
        "21",
        "--normals",
        "face-average,gman",
        "--resolution",
        "32",
        "--out",
        &png,
        "--json",
    ]));
    assert_stages_add_up(&volume, "render --phantom", &render);
    assert_eq!(volume["seconds"], volume["total_seconds"]);
    let p = json(&luz(&[
        "pattern", "--size", "32", "--out", &pattern, "--json",
    ]));
    let stages = ["aperture_s", "fft_s", "bands_s", "tone_map_s", "write_s"];
    assert_stages_add_up(&p, "pattern", &stages);
    assert_eq!(p["seconds"], p["total_seconds"]);
    let phantom = ["--phantom", "ball", "--size", "15"];
    let with = |cmd: &str, extra: &[&str]| {
        let mut a = vec![cmd];
        a.extend_from_slice(&phantom);
        a.extend_from_slice(extra);
        a.push("--json");
        json(&luz(&a))
    };
    let surface = with("surface", &["--out", &ply]);
    assert_stages_add_up(&surface, "surface", &["load_s", "track_s", "write_s"]);
    let normals = with("normals", &["--out", &glb]);
    let stages = ["load_s", "surface_s", "normals_s", "write_s"];
    assert_stages_add_up(&normals, "normals", &stages);
    let art = with("art", &["--iterations", "2"]);
    let stages = ["load_s", "fit_s", "track_s", "sman_s"];
    assert_stages_add_up(&art, "art", &stages);
    let blob = json(&luz(&["blob", "params", "--a", "2.4", "--json"]));
    assert_stages_add_up(&blob, "blob params", &["compute_s"]);
    let polar = json(&luz(&[
        "polar", "fresnel", "--eta", "1.5", "--angle", "30", "--json",
    ]));
    assert_stages_add_up(&polar, "polar fresnel", &["compute_s"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn normals_and_surface_say_what_they_wrote_and_how_long_it_took() {
    let dir = scratch("wrote");
    for (cmd, file) in [("surface", "s.glb"), ("normals", "n.glb")] {
        let path = dir.join(file);
        let out = luz(&[
            cmd,
            "--phantom",
            "ball",
            "--size",
            "15",
            "--out",
            &path.display().to_string(),
        ]);
        assert!(out.status.success(), "{cmd}");
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            text.contains(&format!("wrote {}", path.display())),
            "{cmd}: {text}"
        );
        assert!(text.contains("whole run in "), "{cmd}: {text}");
        assert!(path.is_file(), "{cmd}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The figures of a gallery page: (file, command), HTML entities undone.
fn page_figures(page: &str) -> Vec<(String, String)> {
    let unescape = |s: &str| {
        s.replace("&lt;", "<")
            .replace("&gt;", ">")
            .replace("&quot;", "\"")
            .replace("&amp;", "&")
    };
    let between = |s: &str, a: &str, b: &str| -> Option<String> {
        let i = s.find(a)? + a.len();
        Some(unescape(&s[i..i + s[i..].find(b)?]))
    };
    page.split("<figure")
        .skip(1)
        .filter_map(|f| {
            let file = between(f, "<img src=\"", "\"")
                .or_else(|| between(f, "File: <a href=\"", "\""))
                .or_else(|| between(f, "<script src=\"", "\""))?;
            Some((file, between(f, "Command: <code>", "</code>")?))
        })
        .collect()
}

#[test]
fn caption_commands_remake_their_figures_alone() {
    let dir = scratch("captions");
    let gallery = dir.join("gallery");
    let out = luz(&[
        "demo",
        "--quick",
        "--only",
        "blobs,polarization,patterns",
        "--out",
        &gallery.display().to_string(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let page = std::fs::read_to_string(gallery.join("index.html")).unwrap();
    let figures = page_figures(&page);
    assert!(figures.len() > 20, "{} figures", figures.len());
    for (file, command) in &figures {
        assert!(command.starts_with("luz "), "{file}: {command}");
        assert!(
            !command.contains('{'),
            "{file}: a struct literal, not a command: {command}"
        );
        assert!(!command.ends_with("luz demo"), "{file}: {command}");
    }
    // Every `luz demo --only` command of the page, and a sample of pattern commands: each
    // succeeds, and the file its figure shows is there (for patterns, the same bytes).
    let mut ran = std::collections::BTreeSet::new();
    let mut patterns = 0;
    for (file, command) in &figures {
        let words: Vec<&str> = command.split_whitespace().skip(1).collect();
        if words.first() == Some(&"demo") {
            let fresh = dir.join(format!("remade-{}", ran.len()));
            let mut args: Vec<String> = words.iter().map(|w| w.to_string()).collect();
            let at = args.iter().position(|w| w == "--out").expect("--out");
            args[at + 1] = fresh.display().to_string();
            if ran.insert(command.clone()) {
                let args: Vec<&str> = args.iter().map(String::as_str).collect();
                let out = luz(&args);
                assert!(
                    out.status.success(),
                    "{command}: {}",
                    String::from_utf8_lossy(&out.stderr)
                );
                assert!(fresh.join(file).is_file(), "{command} did not write {file}");
            }
        } else if words.first() == Some(&"pattern") && patterns < 3 && !file.ends_with(".exr") {
            if patterns > 0 && !command.contains("--colour") {
                continue;
            }
            patterns += 1;
            let cwd = dir.join(format!("pattern-{patterns}"));
            std::fs::create_dir_all(cwd.join("pattern")).unwrap();
            let out = Command::new(env!("CARGO_BIN_EXE_luz"))
                .args(&words)
                .current_dir(&cwd)
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "{command}: {}",
                String::from_utf8_lossy(&out.stderr)
            );
            assert_eq!(
                std::fs::read(cwd.join(file)).unwrap(),
                std::fs::read(gallery.join(file)).unwrap(),
                "{command} does not remake {file}"
            );
        }
    }
    assert_eq!(ran.len(), 3, "{ran:?}");
    assert!(patterns >= 2);
    let _ = std::fs::remove_dir_all(&dir);
}
