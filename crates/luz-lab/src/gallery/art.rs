//! The "ART and SMAN" part of `luz demo`: the ART convergence charts and SMAN rms vs D at
//! small sizes (the experiments of `luz bench sman`).

use super::{DemoContext, Figure};
use crate::Context as _;
use crate::experiments::sman::{Convergence, PROBED, convergence, sweep};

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
    let run = convergence(&dir, conv, iters, ctx.quick, &mut log, ctx.report)?;
    let points = sweep(&dir, &sizes, &proj, 60, iters, &mut log, ctx.report)?;
    crate::paths::write(dir.join("sman_demo.txt"), &log)?;
    let mut figures = vec![
        Figure::new(
            "ART and SMAN",
            "art/art_convergence_residual.png",
            "ART convergence: residual",
            &format!(
                "Relative residual ‖y − Ac‖/‖y‖ per iteration on the gray-level (partial-volume) torus D = {conv}: ART fitted to the voxel values (band of 6 voxels, spread order) for λ ∈ {{0.05, 0.1, 0.5, 1}}, at λ = 0.1 also in the sequential and a random order, and ART from 60 exact parallel projections (λ = 0.5). The three orders at λ = 0.1 give almost the same residual, so their curves lie on top of one another."
            ),
            &ctx.remake(PART),
        ),
        Figure::new(
            "ART and SMAN",
            "art/art_convergence_rms.png",
            "ART convergence: SMAN normal rms",
            &rms_caption(&run),
            &ctx.remake(PART),
        ),
    ];
    for (l, r) in run.finals.iter().take(4) {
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

/// The caption of the SMAN-rms chart: what it shows and why the rms rises while the
/// residual falls, with the numbers of `run`'s probe of the λ = 0.1 fit.
fn rms_caption(run: &Convergence) -> String {
    let mut text = String::from(
        "SMAN normal rms (theory eq 3.5) of the same reconstructions after every iteration, each smoothed on the lattice (R = 4) before the normals. \
         Why it rises at small λ while the residual falls: the fit starts from the blob-weighted average of the voxels, which is already a smooth fit of them, \
         and each ART sweep fits the voxel values more closely; what a sweep adds is detail at the scale of the voxel grid, \
         so the expansion sharpens towards the partial-volume edge and its gradient at the vertices (on the voxel corners, up to √3/2 voxel off the surface) gets rougher.",
    );
    let at = |r: f64| run.smoothing.iter().find(|p| p.0 == r);
    if let (Some(none), Some(wide)) = (at(0.0), at(6.0)) {
        text.push_str(&format!(
            " The smoothing removes most of that roughness, not all: in the {PROBED} run (residual {:.3} at the start, {:.3} after the last sweep), the rms after the first and after the last sweep is {:.2e} and {:.2e} without smoothing, the chart's curve with R = 4, and {:.2e} and {:.2e} with R = 6.",
            run.residual.0, run.residual.1, none.1, none.2, wide.1, wide.2
        ));
    }
    text.push_str(
        " At λ = 0.5 and 1 the first sweep overshoots: the rms is highest after it and falls as later sweeps settle. \
         The fit to exact projections sharpens towards the torus's indicator in the same way. \
         A lower residual is therefore not better normals; fewer sweeps or a smaller λ are (docs/art.md, \"Smoothing\").",
    );
    text
}
