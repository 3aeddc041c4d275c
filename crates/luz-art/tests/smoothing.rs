//! Lattice smoothing of coefficients (docs/art.md "Smoothing"): it keeps constants and
//! linear fields, agrees with its near-points form, rejects radii below the bcc relation's
//! bound, and turns the ringing of an ART fit to exact projections into gradients that
//! point along the true normal near the surface.

use glam::DVec3;
use luz_art::solid::Ball;
use luz_art::{
    BccGrid, Coefficients, Order, ParallelBeam, Params, ProjectionSystem, Projections, Smoothing,
    art, hemisphere_directions,
};
use luz_blob::Blob;

const H: f64 = std::f64::consts::FRAC_1_SQRT_2;

fn blob() -> Blob {
    Blob::new(2, 13.3633, 2.40).unwrap()
}

#[test]
fn constants_stay_constant_and_linear_fields_stay_linear_inside() {
    let grid = BccGrid::covering(DVec3::splat(-6.0), DVec3::splat(6.0), H).unwrap();
    let k = Smoothing::new(3.0, H).unwrap();
    let ones = Coefficients::from_values(grid, blob(), vec![2.5; grid.len()]).unwrap();
    for v in k.apply(&ones).values() {
        assert!((v - 2.5).abs() < 1e-12, "{v}");
    }
    let slope = DVec3::new(0.3, -0.2, 0.7);
    let linear: Vec<f64> = (0..grid.len())
        .map(|j| 1.0 + slope.dot(grid.point(j)))
        .collect();
    let lin = Coefficients::from_values(grid, blob(), linear.clone()).unwrap();
    let smooth = k.apply(&lin);
    let mut inside = 0;
    for (j, (&got, &want)) in smooth.values().iter().zip(&linear).enumerate() {
        let p = grid.point(j);
        // Far enough from the box that the kernel's support is whole and symmetric.
        if p.abs().max_element() < 6.0 - 3.0 - 0.5 {
            inside += 1;
            assert!((got - want).abs() < 1e-9, "at {p}: {got} vs {want}");
        }
    }
    assert!(inside > 50);
}

#[test]
fn smoothing_near_points_matches_the_full_smoothing_there() {
    let grid = BccGrid::covering(DVec3::splat(-5.0), DVec3::splat(5.0), H).unwrap();
    let values: Vec<f64> = (0..grid.len())
        .map(|j| (grid.point(j).x * 0.9).sin() + 0.1 * (j % 7) as f64)
        .collect();
    let c = Coefficients::from_values(grid, blob(), values).unwrap();
    let k = Smoothing::new(2.5, H).unwrap();
    let points = [DVec3::new(0.5, 0.5, 0.5), DVec3::new(-2.0, 1.0, 0.25)];
    let full = k.apply(&c);
    let near = k.apply_near(&c, &points);
    for &p in &points {
        let (a, b) = (full.value(p), near.value(p));
        assert!((a - b).abs() < 1e-12, "{a} vs {b}");
        assert!((full.gradient(p) - near.gradient(p)).length() < 1e-12);
    }
}

#[test]
fn radius_below_the_bcc_bound_or_not_finite_is_an_error() {
    assert!(Smoothing::new(1.0, H).is_err());
    assert!(Smoothing::new(f64::NAN, H).is_err());
    assert!(Smoothing::new(-3.0, H).is_err());
    assert!(Smoothing::new(1.2, H).is_ok());
}

/// ART on exact projections of a ball: raw coefficients ring within a voxel of the
/// surface (gradients there point anywhere), the smoothed ones point radially.
#[test]
fn smoothed_projection_fit_has_radial_gradients_near_the_surface() {
    let radius = 6.0;
    let a = blob().a();
    let grid = BccGrid::covering(DVec3::splat(-9.0 - a), DVec3::splat(9.0 + a), H).unwrap();
    let ball = Ball::new(DVec3::ZERO, radius).unwrap();
    let beam =
        ParallelBeam::new(hemisphere_directions(60).unwrap(), 26, 26, 1.0, DVec3::ZERO).unwrap();
    let system = ProjectionSystem::new(Projections::of_solid(beam, &ball), grid, blob()).unwrap();
    let mut c = vec![0.0; grid.len()];
    let params = Params {
        lambda: 0.5,
        iterations: 6,
        tolerance: None,
        order: Order::Spread,
    };
    art(&system, &params, &mut c).unwrap();
    let raw = Coefficients::from_values(grid, blob(), c).unwrap();
    let smooth = Smoothing::new(4.0, H).unwrap().apply(&raw);
    // Points 0.8 voxel inside and outside the sphere, in many directions.
    let dirs = hemisphere_directions(40).unwrap();
    let worst = |coeffs: &Coefficients| {
        let mut worst: f64 = 1.0;
        for &d in &dirs {
            for d in [d, -d] {
                for r in [radius - 0.8, radius + 0.8] {
                    let g = -coeffs.gradient(d * r);
                    worst = worst.min(g.normalize_or_zero().dot(d));
                }
            }
        }
        worst
    };
    let (raw_worst, smooth_worst) = (worst(&raw), worst(&smooth));
    assert!(
        smooth_worst > 0.98,
        "smoothed: worst cosine to the radial direction {smooth_worst}"
    );
    assert!(
        smooth_worst > raw_worst,
        "smoothing should help: raw {raw_worst}, smoothed {smooth_worst}"
    );
}
