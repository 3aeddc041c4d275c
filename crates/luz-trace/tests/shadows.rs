//! Shadow rays from smooth-shaded meshes: the origin lies on the side the ray leaves from,
//! whatever the winding (docs/trace.md, "Shadows on smooth-normal surfaces").

use glam::Vec3;
use luz_trace::{
    Camera, Image, IntegratorKind, Material, Mesh, PointLight, Primitive, RenderSettings,
    SceneBuilder, render,
};

/// A coarse torus (axis z, radii 1 and 0.4) as triangles, counter-clockwise seen from
/// outside, or reversed (`inward`).
fn torus(nu: u32, nv: u32, inward: bool) -> Mesh {
    let mut positions = Vec::new();
    for i in 0..nu {
        let u = i as f32 / nu as f32 * std::f32::consts::TAU;
        for j in 0..nv {
            let v = j as f32 / nv as f32 * std::f32::consts::TAU;
            let n = Vec3::new(v.cos() * u.cos(), v.cos() * u.sin(), v.sin());
            positions.push(Vec3::new(u.cos(), u.sin(), 0.0) + 0.4 * n);
        }
    }
    let id = |i: u32, j: u32| (i % nu) * nv + (j % nv);
    let mut triangles = Vec::new();
    for i in 0..nu {
        for j in 0..nv {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            for t in [[a, b, c], [a, c, d]] {
                triangles.push(if inward { [t[0], t[2], t[1]] } else { t });
            }
        }
    }
    let mut m = Mesh::new(positions, None, triangles, Vec::new()).unwrap();
    m.compute_vertex_normals();
    m
}

fn render_torus(mesh: Mesh) -> Image {
    let cam =
        Camera::look_at(Vec3::new(0.0, -3.0, 3.0), Vec3::ZERO, Vec3::Z, 40.0, 96, 72).unwrap();
    let mut b = SceneBuilder::new(cam).settings(RenderSettings {
        integrator: IntegratorKind::Whitted,
        max_depth: 1,
        ..RenderSettings::default()
    });
    let m = b
        .material(Material::Matte {
            albedo: Vec3::splat(0.8),
        })
        .unwrap();
    b.shape(Primitive::Mesh(mesh), m, None).unwrap();
    b.point_light(PointLight::new(Vec3::new(2.0, -1.0, 4.0), Vec3::splat(20.0)).unwrap());
    render(&b.build().unwrap()).0
}

#[test]
fn inward_wound_mesh_shades_and_shadows_like_the_outward_one() {
    let out = render_torus(torus(24, 12, false));
    let inw = render_torus(torus(24, 12, true));
    let lit = out.rgb.iter().filter(|p| p.x > 0.0).count();
    assert!(lit > 500, "{lit} lit pixels");
    let worst = out
        .rgb
        .iter()
        .zip(&inw.rgb)
        .map(|(a, b)| (*a - *b).abs().max_element())
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-4, "largest pixel difference {worst}");
}

#[test]
fn normals_against_the_winding_are_turned_to_the_geometric_side() {
    // Outward triangles with inward vertex normals shade like outward normals.
    let reference = render_torus(torus(24, 12, false));
    let mut flipped = torus(24, 12, false);
    for n in flipped.normals.as_mut().unwrap() {
        *n = -*n;
    }
    let img = render_torus(flipped);
    let worst = reference
        .rgb
        .iter()
        .zip(&img.rgb)
        .map(|(a, b)| (*a - *b).abs().max_element())
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-4, "largest pixel difference {worst}");
}
