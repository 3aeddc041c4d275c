//! The thesis's normal experiments of `luz bench normals` (docs/theory.md §4) — ms vs α, rms and time
//! vs D, the speed/accuracy frontier and the shipped real volumes — with charts and a CSV of
//! every point.

use crate::chart::{Chart, Series, Style};
use crate::{Context as _, Report, Result};
use luz_normals::{ErrorStats, Gman, NormalEstimator, THESIS_ALPHA};
use luz_pipeline::{Dataset, Estimate, Method};
use luz_surface::{Phantom, PhantomKind, QuadMesh};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A tracked surface ready for the estimators.
pub struct Case {
    /// The volumes and, for phantoms, the solid.
    pub data: Dataset,
    /// The tracked surface.
    pub mesh: QuadMesh,
    /// Seconds spent tracking.
    pub track_seconds: f64,
}

impl Case {
    /// Tracks `data`.
    pub fn of(data: Dataset) -> Result<Self> {
        let t = data.track()?;
        Ok(Case {
            data,
            mesh: t.mesh,
            track_seconds: t.seconds,
        })
    }

    /// The phantom `kind` of size `d` (default tube and margin), gray levels on request.
    pub fn phantom(kind: PhantomKind, d: usize, gray: bool) -> Result<Self> {
        Case::of(Dataset::phantom(&Phantom::new(kind, d)?, gray)?)
    }
}

/// The estimator of a method name.
pub fn method_from_str(spec: &str) -> Result<Box<dyn NormalEstimator>> {
    Ok(Method::parse(spec, "method")?.estimator()?)
}

/// Runs `estimator` on `case` `repeat` times (best time) and measures its error.
pub fn measure(case: &Case, estimator: &dyn NormalEstimator, repeat: usize) -> Result<Estimate> {
    Ok(case.data.estimate(estimator, &case.mesh, repeat)?)
}

/// Methods of the rms-vs-D and time-vs-D sweeps (one line each). Add entries to extend.
pub const SWEEP_METHODS: &[&str] = &[
    "face-average",
    "sobel-trilinear",
    "sobel-tricubic",
    "sobel-bspline",
    "gman",
    "ii",
];

/// Points of the speed/accuracy chart: every method and parameter setting. Add entries to
/// extend; points with the same name before ':' form one series.
pub const FRONTIER_METHODS: &[&str] = &[
    "face-average",
    "sobel-trilinear",
    "sobel-tricubic",
    "sobel-bspline",
    "gman:10",
    "gman:15",
    "gman:20",
    "gman",
    "gman:40",
    "gman:50",
    "gman:60",
    "ii:3",
    "ii:5",
    "ii:7",
    "covariance-blob",
];

/// One CSV row.
struct Point {
    experiment: &'static str,
    shape: &'static str,
    size: usize,
    source: &'static str,
    method: String,
    vertices: usize,
    stats: ErrorStats,
    seconds: f64,
    cpu_seconds: f64,
    fallbacks: usize,
}

impl Point {
    fn new(
        experiment: &'static str,
        shape: PhantomKind,
        size: usize,
        case: &Case,
        spec: &str,
        run: &Estimate,
    ) -> Result<Self> {
        Ok(Point {
            experiment,
            shape: shape.name(),
            size,
            source: if case.data.gray.is_some() {
                "gray"
            } else {
                "binary"
            },
            method: spec.to_string(),
            vertices: case.mesh.vertices.len(),
            stats: run.stats.context("phantom without statistics")?,
            seconds: run.seconds,
            cpu_seconds: run.cpu_seconds.unwrap_or(f64::NAN),
            fallbacks: run.normals.fallbacks,
        })
    }
}

fn write_csv(path: &Path, points: &[Point]) -> Result<()> {
    let mut s = String::from(
        "experiment,shape,size,source,method,vertices,ms,rms,mean_deg,p50_deg,p95_deg,p99_deg,max_deg,seconds,cpu_seconds,fallbacks\n",
    );
    for p in points {
        let e = &p.stats;
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{:.6e},{:.6e},{:.5},{:.5},{:.5},{:.5},{:.5},{:.6},{:.6},{}",
            p.experiment,
            p.shape,
            p.size,
            p.source,
            p.method,
            p.vertices,
            e.ms,
            e.rms,
            e.mean_deg,
            e.p50_deg,
            e.p95_deg,
            e.p99_deg,
            e.max_deg,
            p.seconds,
            p.cpu_seconds,
            p.fallbacks
        );
    }
    crate::paths::write(path, s).with_context(|| format!("writing {}", path.display()))
}

/// Sizes of the D sweeps: 231…421 step 5 (quick: step 38).
fn sweep_sizes(quick: bool) -> Vec<usize> {
    (231..=421).step_by(if quick { 38 } else { 5 }).collect()
}

/// The α values of the ms-vs-α sweep.
fn alphas(quick: bool) -> Vec<f64> {
    let step = if quick { 10.0 } else { 5.0 };
    let mut v: Vec<f64> = (0..)
        .map(|i| 10.0 + step * f64::from(i))
        .take_while(|a| *a <= 90.0 + 1e-9)
        .collect();
    v.push(THESIS_ALPHA);
    v.sort_by(f64::total_cmp);
    v
}

/// Everything `luz bench normals` measures, with the charts made from it.
struct Bench<'a> {
    out: PathBuf,
    quick: bool,
    points: Vec<Point>,
    log: String,
    report: &'a dyn Report,
}

impl Bench<'_> {
    fn say(&mut self, line: String) {
        self.report.line(&line);
        self.log.push_str(&line);
        self.log.push('\n');
    }

    /// The thesis's reference numbers on the D = 421 ball, binary and gray.
    fn thesis(&mut self) -> Result<()> {
        let d = 421;
        for gray in [false, true] {
            let case = Case::phantom(PhantomKind::Ball, d, gray)?;
            let src = if gray { "gray" } else { "binary" };
            self.say(format!(
                "D = {d} ball ({src}): {} vertices, tracked in {:.3} s",
                case.mesh.vertices.len(),
                case.track_seconds
            ));
            for spec in SWEEP_METHODS {
                let r = measure(&case, method_from_str(spec)?.as_ref(), 1)?;
                let s = r.stats.context("stats")?;
                self.say(format!(
                    "  {spec:16} ms {:.5e} rms {:.5e} mean {:.3}° p95 {:.3}° max {:.3}° ({:.3} s)",
                    s.ms, s.rms, s.mean_deg, s.p95_deg, s.max_deg, r.seconds
                ));
                self.points
                    .push(Point::new("thesis", PhantomKind::Ball, d, &case, spec, &r)?);
            }
        }
        Ok(())
    }

    /// The real volumes shipped in `data/`, at their documented thresholds. They have no
    /// analytic normals, so every method, from the binary volume and from the gray levels,
    /// is compared with GMAN from the gray levels — the most accurate method on the gray
    /// phantoms (rms ≈ 1.2e-4, mean 0.4°, D = 231…421) — and timed; fallbacks are counted.
    fn real_volumes(&mut self) -> Result<()> {
        let data = crate::paths::data_dir();
        let volumes = [
            ("tooth_103x94x161_uint8.raw", 120.0),
            ("neghip_64x64x64_uint8.raw", 88.0),
            ("headsq_64x64x93_int16.raw", 500.0),
            ("headsq_64x64x93_int16.raw", 1150.0),
        ];
        let mut csv = String::from(
            "volume,threshold,vertices,method,source,mean_deg,p95_deg,max_deg,seconds,fallbacks\n",
        );
        for (file, threshold) in volumes {
            let path = data.join(file);
            let v = luz_surface::read_volume(&path)
                .with_context(|| format!("reading {}", path.display()))?;
            let gray = Case::of(Dataset::volume(file, &v, Some(threshold))?)?;
            let plain = Case::of(Dataset {
                gray: None,
                ..Dataset::volume(file, &v, Some(threshold))?
            })?;
            let reference = measure(&gray, &Gman::thesis()?, 1)?.normals.normals;
            self.say(format!(
                "{file} at threshold {threshold}: {} vertices, tracked in {:.3} s; angles to GMAN from the gray levels",
                gray.mesh.vertices.len(),
                gray.track_seconds
            ));
            for spec in SWEEP_METHODS {
                for (src, case) in [("binary", &plain), ("gray", &gray)] {
                    let r = measure(case, method_from_str(spec)?.as_ref(), 1)?;
                    let s = ErrorStats::compare(&r.normals.normals, &reference)?;
                    self.say(format!(
                        "  {spec:16} {src:6} mean {:6.3}° p95 {:6.3}° max {:7.3}° ({:.3} s, {} fallbacks)",
                        s.mean_deg, s.p95_deg, s.max_deg, r.seconds, r.normals.fallbacks
                    ));
                    let _ = writeln!(
                        csv,
                        "{file},{threshold},{},{spec},{src},{:.4},{:.4},{:.4},{:.6},{}",
                        case.mesh.vertices.len(),
                        s.mean_deg,
                        s.p95_deg,
                        s.max_deg,
                        r.seconds,
                        r.normals.fallbacks
                    );
                }
            }
        }
        crate::paths::write(self.out.join("real_volumes.csv"), csv)?;
        Ok(())
    }

    /// GMAN ms against α on the D = 421 ball, with the Sobel levels.
    fn ms_vs_alpha(&mut self) -> Result<()> {
        let d = 421;
        let mut chart = Chart {
            title: format!("GMAN ms vs α, D = {d} ball (a from the cubic relation)"),
            x_label: "α".into(),
            y_label: "ms (theory eq 3.5)".into(),
            x_log: false,
            y_log: true,
            series: Vec::new(),
        };
        for gray in [false, true] {
            let case = Case::phantom(PhantomKind::Ball, d, gray)?;
            let src = if gray { "gray" } else { "binary" };
            let mut pts = Vec::new();
            for alpha in alphas(self.quick) {
                let spec = format!("gman:{alpha}");
                let r = measure(&case, method_from_str(&spec)?.as_ref(), 1)?;
                let s = r.stats.context("stats")?;
                pts.push((alpha, s.ms));
                self.say(format!(
                    "  α {alpha:7.4} ({src}) ms {:.5e} ({:.3} s)",
                    s.ms, r.seconds
                ));
                self.points.push(Point::new(
                    "ms_vs_alpha",
                    PhantomKind::Ball,
                    d,
                    &case,
                    &spec,
                    &r,
                )?);
            }
            chart.series.push(Series::new(
                format!("GMAN ({src})"),
                pts,
                Style::LineMarkers,
            ));
            if !gray {
                for spec in ["sobel-trilinear", "sobel-tricubic", "sobel-bspline"] {
                    let r = measure(&case, method_from_str(spec)?.as_ref(), 1)?;
                    let s = r.stats.context("stats")?;
                    chart.series.push(Series::new(
                        format!("{spec} ({src})"),
                        vec![(10.0, s.ms), (90.0, s.ms)],
                        Style::Level,
                    ));
                }
            }
        }
        chart.write(&self.out.join("ms_vs_alpha"))
    }

    /// rms and time against D for ball and torus.
    fn sweeps(&mut self) -> Result<()> {
        for kind in [PhantomKind::Ball, PhantomKind::Torus] {
            let mut rms: Vec<Vec<(f64, f64)>> = vec![Vec::new(); SWEEP_METHODS.len() + 2];
            let mut time: Vec<Vec<(f64, f64)>> = vec![Vec::new(); SWEEP_METHODS.len() + 2];
            let sizes = sweep_sizes(self.quick);
            for (k, &d) in sizes.iter().enumerate() {
                let case = Case::phantom(kind, d, false)?;
                let mut line = format!(
                    "{} D = {d}: {} vertices",
                    kind.name(),
                    case.mesh.vertices.len()
                );
                for (m, spec) in SWEEP_METHODS.iter().enumerate() {
                    let r = measure(&case, method_from_str(spec)?.as_ref(), 1)?;
                    let s = r.stats.context("stats")?;
                    rms[m].push((d as f64, s.rms));
                    time[m].push((d as f64, r.seconds));
                    let _ = write!(line, " | {spec} {:.3e} {:.3}s", s.rms, r.seconds);
                    self.points
                        .push(Point::new("sweep", kind, d, &case, spec, &r)?);
                }
                self.say(line);
                // Gray-level sources at every fourth size (every size when quick).
                if self.quick || k % 4 == 0 || d == 421 {
                    let case = Case::phantom(kind, d, true)?;
                    for (j, spec) in ["sobel-tricubic", "gman"].iter().enumerate() {
                        let r = measure(&case, method_from_str(spec)?.as_ref(), 1)?;
                        let s = r.stats.context("stats")?;
                        rms[SWEEP_METHODS.len() + j].push((d as f64, s.rms));
                        time[SWEEP_METHODS.len() + j].push((d as f64, r.seconds));
                        self.say(format!(
                            "   gray {spec} rms {:.3e} {:.3}s",
                            s.rms, r.seconds
                        ));
                        self.points
                            .push(Point::new("sweep", kind, d, &case, spec, &r)?);
                    }
                }
            }
            let labels: Vec<String> = SWEEP_METHODS
                .iter()
                .map(|s| s.to_string())
                .chain([
                    "sobel-tricubic (gray)".to_string(),
                    "gman (gray)".to_string(),
                ])
                .collect();
            let name = kind.name();
            let mk = |title: String, y: &str, data: &[Vec<(f64, f64)>]| Chart {
                title,
                x_label: "D (voxels along the diameter)".into(),
                y_label: y.into(),
                x_log: false,
                y_log: true,
                series: labels
                    .iter()
                    .zip(data)
                    .map(|(l, p)| Series::new(l.clone(), p.clone(), Style::LineMarkers))
                    .collect(),
            };
            mk(format!("rms vs D, {name}"), "rms (theory eq 3.5)", &rms)
                .write(&self.out.join(format!("rms_vs_d_{name}")))?;
            mk(
                format!("normal computation time vs D, {name}"),
                "seconds",
                &time,
            )
            .write(&self.out.join(format!("time_vs_d_{name}")))?;
        }
        Ok(())
    }

    /// Seconds against rms for every method and setting: the headline chart.
    fn frontier(&mut self) -> Result<()> {
        for (kind, d) in [(PhantomKind::Torus, 401), (PhantomKind::Ball, 421)] {
            let case = Case::phantom(kind, d, false)?;
            let name = kind.name();
            self.say(format!(
                "speed/accuracy, {name} D = {d}: {} vertices, tracked in {:.3} s",
                case.mesh.vertices.len(),
                case.track_seconds
            ));
            let mut series: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
            for spec in FRONTIER_METHODS {
                let r = measure(&case, method_from_str(spec)?.as_ref(), 3)?;
                let s = r.stats.context("stats")?;
                self.say(format!(
                    "  {spec:16} rms {:.4e} mean {:.3}° {:.4} s wall, {:.4} s cpu ({:.2} M vertices/s wall)",
                    s.rms,
                    s.mean_deg,
                    r.seconds,
                    r.cpu_seconds.unwrap_or(f64::NAN),
                    case.mesh.vertices.len() as f64 / r.seconds / 1e6
                ));
                self.points
                    .push(Point::new("frontier", kind, d, &case, spec, &r)?);
                let family = spec.split(':').next().unwrap_or(spec).to_string();
                match series.iter_mut().find(|(f, _)| *f == family) {
                    Some((_, p)) => p.push((r.seconds, s.rms)),
                    None => series.push((family, vec![(r.seconds, s.rms)])),
                }
            }
            Chart {
                title: format!("speed vs accuracy, {name} D = {d} (2 cores)"),
                x_label: "seconds (normals only, best of 3)".into(),
                y_label: "rms (theory eq 3.5)".into(),
                x_log: true,
                y_log: true,
                series: series
                    .into_iter()
                    .map(|(f, p)| {
                        let style = if p.len() > 1 {
                            Style::LineMarkers
                        } else {
                            Style::Markers
                        };
                        Series::new(f, p, style)
                    })
                    .collect(),
            }
            .write(&self.out.join(format!("speed_accuracy_{name}")))?;
        }
        Ok(())
    }
}

/// What [`run`] measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NormalsBench {
    /// Points written to `normals.csv`.
    pub points: usize,
    /// Wall seconds of the whole run.
    pub seconds: f64,
}

/// Runs every experiment of `luz bench normals` (`quick`: coarser sweeps) and writes the
/// charts, `normals.csv`, `real_volumes.csv` and the log `normals.txt` into `out`; each
/// log line also goes to `report`.
pub fn run(out: &Path, quick: bool, report: &dyn Report) -> Result<NormalsBench> {
    crate::paths::create_dir_all(out)?;
    let mut b = Bench {
        out: out.to_path_buf(),
        quick,
        points: Vec::new(),
        log: String::new(),
        report,
    };
    let started = Instant::now();
    b.thesis()?;
    b.frontier()?;
    b.ms_vs_alpha()?;
    b.sweeps()?;
    b.real_volumes()?;
    write_csv(&out.join("normals.csv"), &b.points)?;
    crate::paths::write(out.join("normals.txt"), &b.log)?;
    Ok(NormalsBench {
        points: b.points.len(),
        seconds: started.elapsed().as_secs_f64(),
    })
}
