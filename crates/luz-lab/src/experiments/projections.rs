//! The projection sweep of `luz bench sman --max-size D`: SMAN from exact parallel projections of the torus against
//! D, next to GMAN and Sobel+tricubic from the binary volume on the same tracked surface
//! (docs/theory.md §4 eq 3.5 rms), with the cost of the reconstruction.
//!
//! Each point is the torus of size D (R = D/3, r = D/6, 3 empty voxels around it) seen in
//! `views_for(D)` ≈ 2.5·D parallel views (the D = 201 point: 500 views, the thesis's kind
//! of experiment) on a square detector of unit pixels covering the volume; one SART
//! iteration (one view per block, λ = 0.25: the best SMAN rms per unit time in docs/art.md)
//! from zero, the lattice smoothing R = 4 near the vertices, SMAN normals. Row-action ART
//! (eq 3.8, λ = 0.5, one sweep) runs as well up to `art_max` for comparison. Wall and CPU
//! time (all threads) are kept apart for the projections, the iteration and the residual,
//! so the figures mean something on a shared machine.

use crate::chart::{Chart, Series, Style};
use crate::{Context as _, Progress, Report, Result};
use luz_art::{Coefficients, LinearSystem, Order, ProjectionSystem, Projections, Schedule};
use luz_normals::{Gman, Interpolation, NormalEstimator, Sman, Sobel};
use luz_pipeline::fit::{beam_for, exact_solid, lattice_for};
use luz_pipeline::{Dataset, FitSettings, cpu_seconds, sman_for};
use luz_surface::{Phantom, PhantomKind, QuadMesh};
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// The sizes of the full sweep; `--max-size` keeps those up to it.
pub const SIZES: [usize; 6] = [41, 61, 81, 121, 161, 201];

/// Largest D the sweep accepts (the D = 401 problem needs ≈ 2 GB of projections and days
/// of CPU time on two cores).
pub const MAX_SIZE: usize = 401;

/// Views at size D: 50 · round(D / 20), at least 50 (100 at D = 41, 500 at D = 201).
pub fn views_for(d: usize) -> usize {
    50 * ((d + 10) / 20).max(1)
}

/// The sizes of [`SIZES`] up to `max`, and `max` itself if it is not one of them.
pub fn sizes_up_to(max: usize) -> Result<Vec<usize>> {
    if !(21..=MAX_SIZE).contains(&max) {
        crate::error::bail!("--max-size {max}: must be between 21 and {MAX_SIZE}");
    }
    let mut sizes: Vec<usize> = SIZES.iter().copied().filter(|&d| d <= max).collect();
    if !sizes.contains(&max) {
        sizes.push(max);
    }
    Ok(sizes)
}

/// One reconstruction of the sweep.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Point {
    /// Size D of the torus.
    pub d: usize,
    /// `sart` (one view per block) or `art` (row action, eq 3.8).
    pub solver: &'static str,
    /// Relaxation λ.
    pub lambda: f64,
    /// Views (parallel projections).
    pub views: usize,
    /// Detector side in pixels.
    pub detector: usize,
    /// Rays (equations).
    pub rays: usize,
    /// Blobs (unknowns).
    pub blobs: usize,
    /// Vertices of the tracked surface.
    pub vertices: usize,
    /// Non-zeros of A ([`ProjectionSystem::pair_count`]; from a sample of views above 50).
    pub pairs: u64,
    /// Whether `pairs` is the exact count.
    pub pairs_exact: bool,
    /// Relative residual ‖y − Ac‖/‖y‖ after the iteration.
    pub residual: f64,
    /// SMAN rms (eq 3.5) after smoothing R = 4.
    pub rms: f64,
    /// Mean angle error of SMAN (degrees).
    pub mean_deg: f64,
    /// Largest angle error of SMAN (degrees).
    pub max_deg: f64,
    /// GMAN rms from the binary volume on the same surface.
    pub gman_rms: f64,
    /// Sobel + tricubic rms from the binary volume on the same surface.
    pub sobel_rms: f64,
    /// Wall seconds of the exact projections.
    pub projections_wall: f64,
    /// Wall seconds of the one iteration (residual excluded).
    pub iteration_wall: f64,
    /// CPU seconds (all threads) of the one iteration; `None` where the OS does not say.
    pub iteration_cpu: Option<f64>,
    /// CPU seconds of the residual after it (one forward projection).
    pub residual_cpu: Option<f64>,
    /// Wall seconds of smoothing and SMAN normals.
    pub normals_wall: f64,
    /// Non-zeros of A handled per CPU-second by the iteration (SART touches each twice).
    pub pairs_per_cpu_second: Option<f64>,
    /// Peak resident memory of the process so far (MB).
    pub peak_mb: Option<f64>,
}

/// rms of face-average normals on the D = 401 torus (docs/BENCHMARKS.md, luz-normals):
/// the reference level of the rms chart.
const FACE_AVERAGE_D401_RMS: f64 = 8.24e-2;

/// Peak resident memory of this process in MB, where the OS reports it.
fn peak_mb() -> Option<f64> {
    luz_io::peak_resident_bytes().map(|b| b as f64 / (1 << 20) as f64)
}

/// CPU seconds since `start` (`None` if either reading is missing).
fn cpu_since(start: Option<f64>) -> Option<f64> {
    Some(cpu_seconds()? - start?)
}

/// Reports `done` of `views` views of step `label`, `t` after it started. Where the
/// progress is not drawn (a log file) a line per tenth of the views says it moves.
fn report_progress(report: &dyn Report, label: &str, done: usize, views: usize, t: Instant) {
    report.progress(Progress {
        step: label,
        done: done as u64,
        total: views as u64,
        unit: "views",
    });
    if !report.drawn() {
        let cpu = cpu_seconds().map_or(String::new(), |c| format!(", process CPU {c:.0} s"));
        report.line(&format!(
            "  {label}: {done}/{views} views, {:.0} s{cpu}",
            t.elapsed().as_secs_f64()
        ));
    }
}

/// One SART iteration (blocks of one view, spread order) from the current `c`, run in ten
/// slices of the views for progress: [`ProjectionSystem::block_sweep`] treats its blocks
/// one after another, so the slices give exactly the one-call result.
fn sart_iteration(
    system: &ProjectionSystem,
    lambda: f64,
    c: &mut [f64],
    label: &str,
    report: &dyn Report,
) {
    let blocks = system.view_blocks(Order::Spread, 1);
    let views = blocks.len();
    let t = Instant::now();
    let step = views.div_ceil(10).max(1);
    let mut done = 0;
    for slice in blocks.chunks(step) {
        system.block_sweep(slice, lambda, c);
        done += slice.len();
        report_progress(report, label, done, views, t);
    }
}

/// One row-action ART sweep (eq 3.8, spread order) in ten slices of whole views: the
/// kernel rebuilds its cells when the view changes and writes them back at the end of a
/// call, so the slices give exactly the one-call result.
fn art_iteration(
    system: &ProjectionSystem,
    lambda: f64,
    c: &mut [f64],
    label: &str,
    report: &dyn Report,
) {
    let schedule = system.schedule(Order::Spread);
    let per = system.projections().beam().rays_per_view();
    let views = system.projections().beam().views();
    let view_of = |phase: &Vec<Vec<u32>>| phase.iter().flatten().next().map(|&i| i as usize / per);
    let t = Instant::now();
    let step = views.div_ceil(10).max(1);
    let mut slice: Schedule = Vec::new();
    let (mut in_slice, mut done, mut last) = (0, 0, None);
    for phase in schedule {
        let view = view_of(&phase);
        if view != last {
            if in_slice == step {
                system.art_sweep(&slice, lambda, c);
                done += in_slice;
                report_progress(report, label, done, views, t);
                slice.clear();
                in_slice = 0;
            }
            in_slice += 1;
            last = view;
        }
        slice.push(phase);
    }
    if !slice.is_empty() {
        system.art_sweep(&slice, lambda, c);
        report_progress(report, label, views, views, t);
    }
}

/// rms of `est` on `mesh` of `data`.
fn rms_of(data: &Dataset, mesh: &QuadMesh, est: &dyn NormalEstimator) -> Result<f64> {
    Ok(data.estimate(est, mesh, 1)?.stats.context("phantom")?.rms)
}

/// The sweep over `sizes` (torus), SART at every size and ART up to `art_max`, after the
/// points of `earlier` (read back from earlier runs' CSV files, so that the largest sizes
/// can run on their own); writes `sman_projections.csv`, `.json` and the charts
/// `sman_projections_rms` and `sman_projections_cpu` into `out`, and appends a line per
/// point to `log`.
pub fn sweep(
    out: &Path,
    sizes: &[usize],
    art_max: usize,
    earlier: Vec<Point>,
    log: &mut String,
    report: &dyn Report,
) -> Result<Vec<Point>> {
    crate::paths::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let mut points = earlier;
    points.sort_by_key(|p| (p.d, p.solver != "sart"));
    if !points.is_empty() {
        write_outputs(out, &points)?;
    }
    let blob = Sman::thesis_blob();
    for &d in sizes {
        let views = views_for(d);
        let phantom = Phantom::new(PhantomKind::Torus, d)?;
        let data = Dataset::phantom(&phantom, false)?;
        let mesh = data.track()?.mesh;
        let sobel_rms = rms_of(&data, &mesh, &Sobel::new(Interpolation::Tricubic))?;
        let gman_rms = rms_of(&data, &mesh, &Gman::thesis()?)?;
        let settings = FitSettings::projections(views, 1);
        let beam = beam_for(data.dims(), &settings)?;
        let detector = beam.width();
        let grid = lattice_for(data.dims())?;
        // Projections (f64), coefficients and two per-blob sums (f64), one cell set of
        // the ART kernel (20 bytes a blob) and the view images.
        let needed = 8 * beam.ray_count() as u64 + 44 * grid.len() as u64;
        luz_io::check_memory(&format!("the torus D = {d} from {views} views"), needed)?;
        report.line(&format!(
            "torus D={d}: {views} views of {detector}², {} rays, {} blobs; Sobel {sobel_rms:.3e}, GMAN {gman_rms:.3e}",
            beam.ray_count(),
            grid.len()
        ));
        let solid = exact_solid(&data)?.context("a phantom has an exact solid")?;
        let t = Instant::now();
        let projections = Projections::of_solid(beam, solid.as_ref());
        let projections_wall = t.elapsed().as_secs_f64();
        let system = ProjectionSystem::new(projections, grid, blob)?;
        let (pairs, pairs_exact) = system.pair_count_sampled(50);
        let smoothing = settings.smoothing()?;
        let mut solvers: Vec<(&'static str, f64)> = vec![("sart", 0.25)];
        if d <= art_max {
            solvers.push(("art", settings.params.lambda));
        }
        for (solver, lambda) in solvers {
            let label = format!("torus D={d} {solver} λ={lambda}");
            let mut c = vec![0.0; grid.len()];
            let (t, cpu) = (Instant::now(), cpu_seconds());
            match solver {
                "sart" => sart_iteration(&system, lambda, &mut c, &label, report),
                _ => art_iteration(&system, lambda, &mut c, &label, report),
            }
            let (iteration_wall, iteration_cpu) = (t.elapsed().as_secs_f64(), cpu_since(cpu));
            let cpu = cpu_seconds();
            let residual = luz_art::residual(&system, &c);
            let residual_cpu = cpu_since(cpu);
            let t = Instant::now();
            let coefficients = Coefficients::from_values(grid, blob, c)?;
            let sman = sman_for(&mesh, &coefficients, smoothing.as_ref())?;
            let stats = data.estimate(&sman, &mesh, 1)?.stats.context("phantom")?;
            let normals_wall = t.elapsed().as_secs_f64();
            let p = Point {
                d,
                solver,
                lambda,
                views,
                detector,
                rays: system.measurements().len(),
                blobs: grid.len(),
                vertices: mesh.vertices.len(),
                pairs,
                pairs_exact,
                residual,
                rms: stats.rms,
                mean_deg: stats.mean_deg,
                max_deg: stats.max_deg,
                gman_rms,
                sobel_rms,
                projections_wall,
                iteration_wall,
                iteration_cpu,
                residual_cpu,
                normals_wall,
                pairs_per_cpu_second: iteration_cpu.filter(|&s| s > 0.0).map(|s| pairs as f64 / s),
                peak_mb: peak_mb(),
            };
            let line = describe(&p);
            report.line(&line);
            let _ = writeln!(log, "{line}");
            points.push(p);
            write_outputs(out, &points)?;
        }
    }
    if let Some(line) = ten_minute_problem(&points) {
        report.line(&line);
        let _ = writeln!(log, "{line}");
    }
    Ok(points)
}

/// Largest `sman_projections.csv` read back: a sweep writes one short line per size.
pub const MAX_CSV_BYTES: u64 = 16 << 20;

/// The points of a `sman_projections.csv` written by [`sweep`] (the file of an earlier
/// run); a malformed line is an error naming the file and the line.
pub fn read_points(path: &Path) -> Result<Vec<Point>> {
    let text = luz_io::read_to_string_limited(path, MAX_CSV_BYTES)?;
    let mut points = Vec::new();
    for (n, line) in text.lines().enumerate().skip(1) {
        let bad = || format!("{} line {}: not a sweep point", path.display(), n + 1);
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 23 {
            return Err(crate::LabError::Check(bad()));
        }
        let num = |i: usize| -> Result<f64> {
            let v: f64 = f[i].parse().with_context(bad)?;
            if !v.is_finite() {
                return Err(crate::LabError::Check(bad()));
            }
            Ok(v)
        };
        let int = |i: usize| -> Result<u64> { f[i].parse().with_context(bad) };
        let opt = |i: usize| -> Result<Option<f64>> {
            if f[i].is_empty() {
                Ok(None)
            } else {
                num(i).map(Some)
            }
        };
        points.push(Point {
            d: int(0)? as usize,
            solver: match f[1] {
                "sart" => "sart",
                "art" => "art",
                _ => return Err(crate::LabError::Check(bad())),
            },
            lambda: num(2)?,
            views: int(3)? as usize,
            detector: int(4)? as usize,
            rays: int(5)? as usize,
            blobs: int(6)? as usize,
            vertices: int(7)? as usize,
            pairs: int(8)?,
            pairs_exact: f[9] == "true",
            residual: num(10)?,
            rms: num(11)?,
            mean_deg: num(12)?,
            max_deg: num(13)?,
            gman_rms: num(14)?,
            sobel_rms: num(15)?,
            projections_wall: num(16)?,
            iteration_wall: num(17)?,
            iteration_cpu: opt(18)?,
            residual_cpu: opt(19)?,
            normals_wall: num(20)?,
            pairs_per_cpu_second: opt(21)?,
            peak_mb: opt(22)?,
        });
    }
    Ok(points)
}

/// One log line for a point.
fn describe(p: &Point) -> String {
    let opt = |v: Option<f64>, unit: &str| v.map_or("–".into(), |v| format!("{v:.1}{unit}"));
    format!(
        "torus D={} {} views {} λ={}: SMAN rms {:.4e} (mean {:.2}°, max {:.2}°), GMAN {:.4e}, Sobel+tricubic {:.4e}; residual {:.4e}; {} rays, {} blobs, {:.3e} pairs{}; projections {:.1} s; iteration {:.1} s wall, {} CPU; residual {} CPU; normals {:.2} s; {} M pairs per CPU-second; peak {}",
        p.d,
        p.views,
        p.solver,
        p.lambda,
        p.rms,
        p.mean_deg,
        p.max_deg,
        p.gman_rms,
        p.sobel_rms,
        p.residual,
        p.rays,
        p.blobs,
        p.pairs as f64,
        if p.pairs_exact {
            ""
        } else {
            " (sampled views)"
        },
        p.projections_wall,
        p.iteration_wall,
        opt(p.iteration_cpu, " s"),
        opt(p.residual_cpu, " s"),
        p.normals_wall,
        opt(p.pairs_per_cpu_second.map(|r| r / 1e6), ""),
        opt(p.peak_mb, " MB"),
    )
}

/// The largest torus (views = 2.5·D) one SART iteration does in 10 minutes on 2 cores
/// (1200 CPU-seconds), from the pair rate of the largest point and pairs ∝ views ·
/// (D + 10)³ (the blobs of the lattice around the padded volume) fitted on it.
fn ten_minute_problem(points: &[Point]) -> Option<String> {
    let p = points
        .iter()
        .filter(|p| p.solver == "sart" && p.pairs_per_cpu_second.is_some())
        .max_by_key(|p| p.d)?;
    let rate = p.pairs_per_cpu_second?;
    let budget = rate * 2.0 * 600.0;
    let pairs_at = |d: f64, k: f64| k * 2.5 * d * (d + 10.0).powi(3);
    let k = p.pairs as f64 / pairs_at(p.d as f64, 1.0) * 2.5 * p.d as f64 / p.views as f64;
    // pairs_at grows with d: bisection on [1, 10⁴]
    let (mut lo, mut hi) = (1.0f64, 1e4f64);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if pairs_at(mid, k) > budget {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(format!(
        "10-minute SART iteration on 2 cores (at D={}'s {:.0} M pairs per CPU-second): {:.3e} pairs, the torus D ≈ {:.0} from ≈ {:.0} views",
        p.d,
        rate / 1e6,
        budget,
        lo,
        2.5 * lo
    ))
}

/// The CSV text of `points` (one line per point, the columns [`read_points`] reads).
fn csv_of(points: &[Point]) -> String {
    let mut csv = String::from(
        "d,solver,lambda,views,detector,rays,blobs,vertices,pairs,pairs_exact,residual,sman_rms,sman_mean_deg,sman_max_deg,gman_rms,sobel_tricubic_rms,projections_wall_s,iteration_wall_s,iteration_cpu_s,residual_cpu_s,normals_wall_s,pairs_per_cpu_s,peak_mb\n",
    );
    let opt = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.3}"));
    for p in points {
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{:.6e},{:.6e},{:.4},{:.4},{:.6e},{:.6e},{:.3},{:.3},{},{},{:.3},{},{}",
            p.d,
            p.solver,
            p.lambda,
            p.views,
            p.detector,
            p.rays,
            p.blobs,
            p.vertices,
            p.pairs,
            p.pairs_exact,
            p.residual,
            p.rms,
            p.mean_deg,
            p.max_deg,
            p.gman_rms,
            p.sobel_rms,
            p.projections_wall,
            p.iteration_wall,
            opt(p.iteration_cpu),
            opt(p.residual_cpu),
            p.normals_wall,
            p.pairs_per_cpu_second
                .map_or(String::new(), |r| format!("{r:.0}")),
            opt(p.peak_mb),
        );
    }
    csv
}

/// CSV, JSON and charts of the points so far (rewritten after every point, so a sweep
/// stopped early keeps what it measured).
fn write_outputs(out: &Path, points: &[Point]) -> Result<()> {
    let csv = csv_of(points);
    crate::paths::write(out.join("sman_projections.csv"), csv)?;
    crate::paths::write(
        out.join("sman_projections.json"),
        serde_json::to_string_pretty(points)?,
    )?;
    let mut sizes: Vec<usize> = points.iter().map(|p| p.d).collect();
    sizes.sort_unstable();
    sizes.dedup();
    let first = |f: fn(&Point) -> f64| -> Vec<(f64, f64)> {
        sizes
            .iter()
            .filter_map(|&d| points.iter().find(|p| p.d == d))
            .map(|p| (p.d as f64, f(p)))
            .collect()
    };
    let of = |solver: &str, f: fn(&Point) -> Option<f64>| -> Vec<(f64, f64)> {
        let mut xy: Vec<(f64, f64)> = points
            .iter()
            .filter(|p| p.solver == solver)
            .filter_map(|p| Some((p.d as f64, f(p)?)))
            .collect();
        xy.sort_by(|a, b| a.0.total_cmp(&b.0));
        xy
    };
    let mut rms = vec![
        Series::new(
            "Sobel+tricubic (binary)",
            first(|p| p.sobel_rms),
            Style::LineMarkers,
        ),
        Series::new("GMAN (binary)", first(|p| p.gman_rms), Style::LineMarkers),
        Series::new(
            "SMAN, 1 SART iteration λ=0.25",
            of("sart", |p| Some(p.rms)),
            Style::LineMarkers,
        ),
    ];
    let art = of("art", |p| Some(p.rms));
    if !art.is_empty() {
        rms.push(Series::new(
            "SMAN, 1 ART sweep λ=0.5",
            art,
            Style::LineMarkers,
        ));
    }
    // The naive normal for scale (docs/BENCHMARKS.md, luz-normals): it also keeps the
    // curves below the legend.
    rms.push(Series::new(
        "face average (binary), D=401: 8.24e-2",
        vec![(
            sizes.first().map_or(0.0, |&d| d as f64),
            FACE_AVERAGE_D401_RMS,
        )],
        Style::Level,
    ));
    Chart {
        title: "Torus from ≈2.5·D exact projections: normal rms vs D".into(),
        x_label: "D (voxels along a diameter); views 50·round(D/20)".into(),
        y_label: "rms (eq 3.5)".into(),
        x_log: false,
        y_log: true,
        series: rms,
    }
    .write(&out.join("sman_projections_rms"))?;
    let mut cpu = vec![Series::new(
        "SART iteration",
        of("sart", |p| p.iteration_cpu),
        Style::LineMarkers,
    )];
    let art = of("art", |p| p.iteration_cpu);
    if !art.is_empty() {
        cpu.push(Series::new("ART sweep", art, Style::LineMarkers));
    }
    cpu.push(Series::new(
        "10 minutes on 2 cores (1200 CPU-s)",
        vec![(sizes.first().map_or(0.0, |&d| d as f64), 1200.0)],
        Style::Level,
    ));
    Chart {
        title: "Torus from ≈2.5·D exact projections: CPU seconds per iteration".into(),
        x_label: "D (voxels along a diameter)".into(),
        y_label: "CPU seconds (all threads)".into(),
        x_log: false,
        y_log: true,
        series: cpu,
    }
    .write(&out.join("sman_projections_cpu"))?;
    Ok(())
}
