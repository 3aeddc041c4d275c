//! Validation of far-field patterns against analytic optics (theory §6).

use luz_fraunhofer::validation::{
    AIRY_SECONDARY_MAXIMA, AIRY_ZEROS, airy_bins, grating, single_slit,
};
use luz_fraunhofer::{
    Aperture, FarField, Form, Illuminant, Layout, Normalisation, Pattern, PhysicalAxes,
    ScaledSampler, Speckle, SpectralComposite, thesis_composite,
};
use proptest::prelude::*;

/// Radius 16 px, 8× supersampling, FFT 1040²: the first ring sits at 39.6 bins, so the
/// estimator's sub-bin error is ~1e-3 relative and the disc's edge is resolved well enough
/// that the error table (docs/fraunhofer.md) has flattened out at ≤ 0.05 %.
#[test]
fn circle_dark_rings_match_airy_zeros() {
    let (r, n, m) = (16.0, 64, 1040);
    let a = Aperture::circle(n, r, 1e-6, 8).unwrap();
    let p = FarField::with_padded_size(n, n, m, m)
        .unwrap()
        .intensity(&a)
        .unwrap();
    let e = p.radial_extrema();
    for (i, &x) in AIRY_ZEROS.iter().enumerate() {
        let want = airy_bins(x, r, m);
        let got = e.minima[i].radius;
        assert!((got / want - 1.0).abs() < 1e-3, "ring {i}: {got} vs {want}");
    }
    // Secondary maxima: the pixel-coverage image is the disc convolved with a pixel box,
    // so its spectrum carries the box's sinc² (−0.85 % at the first maximum here).
    let peak = f64::from(p.values()[0]);
    for (i, &h) in AIRY_SECONDARY_MAXIMA.iter().enumerate() {
        let got = e.maxima[i].value / peak;
        assert!((got / h - 1.0).abs() < 0.02, "maximum {i}: {got} vs {h}");
    }
}

#[test]
fn ring_error_falls_with_supersampling() {
    let (r, n, m) = (8.0, 32, 520);
    let err = |s: usize| {
        let a = Aperture::circle(n, r, 1e-6, s).unwrap();
        let p = FarField::with_padded_size(n, n, m, m)
            .unwrap()
            .intensity(&a)
            .unwrap();
        (p.first_dark_ring().unwrap() / airy_bins(AIRY_ZEROS[0], r, m) - 1.0).abs()
    };
    let (e1, e4) = (err(1), err(4));
    assert!(e4 < e1 / 4.0, "supersampling 4 error {e4} vs 1: {e1}");
}

#[test]
fn single_slit_follows_sinc_squared() {
    // Slit 8 px wide, FFT 512: zeros at multiples of 512/8 = 64 bins (exact for the DFT).
    let (n, w, pad) = (128, 8.0, 4);
    let a = Aperture::slit(n, w, 1e-6, 1).unwrap();
    let p = FarField::new(n, n, pad).unwrap().intensity(&a).unwrap();
    let m = n * pad;
    let i0 = f64::from(p.at_frequency(0, 0));
    for k in 1..200i64 {
        let got = f64::from(p.at_frequency(k, 0)) / i0;
        // The DFT of a sampled slit is the Dirichlet kernel, sinc² times
        // ((πk/M) / sin(πk/M))², which is within a relative (πk/M)²/2 of sinc².
        let want = single_slit(k as f64, w, m);
        let x = std::f64::consts::PI * k as f64 / m as f64;
        let tol = want * x * x / 2.0 + 1e-6;
        assert!((got - want).abs() <= tol, "k = {k}: {got} vs {want}");
    }
    for j in 1..4 {
        assert!(f64::from(p.at_frequency(64 * j, 0)) / i0 < 1e-9);
    }
}

#[test]
fn grating_has_n_minus_one_minima_between_principal_maxima() {
    // N = 5 slits, width 4, spacing 16, FFT 640: principal maxima every 640/16 = 40 bins,
    // zeros every 8 bins between them.
    let (n_slits, b, spacing, size) = (5usize, 4.0, 16.0, 160usize);
    let a = Aperture::grating(size, n_slits, b, spacing, 1e-6, 1).unwrap();
    let p = FarField::new(size, size, 4).unwrap().intensity(&a).unwrap();
    let m = size * 4;
    let i0 = f64::from(p.at_frequency(0, 0));
    let row: Vec<f64> = (0..=40)
        .map(|k| f64::from(p.at_frequency(k, 0)) / i0)
        .collect();
    let minima = (1..40)
        .filter(|&k| row[k] < row[k - 1] && row[k] <= row[k + 1])
        .count();
    assert_eq!(minima, n_slits - 1);
    for k in (0..=120).step_by(40) {
        let got = f64::from(p.at_frequency(k as i64, 0)) / i0;
        let want = grating(k as f64, n_slits, b, spacing, m);
        // The sampled slit's envelope is the Dirichlet kernel, within (πk/M)²/2 of sinc².
        let x = std::f64::consts::PI * k as f64 / m as f64;
        assert!(
            (got - want).abs() <= want * x * x / 2.0 + 1e-9,
            "principal max at {k}: {got} vs {want}"
        );
    }
    for k in 1..120 {
        let got = f64::from(p.at_frequency(k, 0)) / i0;
        let want = grating(k as f64, n_slits, b, spacing, m);
        let x = std::f64::consts::PI * k as f64 / m as f64;
        assert!(
            (got - want).abs() <= want * x * x / 2.0 + 1e-6,
            "k = {k}: {got} vs {want}"
        );
    }
}

#[test]
fn parseval_energy_ratio_is_one() {
    for (a, pad) in [
        (Aperture::circle(100, 20.0, 1e-6, 4).unwrap(), 2),
        (Aperture::hexagon(77, 20.0, 1e-6, 4).unwrap(), 3),
        (Aperture::cd_tracks(96, 0.05e-6, 7, 2).unwrap(), 1),
    ] {
        let p = FarField::new(a.width(), a.height(), pad)
            .unwrap()
            .intensity(&a)
            .unwrap();
        let ratio = p.total() / a.energy();
        assert!((ratio - 1.0).abs() < 1e-5, "ratio {ratio}");
    }
}

#[test]
fn wavelength_scales_the_pattern_in_angle() {
    let (r, n, pad) = (12.0, 64, 8);
    let pitch = 0.5e-6;
    let a = Aperture::circle(n, r, pitch, 8).unwrap();
    let p = FarField::new(n, n, pad).unwrap().intensity(&a).unwrap();
    let ring = p.first_dark_ring().unwrap();
    let d = 2.0 * r * pitch;
    for l in [444e-9, 526e-9, 645e-9] {
        let axes = PhysicalAxes::new(l, pitch, n * pad, n * pad).unwrap();
        let s = axes.sin_theta(ring, 0.0).0;
        // sin θ = 1.2197 λ / D for the first dark ring.
        assert!(
            (s / (1.219_67 * l / d) - 1.0).abs() < 2e-3,
            "λ = {l}: sin θ {s}"
        );
    }
    // The λ₂ pattern at angle s is the λ₁ pattern at angle s·λ₁/λ₂, sampled on the λ₁ grid.
    let sampler = ScaledSampler::new(&p, 645.0, [645.0, 526.0, 444.0]).unwrap();
    let bins_526 = ring * 526.0 / 645.0;
    let v = sampler.sample_frequency(bins_526, 0.0)[1];
    assert!(f64::from(v) / f64::from(p.values()[0]) < 1e-4);
}

#[test]
fn opaque_aperture_gives_zero_pattern_without_nan() {
    let a = Aperture::opaque(33, 17, 1e-6).unwrap();
    let p = FarField::new(33, 17, 2).unwrap().intensity(&a).unwrap();
    assert!(p.values().iter().all(|&v| v == 0.0));
    for norm in [
        Normalisation::Peak,
        Normalisation::Energy,
        Normalisation::ExcludingPeak { radius: 3.0 },
    ] {
        for form in [
            Form::Modulus,
            Form::Squared,
            Form::LogSquared { weight: 100.0 },
        ] {
            let d = p.display(form, norm).unwrap();
            assert!(d.values().iter().all(|&v| v == 0.0));
        }
    }
    assert_eq!(p.first_dark_ring(), None);
    let mut rgb = thesis_composite(&p);
    rgb.display(Form::LogSquared { weight: 10.0 }, Normalisation::Peak)
        .unwrap();
    assert!(rgb.pixels().iter().flatten().all(|&v| v == 0.0));
}

#[test]
fn one_pixel_aperture_gives_flat_pattern() {
    let a = Aperture::from_values(5, 5, 1e-6, {
        let mut v = vec![0.0; 25];
        v[12] = 1.0;
        v
    })
    .unwrap();
    let p = FarField::new(5, 5, 3).unwrap().intensity(&a).unwrap();
    let want = 1.0 / 225.0;
    assert!(
        p.values()
            .iter()
            .all(|&v| (f64::from(v) - want).abs() < 1e-7)
    );
}

/// Direct O(N⁴) DFT intensity, the reference for odd and non-power-of-two sizes.
fn direct_intensity(a: &Aperture, mw: usize, mh: usize) -> Vec<f64> {
    let (w, h) = (a.width(), a.height());
    let mut out = vec![0.0; mw * mh];
    for ky in 0..mh {
        for kx in 0..mw {
            let (mut re, mut im) = (0.0f64, 0.0f64);
            for y in 0..h {
                for x in 0..w {
                    let t = f64::from(a.values()[y * w + x]);
                    let ph = -std::f64::consts::TAU
                        * ((kx * x) as f64 / mw as f64 + (ky * y) as f64 / mh as f64);
                    re += t * ph.cos();
                    im += t * ph.sin();
                }
            }
            out[ky * mw + kx] = (re * re + im * im) / (mw * mh) as f64;
        }
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn fft_matches_direct_dft_for_any_size(
        w in 1usize..12, h in 1usize..12, pw in 0usize..7, ph in 0usize..7,
        seed in any::<u64>(),
    ) {
        let mut rng = luz_fraunhofer::rng::SplitMix64::new(seed);
        let vals: Vec<f32> = (0..w * h).map(|_| rng.uniform() as f32).collect();
        let a = Aperture::from_values(w, h, 1e-6, vals).unwrap();
        let (mw, mh) = (w + pw, h + ph);
        let p = FarField::with_padded_size(w, h, mw, mh).unwrap().intensity(&a).unwrap();
        let want = direct_intensity(&a, mw, mh);
        let scale = want.iter().cloned().fold(0.0, f64::max).max(1e-12);
        for (g, d) in p.values().iter().zip(&want) {
            prop_assert!((f64::from(*g) - d).abs() < 1e-5 * scale);
        }
    }

    #[test]
    fn layout_round_trip_is_exact(w in 1usize..20, h in 1usize..20, seed in any::<u64>()) {
        let mut rng = luz_fraunhofer::rng::SplitMix64::new(seed);
        let vals: Vec<f32> = (0..w * h).map(|_| rng.uniform() as f32).collect();
        let p = Pattern::from_values(w, h, Layout::Corner, vals).unwrap();
        let c = p.to_layout(Layout::Centred);
        // Zero frequency moves to (w/2, h/2); every frequency keeps its value.
        prop_assert_eq!(c.get(w / 2, h / 2), p.get(0, 0));
        for ky in -(h as i64)..(h as i64) {
            for kx in -(w as i64)..(w as i64) {
                prop_assert_eq!(c.at_frequency(kx, ky), p.at_frequency(kx, ky));
            }
        }
        prop_assert_eq!(c.to_layout(Layout::Corner), p);
    }

    #[test]
    fn coverage_of_a_circle_has_its_area(r in 2.0f64..20.0, s in 2usize..8) {
        let a = Aperture::circle(48, r, 1e-6, s).unwrap();
        let area: f64 = a.values().iter().map(|&v| f64::from(v)).sum();
        let want = std::f64::consts::PI * r * r;
        // Each edge pixel's coverage is within 1/(2s) of the truth on average, and there are
        // about 2π r · √2 edge pixels.
        prop_assert!((area - want).abs() < 2.0 * std::f64::consts::PI * r * 1.5 / s as f64);
    }
}

#[test]
fn thesis_composite_equals_scaled_sampler() {
    let a = Aperture::hexagon(32, 6.0, 1e-6, 4).unwrap();
    let p = FarField::new(32, 32, 2).unwrap().intensity(&a).unwrap();
    let baked = ScaledSampler::thesis(&p).bake();
    let direct = thesis_composite(&p);
    for (u, v) in baked.pixels().iter().zip(direct.pixels()) {
        for c in 0..3 {
            assert!((u[c] - v[c]).abs() <= 1e-6 * u[c].abs().max(1e-6));
        }
    }
    // Red is the pattern itself; texture (0, 0) is the peak in every channel.
    assert_eq!(direct.get(5, 7).unwrap()[0], p.get(5, 7).unwrap());
    let peak = ScaledSampler::thesis(&p).sample_uv(0.0, 1.0);
    assert!(peak.iter().all(|&c| c == p.values()[0]));
}

#[test]
fn spectral_composite_of_d65_integrates_to_white() {
    // Every wavelength carries the same integrated power, so summed over all angles the
    // D65 composite is the D65 white (linear sRGB ≈ (1, 1, 1)) times the pattern total.
    let a = Aperture::circle(64, 16.0, 1e-6, 4).unwrap();
    let p = FarField::new(64, 64, 4).unwrap().intensity(&a).unwrap();
    let comp = SpectralComposite::new(Illuminant::D65, 40, 645.0).unwrap();
    let img = comp.apply(&p);
    let t = p.total();
    for c in img.channel_totals() {
        assert!((c / t - 1.0).abs() < 0.03, "channel total {c} vs {t}");
    }
    let laser = SpectralComposite::new(
        Illuminant::Laser {
            wavelength_nm: 632.8,
        },
        1,
        645.0,
    )
    .unwrap();
    let red = laser.sample_frequency(&p, 0.0, 0.0);
    assert!(red[0] > 0.0 && red[1] < 0.0 && red[0] > red[2]);
    assert!(
        SpectralComposite::new(
            Illuminant::Laser {
                wavelength_nm: 1200.0
            },
            1,
            645.0
        )
        .is_err()
    );
}

#[test]
fn speckle_contrast_is_one_when_fully_developed() {
    let s = Speckle {
        size: 128,
        pad: 2,
        lit_radius: 48.0,
        roughness: 2e-6,
        wavelength: 633e-9,
        seed: 1,
    };
    let p = s.pattern().unwrap();
    let v: Vec<f64> = p.values().iter().map(|&x| f64::from(x)).collect();
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64).sqrt();
    assert!((sd / mean - 1.0).abs() < 0.1, "contrast {}", sd / mean);
    // Smooth surface: the Airy pattern of the lit disc.
    let smooth = Speckle {
        roughness: 0.0,
        ..s
    }
    .pattern()
    .unwrap();
    let ring = smooth.first_dark_ring().unwrap();
    assert!((ring / airy_bins(AIRY_ZEROS[0], 48.0, 256) - 1.0).abs() < 0.02);
}

#[test]
fn bad_inputs_are_errors_naming_the_value() {
    let e = Aperture::circle(0, 3.0, 1e-6, 2).unwrap_err().to_string();
    assert!(e.contains("0×0"), "{e}");
    let e = Aperture::circle(16, -1.0, 1e-6, 2).unwrap_err().to_string();
    assert!(e.contains("-1"), "{e}");
    assert!(Aperture::from_values(2, 1, 1e-6, vec![0.5, 1.5]).is_err());
    assert!(Aperture::polygon(16, 2, 4.0, 1e-6, 2).is_err());
    assert!(FarField::new(16, 16, 0).is_err());
    let a = Aperture::circle(16, 4.0, 1e-6, 2).unwrap();
    assert!(FarField::new(8, 8, 2).unwrap().intensity(&a).is_err());
    let p = FarField::new(16, 16, 1).unwrap().intensity(&a).unwrap();
    assert!(
        p.display(Form::LogSquared { weight: -1.0 }, Normalisation::Peak)
            .is_err()
    );
    assert!(luz_fraunhofer::write_pattern(&p, std::path::Path::new("x.bmp")).is_err());
    assert!(luz_fraunhofer::fresnel_number(1e-3, 0.0, 1.0).is_err());
}

#[test]
fn far_field_criterion() {
    // 1 mm aperture at 500 nm: far field beyond 2 m.
    let d = luz_fraunhofer::fraunhofer_distance(1e-3, 500e-9).unwrap();
    assert!((d - 2.0).abs() < 1e-12);
    assert!(luz_fraunhofer::is_far_field(1e-3, 500e-9, 3.0).unwrap());
    assert!(!luz_fraunhofer::is_far_field(1e-3, 500e-9, 1.0).unwrap());
}
