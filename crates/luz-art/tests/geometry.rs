//! Geometry: directions, chords of analytic solids, the voxel projector, the bcc grid.

use glam::{DVec3, IVec3};
use luz_art::roots::roots_in;
use luz_art::solid::{Ball, Torus};
use luz_art::{BccGrid, Line, ParallelBeam, Solid, VoxelData, hemisphere_directions};
use proptest::prelude::*;

fn march<S: Solid>(s: &S, ray: &Line, half: f64, n: usize) -> f64 {
    let dt = 2.0 * half / n as f64;
    (0..n)
        .filter(|&k| s.contains(ray.origin + ray.direction * (-half + (k as f64 + 0.5) * dt)))
        .count() as f64
        * dt
}

#[test]
fn quartic_roots_are_found_in_order() {
    // (x-1)(x+0.5)(x-0.25)(x-2) expanded
    let r = [1.0, -0.5, 0.25, 2.0];
    let mut c = vec![1.0];
    for root in r {
        let mut n = vec![0.0; c.len() + 1];
        for (k, v) in c.iter().enumerate() {
            n[k + 1] += v;
            n[k] -= root * v;
        }
        c = n;
    }
    let found = roots_in(&c, -3.0, 3.0);
    let want = [-0.5, 0.25, 1.0, 2.0];
    assert_eq!(found.len(), 4);
    for (f, w) in found.iter().zip(want) {
        assert!((f - w).abs() < 1e-12, "{f} vs {w}");
    }
}

#[test]
fn directions_are_unit_and_on_the_upper_hemisphere() {
    let d = hemisphere_directions(500).unwrap();
    assert!(
        d.iter()
            .all(|v| (v.length() - 1.0).abs() < 1e-12 && v.z > 0.0)
    );
    // Quasi-uniform: the mean of z over a uniform hemisphere is 1/2.
    let mz = d.iter().map(|v| v.z).sum::<f64>() / 500.0;
    assert!((mz - 0.5).abs() < 1e-3);
    assert!(hemisphere_directions(0).is_err());
}

#[test]
fn ball_chord_is_analytic() {
    let ball = Ball::new(DVec3::new(1.0, 2.0, 3.0), 5.0).unwrap();
    let ray = Line {
        origin: DVec3::new(1.0 + 3.0, 2.0, -40.0),
        direction: DVec3::Z,
    };
    assert!((ball.chord(&ray) - 8.0).abs() < 1e-12);
}

#[test]
fn torus_chord_through_hole_and_across_tubes() {
    let t = Torus::new(DVec3::ZERO, 10.0, 3.0).unwrap();
    // Along the axis: nothing.
    let axis = Line {
        origin: DVec3::ZERO,
        direction: DVec3::Z,
    };
    assert_eq!(t.chord(&axis), 0.0);
    // Along x through the centre: both tubes, 4r.
    let across = Line {
        origin: DVec3::new(-50.0, 0.0, 0.0),
        direction: DVec3::X,
    };
    assert!((t.chord(&across) - 12.0).abs() < 1e-9);
    // Vertical through a tube centre: 2r.
    let down = Line {
        origin: DVec3::new(10.0, 0.0, 7.0),
        direction: -DVec3::Z,
    };
    assert!((t.chord(&down) - 6.0).abs() < 1e-9);
    // Grazing the top of the tube (z = r - ε, horizontal through the ring plane's
    // tangent): the chord is 2√(2Rε)-ish per crossing and must be small and non-negative.
    let eps = 1e-6;
    let graze = Line {
        origin: DVec3::new(-50.0, 0.0, 3.0 - eps),
        direction: DVec3::X,
    };
    let c = t.chord(&graze);
    assert!((0.0..0.05).contains(&c), "grazing chord {c}");
    // Above the torus: nothing.
    let above = Line {
        origin: DVec3::new(-50.0, 0.0, 3.0 + 1e-9),
        direction: DVec3::X,
    };
    assert_eq!(t.chord(&above), 0.0);
}

#[test]
fn torus_chord_matches_ray_marching_on_a_grazing_family() {
    let t = Torus::new(DVec3::new(0.5, -0.25, 0.125), 9.0, 2.5).unwrap();
    // Rays tangent to the inner equator (through the hole, touching the tube).
    for k in 0..20 {
        let y = 9.0 - 2.5 + (k as f64 - 10.0) * 1e-3;
        let ray = Line {
            origin: t.centre + DVec3::new(0.0, y, 0.0),
            direction: DVec3::X,
        };
        let exact = t.chord(&ray);
        let marched = march(&t, &ray, 40.0, 400_000);
        assert!(
            (exact - marched).abs() < 2e-3,
            "y={y}: {exact} vs {marched}"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn torus_chord_matches_ray_marching(
        ox in -14.0f64..14.0, oy in -14.0f64..14.0, oz in -4.0f64..4.0,
        th in 0.0f64..std::f64::consts::PI, ph in 0.0f64..std::f64::consts::TAU,
    ) {
        let t = Torus::new(DVec3::ZERO, 9.0, 3.0).unwrap();
        let d = DVec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos());
        let ray = Line { origin: DVec3::new(ox, oy, oz), direction: d };
        let exact = t.chord(&ray);
        let marched = march(&t, &ray, 40.0, 200_000);
        prop_assert!((exact - marched).abs() < 2e-3, "{} vs {}", exact, marched);
    }

    #[test]
    fn voxel_projector_of_a_box_of_ones_is_the_box_chord(
        ox in -3.0f64..9.0, oy in -3.0f64..9.0, oz in -3.0f64..9.0,
        th in 0.0f64..std::f64::consts::PI, ph in 0.0f64..std::f64::consts::TAU,
    ) {
        let dims = [5usize, 6, 7];
        let values = vec![1.0f32; 210];
        let spacing = DVec3::new(1.0, 0.5, 0.75);
        let data = VoxelData::new(&values, dims, DVec3::new(0.2, 0.1, 0.0), spacing).unwrap();
        let d = DVec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos());
        let ray = Line { origin: DVec3::new(ox, oy, oz), direction: d };
        let (lo, hi) = data.bounds();
        let mut t0 = f64::NEG_INFINITY;
        let mut t1 = f64::INFINITY;
        for a in 0..3 {
            if d[a].abs() < 1e-12 { continue; }
            let ta = (lo[a] - ray.origin[a]) / d[a];
            let tb = (hi[a] - ray.origin[a]) / d[a];
            t0 = t0.max(ta.min(tb));
            t1 = t1.min(ta.max(tb));
        }
        let expected = (t1 - t0).max(0.0);
        prop_assert!((data.line_integral(&ray) - expected).abs() < 1e-9);
    }

    #[test]
    fn bcc_neighbour_enumeration_matches_brute_force(
        x in -3.0f64..6.0, y in -3.0f64..6.0, z in -3.0f64..6.0, r in 0.0f64..3.0,
    ) {
        let grid = BccGrid::covering(DVec3::splat(-2.0), DVec3::splat(5.0), 0.7).unwrap();
        let p = DVec3::new(x, y, z);
        let mut fast = Vec::new();
        grid.for_each_within(p, r, |i, _| fast.push(i));
        fast.sort_unstable();
        let brute: Vec<usize> = (0..grid.len())
            .filter(|&i| grid.point(i).distance_squared(p) <= r * r)
            .collect();
        prop_assert_eq!(fast, brute);
    }
}

#[test]
fn voxel_projector_sums_values_along_an_axis() {
    let values: Vec<f32> = (0..27).map(|v| v as f32).collect();
    let data = VoxelData::new(&values, [3, 3, 3], DVec3::ZERO, DVec3::ONE).unwrap();
    let ray = Line {
        origin: DVec3::new(1.0, 2.0, -10.0),
        direction: DVec3::Z,
    };
    // voxels (1, 2, z): 1 + 3·2 + 9z
    let want: f64 = (0..3).map(|z| f64::from(1 + 6 + 9 * z)).sum();
    assert!((data.line_integral(&ray) - want).abs() < 1e-12);
}

#[test]
fn bcc_grid_index_and_key_are_inverse_and_points_are_bcc() {
    let grid = BccGrid::covering(DVec3::splat(-3.3), DVec3::new(2.0, 4.0, 1.0), 0.5).unwrap();
    for i in 0..grid.len() {
        let k = grid.key(i);
        assert!((k.x - k.y) % 2 == 0 && (k.y - k.z) % 2 == 0);
        assert_eq!(grid.index(k), Some(i));
    }
    assert_eq!(grid.index(IVec3::new(0, 1, 0)), None);
    assert!(BccGrid::covering(DVec3::ONE, DVec3::ZERO, 0.5).is_err());
    assert!(BccGrid::covering(DVec3::ZERO, DVec3::ONE, -0.5).is_err());
}

#[test]
fn beam_rays_project_back_to_their_pixels() {
    let dirs = hemisphere_directions(7).unwrap();
    let beam = ParallelBeam::new(dirs, 5, 4, 0.5, DVec3::new(1.0, 2.0, 3.0)).unwrap();
    for v in 0..beam.views() {
        let r = beam.ray(v, 3, 1);
        let (u, w) = beam.detector_coordinates(v, r.origin + 7.0 * r.direction);
        assert!((u - 3.0).abs() < 1e-12 && (w - 1.0).abs() < 1e-12);
    }
    assert!(ParallelBeam::new(vec![DVec3::ZERO], 5, 4, 0.5, DVec3::ZERO).is_err());
    assert!(ParallelBeam::new(vec![DVec3::Z], 0, 4, 0.5, DVec3::ZERO).is_err());
}

#[test]
fn within_any_marks_exactly_the_points_near_some_query_point() {
    let grid = BccGrid::covering(DVec3::splat(-3.0), DVec3::splat(3.0), 0.5f64.sqrt()).unwrap();
    let points: Vec<DVec3> = (0..300)
        .map(|i| {
            let t = i as f64 * 0.37;
            DVec3::new(2.5 * t.sin(), 2.5 * (1.3 * t).cos(), 2.5 * (0.7 * t).sin())
        })
        .collect();
    let radius = 1.3;
    let marks = grid.within_any(&points, radius);
    for (i, &m) in marks.iter().enumerate() {
        let p = grid.point(i);
        let near = points
            .iter()
            .any(|&q| (q - p).length_squared() <= radius * radius);
        assert_eq!(m, near, "grid point {i} at {p}");
    }
    assert!(marks.iter().any(|&m| m) && !marks.iter().all(|&m| m));
}
