//! Fuzzing the scene-file reader (TOML through the public `scene_file::parse`, and OBJ
//! mesh loading) with mutated values and bytes: each parse returns `Ok` or `Err` within a
//! time bound and never panics; limits give named errors; image output is atomic under a
//! file-size limit.

use luz_trace::scene_file::parse;
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// A hang check, not a speed target: every case builds a scene of a few primitives.
/// Generous so that a loaded CI machine (2 cores shared by several jobs) does not trip it:
/// unbounded work (the class this guards against) never returns at all.
const TIME_BOUND: Duration = Duration::from_secs(30);
const CHILD_ENV: &str = "LUZ_TRACE_TEST_CHILD";
const FILE_ENV: &str = "LUZ_TRACE_TEST_FILE";

const SCENE: &str = r#"
[camera]
position = [0.0, 1.0, 5.0]
look_at = [0.0, 0.0, 0.0]
width = 32
height = 24

[render]
integrator = "whitted"
spp = 1

[materials.white]
type = "matte"
albedo = [0.8, 0.8, 0.8]

[materials.disc]
type = "diffraction"
base = "white"
pattern = { airy = 0.05, size = 16 }

[materials.filter]
type = "polarizer"
angle = 90.0
channels = "r"

[[shapes]]
type = "sphere"
centre = [0.0, 0.0, 0.0]
radius = 1.0
material = "disc"

[[shapes]]
type = "mesh"
file = "tri.obj"
material = "white"
scale = 2.0

[[shapes]]
type = "quad"
corner = [-1.0, -1.0, 3.0]
u = [2.0, 0.0, 0.0]
v = [0.0, 2.0, 0.0]
material = "filter"

[[lights]]
type = "point"
position = [2.0, 4.0, 3.0]
intensity = [20.0, 20.0, 20.0]
polarization = { angle = 0.0 }
"#;

const TRIANGLE: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\n";

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("luz-trace-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    if !d.join("tri.obj").exists() {
        std::fs::write(d.join("tri.obj"), TRIANGLE).unwrap();
    }
    d
}

/// Byte ranges of the numbers in `text`.
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts =
            b[i].is_ascii_digit() || (b[i] == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit));
        if starts && (i == 0 || !b[i - 1].is_ascii_alphanumeric()) {
            let j = (i + 1..b.len())
                .find(|&j| !(b[j].is_ascii_digit() || b[j] == b'.' || b[j] == b'e' || b[j] == b'-'))
                .unwrap_or(b.len());
            out.push((i, j));
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

/// Values a scene must survive, huge finite magnitudes included.
fn evil_number() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("0".to_string()),
        Just("-1".to_string()),
        Just("1e300".to_string()),
        Just("-1e300".to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("4294967295".to_string()),
        Just("1000000000".to_string()),
        Just("1e19".to_string()),
        Just("3e38".to_string()),
        Just("0.0".to_string()),
        Just("\"x\"".to_string()),
        Just("[]".to_string()),
        (-1000.0..1000.0f64).prop_map(|v| format!("{v:.3}")),
    ]
}

/// Builds `text` and reads its settings, within the time bound.
fn bounded(text: &str, base: &Path) {
    let t = Instant::now();
    let r = parse(text, base);
    let dt = t.elapsed();
    assert!(dt < TIME_BOUND, "parse took {dt:?}: {:?}", r.err());
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn scenes_with_mutated_values_never_panic(
        edits in proptest::collection::vec((any::<prop::sample::Index>(), evil_number()), 1..4),
    ) {
        let spans = numbers(SCENE);
        let mut chosen: Vec<(usize, usize, String)> = edits
            .iter()
            .map(|(i, v)| { let (a, b) = spans[i.index(spans.len())]; (a, b, v.clone()) })
            .collect();
        chosen.sort_by_key(|c| std::cmp::Reverse(c.0));
        chosen.dedup_by_key(|c| c.0);
        let mut text = SCENE.to_string();
        for (a, b, v) in chosen {
            text.replace_range(a..b, &v);
        }
        bounded(&text, &dir());
    }

    #[test]
    fn scenes_with_mutated_bytes_never_panic(
        edits in proptest::collection::vec((0.0..1.0f64, any::<u8>()), 1..6),
        cut in 0.0..1.5f64,
    ) {
        let mut bytes = SCENE.as_bytes().to_vec();
        for (at, b) in edits {
            let i = ((at * bytes.len() as f64) as usize).min(bytes.len() - 1);
            bytes[i] = b;
        }
        if cut < 1.0 {
            bytes.truncate((cut * bytes.len() as f64) as usize);
        }
        let text = String::from_utf8_lossy(&bytes);
        bounded(&text, &dir());
    }

    #[test]
    fn mutated_obj_meshes_never_panic(
        edits in proptest::collection::vec((0.0..1.0f64, any::<u8>()), 1..6),
        n in any::<u32>(),
    ) {
        let d = dir().join(format!("obj{n}"));
        std::fs::create_dir_all(&d).unwrap();
        let mut bytes = TRIANGLE.as_bytes().to_vec();
        for (at, b) in edits {
            let i = ((at * bytes.len() as f64) as usize).min(bytes.len() - 1);
            bytes[i] = b;
        }
        std::fs::write(d.join("tri.obj"), &bytes).unwrap();
        bounded(SCENE, &d);
    }
}

fn error_of(text: &str) -> String {
    match parse(text, &dir()) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    /// EXR pattern textures (read by scene files) with mutated bytes.
    #[test]
    fn mutated_exr_textures_never_panic(
        edits in proptest::collection::vec((0.0..1.0f64, any::<u8>()), 1..6),
        cut in 0.0..1.5f64,
        n in any::<u32>(),
    ) {
        let mut bytes = exr_bytes();
        for (at, b) in edits {
            let i = ((at * bytes.len() as f64) as usize).min(bytes.len() - 1);
            bytes[i] = b;
        }
        if cut < 1.0 {
            bytes.truncate((cut * bytes.len() as f64) as usize);
        }
        let p = dir().join(format!("t{n}.exr"));
        std::fs::write(&p, &bytes).unwrap();
        let t = Instant::now();
        let r = luz_trace::read_exr_rgb(&p);
        prop_assert!(t.elapsed() < TIME_BOUND, "{:?}", r.err());
    }
}

/// A small EXR texture, written once.
fn exr_bytes() -> Vec<u8> {
    static BYTES: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    BYTES
        .get_or_init(|| {
            let img = luz_trace::Image {
                width: 6,
                height: 4,
                rgb: (0..24)
                    .map(|i| glam::Vec3::splat(i as f32 / 24.0))
                    .collect(),
                stokes: None,
            };
            let p = dir().join("base.exr");
            img.write_exr(&p).unwrap();
            std::fs::read(&p).unwrap()
        })
        .clone()
}

#[test]
fn an_exr_texture_over_the_side_limit_is_refused() {
    let img = luz_trace::Image {
        width: 20000,
        height: 1,
        rgb: vec![glam::Vec3::ONE; 20000],
        stokes: None,
    };
    let p = dir().join("wide.exr");
    img.write_exr(&p).unwrap();
    let e = luz_trace::read_exr_rgb(&p).err().unwrap_or_default();
    assert!(e.contains("over the limit of 16384"), "{e}");
}

#[test]
fn a_mesh_file_that_is_a_directory_says_so() {
    let text = SCENE.replace("file = \"tri.obj\"", "file = \".\"");
    let e = error_of(&text);
    assert!(e.contains("is a directory"), "{e}");
}

#[test]
fn a_pattern_over_the_size_limit_is_named() {
    let text = SCENE.replace("size = 16", "size = 100000");
    let e = error_of(&text);
    assert!(e.contains("size") && e.contains("8192"), "{e}");
}

#[test]
fn film_memory_estimate_counts_every_buffer() {
    assert_eq!(luz_trace::Image::memory_estimate(10, 10, false), 100 * 24);
    // A 32768² film: 12 GiB of radiance and 12 GiB of output channels.
    assert_eq!(
        luz_trace::Image::memory_estimate(32768, 32768, false),
        24 << 30
    );
}

fn run_child(child: &str, limit: &str, file: &Path) -> std::process::Output {
    let exe = std::env::current_exe().unwrap();
    std::process::Command::new("sh")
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

/// Child of `a_render_cut_by_the_file_size_limit_keeps_the_old_file`.
#[test]
fn child_film_write() {
    if std::env::var(CHILD_ENV).as_deref() != Ok("child_film_write") {
        return;
    }
    let path = PathBuf::from(std::env::var(FILE_ENV).unwrap());
    let mut state = 99u32;
    let rgb = (0..256 * 256)
        .map(|_| {
            let mut c = [0.0f32; 3];
            for v in &mut c {
                state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                *v = (state >> 8) as f32 / (1u32 << 24) as f32;
            }
            glam::Vec3::from_array(c)
        })
        .collect();
    let img = luz_trace::Image {
        width: 256,
        height: 256,
        rgb,
        stokes: None,
    };
    let e = img.write(&path, luz_trace::ToneMap::default()).unwrap_err();
    eprintln!("CHILD-ERROR: {e}");
    std::process::exit(7);
}

#[test]
fn a_render_cut_by_the_file_size_limit_keeps_the_old_file() {
    for name in ["render.png", "render.exr"] {
        let d = dir().join(format!("fsize-{name}"));
        std::fs::create_dir_all(&d).unwrap();
        let path = d.join(name);
        std::fs::write(&path, b"previous render").unwrap();
        let out = run_child("child_film_write", "-f 64", &path);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(7), "{stderr}");
        assert!(stderr.contains(name), "{stderr}");
        assert_eq!(std::fs::read(&path).unwrap(), b"previous render");
        let left: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(left.len(), 1, "no temporary left: {left:?}");
    }
}

/// Found by `scenes_with_mutated_values_never_panic`: a finite sphere radius near the f32
/// limit (1e19 … 3.4e38) made the BVH builder index out of bounds; primitives are now
/// bounded by `luz_trace::MAX_EXTENT`.
#[test]
fn a_huge_finite_sphere_radius_is_an_error() {
    let text = SCENE.replace("radius = 1.0", "radius = 1e19");
    assert!(parse(&text, &dir()).is_err());
}

/// Stands in for luz-pipeline's `type = "volume"` shapes (one quad), to put shapes of an
/// extension between the others.
struct VolumeStandIn;

impl luz_trace::scene_file::ShapeExtension for VolumeStandIn {
    fn kind(&self) -> &str {
        "volume"
    }
    fn mesh(
        &self,
        fields: toml::Table,
        _: &Path,
        field: &str,
    ) -> Result<luz_trace::Mesh, luz_trace::TraceError> {
        luz_trace::scene_file::Keys::of(fields, field).finish()?;
        let p = [
            glam::Vec3::ZERO,
            glam::Vec3::X,
            glam::Vec3::new(1.0, 1.0, 0.0),
            glam::Vec3::Y,
        ];
        luz_trace::Mesh::new(p.to_vec(), None, Vec::new(), vec![[0, 1, 2, 3]])
    }
}

/// The lines of [`SCENE`] after which a key of the table they belong to may stand, with
/// the table's path as errors name it.
const TABLES: [(&str, &str); 8] = [
    ("height = 24", "camera"),
    ("spp = 1", "render"),
    ("albedo = [0.8, 0.8, 0.8]", "materials.white"),
    ("base = \"white\"", "materials.disc"),
    ("channels = \"r\"", "materials.filter"),
    ("radius = 1.0", "shapes[0]"),
    ("scale = 2.0", "shapes[1]"),
    ("intensity = [20.0, 20.0, 20.0]", "lights[0]"),
];

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// An unknown key in any table is an error naming the table and the key.
    #[test]
    fn unknown_keys_in_any_table_are_named(
        table in 0..TABLES.len(),
        key in "[a-z]{3,8}",
        value in evil_number(),
    ) {
        let (anchor, path) = TABLES[table];
        let known = ["type", "size", "scale", "axis", "rotate", "translate", "centre",
            "smooth", "seed", "shadows", "background", "integrator", "polarization", "up",
            "fov", "width", "strength", "inner", "outer", "duty", "spp", "angle"];
        prop_assume!(!known.contains(&key.as_str()) && !SCENE.contains(&format!("{key} =")));
        let text = SCENE.replacen(anchor, &format!("{anchor}\n{key} = {value}"), 1);
        let e = error_of(&text);
        prop_assert!(e.starts_with(path) && e.contains(&format!("`{key}`")), "{e}");
    }

    /// Any `max_depth`: accepted up to the limit, an error naming it past the limit.
    #[test]
    fn any_depth_is_accepted_or_named(depth in prop_oneof![0u32..2000, Just(u32::MAX)]) {
        let text = SCENE.replace("spp = 1", &format!("spp = 1\nmax_depth = {depth}"));
        match parse(&text, &dir()) {
            Ok(s) => prop_assert!(depth <= luz_trace::MAX_DEPTH && s.settings.max_depth == depth),
            Err(e) => {
                let e = e.to_string();
                prop_assert!(depth > luz_trace::MAX_DEPTH && e.contains("render.max_depth"), "{e}");
            }
        }
    }

    /// Extension shapes anywhere in `[[shapes]]`: a bad value of a later shape is named by
    /// its index in the file.
    #[test]
    fn shapes_after_extension_shapes_keep_their_index(
        volumes in proptest::collection::vec(any::<bool>(), 1..6),
    ) {
        let volume = "\n[[shapes]]\ntype = \"volume\"\nmaterial = \"white\"\n";
        let bad = "\n[[shapes]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\n\
                   radius = -1.0\nmaterial = \"white\"\n";
        let head = SCENE.split("[[shapes]]").next().unwrap_or_default();
        let mut text = head.to_string();
        for &v in &volumes {
            text.push_str(if v { volume } else { bad });
            if !v {
                break;
            }
        }
        let first_bad = volumes.iter().position(|v| !v);
        let r = luz_trace::scene_file::parse_with(&text, &dir(), &[&VolumeStandIn]);
        match first_bad {
            None => prop_assert!(r.is_ok(), "{:?}", r.err()),
            Some(i) => {
                let e = r.err().map(|e| e.to_string()).unwrap_or_default();
                prop_assert!(e.contains(&format!("shapes[{i}].radius")), "{e}");
            }
        }
    }
}
