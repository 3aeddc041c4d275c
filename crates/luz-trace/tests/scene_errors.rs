//! Scene files that a careless or hostile user writes: deep recursion, files that are not
//! regular files or never end, and values whose errors must name the key as the file
//! writes it (shape indices after extension shapes, unknown keys in every table, type
//! errors inside `[[shapes]]`, tiny values that would make NaN, counts over their limits).

use luz_trace::scene_file::{ShapeExtension, load_reporting, parse, parse_with, read};
use luz_trace::{MAX_AREA_SAMPLES, MAX_DEPTH, MAX_SPP, Mesh, TraceError, render};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// A fresh directory for one test's files.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("luz-trace-errors-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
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

[materials.glass]
type = "glass"
ior = 1.5

[[lights]]
type = "point"
position = [2.0, 4.0, 3.0]
intensity = [20.0, 20.0, 20.0]
"#;

/// A glass sphere (every internal reflection one level deeper) at `max_depth`, with a
/// polarizing shell around it when `polarized`.
fn glass_sphere(max_depth: u32, polarized: bool) -> String {
    let shell = if polarized {
        "[materials.pol]\ntype = \"polarizer\"\nangle = 20.0\n\n[[shapes]]\ntype = \"sphere\"\n\
         centre = [0.0, 0.0, 0.0]\nradius = 1.5\nmaterial = \"pol\"\n"
    } else {
        ""
    };
    format!(
        "{HEAD}\n[render]\nmax_depth = {max_depth}\n\n[[shapes]]\ntype = \"sphere\"\n\
         centre = [0.0, 0.0, 0.0]\nradius = 1.0\nmaterial = \"glass\"\n\n[[shapes]]\n\
         type = \"plane\"\npoint = [0.0, 0.0, -3.0]\nnormal = [0.0, 0.0, 1.0]\nsize = 20.0\n\
         material = \"white\"\n\n{shell}"
    )
}

fn err(text: &str) -> String {
    match parse(text, Path::new(".")) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn a_glass_sphere_at_the_depth_limit_renders_finite_in_both_radiance_types() {
    for polarized in [false, true] {
        let scene = parse(&glass_sphere(MAX_DEPTH, polarized), Path::new(".")).unwrap();
        // Called from a thread with a small stack, as a binding's thread may have: the
        // recursion runs on the render's own threads.
        let (image, stats) = std::thread::Builder::new()
            .stack_size(256 << 10)
            .spawn(move || render(&scene))
            .unwrap()
            .join()
            .expect("the render does not overflow its stack");
        assert_eq!(stats.polarized, polarized);
        assert!(image.rgb.iter().all(|p| p.is_finite()));
        assert!(image.rgb.iter().any(|p| p.max_element() > 0.0));
        // The paths inside the sphere went all the way down.
        assert!(
            stats.rays > 40 * u64::from(MAX_DEPTH),
            "{} rays",
            stats.rays
        );
    }
}

#[test]
fn a_depth_over_the_limit_is_refused_naming_key_value_and_limit() {
    let e = err(&glass_sphere(3000, false));
    assert!(
        e.contains("render.max_depth") && e.contains("3000") && e.contains(&MAX_DEPTH.to_string()),
        "{e}"
    );
    let e = err(&glass_sphere(MAX_DEPTH + 1, true));
    assert!(e.contains("render.max_depth"), "{e}");
}

#[test]
fn settings_raised_after_building_render_at_the_limits() {
    let camera = |w| {
        luz_trace::Camera::look_at(
            glam::Vec3::new(0.0, 0.0, 5.0),
            glam::Vec3::ZERO,
            glam::Vec3::Y,
            40.0,
            w,
            w,
        )
        .unwrap()
    };
    let mut scene = parse(&glass_sphere(5, false), Path::new(".")).unwrap();
    scene.settings.max_depth = u32::MAX;
    scene.camera = camera(4);
    let (image, _) = render(&scene);
    assert!(image.rgb.iter().all(|p| p.is_finite()));
    // One pixel of a matte sphere: the samples are held to MAX_SPP.
    let mut scene = parse(&format!("{HEAD}{SPHERE}"), Path::new(".")).unwrap();
    scene.settings.spp = u32::MAX;
    scene.settings.area_samples = u32::MAX;
    scene.camera = camera(1);
    let (image, stats) = render(&scene);
    assert!(image.rgb[0].is_finite());
    assert!(stats.rays <= 4 * u64::from(MAX_SPP), "{} rays", stats.rays);
}

#[test]
fn the_builder_refuses_a_depth_over_the_limit() {
    let cam = luz_trace::Camera::look_at(
        glam::Vec3::new(0.0, 0.0, 5.0),
        glam::Vec3::ZERO,
        glam::Vec3::Y,
        40.0,
        8,
        8,
    )
    .unwrap();
    let mut b = luz_trace::SceneBuilder::new(cam);
    b.settings_mut().max_depth = 3000;
    let e = b.build().unwrap_err().to_string();
    assert!(e.contains("max_depth") && e.contains("3000"), "{e}");
}

#[test]
fn counts_over_their_limits_are_refused_with_their_keys() {
    let e = err(&format!("{HEAD}\n[render]\nspp = 4294967295\n"));
    assert!(
        e.contains("render.spp") && e.contains(&MAX_SPP.to_string()),
        "{e}"
    );
    let e = err(&format!("{HEAD}\n[render]\narea_samples = 4000000000\n"));
    assert!(
        e.contains("render.area_samples") && e.contains(&MAX_AREA_SAMPLES.to_string()),
        "{e}"
    );
    let e = err(&format!("{HEAD}\n[render]\narea_samples = 4e9\n"));
    assert!(e.contains("render.area_samples"), "{e}");
    // Under the per-pixel limit, over the limit of the whole render.
    let big = HEAD
        .replace("width = 16", "width = 4096")
        .replace("height = 16", "height = 4096");
    let e = err(&format!("{big}\n[render]\nspp = 65536\n"));
    assert!(
        e.contains("render.spp") && e.contains("camera samples"),
        "{e}"
    );
}

/// Stands in for luz-pipeline's `type = "volume"` shapes: one quad, its own keys checked.
struct Stand;

impl ShapeExtension for Stand {
    fn kind(&self) -> &str {
        "volume"
    }
    fn mesh(&self, fields: toml::Table, _: &Path, field: &str) -> Result<Mesh, TraceError> {
        let mut k = luz_trace::scene_file::Keys::of(fields, field);
        let _: Option<String> = k.get("file")?;
        k.finish()?;
        let p = [
            glam::Vec3::ZERO,
            glam::Vec3::X,
            glam::Vec3::new(1.0, 1.0, 0.0),
            glam::Vec3::Y,
        ];
        Mesh::new(p.to_vec(), None, Vec::new(), vec![[0, 1, 2, 3]])
    }
    fn inputs(&self, fields: &toml::Table, base: &Path) -> Vec<PathBuf> {
        fields
            .get("file")
            .and_then(toml::Value::as_str)
            .map(|f| base.join(f))
            .into_iter()
            .collect()
    }
}

const VOLUME: &str = "\n[[shapes]]\ntype = \"volume\"\nfile = \"v.raw\"\nmaterial = \"white\"\n";
const SPHERE: &str = "\n[[shapes]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\n\
                      radius = 1.0\nmaterial = \"white\"\n";

fn err_with(text: &str) -> String {
    match parse_with(text, Path::new("."), &[&Stand]) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn errors_after_extension_shapes_name_the_index_in_the_file() {
    // shapes[0] and [2] volumes, the bad sphere is shapes[4].
    let text = format!(
        "{HEAD}{VOLUME}{SPHERE}{VOLUME}{SPHERE}{}",
        SPHERE.replace("radius = 1.0", "radius = -2.0")
    );
    let e = err_with(&text);
    assert!(e.contains("shapes[4].radius"), "{e}");
    // A bad placement of the volume shape shapes[1].
    let text = format!(
        "{HEAD}{SPHERE}{}{SPHERE}",
        VOLUME.replace("material", "axis = [0.0, 0.0, 0.0]\nmaterial")
    );
    let e = err_with(&text);
    assert!(e.contains("shapes[1].axis"), "{e}");
    // An unknown key of an extension shape, and a type error in a later shape.
    let e = err_with(&format!(
        "{HEAD}{SPHERE}{}",
        VOLUME.replace("file", "fille")
    ));
    assert!(e.contains("shapes[1]") && e.contains("fille"), "{e}");
    let mesh =
        "\n[[shapes]]\ntype = \"mesh\"\nfile = \"x.obj\"\nsmooth = 1\nmaterial = \"white\"\n";
    let e = err_with(&format!("{HEAD}{VOLUME}{SPHERE}{mesh}"));
    assert!(
        e.contains("shapes[2].smooth") && e.contains("expected a boolean"),
        "{e}"
    );
}

fn with_pattern(pattern: &str) -> String {
    format!(
        "{HEAD}\n[materials.disc]\ntype = \"diffraction\"\nbase = \"white\"\npattern = {pattern}\n{}",
        SPHERE.replace("\"white\"", "\"disc\"")
    )
}

#[test]
fn patterns_name_the_key_and_list_the_accepted_forms() {
    let e = err(&with_pattern("{ bessel = 0.04 }"));
    assert!(
        e.contains("materials.disc.pattern")
            && e.contains("bessel")
            && e.contains("airy")
            && !e.contains("untagged"),
        "{e}"
    );
    let e = err(&with_pattern("{ airy = 0.05, sise = 64 }"));
    assert!(e.contains("sise") && e.contains("size"), "{e}");
    let e = err(&with_pattern("{ airy = 0.05, gaussian = 0.02 }"));
    assert!(
        e.contains("airy, gaussian") && e.contains("exactly one"),
        "{e}"
    );
    let e = err(&with_pattern("{ airy = 0.05, duty = 0.5 }"));
    assert!(e.contains("duty"), "{e}");
    let e = err(&with_pattern("3"));
    assert!(
        e.contains("materials.disc.pattern") && e.contains("integer"),
        "{e}"
    );
}

#[test]
fn tiny_and_huge_values_are_refused_with_their_keys() {
    for (pattern, key) in [
        ("{ airy = 1e-45 }", "materials.disc.pattern.airy"),
        ("{ gaussian = 1e-45 }", "materials.disc.pattern.gaussian"),
        ("{ grating = 1e-45 }", "materials.disc.pattern.grating"),
        ("{ disc = 1e-45 }", "materials.disc.pattern.disc"),
        (
            "{ grating = 1.6, width = 1e-30 }",
            "materials.disc.pattern.width",
        ),
    ] {
        let e = err(&with_pattern(pattern));
        assert!(
            e.starts_with(key) && !e.contains("texels["),
            "{pattern}: {e}"
        );
    }
    for (extra, key) in [
        ("pitch_um = 1e-45", "materials.disc.pitch_um"),
        ("scale = 1e-45", "materials.disc.scale"),
        (
            "fresnel_radius_um = 1e-45\npitch_um = 1.0",
            "materials.disc.fresnel_radius_um",
        ),
        (
            "wavelengths_nm = [1e-45, 500.0, 400.0]\npitch_um = 1.0",
            "materials.disc.wavelengths_nm[0]",
        ),
    ] {
        let text = with_pattern("{ airy = 0.05 }").replace(
            "pattern = { airy = 0.05 }",
            &format!("pattern = {{ airy = 0.05 }}\n{extra}"),
        );
        let e = err(&text);
        assert!(e.starts_with(key), "{extra}: {e}");
    }
}

#[test]
fn a_base_that_is_not_matte_or_plastic_names_material_key_and_kind() {
    let e = err(&with_pattern("{ airy = 0.05 }").replace("base = \"white\"", "base = \"glass\""));
    assert!(
        e.contains("materials.disc.base") && e.contains("glass") && e.contains("matte or plastic"),
        "{e}"
    );
}

#[test]
fn unknown_keys_are_refused_in_every_table() {
    let full = with_pattern("{ airy = 0.05 }")
        + "\n[about]\nname = \"x\"\n\n[render]\nspp = 1\n\n[materials.lamp]\ntype = \"emissive\"\n\
           radiance = [1.0, 1.0, 1.0]\npolarization = { angle = 0.0 }\n";
    parse(&full, Path::new(".")).expect("the full scene is valid");
    for (anchor, table) in [
        ("width = 16", "camera"),
        ("name = \"x\"", "about"),
        ("spp = 1", "render"),
        ("albedo = [0.8, 0.8, 0.8]", "materials.white"),
        ("ior = 1.5", "materials.glass"),
        ("base = \"white\"", "materials.disc"),
        ("intensity = [20.0, 20.0, 20.0]", "lights[0]"),
        ("radius = 1.0", "shapes[0]"),
    ] {
        let text = full.replacen(anchor, &format!("{anchor}\nbogus = 1"), 1);
        let e = err(&text);
        assert!(
            e.starts_with(table) && e.contains("unknown key `bogus`"),
            "{table}: {e}"
        );
    }
    let e = err(&full.replace("{ angle = 0.0 }", "{ angle = 0.0, axis = [1.0, 0.0, 0.0] }"));
    assert!(
        e.contains("materials.lamp.polarization") && e.contains("axis"),
        "{e}"
    );
    let e = err(&format!("{full}\n[extra]\nx = 1\n"));
    assert!(e.contains("unknown key `extra`"), "{e}");
}

#[test]
fn light_polarization_errors_name_the_polarization_key() {
    let e = err(&HEAD.replace(
        "intensity = [20.0, 20.0, 20.0]",
        "intensity = [20.0, 20.0, 20.0]\npolarization = { angle = 0.0, axis = [0.0, 0.0, 0.0] }",
    ));
    assert!(e.contains("lights[0].polarization.axis"), "{e}");
}

fn mesh_scene(dir: &Path, file: &str) -> PathBuf {
    let scene = dir.join("scene.toml");
    std::fs::write(
        &scene,
        format!("{HEAD}\n[[shapes]]\ntype = \"mesh\"\nfile = \"{file}\"\nmaterial = \"white\"\n"),
    )
    .unwrap();
    scene
}

fn quick_error(scene: &Path) -> String {
    let t = Instant::now();
    let e = match load_reporting(scene, &[]) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    };
    assert!(
        t.elapsed() < Duration::from_secs(5),
        "took {:?}",
        t.elapsed()
    );
    e
}

#[test]
fn a_device_as_mesh_or_mtllib_is_refused_at_once_naming_key_and_path() {
    if !Path::new("/dev/zero").exists() {
        return;
    }
    let dir = scratch("device");
    let e = quick_error(&mesh_scene(&dir, "/dev/zero"));
    assert!(
        e.contains("shapes[0].file") && e.contains("/dev/zero") && e.contains("device"),
        "{e}"
    );
    std::fs::write(
        dir.join("m.obj"),
        "mtllib /dev/zero\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    let e = quick_error(&mesh_scene(&dir, "m.obj"));
    assert!(
        e.contains("shapes[0].file") && e.contains("mtllib") && e.contains("/dev/zero"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

fn mkfifo(path: &Path) -> bool {
    std::process::Command::new("mkfifo")
        .arg(path)
        .status()
        .is_ok_and(|s| s.success())
}

#[test]
fn fifos_as_scene_mesh_mtllib_or_texture_are_refused_at_once() {
    let dir = scratch("fifo");
    let fifo = dir.join("pipe");
    if !mkfifo(&fifo) {
        eprintln!("mkfifo is not available: skipped");
        return;
    }
    let e = quick_error(&fifo);
    assert!(e.contains("scene") && e.contains("FIFO"), "{e}");
    let e = quick_error(&mesh_scene(&dir, "pipe"));
    assert!(e.contains("shapes[0].file") && e.contains("FIFO"), "{e}");
    std::fs::write(
        dir.join("m.obj"),
        "mtllib pipe\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    let e = quick_error(&mesh_scene(&dir, "m.obj"));
    assert!(e.contains("mtllib") && e.contains("FIFO"), "{e}");
    let scene = dir.join("tex.toml");
    std::fs::write(&scene, with_pattern("\"pipe\"")).unwrap();
    let e = quick_error(&scene);
    assert!(
        e.contains("materials.disc.pattern") && e.contains("FIFO"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn the_loader_reports_every_file_it_read() {
    let dir = scratch("inputs");
    std::fs::write(
        dir.join("m.obj"),
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    std::fs::write(dir.join("m.mtl"), "newmtl a\nKd 1 1 1\n").unwrap();
    let mut tex = image::RgbImage::new(4, 4);
    tex.put_pixel(0, 0, image::Rgb([255, 255, 255]));
    tex.save(dir.join("ap.png")).unwrap();
    let scene = dir.join("scene.toml");
    let text = with_pattern("\"ap.png\"")
        + "\n[[shapes]]\ntype = \"mesh\"\nfile = \"m.obj\"\nmaterial = \"white\"\n"
        + "\n[[shapes]]\ntype = \"volume\"\nfile = \"v.raw\"\nmaterial = \"white\"\n";
    std::fs::write(&scene, text).unwrap();
    let (_, inputs) = load_reporting(&scene, &[&Stand]).unwrap();
    for name in ["scene.toml", "m.obj", "m.mtl", "ap.png", "v.raw"] {
        assert!(
            inputs.iter().any(|p| p.ends_with(name)),
            "{name} missing from {inputs:?}"
        );
    }
    let named = luz_trace::scene_file::named_inputs(&scene, &[&Stand]).unwrap();
    for name in ["scene.toml", "m.obj", "ap.png", "v.raw"] {
        assert!(named.iter().any(|p| p.ends_with(name)), "{name}: {named:?}");
    }
    // The file is parsed as read() parses it, shapes with their indices.
    let file = read(&scene, &[&Stand]).unwrap();
    assert_eq!(file.shape_index, vec![0, 1]);
    let _ = std::fs::remove_dir_all(dir);
}
