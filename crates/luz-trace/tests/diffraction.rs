//! The diffraction material (theory §8): the pattern's centre lands in the specular
//! direction and follows the light and the camera.

use glam::Vec3;
use luz_trace::{
    Camera, Diffraction, Material, PatternTexture, PointLight, Primitive, SceneBuilder, render,
};
use std::sync::Arc;

/// A narrow Gaussian peak at the corners of a 64² texture.
fn peak() -> Arc<PatternTexture> {
    Arc::new(
        PatternTexture::from_fn(64, 64, |x, y| Vec3::splat((-(x * x + y * y) / 2.0).exp()))
            .unwrap(),
    )
}

/// Brightest pixel of a render of a black-based diffraction floor (y = 0), and where the
/// specular point of the light should project.
fn brightest(camera: Vec3, light: Vec3) -> ((f32, f32), (f32, f32)) {
    let cam = Camera::look_at(camera, Vec3::new(0.0, 0.0, 0.0), Vec3::Y, 60.0, 160, 120).unwrap();
    let mut b = SceneBuilder::new(cam);
    let d = Diffraction::new(Material::Matte { albedo: Vec3::ZERO }, peak(), 0.5).unwrap();
    let m = b.material(Material::Diffraction(d)).unwrap();
    b.shape(
        Primitive::Quad {
            corner: Vec3::new(-20.0, 0.0, 20.0),
            u: Vec3::new(40.0, 0.0, 0.0),
            v: Vec3::new(0.0, 0.0, -40.0),
        },
        m,
        None,
    )
    .unwrap();
    b.point_light(PointLight::new(light, Vec3::splat(50.0)).unwrap());
    let scene = b.build().unwrap();
    let (img, _) = render(&scene);
    let (mut best, mut at) = (0.0, (0, 0));
    for y in 0..img.height {
        for x in 0..img.width {
            let v = img.pixel(x, y).x;
            if v > best {
                best = v;
                at = (x, y);
            }
        }
    }
    assert!(best > 0.0, "pattern not visible");
    // Mirror the light in the floor: the specular point is where the line from the
    // camera to the mirrored light crosses y = 0.
    let mirrored = Vec3::new(light.x, -light.y, light.z);
    let t = camera.y / (camera.y - mirrored.y);
    let spec = camera + (mirrored - camera) * t;
    let want = scene.camera.project(spec).unwrap();
    ((at.0 as f32 + 0.5, at.1 as f32 + 0.5), want)
}

#[test]
fn pattern_centre_lands_in_the_specular_direction_for_several_placements() {
    for (camera, light) in [
        (Vec3::new(0.0, 3.0, 6.0), Vec3::new(0.0, 4.0, -4.0)),
        (Vec3::new(2.0, 2.0, 5.0), Vec3::new(-1.0, 3.0, -3.0)),
        (Vec3::new(-1.0, 4.0, 4.0), Vec3::new(1.5, 2.5, -2.0)),
    ] {
        let (got, want) = brightest(camera, light);
        let err = ((got.0 - want.0).powi(2) + (got.1 - want.1).powi(2)).sqrt();
        assert!(
            err <= 1.5,
            "camera {camera}, light {light}: peak at {got:?}, specular at {want:?}"
        );
    }
}

#[test]
fn moving_the_light_moves_the_pattern() {
    let camera = Vec3::new(0.0, 3.0, 6.0);
    let (a, wa) = brightest(camera, Vec3::new(-1.0, 4.0, -4.0));
    let (b, wb) = brightest(camera, Vec3::new(1.0, 4.0, -4.0));
    assert!(b.0 - a.0 > 5.0, "pattern did not move right: {a:?} → {b:?}");
    assert!(((b.0 - a.0) - (wb.0 - wa.0)).abs() <= 2.0);
}
