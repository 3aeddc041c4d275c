//! The "Normals" part of `luz demo`: the speed/accuracy of every estimator on a ball and a
//! torus, and in the full demo the thesis's experiments of `luz bench normals`.

use super::{DemoContext, Figure};
use crate::Context as _;
use crate::chart::{Chart, Series, Style};
use crate::experiments::normals::{Case, FRONTIER_METHODS, measure, method_from_str};
use luz_surface::PhantomKind;

/// The slug of this part (`luz demo --only normals`).
pub const PART: &str = "normals";

/// Figures this part contributes to `luz demo`: ball and torus errors, and the charts.
pub fn demo(ctx: &DemoContext) -> crate::Result<Vec<Figure>> {
    let d = if ctx.quick { 101 } else { 201 };
    let mut figures = Vec::new();
    for kind in [PhantomKind::Ball, PhantomKind::Torus] {
        let case = Case::phantom(kind, d, false)?;
        let name = kind.name();
        let mut series: Vec<Series> = Vec::new();
        let mut numbers = Vec::new();
        for spec in FRONTIER_METHODS {
            let r = measure(&case, method_from_str(spec)?.as_ref(), 1)?;
            let s = r.stats.context("stats")?;
            numbers.push((
                format!("{spec} rms"),
                format!("{:.3e} ({:.3} s)", s.rms, r.seconds),
            ));
            let family = spec.split(':').next().unwrap_or(spec).to_string();
            match series.iter_mut().find(|x| x.label == family) {
                Some(x) => x.points.push((r.seconds, s.rms)),
                None => series.push(Series::new(
                    family,
                    vec![(r.seconds, s.rms)],
                    Style::LineMarkers,
                )),
            }
        }
        let file = format!("normals/speed_accuracy_{name}_{d}.png");
        let stem = ctx.file(&file)?.with_extension("");
        Chart {
            title: format!("speed vs accuracy, {name} D = {d}"),
            x_label: "seconds (normals only)".into(),
            y_label: "rms (theory eq 3.5)".into(),
            x_log: true,
            y_log: true,
            series,
        }
        .write(&stem)?;
        let mut fig = Figure::new(
            "Normals",
            &file,
            &format!("Normal estimators on the D = {d} {name}"),
            &format!(
                "Each point is one estimator: time for the normals alone (one run) against the \
                 rms error of theory eq 3.5 against the analytic normals. Lower left is better. \
                 Points of one family are joined in the order of their parameter: gman for α = 10, \
                 15, 20, 30.25 (the thesis's), 40, 50 and 60 (a from the cubic relation), ii (the \
                 integral invariant) at radius 3, 5 and 7; covariance-blob is the blob-weighted \
                 covariance. One point (GMAN): `luz normals --phantom {name} --size {d} --method \
                 gman --json`."
            ),
            &ctx.remake(PART),
        )
        .number("vertices", case.mesh.vertices.len());
        for (k, v) in numbers {
            fig = fig.number(&k, v);
        }
        figures.push(fig);
    }
    if !ctx.quick {
        figures.extend(bench_figures(ctx)?);
    }
    Ok(figures)
}

/// The thesis experiments at full size (`luz bench normals --quick`: D from 231 to 421 in
/// steps of 38), shown in the full demo.
fn bench_figures(ctx: &DemoContext) -> crate::Result<Vec<Figure>> {
    let out = ctx.file("normals/bench/normals.csv")?;
    let dir = out.parent().context("bench directory")?.to_path_buf();
    let bench = crate::experiments::normals::run(&dir, true, ctx.report)?;
    ctx.report.line(&format!(
        "luz bench normals: {} points in {:.1} s, written to {}",
        bench.points,
        bench.seconds,
        dir.display()
    ));
    let cmd = "luz bench normals --out out/normals/bench --quick";
    let fig = |file: &str, title: &str, caption: &str| {
        Figure::new(
            "Normals",
            &format!("normals/bench/{file}"),
            title,
            caption,
            cmd,
        )
    };
    Ok(vec![
        fig(
            "speed_accuracy_torus.png",
            "Speed/accuracy frontier, D = 401 torus",
            "Seconds for the normals alone (2 cores, best of 3) against rms (theory eq 3.5) for \
             every method and parameter: GMAN for α from 10 to 60, integral invariant at radius \
             3, 5 and 7, the blob-weighted covariance, Sobel and face averaging.",
        ),
        fig(
            "speed_accuracy_ball.png",
            "Speed/accuracy frontier, D = 421 ball",
            "As above on the thesis's D = 421 ball.",
        ),
        fig(
            "ms_vs_alpha.png",
            "GMAN ms against α, D = 421 ball",
            "GMAN's ms (a from the cubic relation) with the Sobel levels as dashed lines; the \
             thesis says α ≈ 30.25 crosses the Sobel+tricubic level.",
        ),
        fig(
            "rms_vs_d_ball.png",
            "rms against D, ball",
            "rms of each estimator for D from 231 to 421, binary and gray-level sources.",
        ),
        fig(
            "rms_vs_d_torus.png",
            "rms against D, torus",
            "rms of each estimator for tori of size D (R = D/3, r = D/6).",
        ),
        fig(
            "time_vs_d_ball.png",
            "Time against D, ball",
            "Seconds for the normals alone against D.",
        ),
        fig(
            "time_vs_d_torus.png",
            "Time against D, torus",
            "Seconds for the normals alone against D.",
        ),
        fig(
            "normals.csv",
            "Every measured point",
            "The CSV behind the charts above.",
        ),
    ])
}
