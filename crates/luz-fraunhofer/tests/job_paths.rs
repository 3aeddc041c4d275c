//! The fast paths of the pattern job give what the general code gives: the first dark ring
//! found from the inner annuli is the whole profile's first minimum, the one-pass
//! log-squared display is the two passes of `apply_display` bit for bit, and an image in
//! its own layout is the same image.

use luz_fraunhofer::pattern::apply_display;
use luz_fraunhofer::{
    Aperture, FarField, Form, Layout, Normalisation, Pattern, RgbImage, thesis_composite,
};

fn patterns() -> Vec<Pattern> {
    let far = |a: Aperture, pad| {
        FarField::new(a.width(), a.height(), pad)
            .unwrap()
            .intensity(&a)
            .unwrap()
    };
    vec![
        far(Aperture::circle(256, 32.0, 1e-6, 4).unwrap(), 2),
        far(Aperture::circle(200, 5.0, 1e-6, 4).unwrap(), 3), // a wide first ring
        far(Aperture::hexagon(128, 20.0, 1e-6, 4).unwrap(), 2),
        far(Aperture::polygon(150, 5, 30.0, 1e-6, 1).unwrap(), 2), // jagged, odd size
        far(Aperture::slit(128, 4.0, 1e-6, 4).unwrap(), 2),
        far(Aperture::circle(64, 30.0, 1e-6, 4).unwrap(), 1), // rings past the first disc
    ]
}

#[test]
fn the_first_dark_ring_is_the_first_minimum_of_the_whole_profile() {
    for p in patterns() {
        for layout in [Layout::Corner, Layout::Centred] {
            let p = p.to_layout(layout);
            let whole = p.radial_extrema().minima.first().map(|e| e.radius);
            let ring = p.first_dark_ring();
            match (ring, whole) {
                (Some(a), Some(b)) => assert!((a - b).abs() <= 1e-12 * b, "{a} vs {b}"),
                (a, b) => assert_eq!(a, b),
            }
        }
    }
    let flat = Pattern::from_values(64, 64, Layout::Corner, vec![1.0; 64 * 64]).unwrap();
    assert_eq!(flat.first_dark_ring(), None);
}

#[test]
fn the_log_squared_display_is_the_two_passes_bit_for_bit() {
    for p in patterns() {
        for form in [
            Form::LogSquared { weight: 1000.0 },
            Form::LogSquared { weight: 1.0 },
            Form::LogSquared {
                weight: std::f32::consts::E - 1.0,
            },
            Form::Modulus,
            Form::Squared,
        ] {
            for norm in [
                Normalisation::Peak,
                Normalisation::None,
                Normalisation::Energy,
                Normalisation::ExcludingPeak { radius: 2.0 },
            ] {
                let fast = p.display(form, norm).unwrap();
                let mut slow = p.values().to_vec();
                apply_display(
                    &mut slow,
                    1,
                    (p.width(), p.height()),
                    p.layout(),
                    form,
                    norm,
                )
                .unwrap();
                assert!(
                    fast.values()
                        .iter()
                        .zip(&slow)
                        .all(|(a, b)| a.to_bits() == b.to_bits()),
                    "{form:?} {norm:?}"
                );
            }
        }
    }
    let zero = Pattern::from_values(8, 8, Layout::Corner, vec![0.0; 64]).unwrap();
    let d = zero
        .display(Form::LogSquared { weight: 1000.0 }, Normalisation::Peak)
        .unwrap();
    assert!(d.values().iter().all(|&v| v == 0.0));
    assert!(
        zero.display(Form::LogSquared { weight: f32::NAN }, Normalisation::Peak)
            .is_err()
    );
}

#[test]
fn an_image_in_its_own_layout_is_the_same_image() {
    let p = &patterns()[0];
    let rgb = thesis_composite(p);
    let same = rgb.to_layout(Layout::Corner);
    assert_eq!(same, rgb);
    let centred = rgb.to_layout(Layout::Centred);
    assert_eq!(centred.to_layout(Layout::Corner), rgb);
    // A centred pattern composes to the centred composite of the corner one.
    assert_eq!(
        thesis_composite(&p.to_layout(Layout::Centred)),
        rgb.to_layout(Layout::Centred)
    );
    // Changing a clone leaves the original as it was.
    let mut changed = same.clone();
    changed.display(Form::Modulus, Normalisation::Peak).unwrap();
    assert_ne!(changed, rgb);
    assert_eq!(same, rgb);
    let pixels = same.into_pixels();
    assert_eq!(pixels.as_slice(), rgb.pixels());
    let rebuilt = RgbImage::from_pixels(rgb.width(), rgb.height(), Layout::Corner, pixels);
    assert_eq!(rebuilt.unwrap(), rgb);
    assert_eq!(
        p.to_layout(Layout::Corner).values(),
        p.values(),
        "a pattern in its own layout"
    );
}
