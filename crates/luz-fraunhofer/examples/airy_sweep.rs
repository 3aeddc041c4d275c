//! Prints the Airy validation table: dark-ring and secondary-maximum errors of the FFT
//! pattern of an anti-aliased disc, against aperture radius and supersampling.
//!
//! Run: `cargo run --release -p luz-fraunhofer --example airy_sweep`

use luz_fraunhofer::validation::{AIRY_SECONDARY_MAXIMA, AIRY_ZEROS, airy_bins};
use luz_fraunhofer::{Aperture, FarField};

fn main() -> Result<(), luz_fraunhofer::FraunhoferError> {
    println!(
        "| R (px) | supersampling | FFT size | ring 1 err % | ring 2 err % | ring 3 err % | max 1 height err % |"
    );
    println!("|---|---|---|---|---|---|---|");
    for &r in &[4.0, 8.0, 16.0, 32.0] {
        for &s in &[1usize, 2, 4, 8, 16] {
            let n = (4.0 * r) as usize;
            // Put the first ring near 40 bins whatever the radius: M ≈ 40 · 2π R / 3.83.
            let m = (65.0 * r) as usize;
            let a = Aperture::circle(n, r, 1e-6, s)?;
            let p = FarField::with_padded_size(n, n, m, m)?.intensity(&a)?;
            let e = p.radial_extrema();
            let peak = f64::from(p.values()[0]);
            let ring = |i: usize| {
                e.minima
                    .get(i)
                    .map(|x| 100.0 * (x.radius / airy_bins(AIRY_ZEROS[i], r, m) - 1.0))
                    .unwrap_or(f64::NAN)
            };
            let h1 = e
                .maxima
                .first()
                .map(|x| 100.0 * (x.value / peak / AIRY_SECONDARY_MAXIMA[0] - 1.0))
                .unwrap_or(f64::NAN);
            println!(
                "| {r} | {s} | {m} | {:+.3} | {:+.3} | {:+.3} | {:+.2} |",
                ring(0),
                ring(1),
                ring(2),
                h1
            );
        }
    }
    Ok(())
}
