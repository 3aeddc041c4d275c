//! Build a polarized scene in code and render it (theory §7, §8): a point light linearly
//! polarized at 0° lights a matte sphere seen through two filter plates — the left one
//! passes 90° (crossed with the light on the direct path, but the matte sphere depolarizes,
//! so half of its light gets through), the right one passes 90° only for red.
//!
//! ```sh
//! cargo run --release --example polarized_scene
//! ```

use glam::Vec3;
use luz::trace::{
    Camera, LinearPolarization, Material, PointLight, Primitive, SceneBuilder, ToneMap, render,
};
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    run(Path::new("out/examples"))
}

/// Builds and renders the scene and writes its PNG and EXR to `out`.
fn run(out: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let cam = Camera::look_at(
        Vec3::new(0.0, 0.5, 6.0),
        Vec3::ZERO,
        Vec3::Y,
        35.0,
        640,
        420,
    )?;
    let mut b = SceneBuilder::new(cam);
    let matte = b.material(Material::Matte {
        albedo: Vec3::new(0.8, 0.8, 0.8),
    })?;
    let floor = b.material(Material::Matte {
        albedo: Vec3::splat(0.5),
    })?;
    // A filter's angle is measured from its object's reference axis (here world x), so
    // rotating the plate would rotate the filter.
    let all = b.material(Material::Polarizer {
        angle_deg: 90.0,
        mask: [true; 3],
        transmittance: 1.0,
    })?;
    let red = b.material(Material::Polarizer {
        angle_deg: 90.0,
        mask: [true, false, false],
        transmittance: 1.0,
    })?;

    b.shape(
        Primitive::Sphere {
            centre: Vec3::new(0.0, 0.0, 0.0),
            radius: 1.0,
        },
        matte,
        None,
    )?;
    b.shape(
        Primitive::Quad {
            corner: Vec3::new(-4.0, -1.0, -4.0),
            u: Vec3::new(0.0, 0.0, 8.0),
            v: Vec3::new(8.0, 0.0, 0.0),
        },
        floor,
        None,
    )?;
    // Two filter plates between the sphere and the camera, facing the camera.
    for (x, m) in [(-1.1f32, all), (0.0, red)] {
        b.shape(
            Primitive::Quad {
                corner: Vec3::new(x, -1.0, 2.0),
                u: Vec3::new(1.1, 0.0, 0.0),
                v: Vec3::new(0.0, 2.2, 0.0),
            },
            m,
            Some(Vec3::X),
        )?;
    }
    let light = PointLight::new(Vec3::new(2.0, 4.0, 5.0), Vec3::splat(60.0))?
        .polarized(LinearPolarization::new(Vec3::X, 0.0)?);
    b.point_light(light);

    let scene = b.build()?;
    let (image, stats) = render(&scene);
    std::fs::create_dir_all(out)?;
    image.write_png(
        &out.join("polarized_scene.png"),
        ToneMap::Clamp { exposure: 1.0 },
    )?;
    image.write_exr(&out.join("polarized_scene.exr"))?; // s0…s3 layers per channel
    println!(
        "polarized path: {}, {} rays in {:.3} s ({:.1} Mrays/s)",
        stats.polarized,
        stats.rays,
        stats.seconds,
        stats.mrays_per_s()
    );
    Ok(())
}

/// CI runs this example (`cargo test --example polarized_scene`).
#[test]
fn scene_renders_through_the_polarized_path() {
    let out = std::env::temp_dir().join("luz-example-polarized-scene");
    run(&out).unwrap();
    assert!(out.join("polarized_scene.png").is_file());
    assert!(out.join("polarized_scene.exr").is_file());
}
