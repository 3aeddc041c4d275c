//! Closed-form radiance checks of the integrators.

use glam::{DVec3, Vec3};
use luz_trace::{
    Camera, IntegratorKind, Material, PointLight, Primitive, RenderSettings, Rgb, SceneBuilder,
    render_as,
};

const ALBEDO: f32 = 0.8;
const INTENSITY: f32 = 30.0;

fn lambert_sphere_scene(integrator: IntegratorKind) -> (luz_trace::Scene, Vec3) {
    let cam = Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 30.0, 96, 72).unwrap();
    let light = Vec3::new(2.0, 3.0, 4.0);
    let mut b = SceneBuilder::new(cam).settings(RenderSettings {
        integrator,
        ..RenderSettings::default()
    });
    let m = b
        .material(Material::Matte {
            albedo: Vec3::splat(ALBEDO),
        })
        .unwrap();
    b.shape(
        Primitive::Sphere {
            centre: Vec3::ZERO,
            radius: 1.0,
        },
        m,
        None,
    )
    .unwrap();
    b.point_light(PointLight::new(light, Vec3::splat(INTENSITY)).unwrap());
    (b.build().unwrap(), light)
}

/// The analytic first hit of a camera ray with the unit sphere (f64), if well inside the
/// silhouette.
fn analytic_hit(o: DVec3, d: DVec3) -> Option<DVec3> {
    let b = o.dot(d);
    let c = o.length_squared() - 1.0;
    let disc = b * b - c;
    if disc <= 0.0 {
        return None;
    }
    let t = -b - disc.sqrt();
    let p = o + d * t;
    // Keep away from the silhouette, where a pixel straddles hit and miss.
    (p.dot(-d) > 0.05).then_some(p)
}

fn check(integrator: IntegratorKind) {
    let (scene, light) = lambert_sphere_scene(integrator);
    let (img, _) = render_as::<Rgb>(&scene, &|_, _| {});
    let cam = &scene.camera;
    let mut checked = 0;
    for y in 0..cam.height {
        for x in 0..cam.width {
            let ray = cam.ray(x as f32 + 0.5, y as f32 + 0.5);
            let o = ray.origin.as_dvec3();
            let d = ray.dir.as_dvec3();
            let got = img.pixel(x, y).x as f64;
            match analytic_hit(o, d) {
                Some(p) => {
                    let to = light.as_dvec3() - p;
                    let d2 = to.length_squared();
                    let cos = p.dot(to / d2.sqrt());
                    let want = if cos <= 0.0 {
                        0.0
                    } else {
                        match integrator {
                            IntegratorKind::Whitted => {
                                ALBEDO as f64 / std::f64::consts::PI * INTENSITY as f64 * cos / d2
                            }
                            IntegratorKind::Local => INTENSITY as f64 * ALBEDO as f64 * cos,
                        }
                    };
                    // f32 hit points: relative 1e-4 plus a small absolute term (cos error ~1e-6).
                    let tol = 1e-4 * want + 1e-5 * INTENSITY as f64;
                    assert!(
                        (got - want).abs() <= tol,
                        "pixel ({x},{y}): {got} vs {want}"
                    );
                    checked += 1;
                }
                None => {
                    // Misses (outside the silhouette margin) must be background.
                    let b = o.dot(d);
                    if b * b - (o.length_squared() - 1.0) < -0.01 {
                        assert_eq!(got, 0.0, "pixel ({x},{y}) should miss");
                    }
                }
            }
        }
    }
    assert!(checked > 1000, "only {checked} pixels checked");
}

#[test]
fn lambert_sphere_under_point_light_matches_closed_form_whitted() {
    check(IntegratorKind::Whitted);
}

#[test]
fn lambert_sphere_under_point_light_matches_closed_form_local() {
    check(IntegratorKind::Local);
}

#[test]
fn same_seed_gives_identical_images_and_area_lights_converge() {
    let cam = Camera::look_at(Vec3::new(0.0, 3.0, 3.0), Vec3::ZERO, Vec3::Y, 50.0, 48, 32).unwrap();
    let mut b = SceneBuilder::new(cam).settings(RenderSettings {
        area_samples: 8,
        seed: 11,
        ..RenderSettings::default()
    });
    let floor = b
        .material(Material::Matte {
            albedo: Vec3::splat(0.5),
        })
        .unwrap();
    let lamp = b
        .material(Material::Emissive {
            radiance: Vec3::splat(5.0),
        })
        .unwrap();
    b.shape(
        Primitive::Quad {
            corner: Vec3::new(-5.0, 0.0, 5.0),
            u: Vec3::new(10.0, 0.0, 0.0),
            v: Vec3::new(0.0, 0.0, -10.0),
        },
        floor,
        None,
    )
    .unwrap();
    b.shape(
        Primitive::Quad {
            corner: Vec3::new(-0.5, 2.0, -0.5),
            u: Vec3::new(1.0, 0.0, 0.0),
            v: Vec3::new(0.0, 0.0, 1.0),
        },
        lamp,
        None,
    )
    .unwrap();
    let scene = b.build().unwrap();
    let (a, _) = luz_trace::render(&scene);
    let (b2, _) = luz_trace::render(&scene);
    assert_eq!(a.rgb, b2.rgb);
    // The floor point straight below the lamp: E ≈ L·4·(a/r)·atan(a/r) with a = 0.5, h = 2.
    let (px, py) = scene.camera.project(Vec3::ZERO).unwrap();
    let got = a.pixel(px as u32, py as u32).x as f64;
    let (ha, h) = (0.5f64, 2.0f64);
    let r = (ha * ha + h * h).sqrt();
    let e = 5.0 * 4.0 * (ha / r) * (ha / r).atan();
    let want = 0.5 / std::f64::consts::PI * e;
    assert!((got - want).abs() / want < 0.1, "{got} vs {want}");
}
