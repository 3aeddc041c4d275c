//! Bunny-scene benchmarks (theory §8 timings): primary rays, whole renders with the local
//! and whitted integrators, an area light at 16 samples, and the overheads of diffraction
//! and polarization on the same scene; a voxel staircase (a voxelized ball with analytic
//! normals) with shadows.

use criterion::{Criterion, criterion_group, criterion_main};
use glam::{Mat4, Vec3};
use luz_trace::{
    Camera, Diffraction, IntegratorKind, Material, Mesh, PointLight, Primitive, RenderSettings,
    SceneBuilder, render,
};
use std::hint::black_box;
use std::path::Path;
use std::sync::Arc;

#[derive(Clone, Copy, PartialEq)]
enum Variant {
    Plain,
    Diffraction,
    Polarized,
    Both,
    Area,
}

fn bunny_scene(integrator: IntegratorKind, variant: Variant) -> luz_trace::Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/bunny.obj");
    let mut mesh = Mesh::load_obj(&path, "bunny").expect("data/bunny.obj");
    mesh.compute_vertex_normals();
    mesh.transform(Mat4::from_scale(Vec3::splat(0.2)));
    let cam = Camera::look_at(
        Vec3::new(0.0, 1.6, 5.0),
        Vec3::new(0.0, 0.8, 0.0),
        Vec3::Y,
        35.0,
        640,
        420,
    )
    .expect("camera");
    let mut b = SceneBuilder::new(cam).settings(RenderSettings {
        integrator,
        ..RenderSettings::default()
    });
    let floor = b
        .material(Material::Matte {
            albedo: Vec3::splat(0.6),
        })
        .expect("material");
    b.shape(
        Primitive::Quad {
            corner: Vec3::new(-6.0, 0.0, 6.0),
            u: Vec3::new(12.0, 0.0, 0.0),
            v: Vec3::new(0.0, 0.0, -12.0),
        },
        floor,
        None,
    )
    .expect("floor");
    let base = Material::Plastic {
        diffuse: Vec3::splat(0.7),
        specular: Vec3::splat(0.25),
        exponent: 40.0,
    };
    let bunny = if matches!(variant, Variant::Diffraction | Variant::Both) {
        let pattern = luz_trace::scene_file::airy_pattern(256, 0.03, "pattern").expect("pattern");
        Material::Diffraction(Diffraction::new(base, Arc::new(pattern), 0.6).expect("diffraction"))
    } else {
        base
    };
    let m = b.material(bunny).expect("material");
    b.shape(Primitive::Mesh(mesh), m, None).expect("bunny");
    if variant == Variant::Area {
        let lamp = b
            .material(Material::Emissive {
                radiance: Vec3::splat(12.0),
            })
            .expect("lamp");
        b.shape(
            Primitive::Quad {
                corner: Vec3::new(1.5, 4.0, 2.5),
                u: Vec3::new(1.0, 0.0, 0.0),
                v: Vec3::new(0.0, 0.0, 1.0),
            },
            lamp,
            None,
        )
        .expect("lamp");
    } else {
        b.point_light(PointLight::new(Vec3::new(2.0, 4.0, 3.0), Vec3::splat(25.0)).expect("light"));
    }
    if matches!(variant, Variant::Polarized | Variant::Both) {
        let f = b
            .material(Material::Polarizer {
                angle_deg: 90.0,
                mask: [true; 3],
                transmittance: 1.0,
            })
            .expect("filter");
        b.shape(
            Primitive::Quad {
                corner: Vec3::new(-2.5, -0.5, 2.2),
                u: Vec3::new(2.5, 0.0, 0.0),
                v: Vec3::new(0.0, 3.5, 0.0),
            },
            f,
            None,
        )
        .expect("plate");
    }
    b.build().expect("scene")
}

/// A voxelized ball of radius `r` voxels as a quad mesh of its boundary faces (a voxel
/// staircase, counter-clockwise seen from outside) with the analytic normals at its
/// vertices.
fn voxel_ball(r: i32) -> Mesh {
    use std::collections::HashMap;
    let inside = |x: i32, y: i32, z: i32| {
        let c = Vec3::new(x as f32, y as f32, z as f32);
        c.length() <= r as f32
    };
    let mut index: HashMap<[i32; 3], u32> = HashMap::new();
    let mut positions = Vec::new();
    let mut quads = Vec::new();
    // Corners are at half-integers: stored doubled.
    let mut vertex = |p: [i32; 3], positions: &mut Vec<Vec3>| {
        *index.entry(p).or_insert_with(|| {
            positions.push(Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32) * 0.5);
            positions.len() as u32 - 1
        })
    };
    for z in -r - 1..=r + 1 {
        for y in -r - 1..=r + 1 {
            for x in -r - 1..=r + 1 {
                if !inside(x, y, z) {
                    continue;
                }
                for axis in 0..3 {
                    for sign in [-1i32, 1] {
                        let mut n = [0; 3];
                        n[axis] = sign;
                        if inside(x + n[0], y + n[1], z + n[2]) {
                            continue;
                        }
                        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                        let c = [2 * x, 2 * y, 2 * z];
                        let corner = |a: i32, b: i32| {
                            let mut p = c;
                            p[axis] += sign;
                            p[u] += a;
                            p[v] += b;
                            p
                        };
                        let mut q = [(-1, -1), (1, -1), (1, 1), (-1, 1)]
                            .map(|(a, b)| vertex(corner(a, b), &mut positions));
                        if sign < 0 {
                            q.reverse();
                        }
                        quads.push(q);
                    }
                }
            }
        }
    }
    let normals = positions.iter().map(|p| p.normalize()).collect();
    Mesh::new(positions, Some(normals), Vec::new(), quads).expect("voxel ball")
}

/// The voxel ball (radius 40 voxels, ~60k quads) under a side light with shadows.
fn voxel_scene() -> luz_trace::Scene {
    let cam = Camera::look_at(
        Vec3::new(0.0, -150.0, 60.0),
        Vec3::ZERO,
        Vec3::Z,
        35.0,
        640,
        420,
    )
    .expect("camera");
    let mut b = SceneBuilder::new(cam).settings(RenderSettings {
        integrator: IntegratorKind::Whitted,
        max_depth: 1,
        ..RenderSettings::default()
    });
    let m = b
        .material(Material::Matte {
            albedo: Vec3::splat(0.8),
        })
        .expect("material");
    b.shape(Primitive::Mesh(voxel_ball(40)), m, None)
        .expect("ball");
    b.point_light(PointLight::new(Vec3::new(400.0, 0.0, 100.0), Vec3::splat(2e5)).expect("light"));
    b.build().expect("scene")
}

fn benches(c: &mut Criterion) {
    let mut g = c.benchmark_group("bunny_640x420");
    g.sample_size(10);
    let plain = bunny_scene(IntegratorKind::Whitted, Variant::Plain);
    let cam = plain.camera;
    g.bench_function("primary_rays", |bch| {
        bch.iter(|| {
            use rayon::prelude::*;
            let hits: usize = (0..cam.height)
                .into_par_iter()
                .with_max_len(1)
                .map(|y| {
                    (0..cam.width)
                        .filter(|&x| {
                            plain
                                .intersect(&cam.ray(x as f32 + 0.5, y as f32 + 0.5))
                                .is_some()
                        })
                        .count()
                })
                .sum();
            black_box(hits)
        })
    });
    for (name, integrator, variant) in [
        ("local", IntegratorKind::Local, Variant::Plain),
        ("whitted_point", IntegratorKind::Whitted, Variant::Plain),
        ("whitted_area16", IntegratorKind::Whitted, Variant::Area),
        (
            "whitted_diffraction",
            IntegratorKind::Whitted,
            Variant::Diffraction,
        ),
        (
            "whitted_polarized",
            IntegratorKind::Whitted,
            Variant::Polarized,
        ),
        ("whitted_both", IntegratorKind::Whitted, Variant::Both),
    ] {
        let scene = bunny_scene(integrator, variant);
        g.bench_function(name, |bch| bch.iter(|| black_box(render(&scene).1.rays)));
    }
    g.bench_function("whitted_polarized_path_plain_scene", |bch| {
        bch.iter(|| {
            black_box(
                luz_trace::render_as::<luz_trace::PolarizedRgb>(&plain, &|_, _| {})
                    .1
                    .rays,
            )
        })
    });
    // The plate scene through plain RGB (the filter then halves every channel): the
    // same scene as `whitted_polarized` without Stokes vectors.
    let plate = bunny_scene(IntegratorKind::Whitted, Variant::Polarized);
    g.bench_function("whitted_polarized_scene_rgb_path", |bch| {
        bch.iter(|| {
            black_box(
                luz_trace::render_as::<luz_trace::Rgb>(&plate, &|_, _| {})
                    .1
                    .rays,
            )
        })
    });
    // A voxel staircase: the envelope lift and the near-origin shadow rule at work.
    let voxels = voxel_scene();
    g.bench_function("whitted_voxel_ball_shadows", |bch| {
        bch.iter(|| black_box(render(&voxels).1.rays))
    });
    g.finish();
}

criterion_group!(render_benches, benches);
criterion_main!(render_benches);
