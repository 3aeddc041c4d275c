//! Scene files: a complete file builds, and every kind of bad field gives an error that
//! names it.

use luz_trace::scene_file::parse;
use std::path::Path;

const GOOD: &str = r#"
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
pattern = { airy = 0.05, size = 64 }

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
type = "plane"
point = [0.0, -1.0, 0.0]
normal = [0.0, 1.0, 0.0]
size = 10.0
material = "white"

[[shapes]]
type = "mesh"
file = "../../data/bunny.obj"
material = "white"
scale = 5.0
translate = [2.0, -1.0, 0.0]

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

fn base() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn err(text: &str) -> String {
    match parse(text, base()) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn complete_file_builds_and_is_polarized() {
    let scene = parse(GOOD, base()).unwrap();
    assert!(scene.needs_polarization());
    assert!(scene.primitive_count() > 3674);
}

#[test]
fn unknown_field_is_named() {
    let e = err(&GOOD.replace("radius = 1.0", "radus = 1.0"));
    assert!(e.contains("radus"), "{e}");
}

#[test]
fn negative_radius_is_named() {
    let e = err(&GOOD.replace("radius = 1.0", "radius = -1.0"));
    assert!(e.contains("shapes[0].radius") && e.contains("-1"), "{e}");
}

#[test]
fn unknown_material_is_named() {
    let e = err(&GOOD.replace("material = \"disc\"", "material = \"gold\""));
    assert!(
        e.contains("shapes[0].material") && e.contains("gold") && e.contains("white"),
        "{e}"
    );
}

#[test]
fn unknown_material_type_is_named() {
    let e = err(&GOOD.replace("type = \"matte\"", "type = \"velvet\""));
    assert!(e.contains("velvet"), "{e}");
}

#[test]
fn missing_mesh_file_is_named() {
    let e = err(&GOOD.replace("bunny.obj", "rabbit.obj"));
    assert!(
        e.contains("shapes[2].file") && e.contains("rabbit.obj"),
        "{e}"
    );
}

#[test]
fn bad_integrator_and_channels_are_named() {
    let e = err(&GOOD.replace("integrator = \"whitted\"", "integrator = \"path\""));
    assert!(e.contains("render.integrator"), "{e}");
    let e = err(&GOOD.replace("channels = \"r\"", "channels = \"x\""));
    assert!(e.contains("materials.filter.channels"), "{e}");
}

#[test]
fn bad_diffraction_base_is_named() {
    let e = err(&GOOD.replace("base = \"white\"", "base = \"nothing\""));
    assert!(e.contains("materials.disc.base"), "{e}");
}

#[test]
fn missing_camera_is_reported() {
    let e = err("[render]\nspp = 1\n");
    assert!(e.contains("camera"), "{e}");
}
