//! Mueller elements against analytic answers (theory §7).

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

use luz_polar::{Complex64, Handedness, Mueller, MuellerKind, Stokes};
use proptest::prelude::*;

fn close(a: Stokes, b: Stokes, tol: f64) -> bool {
    a.max_abs_diff(b) <= tol
}

proptest! {
    #[test]
    fn malus_law_holds_for_random_angles(a in -PI..PI, b in -PI..PI, i in 0.01f64..10.0) {
        let out = Mueller::linear_polarizer(b) * Stokes::linear(i, a);
        let expected = i * (a - b).cos().powi(2);
        prop_assert!((out.s0 - expected).abs() < 1e-12 * i.max(1.0));
        // The output is fully polarized along the polarizer.
        prop_assert!(close(out, Stokes::linear(out.s0, b), 1e-12 * i.max(1.0)));
    }

    #[test]
    fn frame_rotations_compose(a in -10.0f64..10.0, b in -10.0f64..10.0) {
        let ab = Mueller::rotator(a) * Mueller::rotator(b);
        prop_assert!(ab.max_abs_diff(&Mueller::rotator(a + b)) < 1e-12);
    }

    #[test]
    fn two_half_wave_plates_compose_to_a_rotation(a in -PI..PI, b in -PI..PI) {
        // A half-wave plate at a mirrors polarization about a; two of them rotate the
        // polarization by 2(b − a), i.e. the frame by 2(a − b).
        let m = Mueller::half_wave(b) * Mueller::half_wave(a);
        prop_assert!(m.max_abs_diff(&Mueller::rotator(2.0 * (a - b))) < 1e-12);
    }

    #[test]
    fn rotated_polarizer_equals_polarizer_at_that_angle(a in -PI..PI) {
        let r = Mueller::rotated_element(a, &Mueller::linear_polarizer(0.0));
        prop_assert!(r.max_abs_diff(&Mueller::linear_polarizer(a)) < 1e-14);
    }

    #[test]
    fn retarder_matches_its_jones_matrix(a in -PI..PI, phase in -PI..PI) {
        let j = luz_polar::jones::linear_retarder(phase);
        let from_j = Mueller::rotated_element(a, &Mueller::from_jones(j));
        prop_assert!(from_j.max_abs_diff(&Mueller::linear_retarder(a, phase)) < 1e-14);
    }

    #[test]
    fn jones_stokes_and_mueller_agree(
        re in prop::array::uniform4(-2.0f64..2.0),
        e in prop::array::uniform4(-2.0f64..2.0),
    ) {
        // Mueller::from_jones(J) · Stokes(E) = Stokes(J E) for any J and E.
        let j = [
            [Complex64::new(re[0], re[1]), Complex64::new(re[2], re[3])],
            [Complex64::new(re[1], -re[3]), Complex64::new(re[0] * 0.5, re[2])],
        ];
        let ev = [Complex64::new(e[0], e[1]), Complex64::new(e[2], e[3])];
        let je = [j[0][0] * ev[0] + j[0][1] * ev[1], j[1][0] * ev[0] + j[1][1] * ev[1]];
        let lhs = Mueller::from_jones(j) * Stokes::from_jones(ev);
        prop_assert!(close(lhs, Stokes::from_jones(je), 1e-10));
    }
}

#[test]
fn crossed_ideal_polarizers_give_exactly_zero() {
    let m = Mueller::linear_polarizer(FRAC_PI_2) * Mueller::linear_polarizer(0.0);
    assert_eq!(m * Stokes::unpolarized(1.0), Stokes::ZERO);
    let m45 = Mueller::linear_polarizer(3.0 * FRAC_PI_4) * Mueller::linear_polarizer(FRAC_PI_4);
    assert_eq!(m45 * Stokes::new(1.0, 0.3, -0.2, 0.5), Stokes::ZERO);
}

#[test]
fn unpolarized_light_loses_half_in_a_polarizer() {
    let out = Mueller::linear_polarizer(0.3) * Stokes::unpolarized(2.0);
    assert!((out.s0 - 1.0).abs() < 1e-15);
    assert!((out.dop() - 1.0).abs() < 1e-12);
}

#[test]
fn quarter_wave_at_45_degrees_turns_horizontal_light_circular() {
    let out = Mueller::quarter_wave(FRAC_PI_4) * Stokes::linear(1.0, 0.0);
    assert!(close(out, Stokes::circular(1.0, Handedness::Right), 1e-15));
    let out = Mueller::quarter_wave(-FRAC_PI_4) * Stokes::linear(1.0, 0.0);
    assert!(close(out, Stokes::circular(1.0, Handedness::Left), 1e-15));
    // And back: circular through a quarter-wave plate becomes linear at ±45°.
    let back = Mueller::quarter_wave(0.0) * Stokes::circular(1.0, Handedness::Right);
    assert!(close(back, Stokes::linear(1.0, FRAC_PI_4), 1e-15));
}

#[test]
fn rotating_by_180_degrees_changes_nothing() {
    let s = Stokes::new(1.0, 0.2, -0.5, 0.4);
    assert_eq!(Mueller::rotator(PI) * s, s);
    assert!(Mueller::rotator(PI).is_non_polarizing());
}

#[test]
fn rotator_matches_mitsuba_example() {
    // Mitsuba 3 documents: horizontal light reads (1, 0, −1, 0) after rotator(45°).
    let s = Mueller::rotator(FRAC_PI_4) * Stokes::linear(1.0, 0.0);
    assert!(close(s, Stokes::new(1.0, 0.0, -1.0, 0.0), 1e-15));
}

#[test]
fn diattenuator_transmits_its_axes() {
    let d = Mueller::diattenuator(0.9, 0.1).expect("valid transmittances");
    assert!((d * Stokes::linear(1.0, 0.0)).max_abs_diff(Stokes::linear(0.9, 0.0)) < 1e-15);
    assert!((d * Stokes::linear(1.0, FRAC_PI_2)).s0 - 0.1 < 1e-15);
    assert!(Mueller::diattenuator(-0.1, 0.5).is_err());
    assert!(Mueller::diattenuator(0.5, f64::NAN).is_err());
}

#[test]
fn kinds_are_tracked_through_products() {
    let a = Mueller::attenuator(0.5);
    let d = Mueller::depolarizer(0.8);
    let p = Mueller::linear_polarizer(0.2);
    assert_eq!((a * a).kind(), MuellerKind::Scalar);
    assert_eq!((a * d).kind(), MuellerKind::Depolarizer);
    assert_eq!((d * a).kind(), MuellerKind::Depolarizer);
    assert_eq!((a * p).kind(), MuellerKind::General);
    assert_eq!(
        Mueller::from_rows(*Mueller::attenuator(2.0).rows()).kind(),
        MuellerKind::Scalar
    );
    // Fast paths give the same numbers as the full product.
    let s = Stokes::new(1.0, 0.3, -0.4, 0.2);
    for (x, y) in [(a, p), (p, a), (d, p), (p, d), (a, d), (d, d), (a, a)] {
        let full = Mueller::from_rows(*x.rows());
        let general = nalgebra::Matrix4::from(full) * nalgebra::Matrix4::from(y);
        let fast = x * y;
        assert!(fast.max_abs_diff(&Mueller::from(general)) < 1e-15);
        let v = nalgebra::Vector4::from(s.to_array());
        let mv = nalgebra::Matrix4::from(x) * v;
        assert!((x * s).max_abs_diff(Stokes::new(mv[0], mv[1], mv[2], mv[3])) < 1e-15);
    }
}

#[test]
fn stokes_derived_quantities() {
    let s = Stokes::elliptical(2.0, 0.3, 0.2);
    assert!((s.dop() - 1.0).abs() < 1e-14);
    assert!((s.aolp() - 0.3).abs() < 1e-14);
    assert!((s.ellipticity() - 0.2).abs() < 1e-14);
    assert_eq!(s.handedness(), Some(Handedness::Right));
    let p = Stokes::partially_polarized(1.0, 0.4, -0.7, 0.0).expect("dop in range");
    assert!((p.dolp() - 0.4).abs() < 1e-14 && p.docp() == 0.0);
    assert!((p.aolp() + 0.7).abs() < 1e-14);
    assert!(Stokes::partially_polarized(1.0, 1.5, 0.0, 0.0).is_err());
    assert_eq!(Stokes::ZERO.dop(), 0.0);
}

#[test]
fn projection_repairs_slightly_nonphysical_vectors() {
    let bad = Stokes::new(1.0, 1.0 + 1e-6, 0.0, 0.0);
    assert!(!bad.is_physical(1e-9) && bad.check_physical(1e-9).is_err());
    let r = bad.project_physical();
    assert!(r.stokes.is_physical(1e-12));
    assert!(r.moved > 0.0 && r.moved < 1e-6);
    // Physical vectors do not move; hopeless ones go to zero.
    let good = Stokes::new(1.0, 0.5, 0.5, 0.5);
    assert_eq!(good.project_physical().moved, 0.0);
    assert_eq!(
        Stokes::new(-3.0, 1.0, 0.0, 0.0).project_physical().stokes,
        Stokes::ZERO
    );
}

proptest! {
    #[test]
    fn projection_is_the_nearest_cone_point(s in prop::array::uniform4(-3.0f64..3.0)) {
        let s = Stokes::from_array(s);
        let r = s.project_physical();
        prop_assert!(r.stokes.is_physical(1e-12));
        // No physical vector on a few random rays is closer.
        for t in [0.0, 0.5, 1.0, 2.0] {
            for dir in [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.6, 0.0, 0.8]] {
                let q = Stokes::new(t, t * dir[0], t * dir[1], t * dir[2]);
                prop_assert!((s - q).norm() >= r.moved - 1e-12);
            }
        }
    }
}
