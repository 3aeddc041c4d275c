//! The systems (rows against p(s) and b(r), transposes) and the solvers (ART as theory §5
//! writes it, SIRT, stability).

use glam::DVec3;
use luz_art::solid::{Ball, Torus};
use luz_art::{
    ArtError, Band, BccGrid, Coefficients, Entries, LinearSystem, Order, ParallelBeam, Params,
    ProjectionSystem, Projections, VoxelData, VoxelSystem, art, hemisphere_directions, residual,
    sirt,
};
use luz_blob::Blob;
use proptest::prelude::*;

const H: f64 = std::f64::consts::FRAC_1_SQRT_2;

fn blob() -> Blob {
    Blob::new(2, 13.3633, 2.40).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    #[test]
    fn projector_line_integral_of_one_blob_is_its_xray_transform(
        th in 0.0f64..std::f64::consts::PI, ph in 0.0f64..std::f64::consts::TAU,
        cx in -0.5f64..0.5, cy in -0.5f64..0.5,
    ) {
        let b = blob();
        let grid = BccGrid::new(H, glam::IVec3::ZERO, [1, 1, 1]).unwrap();
        let d = DVec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos());
        let beam = ParallelBeam::new(vec![d], 9, 9, 0.6, DVec3::new(cx, cy, 0.3)).unwrap();
        let data = Projections::new(beam.clone(), vec![0.0; 81]).unwrap();
        let system = ProjectionSystem::new(data, grid, b).unwrap();
        let tol = system.footprint().max_error() + 1e-12;
        let mut row = Entries::new();
        for i in 0..81 {
            system.row(i, &mut row);
            let ray = beam.ray(0, i % 9, i / 9);
            let q = -ray.origin;
            let s = (q - q.dot(d) * d).length();
            let got: f64 = row.iter().map(|e| e.1).sum();
            prop_assert!((got - b.xray(s)).abs() <= tol, "s={} got {} want {}", s, got, b.xray(s));
        }
    }

    #[test]
    fn projector_rows_hold_exactly_the_blobs_near_the_ray(
        th in 0.0f64..std::f64::consts::PI, ph in 0.0f64..std::f64::consts::TAU,
        u in 0usize..12, v in 0usize..12,
    ) {
        let b = blob();
        let grid = BccGrid::covering(DVec3::splat(-4.0), DVec3::splat(4.0), H).unwrap();
        let d = DVec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos());
        let beam = ParallelBeam::new(vec![d], 12, 12, 0.9, DVec3::ZERO).unwrap();
        let data = Projections::new(beam.clone(), vec![0.0; 144]).unwrap();
        let system = ProjectionSystem::new(data, grid, b).unwrap();
        let i = u + 12 * v;
        let mut row = Entries::new();
        system.row(i, &mut row);
        let mut got: Vec<u32> = row.iter().map(|e| e.0).collect();
        got.sort_unstable();
        let ray = beam.ray(0, u, v);
        let want: Vec<u32> = (0..grid.len())
            .filter(|&j| {
                let q = grid.point(j) - ray.origin;
                let s2 = q.length_squared() - q.dot(d).powi(2);
                s2 < b.a() * b.a() * (1.0 - 1e-9)
            })
            .map(|j| j as u32)
            .collect();
        // Blobs exactly at distance a have weight 0 and may be left out.
        for w in &want {
            prop_assert!(got.binary_search(w).is_ok(), "missing blob {}", w);
        }
    }
}

/// Rows and columns describe the same matrix.
fn assert_transpose<S: LinearSystem>(system: &S, equations: usize) {
    let mut rows = std::collections::HashMap::new();
    let mut buf = Entries::new();
    for i in 0..equations {
        system.row(i, &mut buf);
        for &(j, a) in &buf {
            rows.insert((i as u32, j), a);
        }
    }
    let mut count = 0;
    for j in 0..system.unknowns() {
        system.column(j, &mut buf);
        for &(i, a) in &buf {
            let r = rows.get(&(i, j as u32)).copied().unwrap_or(0.0);
            assert!(
                (r - a).abs() < 1e-9,
                "entry ({i}, {j}): row {r}, column {a}"
            );
            count += 1;
        }
    }
    let nonzero = rows.values().filter(|a| **a > 1e-9).count();
    assert!(
        count >= nonzero,
        "columns hold {count} entries, rows {nonzero}"
    );
}

#[test]
fn voxel_and_projection_systems_are_transposes_of_their_columns() {
    let values = vec![0.5f32; 6 * 5 * 4];
    let data = VoxelData::new(&values, [6, 5, 4], DVec3::new(-1.0, 0.0, 0.5), DVec3::ONE).unwrap();
    let grid = BccGrid::covering(DVec3::splat(-2.0), DVec3::splat(6.0), H).unwrap();
    let vs = VoxelSystem::new(data, grid, blob(), None).unwrap();
    assert_transpose(&vs, 120);
    let beam = ParallelBeam::new(
        hemisphere_directions(3).unwrap(),
        8,
        7,
        1.0,
        DVec3::splat(2.0),
    )
    .unwrap();
    let proj = Projections::new(beam, vec![1.0; 168]).unwrap();
    let ps = ProjectionSystem::new(proj, grid, blob()).unwrap();
    assert_transpose(&ps, 168);
}

#[test]
fn relaxation_outside_zero_two_is_an_error() {
    let values = vec![1.0f32; 27];
    let data = VoxelData::new(&values, [3, 3, 3], DVec3::ZERO, DVec3::ONE).unwrap();
    let grid = BccGrid::covering(DVec3::splat(-1.0), DVec3::splat(3.0), H).unwrap();
    let system = VoxelSystem::new(data, grid, blob(), None).unwrap();
    let mut c = vec![0.0; system.unknowns()];
    for lambda in [0.0, -0.1, 2.0, 2.5, f64::NAN] {
        let p = Params {
            lambda,
            ..Params::thesis()
        };
        assert!(matches!(
            art(&system, &p, &mut c),
            Err(ArtError::Relaxation(_))
        ));
        assert!(matches!(
            sirt(&system, &p, &mut c),
            Err(ArtError::Relaxation(_))
        ));
    }
    let p = Params {
        iterations: 0,
        ..Params::thesis()
    };
    assert!(art(&system, &p, &mut c).is_err());
    let mut short = vec![0.0; 3];
    assert!(art(&system, &Params::thesis(), &mut short).is_err());
}

/// A consistent system y = A c* is solved to a small residual from zero, for every order.
#[test]
fn art_solves_consistent_projection_data_for_every_order() {
    let grid = BccGrid::covering(DVec3::splat(-2.5), DVec3::splat(2.5), H).unwrap();
    let truth: Vec<f64> = (0..grid.len())
        .map(|j| {
            let p = grid.point(j);
            (1.0 - p.length() / 4.0).max(0.0) + 0.1 * (p.x * 1.3).sin()
        })
        .collect();
    let beam =
        ParallelBeam::new(hemisphere_directions(24).unwrap(), 12, 12, 0.8, DVec3::ZERO).unwrap();
    let empty = Projections::new(beam.clone(), vec![0.0; beam.ray_count()]).unwrap();
    let y = ProjectionSystem::new(empty, grid, blob())
        .unwrap()
        .project(&truth);
    let system = ProjectionSystem::new(Projections::new(beam, y).unwrap(), grid, blob()).unwrap();
    for order in [Order::Sequential, Order::Random { seed: 7 }, Order::Spread] {
        let mut c = vec![0.0; grid.len()];
        let p = Params {
            lambda: 1.0,
            iterations: 15,
            tolerance: None,
            order,
        };
        let rep = art(&system, &p, &mut c).unwrap();
        assert_eq!(rep.residuals.len(), 15);
        assert!((rep.initial_residual - 1.0).abs() < 1e-12);
        assert!(rep.residuals[14] < 0.02, "{order}: {:?}", rep.residuals);
        assert!((residual(&system, &c) - rep.residuals[14]).abs() < 1e-12);
    }
}

#[test]
fn art_result_does_not_depend_on_the_thread_count() {
    let values: Vec<f32> = (0..16 * 16 * 20)
        .map(|i| ((i * 7919) % 13) as f32 / 13.0)
        .collect();
    let data = VoxelData::new(&values, [16, 16, 20], DVec3::ZERO, DVec3::ONE).unwrap();
    let grid = BccGrid::covering(DVec3::splat(-1.0), DVec3::new(16.0, 16.0, 20.0), H).unwrap();
    let system = VoxelSystem::new(data, grid, blob(), None).unwrap();
    let p = Params {
        iterations: 2,
        ..Params::thesis()
    };
    let mut c1 = system.weighted_average(true);
    let mut c2 = c1.clone();
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| {
            art(&system, &p, &mut c1).unwrap();
        });
    rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap()
        .install(|| {
            art(&system, &p, &mut c2).unwrap();
        });
    assert_eq!(c1, c2);
}

#[test]
fn tolerance_stops_early_and_sirt_decreases_the_residual() {
    let ball = Ball::new(DVec3::ZERO, 3.0).unwrap();
    let beam =
        ParallelBeam::new(hemisphere_directions(20).unwrap(), 12, 12, 0.8, DVec3::ZERO).unwrap();
    let grid = BccGrid::covering(DVec3::splat(-4.0), DVec3::splat(4.0), H).unwrap();
    let system = ProjectionSystem::new(Projections::of_solid(beam, &ball), grid, blob()).unwrap();
    let mut c = vec![0.0; grid.len()];
    let p = Params {
        lambda: 1.0,
        iterations: 50,
        tolerance: Some(0.12),
        order: Order::Spread,
    };
    let rep = art(&system, &p, &mut c).unwrap();
    assert!(
        rep.iterations < 50 && *rep.residuals.last().unwrap() <= 0.12,
        "{:?}",
        rep.residuals
    );
    let mut c = vec![0.0; grid.len()];
    let p = Params {
        lambda: 1.5,
        iterations: 10,
        tolerance: None,
        order: Order::Sequential,
    };
    let rep = sirt(&system, &p, &mut c).unwrap();
    assert!(
        rep.residuals.windows(2).all(|w| w[1] <= w[0] + 1e-12),
        "{:?}",
        rep.residuals
    );
    assert!(rep.residuals[9] < 0.5 * rep.initial_residual);
}

#[test]
fn noisy_inconsistent_data_does_not_diverge_below_lambda_one() {
    let torus = Torus::new(DVec3::ZERO, 2.6, 1.0).unwrap();
    let beam =
        ParallelBeam::new(hemisphere_directions(12).unwrap(), 10, 10, 0.8, DVec3::ZERO).unwrap();
    let clean = Projections::of_solid(beam.clone(), &torus);
    let mut state = 12345u64;
    let noisy: Vec<f64> = clean
        .values()
        .iter()
        .map(|v| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            v + ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.6
        })
        .collect();
    let grid = BccGrid::covering(DVec3::splat(-4.0), DVec3::splat(4.0), H).unwrap();
    let system =
        ProjectionSystem::new(Projections::new(beam, noisy).unwrap(), grid, blob()).unwrap();
    for lambda in [0.05, 0.5, 0.99] {
        let mut c = vec![0.0; grid.len()];
        let p = Params {
            lambda,
            iterations: 20,
            tolerance: None,
            order: Order::Random { seed: 3 },
        };
        let rep = art(&system, &p, &mut c).unwrap();
        assert!(c.iter().all(|v| v.is_finite()));
        let last = *rep.residuals.last().unwrap();
        let best = rep.residuals.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(
            last < 1.5 * best && last < rep.initial_residual,
            "λ={lambda}: {:?}",
            rep.residuals
        );
    }
}

#[test]
fn voxel_art_from_a_phantom_touching_the_box_and_band_mode() {
    // A ball cut by the volume border (centre on a face).
    let n = 14usize;
    let values: Vec<f32> = (0..n * n * n)
        .map(|i| {
            let p = DVec3::new((i % n) as f64, ((i / n) % n) as f64, (i / (n * n)) as f64);
            f32::from(u8::from(p.distance(DVec3::new(6.5, 6.5, 0.0)) <= 5.0))
        })
        .collect();
    let data = VoxelData::new(&values, [n, n, n], DVec3::ZERO, DVec3::ONE).unwrap();
    let grid = BccGrid::covering(DVec3::splat(-1.0), DVec3::splat(n as f64), H).unwrap();
    let full = VoxelSystem::new(data, grid, blob(), None).unwrap();
    let mut c = full.weighted_average(true);
    let rep = art(&full, &Params::thesis(), &mut c).unwrap();
    assert!(rep.residuals[24] < 0.5 * rep.initial_residual, "{:?}", rep);
    let band = VoxelSystem::new(
        data,
        grid,
        blob(),
        Some(Band {
            threshold: 0.5,
            width: 3,
        }),
    )
    .unwrap();
    assert!(band.active_count() < grid.len());
    assert!(band.equation_voxels().len() < n * n * n);
    let mut cb = band.weighted_average(true);
    let rep = art(&band, &Params::thesis(), &mut cb).unwrap();
    assert!(rep.residuals[24] < 0.5 * rep.initial_residual);
    // The coefficients file round-trips.
    let coeffs = Coefficients::from_values(grid, blob(), cb).unwrap();
    let mut bytes = Vec::new();
    coeffs.write_to(&mut bytes).unwrap();
    let back = Coefficients::read_from(&mut bytes.as_slice()).unwrap();
    assert_eq!(back, coeffs);
    // The expansion near points has the same gradient there.
    let x = DVec3::new(6.0, 6.5, 4.5);
    let e = coeffs.to_expansion_near(&[x]).unwrap();
    assert!((e.gradient(x) - coeffs.gradient(x)).length() < 1e-12);
    assert!((e.value(x) - coeffs.value(x)).abs() < 1e-12);
}

#[test]
fn empty_volume_has_no_band_and_a_clear_error() {
    let values = vec![0.0f32; 64];
    let data = VoxelData::new(&values, [4, 4, 4], DVec3::ZERO, DVec3::ONE).unwrap();
    let grid = BccGrid::covering(DVec3::splat(-1.0), DVec3::splat(4.0), H).unwrap();
    let e = VoxelSystem::new(
        data,
        grid,
        blob(),
        Some(Band {
            threshold: 0.5,
            width: 2,
        }),
    );
    assert!(matches!(e, Err(ArtError::Empty(_))));
    // Without a band, an empty volume reconstructs to zero.
    let system = VoxelSystem::new(data, grid, blob(), None).unwrap();
    let mut c = system.weighted_average(false);
    art(&system, &Params::thesis(), &mut c).unwrap();
    assert!(c.iter().all(|v| *v == 0.0));
    assert!(VoxelData::new(&values, [4, 4, 5], DVec3::ZERO, DVec3::ONE).is_err());
    let nan = vec![f32::NAN; 8];
    assert!(VoxelData::new(&nan, [2, 2, 2], DVec3::ZERO, DVec3::ONE).is_err());
}

#[test]
fn corrupt_coefficient_files_are_rejected_with_a_reason() {
    let grid = BccGrid::new(H, glam::IVec3::ZERO, [2, 2, 2]).unwrap();
    let coeffs = Coefficients::zeros(grid, blob());
    let mut bytes = Vec::new();
    coeffs.write_to(&mut bytes).unwrap();
    let truncated = &bytes[..bytes.len() - 8];
    let e = Coefficients::read_from(&mut &truncated[..]).unwrap_err();
    assert!(e.to_string().contains("doubles"), "{e}");
    let text = String::from_utf8_lossy(&bytes).replace("type: double", "type: float");
    let e = Coefficients::read_from(&mut text.as_bytes()).unwrap_err();
    assert!(e.to_string().contains("type"), "{e}");
    let e = Coefficients::read_from(&mut &b"P6\n"[..]).unwrap_err();
    assert!(e.to_string().contains("NRRD"), "{e}");
}
