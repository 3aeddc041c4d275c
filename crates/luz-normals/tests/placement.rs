//! The smooth surface (theory §4.6): vertices placed on the curvature-corrected level set of
//! the blob expansion stay in their cells, keep every quad facing out, lie on the analytic
//! surface of the phantoms and carry its normals.

use glam::DVec3;
use luz_normals::{BlobField, ErrorStats, Source, SubVoxel};
use luz_surface::{
    AnalyticShape, BinaryVolume, Connectivity, Phantom, PhantomKind, QuadMesh, Volume,
    fan_faces_out, track,
};
use ndarray::Array3;
use proptest::prelude::*;

/// Mean and largest |signed distance| of the mesh's vertices to `shape`.
fn distances(mesh: &QuadMesh, shape: &dyn AnalyticShape) -> (f64, f64) {
    let d: Vec<f64> = mesh
        .vertices
        .iter()
        .map(|&p| shape.signed_distance(p).abs())
        .collect();
    (
        d.iter().sum::<f64>() / d.len() as f64,
        d.iter().copied().fold(0.0, f64::max),
    )
}

/// Every vertex within half a voxel of its corner on each axis, every quad facing out
/// with at least one of its diagonal cuts, and `fan_quads` choosing one that does.
fn assert_in_cells_and_facing_out(mesh: &QuadMesh) {
    assert!(mesh.max_corner_offset() <= 0.5 + 1e-12);
    for (q, s) in mesh.quads.iter().zip(&mesh.surfels) {
        let p = q.map(|v| mesh.vertex_voxel(v as usize));
        // At least one diagonal cut faces out, and the fan of `fan_quads` is one.
        let out = s.direction.vector();
        assert!(
            fan_faces_out(p, out, 0) || fan_faces_out(p, out, 1),
            "quad {q:?} turned over"
        );
    }
    for (q, s) in mesh.fan_quads().iter().zip(&mesh.surfels) {
        let p = q.map(|v| mesh.vertices[v as usize]);
        assert!(
            fan_faces_out(p, s.direction.vector(), 0),
            "fan of {q:?} turned over"
        );
    }
}

/// Tracks the phantom, places its vertices (gray levels or the indicator) and returns the
/// moved mesh with the placement's normals and held-back count.
fn smooth(phantom: &Phantom, gray: bool) -> (QuadMesh, Vec<DVec3>, usize) {
    let binary = phantom.binary().unwrap();
    let levels = phantom.gray().unwrap();
    let source = if gray {
        Source::with_gray(&binary, &levels).unwrap()
    } else {
        Source::binary(&binary)
    };
    let mut mesh = track(&binary, Connectivity::Six).unwrap();
    let placement = SubVoxel::for_source(&source)
        .unwrap()
        .place(&source, &mesh, 0.5)
        .unwrap();
    placement.apply(&mut mesh).unwrap();
    (mesh, placement.normals.normals, placement.held.total())
}

#[test]
fn gray_vertices_lie_on_the_analytic_surface_with_its_normals() {
    for kind in [PhantomKind::Ball, PhantomKind::Torus] {
        let phantom = Phantom::new(kind, 61).unwrap();
        let shape = phantom.shape().unwrap();
        let voxel = track(&phantom.binary().unwrap(), Connectivity::Six).unwrap();
        let (mesh, normals, held) = smooth(&phantom, true);
        assert_eq!(mesh.quads, voxel.quads);
        assert_eq!(mesh.euler(), voxel.euler());
        assert_in_cells_and_facing_out(&mesh);
        let (mean, max) = distances(&mesh, &shape);
        assert!(mean < 0.03 && max < 0.1, "{kind:?}: {mean} {max}");
        let e = ErrorStats::against_shape(&normals, &mesh, &shape).unwrap();
        assert!(e.mean_deg < 0.5 && e.p95_deg < 1.5, "{kind:?}: {e:?}");
        assert_eq!(held, 0, "{kind:?}");
    }
}

#[test]
fn binary_vertices_beat_the_staircase() {
    for kind in [PhantomKind::Ball, PhantomKind::Torus] {
        let phantom = Phantom::new(kind, 61).unwrap();
        let shape = phantom.shape().unwrap();
        let (mesh, normals, _) = smooth(&phantom, false);
        assert_in_cells_and_facing_out(&mesh);
        let (mean, max) = distances(&mesh, &shape);
        assert!(mean < 0.06 && max < 0.4, "{kind:?}: {mean} {max}");
        let e = ErrorStats::against_shape(&normals, &mesh, &shape).unwrap();
        assert!(e.mean_deg < 1.5, "{kind:?}: {e:?}");
    }
}

#[test]
fn the_corner_model_agrees_with_the_exact_expansion() {
    let phantom = Phantom::new(PhantomKind::Torus, 41).unwrap();
    let binary = phantom.binary().unwrap();
    let levels = phantom.gray().unwrap();
    let source = Source::with_gray(&binary, &levels).unwrap();
    let mesh = track(&binary, Connectivity::Six).unwrap();
    let subvoxel = SubVoxel::for_source(&source).unwrap();
    let placement = subvoxel.place(&source, &mesh, 0.5).unwrap();
    let exact = BlobField::new(&source, *subvoxel.blob()).unwrap();
    let mut angles: Vec<f64> = placement
        .positions
        .iter()
        .zip(&placement.normals.normals)
        .map(|(p, n)| {
            (-exact.value_gradient(*p).gradient)
                .angle_between(*n)
                .to_degrees()
        })
        .collect();
    angles.sort_by(f64::total_cmp);
    let mean = angles.iter().sum::<f64>() / angles.len() as f64;
    let p95 = angles[angles.len() * 95 / 100];
    // The model is a second-order expansion from the corner: on this torus its normals
    // are 0.06° from the exact expansion's on average, 0.33° at the 95th percentile.
    assert!(
        mean < 0.1 && p95 < 0.5,
        "model against exact normals: mean {mean}°, p95 {p95}°"
    );
}

#[test]
fn a_one_voxel_sheet_keeps_its_two_sides_apart() {
    // A plate one voxel thick (z = 5), tilted slightly so that its sides are staircases.
    let data = Array3::from_shape_fn((12, 24, 24), |(z, y, x)| {
        let top = 5.0 + 0.15 * x as f64 + 0.05 * y as f64;
        (z as f64 - top).abs() < 0.5 && (3..21).contains(&x) && (3..21).contains(&y)
    });
    let binary: BinaryVolume = Volume::new(data).unwrap();
    let source = Source::binary(&binary);
    let mut mesh = track(&binary, Connectivity::Six).unwrap();
    let placement = SubVoxel::for_source(&source)
        .unwrap()
        .place(&source, &mesh, 0.5)
        .unwrap();
    placement.apply(&mut mesh).unwrap();
    assert_in_cells_and_facing_out(&mesh);
    assert!(placement.normals.normals.iter().all(|n| n.is_finite()));
    // The blob is wider than the plate: the level set does not reach every cell, and the
    // placement says so instead of pretending.
    assert!(placement.held.off_level > 0, "{:?}", placement.held);
}

#[test]
fn shared_label_boundaries_are_placed_alike() {
    // Two labels of a ball split by the plane z = 13.5: each is tracked and placed on its
    // own indicator; away from the rim their shared faces get the same positions.
    let n = 30;
    let ball = |x: usize, y: usize, z: usize| {
        let p = DVec3::new(x as f64, y as f64, z as f64) - DVec3::new(14.3, 14.6, 13.9);
        p.length() < 11.0
    };
    let lower = Volume::new(Array3::from_shape_fn((n, n, n), |(z, y, x)| {
        ball(x, y, z) && z <= 13
    }))
    .unwrap();
    let upper = Volume::new(Array3::from_shape_fn((n, n, n), |(z, y, x)| {
        ball(x, y, z) && z > 13
    }))
    .unwrap();
    let place = |b: &BinaryVolume| {
        let source = Source::binary(b);
        let mut mesh = track(b, Connectivity::Six).unwrap();
        // One blob for every vertex, as SubVoxel::place_between uses for labels.
        let default = SubVoxel::for_source(&source).unwrap();
        let one = SubVoxel::new(*default.thin_blob().unwrap(), false);
        let p = one.place(&source, &mesh, 0.5).unwrap();
        p.apply(&mut mesh).unwrap();
        mesh
    };
    let (a, b) = (place(&lower), place(&upper));
    let at: std::collections::HashMap<[i32; 3], DVec3> = b
        .corners
        .iter()
        .enumerate()
        .map(|(i, &c)| (c, b.vertex_voxel(i)))
        .collect();
    let mut shared = 0;
    for (i, c) in a.corners.iter().enumerate() {
        let p = a.vertex_voxel(i);
        let centre = DVec3::new(14.3, 14.6, p.z);
        if c[2] == 14 && (p - centre).length() < 4.0 {
            let q = at[c];
            // Each label's field is its own indicator's expansion, so where the background
            // is within the blob's reach the two levels part by a hundredth of a voxel.
            assert!((p - q).length() < 2e-2, "{c:?}: {p} against {q}");
            shared += 1;
        }
    }
    assert!(shared > 20, "{shared}");
}

#[test]
fn a_tube_thinner_than_the_binary_blob_is_held_back_not_hidden() {
    // D = 13: tube radius 2.2 voxels, under the binary blob's radius of 6.
    let phantom = Phantom::new(PhantomKind::Torus, 13).unwrap();
    let (mesh, normals, held) = smooth(&phantom, false);
    assert_in_cells_and_facing_out(&mesh);
    assert!(
        held > mesh.vertices.len() / 10,
        "{held} of {}",
        mesh.vertices.len()
    );
    assert!(normals.iter().all(|n| n.is_finite()));
    // Gray levels of the same tube are placed: the crossings of the voxels themselves.
    let (mesh, _, _) = smooth(&phantom, true);
    let (mean, _) = distances(&mesh, &phantom.shape().unwrap());
    assert!(mean < 0.08, "{mean}");
}

#[test]
fn a_level_outside_the_range_is_refused() {
    let phantom = Phantom::new(PhantomKind::Ball, 15).unwrap();
    let binary = phantom.binary().unwrap();
    let source = Source::binary(&binary);
    let mesh = track(&binary, Connectivity::Six).unwrap();
    let s = SubVoxel::for_source(&source).unwrap();
    for level in [0.0, 1.0, f64::NAN, -2.0] {
        let e = s.place(&source, &mesh, level).unwrap_err().to_string();
        assert!(e.contains("level"), "{e}");
    }
    // A single voxel: every vertex is a corner of one cube; nothing turns over.
    let one = Volume::new(Array3::from_shape_fn((3, 3, 3), |(z, y, x)| {
        (x, y, z) == (1, 1, 1)
    }))
    .unwrap();
    let source = Source::binary(&one);
    let mut mesh = track(&one, Connectivity::Six).unwrap();
    let p = s.place(&source, &mesh, 0.5).unwrap();
    p.apply(&mut mesh).unwrap();
    assert_in_cells_and_facing_out(&mesh);
    assert!(
        p.normals
            .normals
            .iter()
            .all(|n| (n.length() - 1.0).abs() < 1e-9)
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    #[test]
    fn random_balls_and_tori_stay_in_their_cells_near_the_surface(
        size in 13usize..40,
        torus in any::<bool>(),
        gray in any::<bool>(),
    ) {
        let kind = if torus { PhantomKind::Torus } else { PhantomKind::Ball };
        // The binary blob (a = 6) needs a tube of more than about five voxels (D ≥ 31); a
        // thinner one is the thin-structure case tested below.
        let size = if gray || !torus { size } else { size.max(31) };
        let phantom = Phantom::new(kind, size).unwrap();
        let shape = phantom.shape().unwrap();
        let (mesh, normals, _) = smooth(&phantom, gray);
        assert_in_cells_and_facing_out(&mesh);
        let (mean, _) = distances(&mesh, &shape);
        prop_assert!(mean < if gray { 0.05 } else { 0.15 }, "mean distance {}", mean);
        prop_assert!(normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-9));
    }
}

#[test]
fn normals_at_the_placed_vertices_are_the_placements_own_with_thin_parts() {
    // A torus thin enough that part of it is placed with the narrower blob.
    for (size, tube) in [(25, 2.5), (41, 9.0)] {
        let phantom = Phantom::new(PhantomKind::Torus, size)
            .unwrap()
            .with_tube(tube)
            .unwrap();
        let binary = phantom.binary().unwrap();
        let gray = phantom.gray().unwrap();
        let source = Source::with_gray(&binary, &gray).unwrap();
        let mut mesh = track(&binary, Connectivity::Six).unwrap();
        let sub = SubVoxel::for_source(&source).unwrap();
        let placement = sub.place(&source, &mesh, 0.5).unwrap();
        placement.apply(&mut mesh).unwrap();
        if tube < 3.0 {
            assert!(placement.thin_parts > 0, "{}", placement.thin_parts);
        }
        let again = sub.normals_at(&source, &mesh, 0.5).unwrap();
        // Equal up to the rounding of the vertices' trip through world coordinates.
        for (a, b) in again.normals.iter().zip(&placement.normals.normals) {
            assert!((*a - *b).length() < 1e-12, "{a} {b}");
        }
    }
}
