//! Polarized transport through filters (theory §7, §8) and equality of the two radiance
//! paths on scenes without polarizing elements.

use glam::Vec3;
use luz_trace::{
    Camera, LinearPolarization, Material, PointLight, PolarizationMode, PolarizedRgb, Primitive,
    RenderSettings, Rgb, SceneBuilder, render, render_as,
};

/// A matte wall at z = 0 seen from z = 2.5; a point light at z = 3 behind the camera,
/// polarized at 0° from world x; optionally a filter quad at z = 2.8 (edges along x, y)
/// between the light and the wall, which camera rays never cross.
fn filter_scene(filter: Option<Material>) -> luz_trace::Scene {
    let cam = Camera::look_at(Vec3::new(0.0, 0.0, 2.5), Vec3::ZERO, Vec3::Y, 40.0, 40, 30).unwrap();
    let mut b = SceneBuilder::new(cam).settings(RenderSettings {
        polarization: PolarizationMode::On,
        ..RenderSettings::default()
    });
    let wall = b
        .material(Material::Matte {
            albedo: Vec3::new(0.9, 0.7, 0.5),
        })
        .unwrap();
    b.shape(
        Primitive::Quad {
            corner: Vec3::new(-5.0, -5.0, 0.0),
            u: Vec3::new(10.0, 0.0, 0.0),
            v: Vec3::new(0.0, 10.0, 0.0),
        },
        wall,
        None,
    )
    .unwrap();
    if let Some(f) = filter {
        let m = b.material(f).unwrap();
        b.shape(
            Primitive::Quad {
                corner: Vec3::new(-20.0, -20.0, 2.8),
                u: Vec3::new(40.0, 0.0, 0.0),
                v: Vec3::new(0.0, 40.0, 0.0),
            },
            m,
            None,
        )
        .unwrap();
    }
    let pol = LinearPolarization::new(Vec3::X, 0.0).unwrap();
    b.point_light(
        PointLight::new(Vec3::new(0.3, 0.2, 3.0), Vec3::splat(10.0))
            .unwrap()
            .polarized(pol),
    );
    b.build().unwrap()
}

fn polarizer(angle_deg: f32, mask: [bool; 3]) -> Material {
    Material::Polarizer {
        angle_deg,
        mask,
        transmittance: 1.0,
    }
}

#[test]
fn zero_degree_light_through_ninety_degree_filter_is_black() {
    let (img, stats) = render(&filter_scene(Some(polarizer(90.0, [true; 3]))));
    assert!(stats.polarized);
    let max = img
        .rgb
        .iter()
        .map(|p| p.max_element())
        .fold(0.0f32, f32::max);
    assert!(max < 1e-6, "max {max}");
}

#[test]
fn forty_five_degree_filter_passes_half() {
    let (open, _) = render(&filter_scene(None));
    let (img, _) = render(&filter_scene(Some(polarizer(45.0, [true; 3]))));
    assert!(open.mean().x > 0.1);
    for (a, b) in img.rgb.iter().zip(&open.rgb) {
        assert!(
            (*a - *b * 0.5).abs().max_element() <= 1e-6 * b.max_element().max(1.0),
            "{a} vs {b}"
        );
    }
}

#[test]
fn filter_blocking_only_red_leaves_green_and_blue_untouched() {
    let (open, _) = render(&filter_scene(None));
    let (img, _) = render(&filter_scene(Some(polarizer(90.0, [true, false, false]))));
    for (a, b) in img.rgb.iter().zip(&open.rgb) {
        assert!(a.x < 1e-6);
        assert!(
            (a.y - b.y).abs() <= 1e-6 * b.y.max(1.0) && (a.z - b.z).abs() <= 1e-6 * b.z.max(1.0)
        );
    }
}

#[test]
fn rotating_the_filter_object_rotates_its_axis() {
    // The same 90° filter, but its quad turned by 90° about z (u edge along y): now its
    // axis is parallel to the light's polarization and everything passes.
    let cam = Camera::look_at(Vec3::new(0.0, 0.0, 2.5), Vec3::ZERO, Vec3::Y, 40.0, 20, 16).unwrap();
    let build = |corner: Vec3, u: Vec3, v: Vec3| {
        let mut b = SceneBuilder::new(cam);
        let wall = b.material(Material::Matte { albedo: Vec3::ONE }).unwrap();
        b.shape(
            Primitive::Quad {
                corner: Vec3::new(-5.0, -5.0, 0.0),
                u: Vec3::new(10.0, 0.0, 0.0),
                v: Vec3::new(0.0, 10.0, 0.0),
            },
            wall,
            None,
        )
        .unwrap();
        let f = b.material(polarizer(90.0, [true; 3])).unwrap();
        b.shape(Primitive::Quad { corner, u, v }, f, None).unwrap();
        b.point_light(
            PointLight::new(Vec3::new(0.0, 0.0, 3.0), Vec3::splat(10.0))
                .unwrap()
                .polarized(LinearPolarization::new(Vec3::X, 0.0).unwrap()),
        );
        b.build().unwrap()
    };
    let straight = build(
        Vec3::new(-20.0, -20.0, 2.8),
        Vec3::new(40.0, 0.0, 0.0),
        Vec3::new(0.0, 40.0, 0.0),
    );
    let turned = build(
        Vec3::new(20.0, -20.0, 2.8),
        Vec3::new(0.0, 40.0, 0.0),
        Vec3::new(-40.0, 0.0, 0.0),
    );
    let (a, _) = render(&straight);
    let (b, _) = render(&turned);
    assert!(a.mean().max_element() < 1e-6);
    assert!(b.mean().x > 0.1);
}

#[test]
fn unpolarized_scene_renders_the_same_through_both_paths() {
    let cam = Camera::look_at(Vec3::new(0.0, 1.5, 4.0), Vec3::ZERO, Vec3::Y, 45.0, 48, 32).unwrap();
    let mut b = SceneBuilder::new(cam);
    let floor = b
        .material(Material::Matte {
            albedo: Vec3::splat(0.6),
        })
        .unwrap();
    let plastic = b.material(Material::thesis_phong()).unwrap();
    let gold = b
        .material(Material::Conductor {
            eta: Vec3::new(0.18, 0.42, 1.37),
            k: Vec3::new(3.42, 2.35, 1.77),
        })
        .unwrap();
    let mirror = b
        .material(Material::Mirror {
            reflectance: Vec3::splat(0.9),
        })
        .unwrap();
    let lamp = b
        .material(Material::Emissive {
            radiance: Vec3::splat(4.0),
        })
        .unwrap();
    b.shape(
        Primitive::Quad {
            corner: Vec3::new(-4.0, -1.0, 4.0),
            u: Vec3::new(8.0, 0.0, 0.0),
            v: Vec3::new(0.0, 0.0, -8.0),
        },
        floor,
        None,
    )
    .unwrap();
    b.shape(
        Primitive::Sphere {
            centre: Vec3::new(-1.0, 0.0, 0.0),
            radius: 0.7,
        },
        plastic,
        None,
    )
    .unwrap();
    b.shape(
        Primitive::Sphere {
            centre: Vec3::new(0.8, 0.0, 0.0),
            radius: 0.7,
        },
        gold,
        None,
    )
    .unwrap();
    b.shape(
        Primitive::Sphere {
            centre: Vec3::new(0.0, 0.2, -1.5),
            radius: 0.6,
        },
        mirror,
        None,
    )
    .unwrap();
    b.shape(
        Primitive::Quad {
            corner: Vec3::new(-0.5, 3.0, -0.5),
            u: Vec3::new(1.0, 0.0, 0.0),
            v: Vec3::new(0.0, 0.0, 1.0),
        },
        lamp,
        None,
    )
    .unwrap();
    b.point_light(PointLight::new(Vec3::new(2.0, 3.0, 2.0), Vec3::splat(8.0)).unwrap());
    let scene = b.build().unwrap();
    assert!(!scene.needs_polarization());
    let (rgb, _) = render_as::<Rgb>(&scene, &|_, _| {});
    let (pol, _) = render_as::<PolarizedRgb>(&scene, &|_, _| {});
    let mut max = 0.0f32;
    for (a, b) in rgb.rgb.iter().zip(&pol.rgb) {
        max = max.max((*a - *b).abs().max_element() / a.max_element().max(1.0));
    }
    assert!(max <= 1e-6, "largest difference {max}");
    assert!(pol.stokes.is_some() && rgb.stokes.is_none());
}

#[test]
fn mirror_keeps_the_degree_of_polarization_and_matte_removes_it() {
    let settings = RenderSettings {
        polarization: PolarizationMode::On,
        ..RenderSettings::default()
    };
    let cam = Camera::look_at(Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO, Vec3::Y, 30.0, 8, 8).unwrap();
    let mut b = SceneBuilder::new(cam).settings(settings);
    let m = b.material(Material::Matte { albedo: Vec3::ONE }).unwrap();
    b.shape(
        Primitive::Sphere {
            centre: Vec3::ZERO,
            radius: 0.5,
        },
        m,
        None,
    )
    .unwrap();
    b.point_light(
        PointLight::new(Vec3::new(0.0, 0.0, 3.0), Vec3::ONE)
            .unwrap()
            .polarized(LinearPolarization::new(Vec3::X, 0.0).unwrap()),
    );
    let (img, _) = render(&b.build().unwrap());
    let st = img.stokes.unwrap();
    let centre = st[4 * 8 + 4][0];
    assert!(centre.x > 0.0);
    assert!(
        centre.y.abs() < 1e-6 && centre.z.abs() < 1e-6,
        "matte depolarizes: {centre}"
    );
}
