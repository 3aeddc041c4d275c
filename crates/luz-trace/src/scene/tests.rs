//! Tests of the single-ray queries and the builder.

use super::*;
use crate::mesh::Mesh;
use proptest::prelude::*;

#[test]
fn voxel_surfaces_are_recognised_at_any_rotation() {
    let axes = [Vec3::X, -Vec3::X, Vec3::Y, Vec3::Z, -Vec3::Z];
    assert!(is_voxel_surface(&axes));
    let r = glam::Quat::from_euler(glam::EulerRot::XYZ, 0.3, -0.7, 1.1);
    let turned: Vec<Vec3> = axes.iter().map(|a| r * *a).collect();
    assert!(is_voxel_surface(&turned));
    let mut bent = turned.clone();
    bent.push((turned[0] + turned[2]).normalize());
    assert!(!is_voxel_surface(&bent));
    assert!(!is_voxel_surface(&[Vec3::Z, -Vec3::Z]));
}

#[test]
fn wide_and_narrow_node_tests_find_the_same_hits() {
    let mut sampler = crate::Sampler::new(7, 0);
    let mut r = || sampler.next_f32() * 2.0 - 1.0;
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    for i in 0..300u32 {
        let c = Vec3::new(r(), r(), r()) * 3.0;
        for _ in 0..3 {
            positions.push(c + Vec3::new(r(), r(), r()) * 0.3);
        }
        triangles.push([3 * i, 3 * i + 1, 3 * i + 2]);
    }
    let cam = Camera::look_at(Vec3::Z * 9.0, Vec3::ZERO, Vec3::Y, 40.0, 8, 8).unwrap();
    let mut b = SceneBuilder::new(cam);
    let m = b.material(Material::Matte { albedo: Vec3::ONE }).unwrap();
    let mesh = Mesh::new(positions, None, triangles, Vec::new()).unwrap();
    b.shape(Primitive::Mesh(mesh), m, None).unwrap();
    b.shape(
        Primitive::Sphere {
            centre: Vec3::X,
            radius: 0.7,
        },
        m,
        None,
    )
    .unwrap();
    let wide = b.build().unwrap();
    if !wide.wide {
        return; // No AVX2 here: nothing to compare.
    }
    let mut narrow = wide.clone();
    narrow.wide = false;
    let mut q = RayQuery::default();
    for _ in 0..4000 {
        let o = Vec3::new(r(), r(), r()) * 6.0;
        let Some(d) = Vec3::new(r(), r(), r()).try_normalize() else {
            continue;
        };
        let ray = Ray::new(o, d);
        let (a, b) = (
            wide.intersect_with(&mut q, &ray),
            narrow.intersect_with(&mut q, &ray),
        );
        assert_eq!(a, b);
        let (a, b) = (
            wide.shadow_ray(&mut q, o, d, 4.0, &mut Vec::new()),
            narrow.shadow_ray(&mut q, o, d, 4.0, &mut Vec::new()),
        );
        assert_eq!(a, b);
    }
}

/// Closest hit by obvhs's own traversal macro and node test (the tracer's traversal
/// before its 8-wide triangle tests).
fn reference_closest(scene: &Scene, o: Vec3A, d: Vec3A) -> Option<(usize, f32)> {
    use glam::UVec2;
    let mut state = scene.bvh.new_traversal(d);
    let mut ray = obvhs::ray::Ray::new(o, d, 0.0, f32::INFINITY);
    let mut best = None;
    let mut node;
    obvhs::traverse!(
        scene.bvh,
        node,
        state,
        node.intersect_ray(&ray, state.oct_inv4),
        {
            let id = state.primitive_id as usize;
            let t = scene.prims[id].intersect(&scene.quads, o, d, ray.tmax);
            if t < ray.tmax {
                best = Some((id, t));
                ray.tmax = t;
            }
        }
    );
    best
}

/// The first of `rays` whose bit in `free` (a packet's answer) is not the answer the
/// ray gets alone, if any.
pub(crate) fn shadow_mismatch(
    scene: &Scene,
    q: &mut RayQuery,
    rays: &[ShadowRay],
    free: u32,
) -> Option<usize> {
    (0..rays.len()).find(|&i| {
        let r = &rays[i];
        let alone = scene.shadow_ray_from(q, r.rule, r.origin, r.dir, r.dist, &mut Vec::new());
        (free >> i & 1 == 1) != alone
    })
}

/// A soup of `n` random triangles (some sharing edges: quads of a mesh), a sphere and
/// a quad, and the same scene with the scalar tests.
pub(super) fn soup(seed: u64, n: u32, spread: f32) -> (Scene, Scene) {
    soup_with(seed, n, spread, false)
}

/// As [`soup`], with random unit vertex normals on the mesh when `normals`.
pub(crate) fn soup_with(seed: u64, n: u32, spread: f32, normals: bool) -> (Scene, Scene) {
    let mut sampler = crate::Sampler::new(seed, 1);
    let mut r = || sampler.next_f32() * 2.0 - 1.0;
    let (mut positions, mut triangles, mut quads) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..n {
        let c = Vec3::new(r(), r(), r()) * spread;
        let k = positions.len() as u32;
        for _ in 0..4 {
            positions.push(c + Vec3::new(r(), r(), r()) * 0.4);
        }
        if i % 3 == 0 {
            quads.push([k, k + 1, k + 2, k + 3]);
        } else {
            triangles.push([k, k + 1, k + 2]);
        }
    }
    let cam = Camera::look_at(Vec3::Z * 9.0, Vec3::ZERO, Vec3::Y, 40.0, 8, 8).unwrap();
    let mut b = SceneBuilder::new(cam);
    let m = b.material(Material::Matte { albedo: Vec3::ONE }).unwrap();
    let vertex_normals = normals.then(|| {
        (0..positions.len())
            .map(|_| Vec3::new(r(), r(), r()).normalize_or(Vec3::Z))
            .collect()
    });
    let mesh = Mesh::new(positions, vertex_normals, triangles, quads).unwrap();
    b.shape(Primitive::Mesh(mesh), m, None).unwrap();
    let centre = Vec3::new(r(), r(), r());
    b.shape(
        Primitive::Sphere {
            centre,
            radius: 0.5,
        },
        m,
        None,
    )
    .unwrap();
    let (corner, u, v) = (Vec3::new(r(), r(), -2.0), Vec3::X * 2.0, Vec3::Y * 1.5);
    b.shape(Primitive::Quad { corner, u, v }, m, None).unwrap();
    let wide = b.build().unwrap();
    let mut narrow = wide.clone();
    narrow.wide = false;
    (wide, narrow)
}

#[test]
fn directions_with_negative_zero_components_find_their_hits() {
    // -0.0 has the sign bit of a negative number and obvhs's safe inverse -1/ε: the
    // octant must count it as negative, or the ray enters no box it starts inside.
    let (wide, narrow) = soup(7, 40, 1.0);
    let mut q = RayQuery::default();
    let mut hits = 0;
    // Shadow rays mix signed zeros and octants.
    let shadow_dirs = [
        (-0.0, -1.0, -0.0),
        (0.0, -1.0, 0.0),
        (0.3, -1.0, -0.0),
        (-0.2, -1.0, 0.4),
    ]
    .map(|(x, y, z)| -Vec3::new(x, y, z).normalize());
    for scene in [&wide, &narrow] {
        // A point inside each triangle.
        let targets: Vec<Vec3> = (scene.prims.iter())
            .filter_map(|p| match *p {
                Leaf::Tri { v0, e1, e2, .. } => Some(Vec3::from(v0 + 0.3 * e1 + 0.3 * e2)),
                _ => None,
            })
            .collect();
        for &target in &targets {
            for d in [
                Vec3::new(-0.0, -1.0, -0.0),
                Vec3::new(0.0, -1.0, 0.0),
                Vec3::new(1.0, -0.0, 0.0),
                Vec3::new(-0.0, 0.0, -1.0),
            ] {
                let o = target - 8.0 * d;
                let (od, dd) = (Vec3A::from(o), Vec3A::from(d));
                let brute = (scene.prims.iter())
                    .map(|p| p.intersect(&scene.quads, od, dd, f32::INFINITY))
                    .fold(f32::INFINITY, f32::min);
                let hit = scene.intersect_with(&mut q, &Ray::new(o, d)).map(|h| h.t);
                assert_eq!(hit.unwrap_or(f32::INFINITY), brute, "from {o} along {d:?}");
                hits += usize::from(hit.is_some());
            }
        }
        for (k, group) in targets.chunks(8).enumerate() {
            // Packets of such rays find the same.
            for d in [Vec3::new(-0.0, -1.0, -0.0), Vec3::new(-0.0, 0.0, -1.0)] {
                let rays: Vec<Ray> = group.iter().map(|&t| Ray::new(t - 8.0 * d, d)).collect();
                let mut packet = [None; 8];
                scene.intersect_packet(&mut q, &rays, &mut packet);
                for (ray, hit) in rays.iter().zip(packet) {
                    let alone = scene.intersect_with(&mut q, ray);
                    assert_eq!(hit.map(|h| h.t), alone.map(|h| h.t));
                    assert!(hit.is_some());
                }
            }
            // Shadow packets answer as their rays alone.
            let rays: Vec<ShadowRay> = (group.iter().enumerate())
                .map(|(i, &t)| {
                    let dir = shadow_dirs[(i + k) % 4];
                    ShadowRay {
                        origin: t - 4.0 * dir,
                        dir,
                        dist: 3.0 + i as f32,
                        rule: SelfShadow::OFF,
                    }
                })
                .collect();
            let free = scene.unblocked_packet(&mut q, &rays);
            assert_eq!(
                shadow_mismatch(scene, &mut q, &rays, free),
                None,
                "group {k}"
            );
        }
    }
    assert!(hits > 100, "{hits} hits");
}

proptest! {
    /// The 8-wide triangle and node tests (AVX2) and the scalar ones find the same
    /// closest hits and the same shadow-ray answers, and the closest hit is the one
    /// of a brute-force loop over every primitive; rays aimed at triangle corners and
    /// edge midpoints test the closed edges.
    #[test]
    fn wide_and_scalar_triangle_tests_agree_on_random_rays(
        seed in 0u64..1_000_000, n in 1u32..160, spread in 0.2f32..4.0,
    ) {
        let (wide, narrow) = soup(seed, n, spread);
        let mut sampler = crate::Sampler::new(seed, 2);
        let mut r = || sampler.next_f32() * 2.0 - 1.0;
        let mut q = RayQuery::default();
        let prims = &wide.prims;
        for i in 0..200 {
            let o = Vec3::new(r(), r(), r()) * 6.0;
            let target = match (i % 3, prims[(i / 3) % prims.len()]) {
                (0, Leaf::Tri { v0, .. }) => Vec3::from(v0),
                (1, Leaf::Tri { v0, e1, .. }) => Vec3::from(v0 + 0.5 * e1),
                _ => Vec3::new(r(), r(), r()) * spread,
            };
            let Some(d) = (target - o).try_normalize() else {
                continue;
            };
            let ray = Ray::new(o, d);
            let (a, b) = (wide.intersect_with(&mut q, &ray), narrow.intersect_with(&mut q, &ray));
            prop_assert_eq!(a, b);
            let (od, dd) = (Vec3A::from(o), Vec3A::from(d));
            let reference = reference_closest(&wide, od, dd);
            prop_assert_eq!(a.map(|h| h.t), reference.map(|h| h.1));
            let brute = prims
                .iter()
                .map(|p| p.intersect(&wide.quads, od, dd, f32::INFINITY))
                .fold(f32::INFINITY, f32::min);
            if i % 3 == 2 {
                // (Rays through a corner can slip past the quantized child boxes in
                // obvhs's node test, before as now; random rays must not.)
                prop_assert_eq!(a.map_or(f32::INFINITY, |h| h.t), brute, "ray {}", i);
            }
            let brute = reference.map_or(f32::INFINITY, |h| h.1);
            for dist in [0.5, 3.0, 20.0] {
                let (a, b) = (
                    wide.shadow_ray(&mut q, o, d, dist, &mut Vec::new()),
                    narrow.shadow_ray(&mut q, o, d, dist, &mut Vec::new()),
                );
                prop_assert_eq!(a, b);
                prop_assert_eq!(a, brute >= shadow_end(dist));
            }
        }
    }

    #[test]
    fn shadow_origin_lies_on_the_viewers_side_whatever_the_winding(
        tilt in -0.6f32..0.6, s in 0.05f32..0.95, w in 0.05f32..0.95,
        from_below in proptest::bool::ANY, reversed in proptest::bool::ANY,
    ) {
        // A unit quad in z = 0 whose vertex normals spread like a bump (tilt > 0) or a
        // bowl (tilt < 0) seen from above.
        let pos = [Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y];
        let n = pos.map(|p| Vec3::new(tilt * (p.x - 0.5), tilt * (p.y - 0.5), 1.0).normalize());
        let n = if reversed { n.map(|v| -v) } else { n };
        let ng = if reversed { -Vec3::Z } else { Vec3::Z };
        let wo = if from_below { -Vec3::Z } else { Vec3::Z };
        let point = Vec3::new(s, w, 0.0);
        let weights = [(1.0 - s) * (1.0 - w), s * (1.0 - w), s * w, (1.0 - s) * w];
        let (ns, origin, _, _) = smooth_point(point, ng, wo, &pos, &n, &[[0.0; 2]; 4], &weights);
        prop_assert!(ns.dot(ng) > 0.0);
        // Never to the far side; seen from above the bump is convex and the point is
        // lifted (from below it is a bowl, whose tangent planes lie below the point).
        prop_assert!((origin - point).dot(wo) >= 0.0);
        if tilt > 0.1 && !from_below {
            prop_assert!((origin - point).dot(wo) > 0.0);
        }
    }
}
