//! Near-field propagation against analytic Fresnel diffraction: the on-axis intensity
//! behind a circular aperture, the straight-edge pattern, and the far field at large z.

use luz_fraunhofer::nearfield::fresnel_e;
use luz_fraunhofer::{Aperture, FarField, NearField, PropagationMethod};
use std::f64::consts::PI;

const LAMBDA: f64 = 0.5e-6;

/// I(z) = 4 sin²(π a²/(2λz)) = 4 sin²(π N / 2) on the axis of a disc of radius a.
fn circle_on_axis(n: f64) -> f64 {
    4.0 * (PI * n / 2.0).sin().powi(2)
}

#[test]
fn circle_on_axis_intensity_is_four_sin_squared_with_maxima_at_odd_fresnel_numbers() {
    // a = 48 px × 1 µm; a²/λ = 4.608 mm. The anti-aliased edge blurs the disc over about
    // a pixel, which lowers the maxima by ~(π N/a_px)²/6 relative or more: ~1 % at N = 3.
    let (size, radius, pitch) = (128, 48.0, 1e-6);
    let aperture = Aperture::circle(size, radius, pitch, 8).unwrap();
    let plan = NearField::new(size, size, 4).unwrap();
    let a = radius * pitch;
    // N ≤ 4 lie past the critical distance (Fresnel impulse response), N = 6 before it
    // (angular spectrum).
    for n in [1.0, 1.5, 2.0, 3.0, 4.0, 6.0] {
        let z = a * a / (LAMBDA * n);
        let r = plan.propagate(&aperture, LAMBDA, z).unwrap();
        let want = circle_on_axis(n);
        assert!(
            (r.fresnel_number - n).abs() < 0.01 * n,
            "N = {} for {n}",
            r.fresnel_number
        );
        // The direct on-axis sum: the anti-aliased disc's area and edge set the accuracy.
        assert!(
            (r.on_axis - want).abs() < 0.02 * 4.0,
            "N = {n}: on-axis {} vs {want}",
            r.on_axis
        );
        // The image's axis sample (index 0) from the FFT propagator agrees.
        let img = r.intensity.values()[0] as f64;
        assert!(
            (img - want).abs() < 0.02 * 4.0,
            "N = {n}: {} image {img} vs {want}",
            r.method.name()
        );
        assert!(r.warnings.is_empty(), "N = {n}: {:?}", r.warnings);
    }
}

#[test]
fn both_propagators_agree_at_the_critical_distance() {
    let (size, pitch) = (64, 2e-6);
    let aperture = Aperture::hexagon(size, 14.0, pitch, 4).unwrap();
    let plan = NearField::new(size, size, 4).unwrap();
    let z = plan.critical_distance(pitch, LAMBDA).unwrap();
    let a = plan
        .propagate_with(&aperture, LAMBDA, z, PropagationMethod::AngularSpectrum)
        .unwrap();
    let b = plan
        .propagate_with(&aperture, LAMBDA, z, PropagationMethod::FresnelImpulse)
        .unwrap();
    // λ z_c/(M p) = p √(1 − (λ/2p)²): the non-paraxial refinement of z_c = M p²/λ.
    assert!((a.sample_pitch - b.sample_pitch).abs() < 0.01 * a.sample_pitch);
    let peak = a.intensity.peak() as f64;
    let worst = a
        .intensity
        .values()
        .iter()
        .zip(b.intensity.values())
        .map(|(x, y)| (*x as f64 - *y as f64).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.03 * peak, "worst {worst} of peak {peak}");
}

#[test]
fn straight_edge_follows_the_fresnel_integrals() {
    // Open from the sharp edge x0 on, over the whole height (the window is periodic in y:
    // the problem is one-dimensional); the opening ends in a slow raised-cosine ramp,
    // which diffracts next to nothing, so near x0 the pattern is the straight edge's:
    // I = ½ |E(d s) + (1 + i)/2|², s = √(2/(λz)), d the distance into the opening.
    let (w, h, pitch) = (1024, 4, 1e-6);
    let (x0, r0, r1) = (128usize, 512usize, 960usize);
    let t = |x: usize| -> f32 {
        if x < x0 || x >= r1 {
            0.0
        } else if x < r0 {
            1.0
        } else {
            let f = (x - r0) as f64 / (r1 - r0) as f64;
            (0.5 + 0.5 * (PI * f).cos()) as f32
        }
    };
    let data = (0..w * h).map(|i| t(i % w)).collect();
    let aperture = Aperture::from_values(w, h, pitch, data).unwrap();
    let plan = NearField::with_padded_size(w, h, w, h).unwrap();
    let z = 1e-3; // √(λz/2) = 15.8 µm: fringes over a few tens of pixels
    let r = plan
        .propagate_with(&aperture, LAMBDA, z, PropagationMethod::AngularSpectrum)
        .unwrap();
    let s = (2.0 / (LAMBDA * z)).sqrt();
    let values = r.intensity.values();
    let mut worst: f64 = 0.0;
    let mut checked = 0;
    for (i, &v) in values.iter().enumerate().take(w) {
        // The axis is the window centre (w/2 px); sample i (wrapped) lies i px from it.
        let offset = if i < w / 2 {
            i as f64
        } else {
            i as f64 - w as f64
        };
        let x = (offset + w as f64 / 2.0) * pitch; // from the window's left border
        let d = x - x0 as f64 * pitch;
        if d.abs() > 60e-6 {
            continue;
        }
        let e = fresnel_e(d * s) + num_complex::Complex64::new(0.5, 0.5);
        worst = worst.max((v as f64 - 0.5 * e.norm_sqr()).abs());
        checked += 1;
    }
    assert!(checked > 100);
    assert!(
        worst < 0.01,
        "worst deviation {worst} from the straight edge"
    );
}

#[test]
fn far_field_is_the_large_distance_limit() {
    let (size, pitch) = (64, 1e-6);
    let aperture = Aperture::circle(size, 10.0, pitch, 4).unwrap();
    let pad = 4;
    let plan = NearField::new(size, size, pad).unwrap();
    let m = (size * pad) as f64;
    // a = 10 µm, a²/λ = 0.2 mm: N = 1e-3 at 0.2 m.
    let z = 0.2;
    let r = plan.propagate(&aperture, LAMBDA, z).unwrap();
    assert_eq!(r.method, PropagationMethod::FresnelImpulse);
    assert!(r.fresnel_number < 2e-3);
    assert!((r.sin_theta_per_sample() - LAMBDA / (m * pitch)).abs() < 1e-12);
    let far = FarField::new(size, size, pad)
        .unwrap()
        .intensity(&aperture)
        .unwrap();
    // |U|² = I_far · M² p⁴ / (λz)².
    let k = (m * m * pitch.powi(4) / (LAMBDA * z).powi(2)) as f32;
    let peak = far.peak() * k;
    let worst = far
        .values()
        .iter()
        .zip(r.intensity.values())
        .map(|(f, n)| (f * k - n).abs())
        .fold(0.0f32, f32::max);
    assert!(worst < 0.005 * peak, "worst {worst} of peak {peak}");
}

#[test]
fn forced_methods_outside_their_range_warn() {
    let (size, pitch) = (32, 1e-6);
    let aperture = Aperture::circle(size, 8.0, pitch, 2).unwrap();
    let plan = NearField::new(size, size, 2).unwrap();
    let far = plan
        .propagate_with(&aperture, LAMBDA, 1.0, PropagationMethod::AngularSpectrum)
        .unwrap();
    assert!(far.warnings.iter().any(|w| matches!(
        w,
        luz_fraunhofer::SamplingWarning::TransferFunctionUndersampled { .. }
    )));
    let near = plan
        .propagate_with(&aperture, LAMBDA, 1e-6, PropagationMethod::FresnelImpulse)
        .unwrap();
    assert!(
        near.warnings
            .iter()
            .any(|w| matches!(w, luz_fraunhofer::SamplingWarning::ChirpUndersampled { .. }))
    );
    assert!(!near.warnings[0].to_string().is_empty());
}
