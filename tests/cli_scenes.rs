//! `luz render` and `luz pattern` given scene files and specs a careless or hostile user
//! writes: an output that the scene reads, recursion and counts over their limits,
//! non-regular files, errors that name the key in the user's file, parameters that do not
//! apply. Each case runs the release binary of this build.

mod support;

use std::path::Path;
use std::process::{Command, Output};
use std::time::{Duration, Instant};
use support::{luz, scratch};

/// The run failed with exit code 1 (an error, not a crash) and said `what` on stderr.
fn refused(out: &Output) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    stderr
}

const HEAD: &str = r#"
[camera]
position = [0.0, 0.0, 5.0]
look_at = [0.0, 0.0, 0.0]
width = 16
height = 16

[materials.white]
type = "matte"
albedo = [0.8, 0.8, 0.8]

[[lights]]
type = "point"
position = [2.0, 4.0, 3.0]
intensity = [20.0, 20.0, 20.0]
"#;

const SPHERE: &str = "\n[[shapes]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\n\
                      radius = 1.0\nmaterial = \"white\"\n";

fn write_scene(dir: &Path, text: &str) -> String {
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

#[test]
fn render_refuses_an_output_the_scene_reads_as_a_texture() {
    let dir = scratch("texture");
    let mut tex = image::RgbImage::new(8, 8);
    tex.put_pixel(0, 0, image::Rgb([255, 255, 255]));
    tex.save(dir.join("ap.png")).unwrap();
    let before = std::fs::read(dir.join("ap.png")).unwrap();
    let scene = write_scene(
        &dir,
        &format!(
            "{HEAD}\n[materials.disc]\ntype = \"diffraction\"\nbase = \"white\"\n\
             pattern = \"ap.png\"\n{}",
            SPHERE.replace("\"white\"", "\"disc\"")
        ),
    );
    // The same file under another spelling.
    let out = dir.join("sub/../ap.png");
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    let e = refused(&luz(&["render", &scene, "--out", out.to_str().unwrap()]));
    assert!(
        e.contains("same file as the input") && e.contains("ap.png"),
        "{e}"
    );
    assert_eq!(std::fs::read(dir.join("ap.png")).unwrap(), before);
    // The scene file itself, as an EXR-named hard link.
    let link = dir.join("scene.exr");
    std::fs::hard_link(&scene, &link).unwrap();
    let e = refused(&luz(&["render", &scene, "--out", link.to_str().unwrap()]));
    assert!(e.contains("same file as the input"), "{e}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn render_refuses_an_output_the_scene_reads_as_a_volume() {
    let dir = scratch("volume");
    // A "volume" that is an EXR path: refused before the volume reader runs.
    let scene = write_scene(
        &dir,
        &format!("{HEAD}\n[[shapes]]\ntype = \"volume\"\nfile = \"v.exr\"\nmaterial = \"white\"\n"),
    );
    std::fs::write(dir.join("v.exr"), b"not a volume").unwrap();
    let out = dir.join("v.exr");
    let e = refused(&luz(&["render", &scene, "--out", out.to_str().unwrap()]));
    assert!(
        e.contains("same file as the input") && e.contains("v.exr"),
        "{e}"
    );
    assert_eq!(std::fs::read(&out).unwrap(), b"not a volume");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn deep_recursion_is_an_error_not_a_crash() {
    let dir = scratch("depth");
    let scene = write_scene(
        &dir,
        &format!(
            "{HEAD}\n[materials.glass]\ntype = \"glass\"\nior = 1.5\n\n[render]\nmax_depth = 3000\n{}",
            SPHERE.replace("\"white\"", "\"glass\"")
        ),
    );
    let out = dir.join("r.png");
    let e = refused(&luz(&["render", &scene, "--out", out.to_str().unwrap()]));
    assert!(
        e.contains("render.max_depth") && e.contains("3000") && e.contains("1024"),
        "{e}"
    );
    assert!(!out.exists());
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn sample_counts_over_their_limits_are_refused() {
    let dir = scratch("counts");
    let scene = write_scene(&dir, &format!("{HEAD}{SPHERE}"));
    let out = dir.join("r.png");
    let o = out.to_str().unwrap();
    let e = refused(&luz(&["render", &scene, "--out", o, "--spp", "4294967295"]));
    assert!(e.contains("--spp 4294967295") && e.contains("65536"), "{e}");
    let scene = write_scene(
        &dir,
        &format!("{HEAD}{SPHERE}\n[render]\nspp = 4294967295\n"),
    );
    let e = refused(&luz(&["render", &scene, "--out", o]));
    assert!(e.contains("render.spp"), "{e}");
    let scene = write_scene(
        &dir,
        &format!("{HEAD}{SPHERE}\n[render]\narea_samples = 4e9\n"),
    );
    let e = refused(&luz(&["render", &scene, "--out", o]));
    assert!(e.contains("render.area_samples"), "{e}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn non_regular_scene_and_mesh_files_are_refused_at_once() {
    let dir = scratch("devices");
    let out = dir.join("r.png");
    let o = out.to_str().unwrap();
    if Path::new("/dev/zero").exists() {
        let scene = write_scene(
            &dir,
            &format!(
                "{HEAD}\n[[shapes]]\ntype = \"mesh\"\nfile = \"/dev/zero\"\nmaterial = \"white\"\n"
            ),
        );
        let t = Instant::now();
        let e = refused(&luz(&["render", &scene, "--out", o]));
        assert!(t.elapsed() < Duration::from_secs(10));
        assert!(
            e.contains("shapes[0].file") && e.contains("/dev/zero"),
            "{e}"
        );
    }
    let fifo = dir.join("pipe.toml");
    let made = Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success());
    if made {
        let t = Instant::now();
        let e = refused(&luz(&["render", fifo.to_str().unwrap(), "--out", o]));
        assert!(t.elapsed() < Duration::from_secs(10));
        assert!(e.contains("FIFO") && e.contains("pipe.toml"), "{e}");
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn scene_errors_name_the_key_in_the_users_file() {
    let dir = scratch("keys");
    let out = dir.join("r.png");
    let o = out.to_str().unwrap();
    let volume = "\n[[shapes]]\ntype = \"volume\"\nphantom = { kind = \"ball\", size = 9 }\n\
                  material = \"white\"\n";
    // shapes[0] a volume: the bad sphere is shapes[2], as the file counts.
    let bad = SPHERE.replace("radius = 1.0", "radius = -1.0");
    let scene = write_scene(&dir, &format!("{HEAD}{volume}{SPHERE}{bad}"));
    let e = refused(&luz(&["render", &scene, "--out", o]));
    assert!(e.contains("shapes[2].radius"), "{e}");
    for (change, key) in [
        ("size = 9 }", "shapes[0].phantom"),
        ("material = \"white\"\n", "shapes[0].sman.smooth"),
    ] {
        let edited = match key {
            "shapes[0].phantom" => volume.replacen(change, "size = 9, sise = 3 }", 1),
            _ => volume.replacen(
                change,
                "material = \"white\"\nnormals = \"sman\"\nsman = { smooth = nan }\n",
                1,
            ),
        };
        let scene = write_scene(&dir, &format!("{HEAD}{edited}"));
        let e = refused(&luz(&["render", &scene, "--out", o]));
        assert!(e.contains(key) && !e.contains(" a = "), "{key}: {e}");
    }
    let scene = write_scene(
        &dir,
        &format!(
            "{HEAD}\n[materials.disc]\ntype = \"diffraction\"\nbase = \"white\"\n\
             pattern = {{ bessel = 0.04 }}\n{SPHERE}"
        ),
    );
    let e = refused(&luz(&["render", &scene, "--out", o]));
    assert!(
        e.contains("materials.disc.pattern") && e.contains("airy") && !e.contains("untagged"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn pattern_refuses_parameters_that_do_not_apply() {
    let dir = scratch("pattern");
    let out = dir.join("p.png");
    let o = out.to_str().unwrap();
    for (args, said) in [
        (&["--aperture", "circle:1:2:3"][..], "`2:3` does not apply"),
        (&["--aperture", "slit:2:5"][..], "`5` does not apply"),
        (&["--form", "squared:3"][..], "`:3` does not apply"),
        (&["--form", "modulus:1"][..], "`:1` does not apply"),
    ] {
        let mut all = vec!["pattern", "--size", "32", "--out", o];
        all.extend_from_slice(args);
        let e = refused(&luz(&all));
        assert!(e.contains(said), "{args:?}: {e}");
        assert!(!out.exists());
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn pattern_refuses_an_aperture_that_is_not_a_regular_file() {
    let dir = scratch("pattern-fifo");
    let fifo = dir.join("ap.png");
    let made = Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success());
    if !made {
        return;
    }
    let out = dir.join("p.png");
    let t = Instant::now();
    let e = refused(&luz(&[
        "pattern",
        "--aperture",
        fifo.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(t.elapsed() < Duration::from_secs(10));
    assert!(e.contains("FIFO"), "{e}");
    let _ = std::fs::remove_dir_all(dir);
}
