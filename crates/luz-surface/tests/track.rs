//! Surface tracking: topology, orientation and completeness on small cases, phantoms and a
//! real volume.

use glam::DVec3;
use luz_surface::{
    AnalyticShape, Ball, BinaryVolume, Connectivity, PhantomGrid, Torus, Volume, track, voxelize,
    voxelize_fraction,
};
use proptest::prelude::*;

fn volume_with(dims: [usize; 3], voxels: &[[usize; 3]]) -> BinaryVolume {
    let mut v = BinaryVolume::zeros(dims).unwrap();
    for &[x, y, z] in voxels {
        v.data_mut()[[z, y, x]] = true;
    }
    v
}

fn check_quads_match_surfels(mesh: &luz_surface::QuadMesh) {
    for (q, s) in mesh.quads.iter().zip(&mesh.surfels) {
        let p: Vec<DVec3> = q.iter().map(|&i| mesh.vertex_voxel(i as usize)).collect();
        // Counter-clockwise seen from outside: the polygon normal is the outward direction.
        let n = (p[1] - p[0]).cross(p[2] - p[1]);
        assert_eq!(n, s.direction.vector(), "quad {q:?} of {s:?}");
        // The quad is the shared face of inside and outside voxel.
        let c = (p[0] + p[1] + p[2] + p[3]) / 4.0;
        let inside = DVec3::new(s.inside[0] as f64, s.inside[1] as f64, s.inside[2] as f64);
        assert_eq!(c, inside + s.direction.vector() / 2.0);
    }
}

#[test]
fn single_voxel_has_six_quads_eight_vertices_euler_two() {
    for conn in [Connectivity::Six, Connectivity::Eighteen] {
        let v = volume_with([3, 3, 3], &[[1, 1, 1]]);
        let m = track(&v, conn).unwrap();
        assert_eq!(m.quads.len(), 6);
        assert_eq!(m.vertices.len(), 8);
        assert_eq!(m.edge_count(), 12);
        assert_eq!(m.euler(), 2);
        assert_eq!(m.components.len(), 1);
        assert!(m.is_closed_and_oriented());
        check_quads_match_surfels(&m);
        for k in &m.corners {
            for &c in k {
                assert!(c == 1 || c == 2, "corner {k:?}");
            }
        }
    }
}

#[test]
fn single_voxel_at_volume_corner_is_closed() {
    let v = volume_with([1, 1, 1], &[[0, 0, 0]]);
    let m = track(&v, Connectivity::default()).unwrap();
    assert_eq!(m.quads.len(), 6);
    assert_eq!(m.euler(), 2);
    assert!(m.is_closed_and_oriented());
    let outside: Vec<[i32; 3]> = m.surfels.iter().map(|s| s.outside()).collect();
    assert!(outside.contains(&[-1, 0, 0]) && outside.contains(&[0, 0, 1]));
}

#[test]
fn edge_sharing_voxels_follow_connectivity() {
    let v = volume_with([4, 4, 3], &[[1, 1, 1], [2, 2, 1]]);
    let six = track(&v, Connectivity::Six).unwrap();
    assert_eq!(six.components.len(), 2);
    assert_eq!(six.quads.len(), 12);
    assert_eq!(six.euler(), 4);
    assert!(six.is_closed_and_oriented());
    let eighteen = track(&v, Connectivity::Eighteen).unwrap();
    assert_eq!(eighteen.components.len(), 1);
    assert_eq!(eighteen.quads.len(), 12);
    // One sphere pinched at the shared edge: its two end corners are shared vertices.
    assert_eq!(eighteen.vertices.len(), 14);
    assert_eq!(eighteen.pinched_edges(), 1);
    assert_eq!(eighteen.edge_count(), 24);
    assert_eq!(eighteen.euler(), 2);
    assert!(eighteen.is_balanced() && !eighteen.is_closed_and_oriented());
    check_quads_match_surfels(&eighteen);
}

#[test]
fn corner_sharing_voxels_are_two_surfaces_for_both_connectivities() {
    let v = volume_with([4, 4, 4], &[[1, 1, 1], [2, 2, 2]]);
    for conn in [Connectivity::Six, Connectivity::Eighteen] {
        let m = track(&v, conn).unwrap();
        assert_eq!(m.components.len(), 2);
        assert_eq!(m.euler(), 4);
        assert!(m.is_closed_and_oriented());
    }
}

#[test]
fn ring_touching_itself_at_a_corner_gets_two_vertices_there() {
    // A 6-connected ring of voxels whose ends meet only at a corner, at (2, 2, 2).
    let path = [
        [1, 1, 1],
        [1, 1, 0],
        [0, 1, 0],
        [0, 2, 0],
        [0, 3, 0],
        [1, 3, 0],
        [2, 3, 0],
        [3, 3, 0],
        [3, 3, 1],
        [3, 3, 2],
        [3, 2, 2],
        [2, 2, 2],
    ];
    let v = volume_with([4, 4, 3], &path);
    let m = track(&v, Connectivity::Six).unwrap();
    assert_eq!(m.components.len(), 1);
    assert!(m.is_closed_and_oriented());
    assert_eq!(m.pinched_edges(), 0);
    // Sphere topology (the corner contact is not glued).
    assert_eq!(m.euler(), 2);
    let at_corner = m.corners.iter().filter(|&&k| k == [2, 2, 2]).count();
    assert_eq!(at_corner, 2);
}

#[test]
fn empty_and_full_volumes() {
    let e = BinaryVolume::zeros([5, 4, 3]).unwrap();
    let m = track(&e, Connectivity::Six).unwrap();
    assert!(m.quads.is_empty() && m.components.is_empty());
    let f = e.map(|_| true);
    let m = track(&f, Connectivity::Six).unwrap();
    assert_eq!(m.quads.len(), 2 * (5 * 4 + 4 * 3 + 5 * 3));
    assert_eq!(m.euler(), 2);
    assert!(m.is_closed_and_oriented());
}

#[test]
fn world_vertices_follow_spacing_and_origin() {
    let mut v = volume_with([2, 2, 2], &[[1, 0, 1]]);
    v.set_spacing(DVec3::new(0.5, 2.0, 3.0)).unwrap();
    v.set_origin(DVec3::new(10.0, 20.0, 30.0)).unwrap();
    let m = track(&v, Connectivity::Six).unwrap();
    for (i, p) in m.vertices.iter().enumerate() {
        let expect = v.voxel_to_world(m.vertex_voxel(i));
        assert_eq!(*p, expect);
    }
    let min = m.vertices.iter().fold(DVec3::INFINITY, |a, &b| a.min(b));
    assert_eq!(min, DVec3::new(10.25, 19.0, 31.5));
}

#[test]
fn face_average_normals_of_a_voxel_point_to_the_corners() {
    let v = volume_with([3, 3, 3], &[[1, 1, 1]]);
    let m = track(&v, Connectivity::Six).unwrap();
    let n = m.face_average_normals();
    for (i, n) in n.iter().enumerate() {
        let dir = (m.vertex_voxel(i) - DVec3::ONE).normalize();
        assert!((*n - dir).length() < 1e-12);
    }
}

#[test]
fn hollow_ball_has_two_surfaces_of_euler_two() {
    let grid = PhantomGrid::for_size(25, 1).unwrap();
    let outer = voxelize(&Ball::of_size(25).unwrap(), &grid).unwrap();
    let inner = voxelize(&Ball::new(DVec3::ZERO, 6.3).unwrap(), &grid).unwrap();
    let data = ndarray::Zip::from(&outer.data())
        .and(&inner.data())
        .map_collect(|&a, &b| a && !b);
    let hollow = Volume::with_geometry(data, outer.spacing(), outer.origin()).unwrap();
    for conn in [Connectivity::Six, Connectivity::Eighteen] {
        let m = track(&hollow, conn).unwrap();
        assert_eq!(m.components.len(), 2);
        for c in 0..2 {
            assert_eq!(m.component_euler(c), 2);
        }
        assert!(m.is_closed_and_oriented());
        assert_eq!(m.quads.len(), hollow.count_surfels());
        // The cavity surface faces inwards: its normals point towards the centre.
        let cavity = &m.components[1];
        for q in cavity.quads.clone() {
            let c = m.quads[q]
                .iter()
                .map(|&i| m.vertices[i as usize])
                .sum::<DVec3>();
            assert!(c.dot(m.face_normal(q)) < 0.0);
        }
    }
}

#[test]
fn ball_of_size_has_size_points_on_a_diameter() {
    for d in [7usize, 8, 21, 22] {
        let grid = PhantomGrid::for_size(d, 2).unwrap();
        let b = voxelize(&Ball::of_size(d).unwrap(), &grid).unwrap();
        let n = grid.dims[0];
        // Row through (or next to) the centre along x.
        let mid = n / 2;
        let row: usize = (0..n).filter(|&x| b.data()[[mid, mid, x]]).count();
        assert_eq!(row, d, "size {d}");
        // The ball fits the inner d³ block exactly.
        let [lo, hi] = [2, 2 + d - 1];
        assert!(b.data()[[mid, mid, lo]] && b.data()[[mid, mid, hi]]);
    }
}

#[test]
fn torus_of_size_fits_its_grid() {
    let t = Torus::of_size(60).unwrap();
    assert_eq!(t.major, 20.0);
    assert_eq!(t.minor, 10.0);
    let t = Torus::of_size_with_tube(60, 5.0).unwrap();
    assert_eq!(t.major, 25.0);
    assert!(Torus::of_size_with_tube(60, 15.0).is_err());
    assert!(Torus::of_size_with_tube(60, -1.0).is_err());
    assert!(Ball::of_size(0).is_err());
}

#[test]
fn analytic_normals_are_outward_units() {
    let t = Torus::of_size(30).unwrap();
    let p = DVec3::new(10.0 + 5.0, 0.0, 0.0);
    assert!((t.normal(p) - DVec3::X).length() < 1e-15);
    let p = DVec3::new(0.0, 10.0, 5.0);
    assert!((t.normal(p) - DVec3::Z).length() < 1e-15);
    let b = Ball::new(DVec3::ONE, 3.0).unwrap();
    assert!((b.normal(DVec3::new(1.0, 5.0, 1.0)) - DVec3::Y).length() < 1e-15);
}

#[test]
fn gray_phantom_thresholds_to_nearly_the_binary_phantom() {
    let d = 31;
    let grid = PhantomGrid::for_size(d, 2).unwrap();
    for shape in [
        &Ball::of_size(d).unwrap() as &dyn AnalyticShape,
        &Torus::of_size(d).unwrap() as &dyn AnalyticShape,
    ] {
        let bin = voxelize(shape, &grid).unwrap();
        let gray = voxelize_fraction(shape, &grid, 8).unwrap();
        let (lo, hi) = gray.min_max();
        assert_eq!((lo, hi), (0.0, 1.0));
        let thr = gray.threshold(0.5);
        let differ = thr
            .as_slice()
            .iter()
            .zip(bin.as_slice())
            .filter(|(a, b)| a != b)
            .count();
        let surf = bin.count_surfels();
        assert!(differ * 20 < surf, "{differ} of {surf}");
    }
}

#[test]
fn gray_ball_volume_matches_analytic() {
    let d = 31;
    let grid = PhantomGrid::for_size(d, 1).unwrap();
    let b = Ball::of_size(d).unwrap();
    let gray = voxelize_fraction(&b, &grid, 8).unwrap();
    let vol: f64 = gray.as_slice().iter().map(|&v| v as f64).sum();
    let exact = 4.0 / 3.0 * std::f64::consts::PI * b.radius.powi(3);
    assert!((vol - exact).abs() / exact < 2e-3, "{vol} vs {exact}");
    let t = Torus::of_size(d).unwrap();
    let gray = voxelize_fraction(&t, &grid, 8).unwrap();
    let vol: f64 = gray.as_slice().iter().map(|&v| v as f64).sum();
    let exact = 2.0 * std::f64::consts::PI.powi(2) * t.major * t.minor * t.minor;
    assert!((vol - exact).abs() / exact < 2e-3, "{vol} vs {exact}");
    assert!(voxelize_fraction(&t, &grid, 6).is_err());
}

#[test]
fn gray_phantom_matches_plain_supersampling() {
    let grid = PhantomGrid::for_size(9, 1).unwrap();
    let t = Torus::new(DVec3::new(0.2, -0.1, 0.3), 3.0, 1.3).unwrap();
    let gray = voxelize_fraction(&t, &grid, 4).unwrap();
    let [nx, ny, nz] = grid.dims;
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                let c = grid.centre(x, y, z);
                let mut n = 0;
                for k in 0..64 {
                    let o = DVec3::new((k % 4) as f64, ((k / 4) % 4) as f64, (k / 16) as f64);
                    n += t.contains(c + (o + 0.5) / 4.0 - 0.5) as u32;
                }
                assert_eq!(gray.data()[[z, y, x]], n as f32 / 64.0);
            }
        }
    }
}

#[test]
fn tracking_finds_every_surfel_of_a_real_volume() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/");
    for (file, t) in [
        ("neghip_64x64x64_uint8.raw", 88.0),
        ("tooth_103x94x161_uint8.raw", 120.0),
    ] {
        let v = luz_surface::read_raw_with_sidecar(format!("{dir}{file}"))
            .unwrap()
            .threshold(t)
            .unwrap();
        for conn in [Connectivity::Six, Connectivity::Eighteen] {
            let m = track(&v, conn).unwrap();
            assert_eq!(m.quads.len(), v.count_surfels());
            assert!(!m.components.is_empty());
            assert!(m.is_balanced());
            for c in 0..m.components.len() {
                assert!(m.component_euler(c) <= 2 && m.component_euler(c) % 2 == 0);
            }
            check_quads_match_surfels(&m);
            // No surfel twice.
            let mut s = m.surfels.clone();
            s.sort_by_key(|s| (s.inside, s.direction as u8));
            s.dedup();
            assert_eq!(s.len(), m.quads.len());
        }
    }
}

fn ball_volume(radius: f64, offset: DVec3) -> BinaryVolume {
    let n = (2.0 * radius).ceil() as usize + 3;
    let grid = PhantomGrid {
        dims: [n, n, n],
        spacing: DVec3::ONE,
        origin: DVec3::splat(-((n - 1) as f64) / 2.0),
    };
    voxelize(&Ball::new(offset, radius).unwrap(), &grid).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn ball_surface_is_one_closed_sphere(radius in 1.0f64..14.0, ox in -0.5f64..0.5, oy in -0.5f64..0.5, oz in -0.5f64..0.5, six in any::<bool>()) {
        let v = ball_volume(radius, DVec3::new(ox, oy, oz));
        let conn = if six { Connectivity::Six } else { Connectivity::Eighteen };
        let m = track(&v, conn).unwrap();
        prop_assert_eq!(m.components.len(), 1);
        prop_assert_eq!(m.euler(), 2);
        prop_assert!(m.is_closed_and_oriented());
        prop_assert_eq!(m.quads.len(), v.count_surfels());
    }

    #[test]
    fn torus_surface_has_euler_zero(tube in 2.0f64..5.0, extra in 1.0f64..6.0, ox in -0.5f64..0.5, oy in -0.5f64..0.5, oz in -0.5f64..0.5, six in any::<bool>()) {
        let major = tube + extra + 1.0;
        let t = Torus::new(DVec3::new(ox, oy, oz), major, tube).unwrap();
        let n = (2.0 * (major + tube)).ceil() as usize + 3;
        let grid = PhantomGrid { dims: [n, n, n], spacing: DVec3::ONE, origin: DVec3::splat(-((n - 1) as f64) / 2.0) };
        let v = voxelize(&t, &grid).unwrap();
        let conn = if six { Connectivity::Six } else { Connectivity::Eighteen };
        let m = track(&v, conn).unwrap();
        prop_assert_eq!(m.components.len(), 1);
        prop_assert_eq!(m.euler(), 0);

        prop_assert_eq!(m.quads.len(), v.count_surfels());
    }

    #[test]
    fn hollow_balls_have_two_spheres(outer in 5.0f64..12.0, gap in 2.0f64..4.0) {
        let inner = outer - gap;
        prop_assume!(inner >= 1.0);
        let o = ball_volume(outer, DVec3::ZERO);
        let n = o.dims()[0];
        let grid = PhantomGrid { dims: [n, n, n], spacing: DVec3::ONE, origin: o.origin() };
        let i = voxelize(&Ball::new(DVec3::ZERO, inner).unwrap(), &grid).unwrap();
        let data = ndarray::Zip::from(&o.data()).and(&i.data()).map_collect(|&a, &b| a && !b);
        let h = Volume::with_geometry(data, o.spacing(), o.origin()).unwrap();
        let m = track(&h, Connectivity::Six).unwrap();
        prop_assert_eq!(m.components.len(), 2);
        prop_assert_eq!(m.component_euler(0), 2);
        prop_assert_eq!(m.component_euler(1), 2);
        prop_assert!(m.is_closed_and_oriented());
    }
}
