//! The experiments of `luz bench sman`: SMAN rms vs D against GMAN and Sobel+tricubic, and ART convergence
//! (residual and SMAN rms per iteration for several λ and equation orders), with charts.
//! The demo's "ART and SMAN" part runs the same experiments at small sizes.

use crate::chart::{Chart, Series, Style};
use crate::experiments::projections;
use crate::{Context as _, Progress, Report, Result};
use luz_art::{Coefficients, Order};
use luz_normals::{Gman, Interpolation, NormalEstimator, Sman, Sobel};
use luz_pipeline::fit::lattice_for;
use luz_pipeline::{Dataset, FitSettings, FitSource, fit, sman_for};
use luz_surface::{Phantom, PhantomKind, QuadMesh};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What `luz bench sman` runs.
#[derive(Debug, Clone, Default)]
pub struct SmanBench {
    /// Directory for charts, CSV and logs.
    pub out: PathBuf,
    /// Coarser sweeps for a quick look (the projection sweep stops at D = 41).
    pub quick: bool,
    /// Largest D of the sweep from projections (sizes 41, 61, 81, 121, 161, 201 up to it;
    /// default 41 when quick, else 121).
    pub max_size: Option<usize>,
    /// Smallest D of the sweep from projections (default 0).
    pub min_size: Option<usize>,
    /// Row-action ART runs next to SART in the projection sweep up to this D (default 121).
    pub art_max_size: Option<usize>,
    /// Directories of earlier projection sweeps whose [`CSV`] points are charted with this
    /// one's.
    pub with: Vec<PathBuf>,
    /// The parts to run; all when empty.
    pub only: Vec<Part>,
}

/// The parts of `luz bench sman`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    /// ART convergence: residual and SMAN rms per iteration.
    Convergence,
    /// SMAN from voxels (binary and gray) and projections (25 ART sweeps) against GMAN
    /// and Sobel+tricubic, ball and torus.
    Voxels,
    /// SMAN from projections of the torus against D.
    Projections,
}

impl SmanBench {
    /// Whether `part` runs.
    pub fn wants(&self, part: Part) -> bool {
        self.only.is_empty() || self.only.contains(&part)
    }
}

/// One point of the rms-vs-D sweep.
pub struct Point {
    /// `ball` or `torus`.
    pub shape: &'static str,
    /// Size D.
    pub d: usize,
    /// Method label.
    pub method: String,
    /// rms of theory eq 3.5.
    pub rms: f64,
    /// Seconds of the normal computation (SMAN: smoothing + normals).
    pub seconds: f64,
}

/// The rms and seconds of `estimator` on `mesh` of `data`.
fn rms_of(data: &Dataset, mesh: &QuadMesh, est: &dyn NormalEstimator) -> Result<(f64, f64)> {
    let run = data.estimate(est, mesh, 1)?;
    Ok((run.stats.context("phantom")?.rms, run.seconds))
}

/// SMAN of `mesh` from a fit of `data` by `settings`: (rms, seconds of smoothing and normals,
/// seconds per iteration, equations, unknowns).
fn sman_rms(
    data: &Dataset,
    mesh: &QuadMesh,
    settings: &FitSettings,
) -> Result<(f64, f64, f64, usize, usize)> {
    let o = fit(data, settings, |_, _| {})?;
    let t = Instant::now();
    let sman = sman_for(mesh, &o.coefficients, o.smoothing.as_ref())?;
    let smoothing_seconds = t.elapsed().as_secs_f64();
    let (rms, s) = rms_of(data, mesh, &sman)?;
    let per_it = o.report.seconds / o.report.iterations.max(1) as f64;
    Ok((rms, smoothing_seconds + s, per_it, o.equations, o.active))
}

/// rms vs D for Sobel+tricubic, GMAN and SMAN (binary voxels, gray voxels, projections).
pub fn sweep(
    out: &Path,
    sizes: &[usize],
    projection_sizes: &[usize],
    views: usize,
    iterations: usize,
    log: &mut String,
    report: &dyn Report,
) -> Result<Vec<Point>> {
    crate::paths::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let mut points = Vec::new();
    for kind in [PhantomKind::Ball, PhantomKind::Torus] {
        let name = kind.name();
        for &d in sizes {
            let phantom = Phantom::new(kind, d)?;
            let binary = Dataset::phantom(&phantom, false)?;
            let gray = Dataset::phantom(&phantom, true)?;
            let mesh = binary.track()?.mesh;
            let mut push = |method: &str, rms: f64, seconds: f64, log: &mut String| {
                let _ = writeln!(log, "{name} D={d} {method}: rms {rms:.4e} ({seconds:.3} s)");
                report.line(&format!(
                    "{name} D={d} {method}: rms {rms:.4e} ({seconds:.3} s)"
                ));
                points.push(Point {
                    shape: name,
                    d,
                    method: method.into(),
                    rms,
                    seconds,
                });
            };
            let (r, s) = rms_of(&binary, &mesh, &Sobel::new(Interpolation::Tricubic))?;
            push("sobel-tricubic", r, s, log);
            let (r, s) = rms_of(&binary, &mesh, &Gman::thesis()?)?;
            push("gman", r, s, log);
            for (label, data) in [("sman-binary-voxels", &binary), ("sman-gray-voxels", &gray)] {
                let settings = FitSettings::voxels(FitSettings::DEFAULT_BAND, iterations);
                let (rms, s, per_it, equations, active) = sman_rms(data, &mesh, &settings)?;
                let _ = writeln!(
                    log,
                    "  {label}: {equations} equations, {active} unknowns, {per_it:.3} s per ART iteration"
                );
                push(label, rms, s, log);
            }
            if projection_sizes.contains(&d) {
                let settings = FitSettings::projections(views, iterations);
                let (rms, s, per_it, equations, active) = sman_rms(&binary, &mesh, &settings)?;
                let _ = writeln!(
                    log,
                    "  sman-projections: {views} views, {equations} rays, {active} unknowns, {per_it:.3} s per ART iteration"
                );
                push("sman-projections", rms, s, log);
            }
        }
    }
    let mut csv = String::from("shape,d,method,rms,seconds\n");
    for p in &points {
        let _ = writeln!(
            csv,
            "{},{},{},{:.6e},{:.6}",
            p.shape, p.d, p.method, p.rms, p.seconds
        );
    }
    crate::paths::write(out.join("sman_rms_vs_d.csv"), csv)?;
    for shape in ["ball", "torus"] {
        let mut methods: Vec<String> = points.iter().map(|p| p.method.clone()).collect();
        methods.sort();
        methods.dedup();
        let series = methods
            .iter()
            .map(|m| {
                let pts = points
                    .iter()
                    .filter(|p| p.shape == shape && &p.method == m)
                    .map(|p| (p.d as f64, p.rms))
                    .collect();
                Series::new(m.clone(), pts, Style::LineMarkers)
            })
            .collect();
        Chart {
            title: format!("Normal rms vs D, {shape}: SMAN vs GMAN vs Sobel+tricubic"),
            x_label: "D (voxels along a diameter)".into(),
            y_label: "rms (eq 3.5)".into(),
            x_log: false,
            y_log: true,
            series,
        }
        .write(&out.join(format!("sman_rms_vs_d_{shape}")))?;
    }
    Ok(points)
}

/// The label of the convergence run that [`Convergence::smoothing`] looks into: the
/// thesis's voxel fit (λ = 0.1, spread order).
pub const PROBED: &str = "voxels λ=0.1";

/// Smoothing radii (0 = none) through which [`convergence`] also measures the [`PROBED`]
/// run; the chart's curves use the default radius.
const PROBE_RADII: [f64; 2] = [0.0, 6.0];

/// What [`convergence`] measured besides its charts.
#[derive(Debug, Clone, Default)]
pub struct Convergence {
    /// Each run's label and its SMAN rms after the last iteration.
    pub finals: Vec<(String, f64)>,
    /// The [`PROBED`] run with other smoothing before SMAN than the default: (radius, rms
    /// after the first iteration, rms after the last), radius 0 for none.
    pub smoothing: Vec<(f64, f64, f64)>,
    /// The [`PROBED`] run's relative residual at the start and after the last iteration.
    pub residual: (f64, f64),
}

/// The runs of [`convergence`]: voxel fits for several λ and, at λ = 0.1, equation orders;
/// fits to 60 projections (`quick`: in the spread order only, the costliest runs).
fn convergence_cases(iterations: usize, quick: bool) -> Vec<(String, FitSettings)> {
    let mut cases: Vec<(String, FitSettings)> = Vec::new();
    for lambda in [0.05, 0.1, 0.5, 1.0] {
        let mut s = FitSettings::voxels(FitSettings::DEFAULT_BAND, iterations);
        s.params.lambda = lambda;
        cases.push((format!("voxels λ={lambda}"), s));
    }
    for order in [Order::Sequential, Order::Random { seed: 1 }] {
        let mut s = FitSettings::voxels(FitSettings::DEFAULT_BAND, iterations);
        s.params.order = order;
        cases.push((format!("voxels λ=0.1 {order}"), s));
    }
    let projection_orders: &[Order] = if quick {
        &[Order::Spread]
    } else {
        &[Order::Sequential, Order::Random { seed: 1 }, Order::Spread]
    };
    for &order in projection_orders {
        let mut s = FitSettings::projections(60, iterations);
        s.params.order = order;
        cases.push((format!("projections λ=0.5 {order}"), s));
    }
    cases
}

/// ART convergence on a torus: residual and SMAN rms vs iteration for several λ and orders
/// (`quick`: projections in the spread order only, the costliest runs).
pub fn convergence(
    out: &Path,
    d: usize,
    iterations: usize,
    quick: bool,
    log: &mut String,
    report: &dyn Report,
) -> Result<Convergence> {
    crate::paths::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let phantom = Phantom::new(PhantomKind::Torus, d)?;
    let gray = Dataset::phantom(&phantom, true)?;
    let binary = Dataset::phantom(&phantom, false)?;
    let mesh = binary.track()?.mesh;
    let mut residual = Vec::new();
    let mut rms = Vec::new();
    let cases = convergence_cases(iterations, quick);
    let grid = lattice_for(gray.dims())?;
    let blob = Sman::thesis_blob();
    let mut result = Convergence::default();
    for (label, s) in cases {
        let data = if s.source == FitSource::Projections {
            &binary
        } else {
            &gray
        };
        let mut curve = Vec::new();
        let k = s.smoothing()?;
        // The probed run is also measured through other radii, after its first and last
        // iteration (rms per radius, in the order of PROBE_RADII).
        let probes = if label == PROBED {
            PROBE_RADII
                .iter()
                .map(|&r| FitSettings { smooth: r, ..s }.smoothing())
                .collect::<std::result::Result<Vec<_>, _>>()?
        } else {
            Vec::new()
        };
        let mut probed: Vec<(usize, Vec<f64>)> = Vec::new();
        let o = fit(data, &s, |it, c| {
            let coeffs = Coefficients::from_values(grid, blob, c.to_vec()).ok();
            let rms_with = |k: Option<&luz_art::Smoothing>| {
                coeffs
                    .as_ref()
                    .and_then(|coeffs| sman_for(&mesh, coeffs, k).ok())
                    .and_then(|sman| rms_of(data, &mesh, &sman).ok())
                    .map(|(r, _)| r)
            };
            if let Some(r) = rms_with(k.as_ref()) {
                curve.push((it as f64, r));
            }
            if !probes.is_empty() && (it == 1 || it == iterations) {
                let rms = probes
                    .iter()
                    .map(|p| rms_with(p.as_ref()).unwrap_or(f64::NAN))
                    .collect();
                probed.push((it, rms));
            }
            report.progress(Progress {
                step: &label,
                done: it as u64,
                total: iterations as u64,
                unit: "iterations",
            });
        })?;
        let mut res = vec![(0.0, o.report.initial_residual)];
        res.extend(
            o.report
                .residuals
                .iter()
                .enumerate()
                .map(|(i, r)| ((i + 1) as f64, *r)),
        );
        let last = curve.last().map_or(f64::NAN, |c| c.1);
        let _ = writeln!(
            log,
            "convergence torus D={d} {label}: residual {:.4e} → {:.4e}, SMAN rms {last:.4e}",
            o.report.initial_residual,
            o.report.residuals.last().copied().unwrap_or(f64::NAN)
        );
        if label == PROBED {
            let first = probed.iter().find(|p| p.0 == 1).map(|p| p.1.clone());
            let final_ = probed
                .iter()
                .find(|p| p.0 == iterations)
                .map(|p| p.1.clone());
            if let (Some(a), Some(b)) = (first, final_) {
                result.smoothing = PROBE_RADII
                    .iter()
                    .zip(a.iter().zip(&b))
                    .map(|(&r, (&a, &b))| (r, a, b))
                    .collect();
            }
            result.residual = (
                o.report.initial_residual,
                o.report.residuals.last().copied().unwrap_or(f64::NAN),
            );
        }
        result.finals.push((label.clone(), last));
        residual.push(Series::new(label.clone(), res, Style::Line));
        rms.push(Series::new(label, curve, Style::Line));
    }
    write_convergence_charts(out, d, residual, rms)?;
    Ok(result)
}

/// The two charts of [`convergence`]: the residual and the SMAN rms of every run.
fn write_convergence_charts(
    out: &Path,
    d: usize,
    residual: Vec<Series>,
    rms: Vec<Series>,
) -> Result<()> {
    Chart {
        title: format!("ART convergence, torus D={d}: relative residual"),
        x_label: "iteration".into(),
        y_label: "‖y − Ac‖ / ‖y‖".into(),
        x_log: false,
        y_log: true,
        series: residual,
    }
    .write(&out.join("art_convergence_residual"))?;
    Chart {
        title: format!("ART convergence, torus D={d}: SMAN normal rms"),
        x_label: "iteration".into(),
        y_label: "rms (eq 3.5)".into(),
        x_log: false,
        y_log: true,
        series: rms,
    }
    .write(&out.join("art_convergence_rms"))?;
    Ok(())
}

/// The CSV of the projection sweep, in `out` and in each `with` directory.
pub const CSV: &str = "sman_projections.csv";

/// Runs the parts of `bench` and returns the log (also written to `sman_bench.txt`). The
/// points of `bench.with` are read before any work starts.
pub fn run(bench: &SmanBench, report: &dyn Report) -> Result<String> {
    let mut earlier = Vec::new();
    if bench.wants(Part::Projections) {
        for dir in &bench.with {
            earlier.extend(projections::read_points(&dir.join(CSV))?);
        }
    }
    let max_size = bench.max_size.unwrap_or(if bench.quick { 41 } else { 121 });
    let min_size = bench.min_size.unwrap_or(0);
    let projection_sizes: Vec<usize> = projections::sizes_up_to(max_size)?
        .into_iter()
        .filter(|&d| d >= min_size)
        .collect();
    crate::error::ensure!(
        !bench.wants(Part::Projections) || !projection_sizes.is_empty(),
        "--min-size {min_size} --max-size {max_size}: no size of the projection sweep lies between them"
    );
    crate::paths::create_dir_all(&bench.out)
        .with_context(|| format!("creating {}", bench.out.display()))?;
    let mut log = String::new();
    let (sizes, proj, views, conv): (Vec<usize>, Vec<usize>, usize, usize) = if bench.quick {
        (vec![41, 61, 81], vec![41, 61], 100, 31)
    } else {
        (vec![231, 281, 331, 381, 421], vec![], 200, 61)
    };
    if bench.wants(Part::Convergence) {
        convergence(&bench.out, conv, 25, false, &mut log, report)?;
    }
    if bench.wants(Part::Voxels) {
        sweep(&bench.out, &sizes, &proj, views, 25, &mut log, report)?;
    }
    if bench.wants(Part::Projections) {
        projections::sweep(
            &bench.out,
            &projection_sizes,
            bench.art_max_size.unwrap_or(121),
            earlier,
            &mut log,
            report,
        )?;
    }
    crate::paths::write(bench.out.join("sman_bench.txt"), &log)?;
    Ok(log)
}
