//! Fresnel coefficients against analytic and published values (theory §7).

use luz_polar::{Complex64, Mueller, fresnel};
use proptest::prelude::*;

fn real(n: f64) -> Complex64 {
    Complex64::new(n, 0.0)
}

#[test]
fn normal_incidence_reflectance() {
    for n in [1.33, 1.5, 2.4, 0.5] {
        let f = fresnel(1.0, real(n)).expect("valid");
        let r = ((n - 1.0) / (n + 1.0)).powi(2);
        assert!((f.reflectance_s - r).abs() < 1e-15 && (f.reflectance_p - r).abs() < 1e-15);
        assert!((f.transmittance() - (1.0 - r)).abs() < 1e-15);
        // rₚ = −rₛ at normal incidence in the s/p frames.
        assert!((f.r_p + f.r_s).norm() < 1e-15);
    }
}

#[test]
fn p_reflectance_vanishes_at_brewster() {
    let theta_b = 1.5f64.atan();
    assert!((theta_b.to_degrees() - 56.31).abs() < 0.005);
    let f = fresnel(theta_b.cos(), real(1.5)).expect("valid");
    assert!(f.reflectance_p < 1e-30, "{}", f.reflectance_p);
    assert!(f.reflectance_s > 0.14);
    // Sign change of rₚ across Brewster's angle.
    let below = fresnel((theta_b - 0.01).cos(), real(1.5)).expect("valid");
    let above = fresnel((theta_b + 0.01).cos(), real(1.5)).expect("valid");
    assert!(below.r_p.re > 0.0 && above.r_p.re < 0.0);
}

#[test]
fn total_internal_reflection_has_unit_reflectance_and_the_known_phase() {
    // Glass to air: eta = 1/1.5, critical angle 41.81°.
    let eta = 1.0 / 1.5;
    for deg in [42.0f64, 45.0, 50.0, 54.6, 60.0, 80.0] {
        let th = deg.to_radians();
        let f = fresnel(th.cos(), real(eta)).expect("valid");
        assert!(f.total_internal_reflection);
        assert!((f.reflectance_s - 1.0).abs() < 1e-14 && (f.reflectance_p - 1.0).abs() < 1e-14);
        assert_eq!(f.transmittance(), 0.0);
        // tan(Δ/2) = cos θ √(sin²θ − n²) / sin²θ, Δ = φₛ − φₚ (Born & Wolf §1.5.4).
        let s2 = th.sin().powi(2);
        let expected = 2.0 * (th.cos() * (s2 - eta * eta).sqrt() / s2).atan();
        assert!(
            (f.reflection_phase_difference() - expected).abs() < 1e-12,
            "{deg}"
        );
    }
    // Fresnel's rhomb: n = 1.51 at 54.6° gives Δ ≈ 45°.
    let f = fresnel(54.6f64.to_radians().cos(), real(1.0 / 1.51)).expect("valid");
    assert!((f.reflection_phase_difference().to_degrees() - 45.0).abs() < 0.1);
}

#[test]
fn light_from_inside_sees_the_inverse_index() {
    let inside = fresnel(-0.8, real(1.5)).expect("valid");
    let direct = fresnel(0.8, real(1.0 / 1.5)).expect("valid");
    assert!(inside.from_inside);
    assert!((inside.r_s - direct.r_s).norm() < 1e-15 && (inside.r_p - direct.r_p).norm() < 1e-15);
    assert!(fresnel(-0.5, Complex64::new(0.2, 3.0)).is_err());
}

/// Reflectances of an absorbing medium from the classical real-arithmetic formulas
/// (Born & Wolf §14.2; the form used in K. D. Moeller, Optics), independent of the
/// complex-amplitude code path.
fn conductor_reflectance(cos_i: f64, n: f64, k: f64) -> (f64, f64) {
    let c2 = cos_i * cos_i;
    let s2 = 1.0 - c2;
    let t = n * n - k * k - s2;
    let a2pb2 = (t * t + 4.0 * n * n * k * k).sqrt();
    let a = (0.5 * (a2pb2 + t)).sqrt();
    let (t1, t2) = (a2pb2 + c2, 2.0 * cos_i * a);
    let rs = (t1 - t2) / (t1 + t2);
    let (t3, t4) = (a2pb2 * c2 + s2 * s2, t2 * s2);
    (rs, rs * (t3 - t4) / (t3 + t4))
}

#[test]
fn gold_like_conductor_matches_published_reflectance() {
    // n = 0.18 + 3.42i (gold near 600 nm): R(0°) = ((n−1)² + k²)/((n+1)² + k²) = 0.9450,
    // in line with the ≈ 0.94–0.95 of handbook reflectance curves of gold at 600 nm.
    let eta = Complex64::new(0.18, 3.42);
    let f = fresnel(1.0, eta).expect("valid");
    let r0 = ((0.18f64 - 1.0).powi(2) + 3.42f64.powi(2)) / ((1.18f64).powi(2) + 3.42f64.powi(2));
    assert!((f.reflectance() - r0).abs() < 1e-14);
    assert!((r0 - 0.9450).abs() < 5e-4);
    for deg in [10.0f64, 30.0, 45.0, 60.0, 75.0, 85.0, 89.9] {
        let c = deg.to_radians().cos();
        let f = fresnel(c, eta).expect("valid");
        let (rs, rp) = conductor_reflectance(c, 0.18, 3.42);
        assert!(
            (f.reflectance_s - rs).abs() < 1e-12,
            "{deg}: {} vs {rs}",
            f.reflectance_s
        );
        assert!(
            (f.reflectance_p - rp).abs() < 1e-12,
            "{deg}: {} vs {rp}",
            f.reflectance_p
        );
        assert!(f.reflectance_p <= f.reflectance_s + 1e-15);
    }
    // Grazing incidence reflects everything.
    let g = fresnel(0.0, eta).expect("valid");
    assert!((g.reflectance() - 1.0).abs() < 1e-15);
}

#[test]
fn conductor_phase_difference_passes_90_degrees_at_the_principal_angle() {
    let eta = Complex64::new(0.18, 3.42);
    let delta = |deg: f64| {
        fresnel(deg.to_radians().cos(), eta)
            .expect("valid")
            .reflection_phase_difference()
    };
    // Δ = φₛ − φₚ runs from ±π at normal incidence to 0 at grazing, through ±π/2.
    let (lo, hi) = (delta(5.0).abs(), delta(89.0).abs());
    assert!(lo > 2.9 && hi < 0.2, "{lo} {hi}");
}

#[test]
fn bad_inputs_are_rejected_with_the_rule() {
    assert!(fresnel(1.5, real(1.5)).is_err());
    assert!(fresnel(f64::NAN, real(1.5)).is_err());
    let e = fresnel(0.5, Complex64::new(1.5, -0.1)).expect_err("negative absorption");
    assert!(e.to_string().contains("imaginary part"), "{e}");
    assert!(fresnel(0.5, real(0.0)).is_err());
    assert!(Mueller::specular_reflection(0.5, real(f64::INFINITY)).is_err());
}

proptest! {
    #[test]
    fn dielectric_energy_is_conserved(cos_i in -1.0f64..1.0, n in 0.2f64..4.0) {
        let f = fresnel(cos_i, real(n)).expect("valid");
        prop_assert!((f.reflectance_s + f.transmittance_s - 1.0).abs() < 1e-12);
        prop_assert!((f.reflectance_p + f.transmittance_p - 1.0).abs() < 1e-12);
    }

    #[test]
    fn reflection_matrix_is_the_mueller_matrix_of_the_jones_matrix(
        cos_i in 0.0f64..1.0, n in 0.2f64..4.0, k in 0.0f64..5.0
    ) {
        let eta = Complex64::new(n, k);
        let f = fresnel(cos_i, eta).expect("valid");
        let z = Complex64::new(0.0, 0.0);
        let j = Mueller::from_jones([[f.r_s, z], [z, f.r_p]]);
        prop_assert!(j.max_abs_diff(&f.reflection()) < 1e-12);
        prop_assert!(f.reflectance_s <= 1.0 + 1e-12 && f.reflectance_p <= 1.0 + 1e-12);
    }
}
