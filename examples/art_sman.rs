//! Reconstruct blob coefficients with ART from parallel projections of a ball, then give
//! the tracked voxel surface SMAN normals (theory §4, §5) and compare them with GMAN from
//! the binary volume — the thesis's pipeline, through luz-pipeline.
//!
//! The projections are exact chords of the ball, so they carry the sub-voxel position of
//! its surface that the binary volume has lost; SMAN turns that into normals.
//!
//! ```sh
//! cargo run --release --example art_sman -- [D] [views] [iterations]
//! ```

use luz::normals::Gman;
use luz::pipeline::{Dataset, FitSettings, fit, sman_for};
use luz::surface::{Phantom, PhantomKind};

/// What one run measured: (GMAN rms, SMAN rms).
fn run(
    d: usize,
    views: usize,
    iterations: usize,
) -> Result<(f64, f64), Box<dyn std::error::Error>> {
    // The phantom: a ball of diameter D with 3 empty voxels on every side; its surface is
    // tracked on the binary volume by the voxel-centre rule.
    let data = Dataset::phantom(&Phantom::new(PhantomKind::Ball, d)?, false)?;
    let mesh = data.track()?.mesh;

    // `views` exact parallel projections over the hemisphere, ART (λ = 0.5, views in the
    // order that spreads them apart) on the bcc lattice of the SMAN blob, then the lattice
    // smoothing of docs/art.md.
    let fitted = fit(
        &data,
        &FitSettings::projections(views, iterations),
        |_, _| {},
    )?;
    println!(
        "ART: {} rays, {} blobs, {iterations} iterations in {:.2} s, residual {:.3e} -> {:.3e}",
        fitted.equations,
        fitted.active,
        fitted.report.seconds,
        fitted.report.initial_residual,
        fitted.report.residuals.last().copied().unwrap_or(f64::NAN)
    );

    // SMAN: the gradient of the fitted expansion at every vertex; GMAN: the same gradient
    // of the voxels' own expansion. Both are measured against the analytic ball.
    let sman = sman_for(&mesh, &fitted.coefficients, fitted.smoothing.as_ref())?;
    let s = data.estimate(&sman, &mesh, 1)?.stats.ok_or("a phantom")?;
    let g = data
        .estimate(&Gman::thesis()?, &mesh, 1)?
        .stats
        .ok_or("a phantom")?;
    println!("ball D = {d}, {} vertices", mesh.vertices.len());
    println!(
        "  GMAN (binary voxels): rms {:.3e}, mean {:.2}°",
        g.rms, g.mean_deg
    );
    println!(
        "  SMAN ({views} projections): rms {:.3e}, mean {:.2}°",
        s.rms, s.mean_deg
    );
    Ok((g.rms, s.rms))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let mut next = |default: usize| -> Result<usize, std::num::ParseIntError> {
        args.next().map_or(Ok(default), |s| s.parse())
    };
    let (d, views, iterations) = (next(25)?, next(60)?, next(2)?);
    run(d, views, iterations)?;
    Ok(())
}

/// CI runs this example at a small size (`cargo test --example art_sman`).
#[test]
fn sman_from_projections_beats_gman_from_binary_voxels() {
    let (gman, sman) = run(17, 30, 1).unwrap();
    assert!(sman < gman, "SMAN {sman} vs GMAN {gman}");
}
