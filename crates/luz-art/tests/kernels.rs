//! The f32 projector kernels against the row-by-row definition of A: the ART sweep, the
//! forward projection, the residual and the block-iterative (SART/SIRT) updates, and the
//! block-iterative solver's convergence against row-action ART.

use glam::DVec3;
use luz_art::solid::Ball;
use luz_art::{
    BccGrid, Entries, Footprint, LinearSystem, Order, ParallelBeam, Params, ProjectionSystem,
    Projections, art, hemisphere_directions, residual, row_action_sweep, row_residual_parts, sart,
    sirt,
};
use luz_blob::Blob;

const H: f64 = std::f64::consts::FRAC_1_SQRT_2;

fn blob() -> Blob {
    Blob::new(2, 13.3633, 2.40).unwrap()
}

/// A ball of radius 3 seen in `views` views of 12² pixels of edge 0.8 (radius 3 pixels).
fn ball_system(views: usize) -> ProjectionSystem {
    let ball = Ball::new(DVec3::new(0.1, -0.2, 0.05), 3.0).unwrap();
    let beam = ParallelBeam::new(
        hemisphere_directions(views).unwrap(),
        12,
        12,
        0.8,
        DVec3::ZERO,
    )
    .unwrap();
    let grid = BccGrid::covering(DVec3::splat(-4.5), DVec3::splat(4.5), H).unwrap();
    ProjectionSystem::new(Projections::of_solid(beam, &ball), grid, blob()).unwrap()
}

fn start(n: usize) -> Vec<f64> {
    (0..n)
        .map(|j| 0.2 + 0.1 * ((j * 37) % 11) as f64 / 11.0)
        .collect()
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn pixel_table_error_is_at_single_precision_level() {
    let f = Footprint::new(&blob(), 4096).unwrap();
    assert!(f.pixel_error() < 2e-6 * f.peak(), "{}", f.pixel_error());
    let p = f.in_pixels(0.5);
    assert!((p.radius() - 4.8).abs() < 1e-12);
    assert_eq!(p.weight(f32::NAN), 0.0);
    assert_eq!(p.weight(23.05), 0.0);
    assert_eq!(p.weight(1e30), 0.0);
    assert!((f64::from(p.weight(0.0)) - f.peak()).abs() < 1e-6 * f.peak());
}

#[test]
fn kernel_art_sweep_equals_the_row_by_row_sweep_to_single_precision() {
    let system = ball_system(7);
    for order in [Order::Sequential, Order::Spread] {
        let schedule = system.schedule(order);
        let mut fast = start(system.unknowns());
        let mut rows = fast.clone();
        system.art_sweep(&schedule, 0.7, &mut fast);
        row_action_sweep(&system, &schedule, 0.7, &mut rows);
        let scale = rows.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(
            max_diff(&fast, &rows) < 2e-5 * scale,
            "{order}: {} of {scale}",
            max_diff(&fast, &rows)
        );
    }
}

#[test]
fn forward_projection_and_residual_equal_the_rows() {
    let system = ball_system(5);
    let c = start(system.unknowns());
    let fast = system.project(&c);
    let mut buf = Entries::new();
    let y = system.measurements();
    let mut peak = 0.0f64;
    for (i, &f) in fast.iter().enumerate() {
        system.row(i, &mut buf);
        let slow: f64 = buf.iter().map(|&(j, a)| a * c[j as usize]).sum();
        peak = peak.max(slow.abs());
        assert!(
            (f - slow).abs() < 1e-5 * (1.0 + slow.abs()),
            "ray {i}: {f} vs {slow}"
        );
    }
    assert!(peak > 1.0);
    let (n, d) = row_residual_parts(&system, &c);
    let want = (n / d).sqrt();
    assert!((residual(&system, &c) - want).abs() < 1e-5 * want);
    let d2: f64 = y.iter().map(|v| v * v).sum();
    assert!((d - d2).abs() < 1e-9 * d2);
}

#[test]
fn sirt_iteration_equals_the_formula_through_rows_and_columns() {
    let system = ball_system(4);
    let c0 = start(system.unknowns());
    let y = system.measurements();
    let mut buf = Entries::new();
    let mut scaled = vec![0.0; y.len()];
    for (i, s) in scaled.iter_mut().enumerate() {
        system.row(i, &mut buf);
        let r: f64 = buf.iter().map(|e| e.1).sum();
        let ac: f64 = buf.iter().map(|&(j, a)| a * c0[j as usize]).sum();
        if r > 0.0 {
            *s = (y[i] - ac) / r;
        }
    }
    let mut want = c0.clone();
    for (j, w) in want.iter_mut().enumerate() {
        system.column(j, &mut buf);
        let col: f64 = buf.iter().map(|e| e.1).sum();
        let back: f64 = buf.iter().map(|&(i, a)| a * scaled[i as usize]).sum();
        if col > 0.0 {
            *w += 0.9 * back / col;
        }
    }
    let mut got = c0.clone();
    assert!(system.simultaneous_sweep(0.9, &mut got));
    assert!(max_diff(&got, &want) < 1e-5, "{}", max_diff(&got, &want));
    // one block of every view is the same update
    let mut blocks = c0.clone();
    system.block_sweep(&[(0..4).collect()], 0.9, &mut blocks);
    assert_eq!(blocks, got);
}

#[test]
fn kernel_results_do_not_depend_on_the_thread_count() {
    let system = ball_system(6);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let p = Params {
                    lambda: 0.5,
                    iterations: 2,
                    tolerance: None,
                    order: Order::Spread,
                };
                let mut a = vec![0.0; system.unknowns()];
                let ra = art(&system, &p, &mut a).unwrap();
                let mut s = vec![0.0; system.unknowns()];
                sart(&system, &p, 2, &mut s).unwrap();
                (a, s, ra.residuals)
            })
    };
    let (a1, s1, r1) = run(1);
    let (a2, s2, r2) = run(2);
    assert_eq!(a1, a2);
    assert_eq!(s1, s2);
    assert!((r1[1] - r2[1]).abs() < 1e-12 * r1[1]);
}

/// SART and OS-SART converge on the ball's exact projections to a residual of the order
/// of row-action ART's, and on consistent data (projections of a smooth expansion) their
/// fit agrees with row-action ART's: the same field Σ c_j b(x − p_j) inside the object.
#[test]
fn block_iterative_sart_converges_and_agrees_with_row_action_art() {
    let p = |lambda, iterations| Params {
        lambda,
        iterations,
        tolerance: None,
        order: Order::Spread,
    };
    let ball = ball_system(24);
    let mut art_c = vec![0.0; ball.unknowns()];
    let ra = art(&ball, &p(0.5, 10), &mut art_c).unwrap();
    for (views, level) in [(1, 0.1), (4, 0.15)] {
        let mut c = vec![0.0; ball.unknowns()];
        let rs = sart(&ball, &p(1.0, 10), views, &mut c).unwrap();
        assert!(
            rs.residuals.windows(2).all(|w| w[1] <= w[0] * 1.001),
            "{views}: {:?}",
            rs.residuals
        );
        assert!(rs.residuals[9] < level, "{views}: {:?}", rs.residuals);
        assert!(
            rs.residuals[9] < 3.0 * ra.residuals[9],
            "{views}: {:?} vs {:?}",
            rs.residuals,
            ra.residuals
        );
    }
    // consistent data
    let grid = *ball.grid();
    let truth: Vec<f64> = (0..grid.len())
        .map(|j| {
            let q = grid.point(j);
            (1.0 - q.length() / 4.0).max(0.0) * (1.0 + 0.2 * (q.x * 0.9).sin())
        })
        .collect();
    let beam = ball.projections().beam().clone();
    let y = ball.project(&truth);
    let system = ProjectionSystem::new(Projections::new(beam, y).unwrap(), grid, blob()).unwrap();
    let b = blob();
    let field = |c: &[f64], x: DVec3| -> f64 {
        (0..grid.len())
            .map(|j| c[j] * b.value((grid.point(j) - x).length()))
            .sum()
    };
    let mut art_c = vec![0.0; grid.len()];
    art(&system, &p(1.0, 20), &mut art_c).unwrap();
    for views in [1, 4] {
        let mut c = vec![0.0; grid.len()];
        sart(&system, &p(1.0, 20), views, &mut c).unwrap();
        for x in [
            DVec3::ZERO,
            DVec3::new(1.0, 0.5, -0.5),
            DVec3::new(-1.2, -1.0, 0.6),
        ] {
            let (t, a, s) = (field(&truth, x), field(&art_c, x), field(&c, x));
            assert!(
                (a - s).abs() < 0.05 * t && (s - t).abs() < 0.05 * t,
                "{views} at {x}: truth {t}, ART {a}, SART {s}"
            );
        }
    }
    let mut c = vec![0.0; grid.len()];
    assert!(sart(&system, &p(1.0, 1), 0, &mut c).is_err());
    assert!(sart(&system, &p(2.0, 1), 1, &mut c).is_err());
}

#[test]
fn sirt_on_projections_decreases_the_residual() {
    let system = ball_system(10);
    let mut c = vec![0.0; system.unknowns()];
    let p = Params {
        lambda: 1.5,
        iterations: 8,
        tolerance: None,
        order: Order::Sequential,
    };
    let rep = sirt(&system, &p, &mut c).unwrap();
    assert!(rep.residuals.windows(2).all(|w| w[1] <= w[0] + 1e-9));
    assert!(rep.residuals[7] < 0.5);
}

#[test]
fn pair_count_is_the_number_of_nonzero_entries() {
    let system = ball_system(3);
    let mut buf = Entries::new();
    let rows: u64 = (0..system.measurements().len())
        .map(|i| {
            system.row(i, &mut buf);
            buf.len() as u64
        })
        .sum();
    let pairs = system.pair_count();
    // rim entries within f32 rounding of zero may be counted by one and not the other
    assert!(
        (pairs as f64 - rows as f64).abs() < 1e-3 * rows as f64,
        "{pairs} vs {rows}"
    );
}

#[test]
fn sampled_pair_count_is_exact_with_every_view_and_close_with_a_sample() {
    let system = ball_system(12);
    let pairs = system.pair_count();
    assert_eq!(system.pair_count_sampled(12), (pairs, true));
    assert_eq!(system.pair_count_sampled(100), (pairs, true));
    let per_view: u64 = (0..12).map(|v| system.view_pair_count(v)).sum();
    assert_eq!(per_view, pairs);
    // every other view (stride 2), scaled by 2: views of one ball see about as many pairs
    let (sampled, exact) = system.pair_count_sampled(6);
    assert!(!exact);
    let even: u64 = (0..12).step_by(2).map(|v| system.view_pair_count(v)).sum();
    assert_eq!(sampled, 2 * even);
    assert!((sampled as f64 - pairs as f64).abs() < 0.1 * pairs as f64);
}

#[test]
fn residual_of_zero_coefficients_is_one_without_projecting() {
    let system = ball_system(4);
    let zero = vec![0.0; system.unknowns()];
    let (num, den) = system.residual_parts(&zero);
    let y2: f64 = system.measurements().iter().map(|y| y * y).sum();
    assert!(den > 0.0);
    assert_eq!(num, den);
    assert!((den - y2).abs() <= 1e-12 * y2);
    assert_eq!(luz_art::residual(&system, &zero), 1.0);
    // one non-zero coefficient takes the projecting path
    let mut one = zero.clone();
    one[system.unknowns() / 2] = 1.0;
    assert!(luz_art::residual(&system, &one) != 1.0);
}
