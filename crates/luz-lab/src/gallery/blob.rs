//! The "Blobs" part of `luz demo`: the thesis's two blobs and their transforms, charted.

use super::{DemoContext, Figure};
use crate::chart::{Chart, Series, Style};
use luz_blob::{Blob, Lattice, params};

/// The slug of this part (`luz demo --only blobs`).
pub const PART: &str = "blobs";

/// The two blobs of the thesis: GMAN on the unit cubic grid, SMAN/ART on bcc Δβ = 1/√2.
fn thesis_blobs() -> crate::Result<[(String, Blob, Lattice); 2]> {
    let cubic = Lattice::cubic(1.0)?;
    let bcc = Lattice::bcc(1.0 / 2f64.sqrt())?;
    let gman_alpha = cubic.alpha_for(4.9416, 2)?;
    let sman_alpha = bcc.alpha_for(2.40, 2)?;
    Ok([
        (
            format!("GMAN a=4.9416 α={gman_alpha:.4}"),
            Blob::new(2, gman_alpha, 4.9416)?,
            cubic,
        ),
        (
            format!("SMAN a=2.40 α={sman_alpha:.4}"),
            Blob::new(2, sman_alpha, 2.40)?,
            bcc,
        ),
    ])
}

/// Figures this part contributes to `luz demo`: the radial profiles b(r), ∂b/∂r and the
/// Fourier transforms b̂(R) of the thesis's two blobs.
pub fn demo(ctx: &DemoContext) -> crate::Result<Vec<Figure>> {
    let blobs = thesis_blobs()?;
    let n = if ctx.quick { 120 } else { 400 };
    let mut profile = Chart {
        title: "Kaiser–Bessel blobs (m = 2): value and radial derivative".into(),
        x_label: "r (voxel units)".into(),
        y_label: "b(r), ∂b/∂r".into(),
        ..Chart::default()
    };
    let mut spectrum = Chart {
        title: "Blob Fourier transforms, normalised: |B(R)| / B(0)".into(),
        x_label: "R (cycles per voxel)".into(),
        y_label: "|B(R)| / B(0)".into(),
        y_log: true,
        ..Chart::default()
    };
    let mut figure_numbers = Vec::new();
    let mut markers = Vec::new();
    for (label, blob, lattice) in &blobs {
        let rs: Vec<f64> = (0..=n).map(|i| blob.a() * i as f64 / n as f64).collect();
        profile.series.push(Series::new(
            format!("b, {label}"),
            rs.iter().map(|&r| (r, blob.value(r))).collect(),
            Style::Line,
        ));
        profile.series.push(Series::new(
            format!("∂b/∂r, {label}"),
            rs.iter().map(|&r| (r, blob.derivative(r))).collect(),
            Style::Line,
        ));
        let peak = blob.fourier(0.0);
        let r_max = 2.0;
        spectrum.series.push(Series::new(
            label.clone(),
            (0..=4 * n)
                .map(|i| {
                    let f = r_max * i as f64 / (4 * n) as f64;
                    (f, (blob.fourier(f) / peak).abs().max(1e-18))
                })
                .collect(),
            Style::Line,
        ));
        let rho = params::nearest_reciprocal_distance(lattice.grid(), lattice.spacing());
        let at_rho = (blob.fourier(rho) / peak).abs();
        markers.push((rho, at_rho.max(1e-18)));
        figure_numbers.push((label.clone(), at_rho, blob.integral()));
    }
    spectrum.series.push(Series::new(
        "nearest reciprocal lattice point (cubic Δ = 1 and bcc Δβ = 1/√2: R = 1)",
        markers,
        Style::Markers,
    ));
    let profile_stem = ctx.file("blob/profiles")?;
    profile.write(&profile_stem)?;
    let spectrum_stem = ctx.file("blob/fourier")?;
    spectrum.write(&spectrum_stem)?;
    let mut spectrum_fig = Figure::new(
        "Blobs",
        "blob/fourier.png",
        "Blob Fourier transforms",
        "b̂(R) normalised by b̂(0) on a log scale. The parameter relations put the first zero \
         of b̂ on the nearest non-zero reciprocal lattice point (cubic: R = 1, bcc Δβ = 1/√2: \
         R = 1), which is why constant coefficients give an almost constant expansion. A log \
         scale cannot show zero: values below 10⁻¹⁸ (the zeros at R = 1, and both marked \
         points, which lie on them) are drawn at 10⁻¹⁸. Values at chosen frequencies: `luz blob eval --m 2 --alpha 30.2523 --a 4.9416 --freq 0,0.5,1`.",
        &ctx.remake(PART),
    );
    for (label, at_rho, integral) in figure_numbers {
        spectrum_fig = spectrum_fig
            .number(&format!("|b̂(ρ)|/b̂(0), {label}"), format!("{at_rho:.2e}"))
            .number(&format!("∫b, {label}"), format!("{integral:.6}"));
    }
    Ok(vec![
        Figure::new(
            "Blobs",
            "blob/profiles.png",
            "Blob profiles",
            "b(r) and its radial derivative (corrected formula of docs/theory.md §2) for the GMAN blob \
             (cubic grid) and the SMAN/ART blob (bcc grid). Both are 1 at the centre and \
             vanish smoothly with their first derivative at r = a. Values at chosen radii: `luz blob \
             eval --m 2 --alpha 13.3633 --a 2.40 --r 0,0.5,1,1.5,2,2.4`.",
            &ctx.remake(PART),
        ),
        spectrum_fig,
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn demo_writes_charts() {
        let dir = std::env::temp_dir().join(format!("luz-blob-demo-{}", std::process::id()));
        let ctx = crate::gallery::test_context(&dir);
        let figs = demo(&ctx).unwrap();
        assert_eq!(figs.len(), 2);
        for f in &figs {
            assert!(dir.join(&f.file).is_file(), "{}", f.file);
        }
        if std::env::var_os("LUZ_KEEP_DEMO").is_none() {
            let _ = std::fs::remove_dir_all(&dir);
        }
    }
}
