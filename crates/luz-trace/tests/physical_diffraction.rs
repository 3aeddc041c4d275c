//! Stam's physical mapping of diffraction patterns: features land at the angles of the
//! optics (theory §6), measured in rendered images from the known geometry.

use glam::Vec3;
use luz_trace::scene_file::{airy_pattern, grating_pattern};
use luz_trace::{
    Camera, Diffraction, Image, Material, PatternTexture, PhysicalMapping, PointLight, Primitive,
    Scene, SceneBuilder, render,
};
use std::sync::Arc;

const WAVELENGTHS: [f32; 3] = [645e-9, 526e-9, 444e-9];
const LIGHT: Vec3 = Vec3::new(0.0, 1000.0, 0.0);

/// A black-based physical diffraction floor (y = 0, reference axis x) under a far light
/// straight above, seen from straight above at height 1.
fn scene(pattern: PatternTexture, mapping: PhysicalMapping) -> Scene {
    let cam = Camera::look_at(Vec3::Y, Vec3::ZERO, Vec3::Z, 60.0, 401, 401).unwrap();
    let mut b = SceneBuilder::new(cam);
    let d = Diffraction::physical(
        Material::Matte { albedo: Vec3::ZERO },
        Arc::new(pattern),
        mapping,
    )
    .unwrap();
    let m = b.material(Material::Diffraction(d)).unwrap();
    b.shape(
        Primitive::Quad {
            corner: Vec3::new(-5.0, 0.0, 5.0),
            u: Vec3::new(10.0, 0.0, 0.0),
            v: Vec3::new(0.0, 0.0, -10.0),
        },
        m,
        None,
    )
    .unwrap();
    b.point_light(PointLight::new(LIGHT, Vec3::splat(1e6)).unwrap());
    b.build().unwrap()
}

/// (ω_i + ω_o) along the floor's x axis and its tangential length at pixel column `x`
/// (fractional, pixel centres at k + 0.5) of the middle row, from the geometry.
fn tangential(scene: &Scene, x: f32) -> (f32, f32) {
    let ray = scene.camera.ray(x, scene.camera.height as f32 / 2.0);
    let t = -ray.origin.y / ray.dir.y;
    let p = ray.origin + ray.dir * t;
    let h = (LIGHT - p).normalize() - ray.dir;
    (h.x, (h.x * h.x + h.z * h.z).sqrt())
}

/// Channel `c` along the middle row, from the centre column to the right edge.
fn row(img: &Image, c: usize) -> Vec<f32> {
    let y = img.height / 2;
    (img.width / 2..img.width)
        .map(|x| img.pixel(x, y)[c])
        .collect()
}

/// Sub-pixel position of an extremum at index i by a parabola through i−1, i, i+1.
fn parabola(v: &[f32], i: usize) -> f32 {
    let (a, b, c) = (v[i - 1], v[i], v[i + 1]);
    let den = a - 2.0 * b + c;
    i as f32
        + if den.abs() > 0.0 {
            0.5 * (a - c) / den
        } else {
            0.0
        }
}

#[test]
fn airy_first_dark_ring_lands_at_the_analytic_angle_in_every_channel() {
    // Disc of diameter D: first dark ring at |(ω_i + ω_o)_t| = 1.2197 λ/D; with the light
    // straight above that is the sine of the angle from the specular direction (the
    // normal), 0.30 for red.
    let d = 1.219_67 * 645e-9 / 0.30;
    let (size, ring) = (512, 0.15);
    let mapping = PhysicalMapping::new(ring * d / 1.219_67).unwrap();
    let scene = scene(airy_pattern(size, ring, "pattern").unwrap(), mapping);
    let (img, _) = render(&scene);
    let x0 = (img.width / 2) as f32;
    for (c, l) in WAVELENGTHS.iter().enumerate() {
        let v = row(&img, c);
        assert!(v[0] > 0.0, "channel {c}: no central peak");
        // The first local minimum going out from the centre.
        let i = (1..v.len() - 1)
            .find(|&i| v[i] <= v[i - 1] && v[i] < v[i + 1])
            .expect("a dark ring");
        let at = x0 + parabola(&v, i) + 0.5;
        let (_, got) = tangential(&scene, at);
        let want = 1.219_67 * l / d;
        assert!(
            (got - want).abs() < 0.01 * want,
            "channel {c}: ring at {got}, Airy {want}"
        );
    }
}

#[test]
fn cd_tracks_show_first_orders_at_the_grating_equation_angles() {
    // Tracks 1.6 µm apart: the first order at (ω_i + ω_o)·t = λ/d, i.e. sin θ₁ = λ/d
    // under normal incidence: 0.403, 0.329, 0.2775 for 645, 526, 444 nm.
    let period = 1.6e-6;
    let mapping = PhysicalMapping::new(period / 16.0).unwrap();
    let scene = scene(grating_pattern(1024, 0.3, 1.5, "pattern").unwrap(), mapping);
    let (img, _) = render(&scene);
    let x0 = (img.width / 2) as f32;
    for (c, l) in WAVELENGTHS.iter().enumerate() {
        let v = row(&img, c);
        let (i, peak) =
            v.iter()
                .enumerate()
                .skip(5)
                .take(v.len() - 6)
                .fold(
                    (0, 0.0f32),
                    |best, (i, &x)| if x > best.1 { (i, x) } else { best },
                );
        assert!(peak > 0.0, "channel {c}: no first order");
        let at = x0 + parabola(&v, i) + 0.5;
        let (along, _) = tangential(&scene, at);
        let want = l / period;
        assert!(
            (along.abs() - want).abs() < 0.01 * want,
            "channel {c}: first order at {along}, grating equation {want}"
        );
    }
}
