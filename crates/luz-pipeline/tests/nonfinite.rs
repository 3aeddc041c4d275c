//! One rule for non-finite voxels in every path of the pipeline (a dataset, a volume file,
//! a scene's volume shape): NaN and ±inf do not move the default threshold (midway
//! between the smallest and largest finite value), +inf is object, and only a volume with
//! no finite value at all is an error.

use luz_pipeline::{Dataset, Method, SurfaceKind, parse_scene};
use luz_surface::{AnyVolume, ByteOrder, Volume};
use ndarray::Array3;
use std::path::PathBuf;

/// A 9³ float volume: a ball of value 100 in a background of 0, with one voxel `odd`.
fn ball(odd: f32) -> Volume<f32> {
    let data = Array3::from_shape_fn((9, 9, 9), |(z, y, x)| {
        let r2 = [x, y, z]
            .map(|c| (c as f32 - 4.0).powi(2))
            .iter()
            .sum::<f32>();
        if (x, y, z) == (0, 0, 0) {
            odd
        } else if r2 <= 9.0 {
            100.0
        } else {
            0.0
        }
    });
    Volume::new(data).unwrap()
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir()
        .join(format!("luz-pipeline-nonfinite-{}", std::process::id()))
        .join(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn one_infinite_voxel_keeps_the_finite_midpoint_and_the_normals_work() {
    for odd in [f32::INFINITY, f32::NEG_INFINITY, f32::NAN] {
        let data = Dataset::volume("ball", &AnyVolume::F32(ball(odd)), None).unwrap();
        assert_eq!(data.threshold, 50.0, "{odd}");
        let surface = data.surface(SurfaceKind::Voxel).unwrap();
        let r = data.normals(&Method::parse("gman", "method").unwrap(), &surface);
        let r = r.unwrap_or_else(|e| panic!("{odd}: {e}"));
        assert!(r.normals.normals.iter().all(|n| n.is_finite()), "{odd}");
    }
}

#[test]
fn a_volume_with_no_finite_value_is_the_one_error() {
    let v = Volume::new(Array3::from_elem((2, 2, 2), f32::INFINITY)).unwrap();
    let e = Dataset::volume("inf", &AnyVolume::F32(v), None)
        .err()
        .expect("no finite value");
    assert!(e.to_string().contains("no finite value"), "{e}");
}

#[test]
fn a_volume_file_and_a_scene_volume_shape_follow_the_same_rule() {
    let d = tmp("file");
    let raw = d.join("ball.raw");
    luz_surface::io::write_raw_with_sidecar(&raw, &ball(f32::INFINITY), ByteOrder::Little).unwrap();
    let data = Dataset::read(&raw, None).unwrap();
    assert_eq!(data.threshold, 50.0);
    let scene = format!(
        r#"
        [camera]
        position = [0.0, -30.0, 0.0]
        look_at = [0.0, 0.0, 0.0]
        up = [0.0, 0.0, 1.0]
        width = 8
        height = 8

        [materials.bone]
        type = "plastic"
        diffuse = [0.8, 0.8, 0.7]
        specular = [0.3, 0.3, 0.3]
        exponent = 20.0

        [[shapes]]
        type = "volume"
        file = "{}"
        normals = "gman"
        material = "bone"
        center = true

        [[lights]]
        type = "point"
        position = [0.0, -60.0, 40.0]
        intensity = [3000.0, 3000.0, 3000.0]
        "#,
        raw.display()
    );
    parse_scene(&scene, &d).unwrap_or_else(|e| panic!("{e}"));
}
