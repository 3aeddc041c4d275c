//! Blob values, derivatives, gradients and transforms against analytic answers and
//! numerical quadrature (theory §2).

mod common;

use common::integrate;
use glam::DVec3;
use luz_blob::{Blob, BlobError};
use proptest::prelude::*;
use std::f64::consts::PI;

#[test]
fn constructor_rejects_bad_parameters() {
    assert_eq!(Blob::new(9, 10.0, 2.0), Err(BlobError::Order(9)));
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            Blob::new(2, bad, 2.0),
            Err(BlobError::NotPositive { name: "alpha", .. })
        ));
        assert!(matches!(
            Blob::new(2, 10.0, bad),
            Err(BlobError::NotPositive { name: "a", .. })
        ));
    }
    let msg = Blob::new(2, -3.0, 2.0).unwrap_err().to_string();
    assert!(msg.contains("alpha") && msg.contains("-3"), "{msg}");
}

#[test]
fn value_is_one_at_centre_and_zero_outside() {
    for m in 0..=8 {
        let b = Blob::new(m, 12.5, 2.0).unwrap();
        assert!((b.value(0.0) - 1.0).abs() < 1e-15, "m={m}");
        assert_eq!(b.value(2.0001), 0.0);
        assert_eq!(b.derivative(2.5), 0.0);
        if m > 0 {
            assert_eq!(b.value(2.0), 0.0);
        }
    }
}

#[test]
fn value_matches_closed_form_for_m0() {
    // m = 0: b = I_0(αw)/I_0(α); I_0 via its series, independent of the crate.
    let (alpha, a) = (3.0, 1.5);
    let i0 = |x: f64| -> f64 {
        let mut t = 1.0;
        let mut s = 1.0;
        for k in 1..60 {
            t *= x * x / (4.0 * (k * k) as f64);
            s += t;
        }
        s
    };
    let b = Blob::new(0, alpha, a).unwrap();
    for r in [0.0, 0.3, 0.9, 1.4] {
        let w = (1.0 - (r / a) * (r / a)).sqrt();
        let exact = i0(alpha * w) / i0(alpha);
        assert!((b.value(r) - exact).abs() < 1e-14 * exact, "r={r}");
    }
}

#[test]
fn gman_and_sman_blobs_have_expected_shape() {
    let gman = Blob::new(2, 30.2523, 4.9416).unwrap();
    let sman = Blob::new(2, 13.3633, 2.40).unwrap();
    for b in [gman, sman] {
        let mut prev = 1.0;
        for i in 1..100 {
            let v = b.value(b.a() * i as f64 / 100.0);
            assert!(v < prev && v > 0.0);
            prev = v;
        }
    }
}

proptest! {
    #[test]
    fn derivative_matches_central_differences(
        m in 0u32..=8, alpha in 0.5f64..40.0, a in 0.5f64..6.0, frac in 0.02f64..0.97
    ) {
        let b = Blob::new(m, alpha, a).unwrap();
        let r = frac * a;
        let h = 1e-5 * a;
        let fd = (b.value(r + h) - b.value(r - h)) / (2.0 * h);
        let d = b.derivative(r);
        // Central differences: O(h²) truncation and O(ε/h) rounding.
        let scale = d.abs().max(1e-3 * alpha / a);
        prop_assert!((fd - d).abs() <= 1e-6 * scale, "fd {fd} vs {d}");
    }

    #[test]
    fn gradient_points_along_offset_with_derivative_length(
        m in 0u32..=8, alpha in 0.5f64..40.0, a in 0.5f64..6.0,
        dx in -1.0f64..1.0, dy in -1.0f64..1.0, dz in -1.0f64..1.0,
        px in -5.0f64..5.0, frac in 0.01f64..0.99
    ) {
        let b = Blob::new(m, alpha, a).unwrap();
        let dir = DVec3::new(dx, dy, dz);
        prop_assume!(dir.length() > 1e-3);
        let dir = dir.normalize();
        let p = DVec3::new(px, -px, 0.5 * px);
        let x = p + dir * (frac * a);
        let g = b.gradient(x, p);
        // The offset actually represented (x − p rounds).
        let offset = x - p;
        let d = b.derivative(offset.length());
        let along = offset / offset.length();
        // Rounding of r² vs |d|² is amplified by the steep taper (≈ α/w): 1e-12 relative.
        prop_assert!((g - along * d).length() <= 1e-12 * d.abs() + 1e-300);
        // The blob decreases outwards: the gradient points towards the centre.
        prop_assert!(g.dot(x - p) <= 0.0);
    }
}

#[test]
fn gradient_is_zero_at_centre() {
    let b = Blob::new(2, 10.0, 2.0).unwrap();
    assert_eq!(b.gradient(DVec3::ONE, DVec3::ONE), DVec3::ZERO);
}

fn radial_fourier(b: &Blob, freq: f64) -> f64 {
    // 4π ∫ b(r) r² sinc(2πRr) dr with r = a sin θ (smooth integrand).
    let a = b.a();
    integrate(
        |th: f64| {
            let r = a * th.sin();
            let k = 2.0 * PI * freq * r;
            let sinc = if k == 0.0 { 1.0 } else { k.sin() / k };
            4.0 * PI * b.value(r) * r * r * sinc * a * th.cos()
        },
        0.0,
        PI / 2.0,
        64,
    )
}

#[test]
fn fourier_matches_radial_integral_for_m_1_2_3() {
    for m in 1..=3 {
        for (alpha, a) in [(10.4, 2.0), (13.3633, 2.40), (30.2523, 4.9416)] {
            let b = Blob::new(m, alpha, a).unwrap();
            let peak = b.fourier(0.0);
            // Across both branches: u = 2πaR below, at and above α.
            let branch = alpha / (2.0 * PI * a);
            for freq in [
                0.0,
                0.1,
                0.5 * branch,
                branch,
                1.3 * branch,
                2.0 * branch,
                3.0,
            ] {
                let q = radial_fourier(&b, freq);
                let f = b.fourier(freq);
                assert!(
                    (f - q).abs() <= 1e-12 * peak,
                    "m={m} α={alpha} R={freq}: {f} vs {q}"
                );
            }
            assert!((b.integral() - peak).abs() <= 1e-14 * peak);
        }
    }
}

#[test]
fn fourier_is_continuous_across_branch_point() {
    for m in 0..=8 {
        let b = Blob::new(m, 13.3633, 2.40).unwrap();
        let branch = b.alpha() / (2.0 * PI * b.a());
        let at = b.fourier(branch);
        let below = b.fourier(branch * (1.0 - 1e-12));
        let above = b.fourier(branch * (1.0 + 1e-12));
        assert!(at.is_finite() && at > 0.0);
        assert!((below - at).abs() <= 1e-10 * at && (above - at).abs() <= 1e-10 * at);
    }
}

#[test]
fn fourier_has_first_zero_at_x1() {
    let b = Blob::new(2, 13.3633, 2.40).unwrap();
    let x1 = luz_blob::params::first_zero(2);
    let u = b.alpha().hypot(x1);
    let freq = u / (2.0 * PI * b.a());
    assert!(b.fourier(freq).abs() < 1e-13 * b.fourier(0.0));
}

#[test]
fn xray_matches_line_quadrature_for_m_1_2_3() {
    for m in 1..=3 {
        for (alpha, a) in [(10.4, 2.0), (13.3633, 2.40), (30.2523, 4.9416)] {
            let b = Blob::new(m, alpha, a).unwrap();
            let peak = b.xray(0.0);
            for frac in [0.0, 0.1, 0.37, 0.5, 0.8, 0.95, 0.999] {
                let s = frac * a;
                let l = (a * a - s * s).sqrt();
                let q = integrate(
                    |phi: f64| b.value((s * s + (l * phi.sin()).powi(2)).sqrt()) * l * phi.cos(),
                    -PI / 2.0,
                    PI / 2.0,
                    64,
                );
                let p = b.xray(s);
                assert!((p - q).abs() <= 1e-13 * peak, "m={m} s={s}: {p} vs {q}");
            }
            assert_eq!(b.xray(1.01 * a), 0.0);
        }
    }
}

#[test]
fn xray_integrates_to_volume() {
    // ∫ p(s) 2πs ds over the plane = ∫ b over space.
    let b = Blob::new(2, 13.3633, 2.40).unwrap();
    let a = b.a();
    let q = integrate(
        |th: f64| {
            let s = a * th.sin();
            b.xray(s) * 2.0 * PI * s * a * th.cos()
        },
        0.0,
        PI / 2.0,
        64,
    );
    assert!((q - b.integral()).abs() < 1e-13 * q);
}
