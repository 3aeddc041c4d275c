//! Error metrics (theory eq 3.5) against known angles and analytic normals.

mod common;

use approx::assert_relative_eq;
use glam::{DQuat, DVec3};
use luz_normals::{ErrorStats, NormalsError, analytic_normals};
use proptest::prelude::*;

#[test]
fn identical_normals_have_zero_error() {
    let n = vec![DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 1.0).normalize()];
    let e = ErrorStats::compare(&n, &n).unwrap();
    assert_eq!(e.count, 3);
    assert!(e.ms < 1e-30);
    assert!(e.max_deg < 1e-6);
}

#[test]
fn percentiles_follow_the_nearest_rank_rule() {
    // 100 normals at 1°, 2°, …, 100° from +z.
    let reference = vec![DVec3::Z; 100];
    let est: Vec<DVec3> = (1..=100)
        .map(|k| DQuat::from_rotation_x((k as f64).to_radians()) * DVec3::Z)
        .collect();
    let e = ErrorStats::compare(&est, &reference).unwrap();
    assert_relative_eq!(e.mean_deg, 50.5, epsilon = 1e-9);
    assert_relative_eq!(e.p50_deg, 50.0, epsilon = 1e-9);
    assert_relative_eq!(e.p95_deg, 95.0, epsilon = 1e-9);
    assert_relative_eq!(e.p99_deg, 99.0, epsilon = 1e-9);
    assert_relative_eq!(e.max_deg, 100.0, epsilon = 1e-9);
    let ms: f64 = (1..=100)
        .map(|k| (1.0 - (k as f64).to_radians().cos()).powi(2))
        .sum::<f64>()
        / 100.0;
    assert_relative_eq!(e.ms, ms, max_relative = 1e-12);
    assert_relative_eq!(e.rms, ms.sqrt(), max_relative = 1e-12);
}

#[test]
fn small_angles_are_accurate() {
    let theta = 1e-7_f64;
    let n = [DVec3::new(theta.sin(), 0.0, theta.cos())];
    let e = ErrorStats::compare(&n, &[DVec3::Z]).unwrap();
    assert_relative_eq!(e.max_deg, theta.to_degrees(), max_relative = 1e-6);
}

#[test]
fn mismatched_or_empty_inputs_are_errors() {
    assert!(matches!(
        ErrorStats::compare(&[DVec3::X], &[DVec3::X, DVec3::Y]),
        Err(NormalsError::NormalCount {
            expected: 2,
            found: 1
        })
    ));
    assert!(ErrorStats::compare(&[], &[]).is_err());
    let (ball, _, mesh) = common::ball(9);
    assert!(ErrorStats::against_shape(&[DVec3::X], &mesh, &ball).is_err());
}

#[test]
fn analytic_ball_normals_are_radial() {
    let (ball, _, mesh) = common::ball(11);
    let a = analytic_normals(&mesh, &ball);
    for (p, n) in mesh.vertices.iter().zip(&a) {
        assert_relative_eq!(p.normalize().dot(*n), 1.0, epsilon = 1e-12);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]
    #[test]
    fn a_uniform_rotation_gives_its_angle(theta in 0.0f64..3.0, ax in -1.0f64..1.0, ay in -1.0f64..1.0) {
        let axis = DVec3::new(ax, ay, 1.0).normalize();
        let q = DQuat::from_axis_angle(axis, theta);
        // References perpendicular to the axis, so the rotation moves each by theta.
        let u = axis.any_orthonormal_vector();
        let v = axis.cross(u);
        let reference: Vec<DVec3> = (0..16)
            .map(|k| { let t = k as f64 * 0.4; u * t.cos() + v * t.sin() })
            .collect();
        let est: Vec<DVec3> = reference.iter().map(|r| q * *r).collect();
        let e = ErrorStats::compare(&est, &reference).unwrap();
        prop_assert!((e.mean_deg - theta.to_degrees()).abs() < 1e-8);
        prop_assert!((e.ms - (1.0 - theta.cos()).powi(2)).abs() < 1e-12);
    }
}
