//! Frames, polarized values, operators and the surface step (theory §7).

use std::f64::consts::{FRAC_PI_2, PI};

use luz_polar::{
    Complex64, DVec3, Frame, Handedness, Mueller, Operator, PolarError, Polarized, Stokes,
    SurfaceHit, plane_of_incidence_frame, reflect,
};
use proptest::prelude::*;

fn unit_vec() -> impl Strategy<Value = DVec3> {
    (-1.0f64..1.0, 0.0f64..(2.0 * PI)).prop_map(|(z, phi)| {
        let r = (1.0 - z * z).sqrt();
        DVec3::new(r * phi.cos(), r * phi.sin(), z)
    })
}

fn stokes() -> impl Strategy<Value = Stokes> {
    (0.1f64..5.0, 0.0f64..=1.0, -PI..PI, -0.785f64..0.785)
        .prop_map(|(i, p, a, e)| Stokes::partially_polarized(i, p, a, e).expect("dop in [0, 1]"))
}

#[test]
fn frames_are_right_handed_and_orthonormal() {
    for d in [
        DVec3::X,
        DVec3::Y,
        DVec3::Z,
        -DVec3::Z,
        DVec3::new(1.0, -2.0, 0.3),
    ] {
        let f = Frame::from_direction(d).expect("nonzero direction");
        assert!((f.x().length() - 1.0).abs() < 1e-14 && f.x().dot(f.dir()).abs() < 1e-14);
        assert!((f.x().cross(f.y()) - f.dir()).length() < 1e-14);
    }
    assert!(Frame::from_direction(DVec3::ZERO).is_err());
    assert!(Frame::new(DVec3::Z, DVec3::Z * 2.0).is_err());
    assert!(Frame::new(DVec3::Z, DVec3::new(f64::NAN, 0.0, 0.0)).is_err());
}

proptest! {
    #[test]
    fn rotating_to_another_frame_and_back_is_the_identity(
        d in unit_vec(), a in -PI..PI, s in stokes()
    ) {
        let f = Frame::from_direction(d).expect("unit");
        let g = f.rotated(a);
        let p = Polarized::new(s, f);
        let back = p.rotate_to(&g).and_then(|q| q.rotate_to(&f)).expect("same direction");
        prop_assert!(back.stokes.max_abs_diff(s) < 1e-12);
        prop_assert!((f.angle_to(&g).expect("same direction") - a).abs() < 1e-9
            || (f.angle_to(&g).expect("same direction") - a).abs() > 2.0 * PI - 1e-9);
    }

    #[test]
    fn rotation_preserves_the_physical_polarization_direction(
        d in unit_vec(), a in -PI..PI, psi in -PI..PI
    ) {
        // Linear light along the 3D vector e reads angle (e from x) in every frame.
        let f = Frame::from_direction(d).expect("unit");
        let e = f.x() * psi.cos() + f.y() * psi.sin();
        let g = f.rotated(a);
        let q = Polarized::new(Stokes::linear(1.0, psi), f).rotate_to(&g).expect("same dir");
        let psi_g = e.dot(g.y()).atan2(e.dot(g.x()));
        prop_assert!(q.stokes.max_abs_diff(Stokes::linear(1.0, psi_g)) < 1e-12);
    }

    #[test]
    fn reflection_matches_the_vector_fresnel_field(
        k in unit_vec(), a in -PI..PI, e in prop::array::uniform4(-1.0f64..1.0),
        eta_re in 0.2f64..3.0, eta_im in 0.0f64..4.0,
    ) {
        // Light from the upper side of the plane z = 0 with normal +z.
        prop_assume!(k.z < -1e-3);
        let eta = Complex64::new(eta_re, eta_im);
        let frame = Frame::from_direction(k).expect("unit").rotated(a);
        let (ex, ey) = (Complex64::new(e[0], e[1]), Complex64::new(e[2], e[3]));
        let field = |v: DVec3| (ex * frame.x().dot(v), ey * frame.y().dot(v));
        let hit = SurfaceHit::new(k, DVec3::Z, eta).expect("valid");
        let s_axis = hit.incident_frame().x();
        let p_in = k.cross(s_axis);
        let (a1, b1) = field(s_axis);
        let (a2, b2) = field(p_in);
        let (es, ep) = (a1 + b1, a2 + b2);
        let f = hit.fresnel();
        let expected = Stokes::from_jones([f.r_s * es, f.r_p * ep]);
        let got = hit
            .reflect(&Polarized::new(Stokes::from_jones([ex, ey]), frame))
            .expect("same direction");
        prop_assert!(got.stokes.max_abs_diff(expected) < 1e-10);
        prop_assert!(got.frame.same_frame(hit.reflected_frame()));
        prop_assert!((got.frame.dir() - (k - 2.0 * k.z * DVec3::Z)).length() < 1e-12);
    }

    #[test]
    fn reflected_and_transmitted_energy_add_up_for_dielectrics(
        k in unit_vec(), eta in 0.3f64..3.0, s in stokes()
    ) {
        prop_assume!(k.z.abs() > 1e-3);
        let hit = SurfaceHit::new(k, DVec3::Z, Complex64::new(eta, 0.0)).expect("valid");
        let p = Polarized::new(s, Frame::from_direction(k).expect("unit"));
        let r = hit.reflect(&p).expect("same direction");
        let t = hit.transmit(&p).expect("same direction");
        let t0 = t.map_or(0.0, |t| t.stokes.s0);
        prop_assert!((r.stokes.s0 + t0 - s.s0).abs() < 1e-12 * s.s0.max(1.0));
        prop_assert!(r.stokes.is_physical(1e-9));
        if let Some(t) = t {
            prop_assert!(t.stokes.is_physical(1e-9));
            // Snell's law for the transmitted direction.
            let (si, st) = (k.cross(DVec3::Z).length(), t.frame.dir().cross(DVec3::Z).length());
            let eta_travel = if k.z < 0.0 { eta } else { 1.0 / eta };
            prop_assert!((si - eta_travel * st).abs() < 1e-12);
        }
    }
}

#[test]
fn unpolarized_light_at_brewster_reflects_s_polarized() {
    let th = 1.5f64.atan();
    let k = DVec3::new(th.sin(), 0.0, -th.cos());
    let light = Polarized::new(
        Stokes::unpolarized(1.0),
        Frame::from_direction(k).expect("unit"),
    );
    let out = reflect(&light, DVec3::Z, Complex64::new(1.5, 0.0)).expect("valid");
    // s is the reflected frame's x axis, so the light is horizontal: s1 = s0.
    assert!((out.stokes.s1 - out.stokes.s0).abs() < 1e-15);
    assert!(out.frame.x().dot(DVec3::Y).abs() > 1.0 - 1e-15);
}

#[test]
fn normal_incidence_mirror_flips_handedness_and_uses_a_consistent_frame() {
    let hit = SurfaceHit::new(-DVec3::Z, DVec3::Z, Complex64::new(1.5, 0.0)).expect("valid");
    assert_eq!(hit.incident_frame().x(), hit.reflected_frame().x());
    let f = plane_of_incidence_frame(-DVec3::Z, DVec3::Z).expect("valid");
    let g = plane_of_incidence_frame(DVec3::Z, DVec3::Z).expect("valid");
    assert_eq!(f.x(), g.x());
    let light = Polarized::new(
        Stokes::circular(1.0, Handedness::Right),
        *hit.incident_frame(),
    );
    let out = hit.reflect(&light).expect("same frame");
    assert_eq!(out.stokes.handedness(), Some(Handedness::Left));
    assert!((out.stokes.s0 - 0.04).abs() < 1e-15);
}

#[test]
fn mismatched_frames_are_refused() {
    let f = Frame::from_direction(DVec3::Z).expect("unit");
    let g = f.rotated(0.3);
    let other_dir = Frame::from_direction(DVec3::X).expect("unit");
    let p = Polarized::new(Stokes::linear(1.0, 0.0), f);
    let q = Polarized::new(Stokes::linear(1.0, 0.0), g);
    assert!(matches!(
        p.try_add(&q),
        Err(PolarError::FrameMismatch { .. })
    ));
    assert!(p.add_rotated(&q).is_ok());
    assert!(matches!(
        p.rotate_to(&other_dir),
        Err(PolarError::DirectionMismatch { .. })
    ));
    let op = Operator::in_frame(Mueller::linear_polarizer(0.0), g);
    assert!(matches!(
        op.apply(&p),
        Err(PolarError::FrameMismatch { .. })
    ));
    let rotated = op.apply_rotated(&p).expect("same direction");
    assert!((rotated.stokes.s0 - 0.3f64.cos().powi(2)).abs() < 1e-12);
    let op2 = Operator::in_frame(Mueller::IDENTITY, f);
    assert!(matches!(
        op.then(&op2),
        Err(PolarError::FrameMismatch { .. })
    ));
    let hit = SurfaceHit::new(-DVec3::Z, DVec3::Z, Complex64::new(1.5, 0.0)).expect("valid");
    let sideways = Polarized::new(Stokes::unpolarized(1.0), other_dir);
    assert!(matches!(
        hit.reflect(&sideways),
        Err(PolarError::DirectionMismatch { .. })
    ));
    // The message names the rule.
    let msg = p.try_add(&q).expect_err("mismatch").to_string();
    assert!(msg.contains("rotate_to"), "{msg}");
}

#[test]
fn operators_chain_and_re_express() {
    let f = Frame::from_direction(DVec3::Z).expect("unit");
    let g = f.rotated(FRAC_PI_2 / 3.0);
    let pol = Operator::in_frame(Mueller::linear_polarizer(0.0), f);
    let re = pol.expressed_in(&g, &g).expect("same direction");
    // A horizontal polarizer seen from a frame turned by +30° passes light at −30°.
    assert!(
        re.matrix
            .max_abs_diff(&Mueller::linear_polarizer(-FRAC_PI_2 / 3.0))
            < 1e-14
    );
    let chain = pol
        .then(&Operator::in_frame(Mueller::attenuator(0.5), f))
        .expect("chain");
    let out = chain
        .apply(&Polarized::new(Stokes::unpolarized(1.0), f))
        .expect("frame");
    assert!((out.stokes.s0 - 0.25).abs() < 1e-15);
}
