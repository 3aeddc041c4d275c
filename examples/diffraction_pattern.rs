//! Make the Fraunhofer diffraction pattern of a circular aperture (one FFT, theory §6), check
//! its first dark ring against the Airy value, and save it as a white-light composite in the
//! corner-centred layout the ray tracer samples, plus a centred PNG for viewing.
//!
//! ```sh
//! cargo run --release --example diffraction_pattern
//! ```

use luz::fraunhofer::{Aperture, FarField, Form, Layout, Normalisation, thesis_composite};
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    run(Path::new("out/examples"))
}

/// Makes the pattern, checks it and writes the two images to `out`.
fn run(out: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let (n, pad, radius) = (512, 2, 32.0);
    // 512² aperture image, 1 µm pixels, a 32-pixel radius disc anti-aliased with 4×4 samples.
    let aperture = Aperture::circle(n, radius, 1e-6, 4)?;
    let pattern = FarField::new(n, n, pad)?.intensity(&aperture)?;

    // Airy: first zero of J₁ at 3.8317 → ring radius 3.8317·N_fft/(2π·R) bins.
    let expected = 3.8317 * (n * pad) as f64 / (2.0 * std::f64::consts::PI * radius);
    let ring = pattern
        .first_dark_ring()
        .ok_or("the pattern has no dark ring")?;
    println!("first dark ring: {ring:.3} bins (Airy: {expected:.3})");
    if (ring - expected).abs() > 0.5 {
        return Err(format!("dark ring at {ring:.3} bins, Airy says {expected:.3}").into());
    }
    println!(
        "energy ratio (Parseval): {:.6}",
        pattern.total() / aperture.energy()
    );

    // White light as in the thesis: red reference, green and blue scaled by λ/645 nm.
    let mut rgb = thesis_composite(&pattern);
    rgb.display(Form::LogSquared { weight: 1000.0 }, Normalisation::Peak)?;
    std::fs::create_dir_all(out)?;
    rgb.write(&out.join("circle_corner.exr"))?; // linear floats, zero frequency at corners
    rgb.to_layout(Layout::Centred)
        .write(&out.join("circle_centered.png"))?;
    println!("wrote {}", out.display());
    Ok(())
}

/// CI runs this example (`cargo test --example diffraction_pattern`).
#[test]
fn pattern_is_made_checked_and_written() {
    let out = std::env::temp_dir().join("luz-example-diffraction-pattern");
    run(&out).unwrap();
    assert!(out.join("circle_centered.png").is_file());
    assert!(out.join("circle_corner.exr").is_file());
}
