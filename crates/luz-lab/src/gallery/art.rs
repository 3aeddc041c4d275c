//! The "ART and SMAN" part of `luz demo`: the ART convergence charts and SMAN rms vs D at
//! small sizes (the experiments of `luz bench sman`).

use super::{DemoContext, Figure};
use crate::Context as _;
use crate::experiments::sman::{convergence, sweep};

/// The slug of this part (`luz demo --only art`).
pub const PART: &str = "art";

/// Figures this part contributes to `luz demo`: the ART convergence chart and the SMAN
/// rms-vs-D chart.
pub fn demo(ctx: &DemoContext) -> crate::Result<Vec<Figure>> {
    let dir = ctx
        .file("art/x")?
        .parent()
        .context("art dir")?
        .to_path_buf();
    let mut log = String::new();
    // ART from projections costs rays × blobs per ray per iteration; the full demo keeps
    // the projection runs at the quick sizes so that it stays within minutes.
    let (conv, sizes, proj, iters) = if ctx.quick {
        (25, vec![31, 41], vec![31], 15)
    } else {
        (25, vec![41, 61, 81], vec![31], 25)
    };
    let finals = convergence(&dir, conv, iters, ctx.quick, &mut log, ctx.report)?;
    let points = sweep(&dir, &sizes, &proj, 60, iters, &mut log, ctx.report)?;
    crate::paths::write(dir.join("sman_demo.txt"), &log)?;
    let mut figures = vec![
        Figure::new(
            "ART and SMAN",
            "art/art_convergence_residual.png",
            "ART convergence: residual",
            "Relative residual ‖y − Ac‖/‖y‖ per iteration on a gray-level torus (voxel data, band of 6 voxels) for λ ∈ {0.05, 0.1, 0.5, 1}, and for the three equation orders, plus ART from 60 exact parallel projections.",
            &ctx.remake(PART),
        ),
        Figure::new(
            "ART and SMAN",
            "art/art_convergence_rms.png",
            "ART convergence: SMAN normal rms",
            "SMAN normal rms (theory eq 3.5) of the same reconstructions after every iteration.",
            &ctx.remake(PART),
        ),
    ];
    for (l, r) in finals.iter().take(4) {
        figures[1] = figures[1].clone().number(l, format!("{r:.3e}"));
    }
    for shape in ["ball", "torus"] {
        let mut f = Figure::new(
            "ART and SMAN",
            &format!("art/sman_rms_vs_d_{shape}.png"),
            &format!("SMAN vs GMAN vs Sobel+tricubic, {shape}"),
            &format!(
                "Normal rms vs D: Sobel+tricubic and GMAN from the binary voxels; SMAN from ART coefficients fitted to the binary voxels, to the gray-level (partial-volume) voxels{}, smoothed on the lattice (R = 4, docs/art.md) before the normals.",
                match proj.as_slice() {
                    [] => String::new(),
                    [d] => format!(" and, at D = {d} only, to exact projections"),
                    ds => format!(
                        " and, at D = {}, to exact projections",
                        ds.iter()
                            .map(usize::to_string)
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                }
            ),
            &ctx.remake(PART),
        );
        let dmax = sizes.iter().copied().max().unwrap_or(0);
        for p in points.iter().filter(|p| p.shape == shape && p.d == dmax) {
            f = f.number(&format!("{} D={}", p.method, p.d), format!("{:.3e}", p.rms));
        }
        figures.push(f);
    }
    Ok(figures)
}
