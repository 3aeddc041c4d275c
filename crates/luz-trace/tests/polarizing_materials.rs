//! Polarizing materials (theory §7): retarders, diattenuators, the wire-grid polarizer and
//! polarized area lights, against Malus's law and the textbook wave-plate results.

use glam::{Vec3, Vec4};
use luz_trace::wire_grid_split;
use luz_trace::{Material, PolarizedRgb, Radiance, render, scene_file};
use proptest::prelude::*;
use std::path::Path;

fn scenes() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes"))
}

fn element(m: &Material) -> [[f32; 4]; 4] {
    m.element_matrix().expect("a thin element")
}

/// Linear light along `x` travelling along +z, through `m` with its axis at `deg`
/// (about +z, counter-clockwise looking into the beam), intensity of channel 0.
fn through(light: PolarizedRgb, m: &Material, deg: f32) -> PolarizedRgb {
    let a = deg.to_radians();
    light.element(Vec3::new(a.cos(), a.sin(), 0.0), &element(m))
}

fn horizontal() -> PolarizedRgb {
    PolarizedRgb::linear(Vec3::ONE, Vec3::Z, Vec3::X)
}

#[test]
fn diattenuator_follows_malus_law() {
    let polarizer = Material::Diattenuator {
        angle_deg: 0.0,
        t_x: 1.0,
        t_y: 0.0,
    };
    let partial = Material::Diattenuator {
        angle_deg: 0.0,
        t_x: 0.9,
        t_y: 0.2,
    };
    for deg in [0.0f32, 10.0, 30.0, 45.0, 60.0, 90.0, 135.0] {
        let c2 = deg.to_radians().cos().powi(2);
        let i = through(horizontal(), &polarizer, deg).intensity().x;
        assert!((i - c2).abs() < 1e-5, "{deg}°: {i} vs cos² {c2}");
        let i = through(horizontal(), &partial, deg).intensity().x;
        let want = 0.9 * c2 + 0.2 * (1.0 - c2);
        assert!((i - want).abs() < 1e-5, "{deg}°: {i} vs {want}");
    }
    // Unpolarized light: (t_x + t_y)/2, and it leaves partially polarized.
    let u = PolarizedRgb::unpolarized(Vec3::ONE, Vec3::Z);
    let out = through(u, &partial, 20.0);
    assert!((out.intensity().x - 0.55).abs() < 1e-6);
    assert!((out.dop().x - 0.7 / 1.1).abs() < 1e-5);
}

#[test]
fn quarter_wave_plate_between_crossed_polarizers_passes_half_sin_squared_two_theta() {
    for deg in [0.0f32, 15.0, 22.5, 30.0, 45.0, 60.0, 90.0] {
        let qwp = Material::Retarder {
            angle_deg: 0.0,
            retardance_deg: 90.0,
        };
        let out = through(horizontal(), &qwp, deg).polarizer(Vec3::Y, [true; 3], 1.0);
        let want = 0.5 * (2.0 * deg.to_radians()).sin().powi(2);
        assert!((out.intensity().x - want).abs() < 1e-5, "{deg}°");
    }
    // At 45° the light leaves circular: s₃ = ±1 (+1, right-handed, for the fast axis at
    // +45°, as luz-polar and Mitsuba 3).
    let qwp = Material::Retarder {
        angle_deg: 0.0,
        retardance_deg: 90.0,
    };
    let c = through(horizontal(), &qwp, 45.0);
    assert!((c.s[0].w - 1.0).abs() < 1e-5, "{:?}", c.s[0]);
}

#[test]
fn half_wave_plate_turns_linear_light_by_twice_its_angle() {
    let hwp = Material::Retarder {
        angle_deg: 0.0,
        retardance_deg: 180.0,
    };
    for deg in [10.0f32, 30.0, 45.0] {
        let out = through(horizontal(), &hwp, deg);
        // Linear at 2θ: an analyzer there passes all, one across it nothing.
        let a = (2.0 * deg).to_radians();
        let along = out.polarizer(Vec3::new(a.cos(), a.sin(), 0.0), [true; 3], 1.0);
        let across = out.polarizer(Vec3::new(-a.sin(), a.cos(), 0.0), [true; 3], 1.0);
        assert!((along.intensity().x - 1.0).abs() < 1e-5, "{deg}°");
        assert!(across.intensity().x.abs() < 1e-5, "{deg}°");
    }
}

proptest! {
    #[test]
    fn wire_grid_reflects_plus_transmits_all_the_light(
        psi in 0.0f32..3.2, chi in -0.78f32..0.78, dop in 0.0f32..1.0, wires in 0.0f32..3.2,
    ) {
        // Any partially polarized state: s = (1, p cos2χ cos2ψ, p cos2χ sin2ψ, p sin2χ).
        let (c, s) = ((2.0 * chi).cos(), (2.0 * chi).sin());
        let v = Vec4::new(1.0, dop * c * (2.0 * psi).cos(), dop * c * (2.0 * psi).sin(), dop * s);
        let light = PolarizedRgb { dir: Vec3::Z, x: Vec3::X, s: [v; 3], polarized: true };
        let w = Vec3::new(wires.cos(), wires.sin(), 0.0);
        let (r, t) = wire_grid_split(light, w, Vec3::Z);
        prop_assert!((r.intensity().x + t.intensity().x - 1.0).abs() < 1e-5);
        // Each beam is fully polarized, the reflected one along the wires.
        let along = r.polarizer(w, [true; 3], 1.0).intensity().x;
        prop_assert!((along - r.intensity().x).abs() < 1e-5);
        prop_assert!(t.polarizer(w, [true; 3], 1.0).intensity().x < 1e-5);
    }
}

#[test]
fn quarter_wave_scene_goes_from_dark_to_half_bright() {
    let scene = scene_file::load(&scenes().join("quarter-wave-crossed-polarizers.toml")).unwrap();
    assert!(scene.needs_polarization());
    let (img, stats) = render(&scene);
    assert!(stats.polarized);
    // The panel's radiance 2 leaves the first polarizer as 1; plate centres at z = -1.
    for (deg, x) in [(0.0f32, -2.05f32), (15.0, -0.7), (30.0, 0.7), (45.0, 2.05)] {
        let (px, py) = scene.camera.project(Vec3::new(x, 0.0, -1.0)).unwrap();
        let v = img.pixel(px as u32, py as u32).x;
        let want = 0.5 * (2.0 * deg.to_radians()).sin().powi(2);
        assert!((v - want).abs() < 0.01, "{deg}°: {v} vs {want}");
    }
    // Crossed polarizers without a plate are black.
    let (px, py) = scene.camera.project(Vec3::new(0.0, 0.9, -1.0)).unwrap();
    assert!(img.pixel(px as u32, py as u32).x < 1e-4);
}

#[test]
fn named_polarization_scenes_render_through_the_polarized_path() {
    let mut seen = [false; 2];
    for entry in std::fs::read_dir(scenes()).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let named = ["wire-grid", "quarter-wave"]
            .iter()
            .any(|k| name.contains(k));
        if !name.ends_with(".toml") || !named {
            continue;
        }
        let scene = scene_file::load(&path).unwrap();
        for (i, key) in ["wire-grid", "quarter-wave"].iter().enumerate() {
            if name.contains(key) {
                seen[i] = true;
                assert!(scene.needs_polarization(), "{name}");
            }
        }
    }
    assert_eq!(seen, [true, true]);
}
