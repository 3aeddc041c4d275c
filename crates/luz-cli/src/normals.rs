//! `luz normals`: vertex normals of a tracked surface (face average, Sobel, GMAN, …), their
//! error against analytic phantoms, and `luz bench normals`: the thesis's experiments
//! (SPEC §4) with charts and a CSV of every point.

use crate::chart::{Chart, Series, Style};
use crate::demo::{DemoContext, Figure};
use anyhow::{Context, bail};
use luz_normals::{
    ErrorStats, FaceAverage, Gman, Interpolation, NormalEstimator, Sobel, Source, THESIS_ALPHA,
};
use luz_surface::{
    AnalyticShape, Ball, BinaryVolume, Connectivity, PhantomGrid, QuadMesh, Torus, Volume, io,
    track, voxelize, voxelize_fraction,
};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The method names `method_from_str` accepts, for help and error messages.
pub const METHODS: &str = "face-average, sobel-trilinear, sobel-tricubic (Catmull-Rom), \
     sobel-bspline (cubic B-spline), gman[:ALPHA], ii[:R] (integral invariant, ball radius R, \
     default 5), covariance-blob[:A] (blob-weighted covariance, support A, default 5), sman[:FILE] \
     (SMAN from a coefficient file of `luz art --out`, or reconstructed from the voxels)";

/// Parses a method name into a boxed estimator.
///
/// `gman` alone is the thesis's blob (α = 30.2523, a = 4.9416); `gman:ALPHA` takes the
/// radius from the cubic relation (SPEC eq 3.4).
///
/// Other estimators of luz-normals are added here as one match arm each: the covariance
/// estimators (`ii[:R]`, `covariance-blob[:A]`) and SMAN (`sman`) go in the marked place
/// below, and their names into [`METHODS`].
pub fn method_from_str(spec: &str) -> anyhow::Result<Box<dyn NormalEstimator>> {
    let (name, arg) = match spec.split_once(':') {
        Some((n, a)) => (n, Some(a)),
        None => (spec, None),
    };
    let number = |what: &str| -> anyhow::Result<Option<f64>> {
        arg.map(|a| {
            a.parse::<f64>()
                .with_context(|| format!("{what} in method {spec:?} must be a number, got {a:?}"))
        })
        .transpose()
    };
    let no_arg = || -> anyhow::Result<()> {
        if arg.is_some() {
            bail!("method {name:?} takes no parameter (got {spec:?})");
        }
        Ok(())
    };
    Ok(match name {
        "face-average" => {
            no_arg()?;
            Box::new(FaceAverage)
        }
        "sobel-trilinear" => {
            no_arg()?;
            Box::new(Sobel::new(Interpolation::Trilinear))
        }
        "sobel-tricubic" => {
            no_arg()?;
            Box::new(Sobel::new(Interpolation::Tricubic))
        }
        "sobel-bspline" => {
            no_arg()?;
            Box::new(Sobel::new(Interpolation::TricubicBSpline))
        }
        "gman" => match number("alpha")? {
            None => Box::new(Gman::thesis()?),
            Some(alpha) => Box::new(Gman::with_alpha(alpha)?),
        },
        "ii" => Box::new(luz_normals::IntegralInvariant::new(
            number("radius")?.unwrap_or(luz_normals::IntegralInvariant::DEFAULT_RADIUS),
        )?),
        "covariance-blob" => Box::new(luz_normals::CovarianceBlob::with_alpha(
            luz_normals::CovarianceBlob::DEFAULT_ALPHA,
            number("support radius")?.unwrap_or(luz_normals::CovarianceBlob::DEFAULT_SUPPORT),
        )?),
        // SMAN (SPEC §4): `sman` reconstructs coefficients from the source's voxels first,
        // `sman:FILE` reads a coefficient file written by `luz art --out`.
        "sman" => Box::new(crate::art::SmanMethod {
            file: arg.map(PathBuf::from),
        }),
        // Further estimators: one arm each here (covariance: `ii`, `covariance-blob`).
        _ => bail!("unknown method {spec:?}: expected one of {METHODS}"),
    })
}

/// Phantom shapes of `luz normals`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PhantomKind {
    /// Ball of diameter D (radius D/2), centred on the grid centre.
    Ball,
    /// Torus of outer diameter D: R = D/3, r = D/6, or R = D/2 − r with --tube r.
    Torus,
}

/// Arguments of `luz normals`.
#[derive(clap::Args)]
pub struct Args {
    /// Analytic phantom (errors are measured against its analytic normals).
    #[arg(long, value_enum, conflicts_with = "volume")]
    pub phantom: Option<PhantomKind>,
    /// Phantom size D (lattice points along a diameter).
    #[arg(long, default_value_t = 101)]
    pub size: usize,
    /// Torus tube radius r (then R = D/2 − r); default R = D/3, r = D/6.
    #[arg(long)]
    pub tube: Option<f64>,
    /// Use the gray-level (partial-volume) phantom as the estimator's source; the surface is
    /// still tracked on the binary phantom.
    #[arg(long)]
    pub gray: bool,
    /// A volume file (NRRD, or raw with a JSON sidecar); its values are the source.
    #[arg(long)]
    pub volume: Option<PathBuf>,
    /// Threshold for --volume: a voxel is object iff its value is >= t.
    #[arg(long)]
    pub threshold: Option<f64>,
    /// Method: face-average, sobel-trilinear, sobel-tricubic, sobel-bspline, gman[:ALPHA],
    /// ii[:R], covariance-blob[:A], sman[:FILE].
    #[arg(long, default_value = "gman")]
    pub method: String,
    /// GMAN taper α (same as --method gman:ALPHA).
    #[arg(long)]
    pub alpha: Option<f64>,
    /// SMAN coefficient file written by `luz art --out` (same as --method sman:FILE).
    #[arg(long)]
    pub coefficients: Option<PathBuf>,
    /// Write the mesh with its normals (.ply or .obj).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print a JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// A surface ready for the estimators: volumes, mesh, and the analytic shape if any.
pub struct Case {
    /// The binary volume the surface was tracked on.
    pub binary: BinaryVolume,
    /// The gray-level source, if used.
    pub gray: Option<Volume<f32>>,
    /// The tracked surface.
    pub mesh: QuadMesh,
    /// The analytic solid of a phantom.
    pub shape: Option<Box<dyn AnalyticShape>>,
    /// Seconds spent tracking.
    pub track_seconds: f64,
}

impl Case {
    /// A phantom case: binary by the voxel-centre rule, gray (8³ samples) on request.
    pub fn phantom(
        kind: PhantomKind,
        size: usize,
        tube: Option<f64>,
        gray: bool,
    ) -> anyhow::Result<Self> {
        let shape: Box<dyn AnalyticShape> = match (kind, tube) {
            (PhantomKind::Ball, None) => Box::new(Ball::of_size(size)?),
            (PhantomKind::Ball, Some(_)) => bail!("--tube applies to the torus only"),
            (PhantomKind::Torus, None) => Box::new(Torus::of_size(size)?),
            (PhantomKind::Torus, Some(r)) => Box::new(Torus::of_size_with_tube(size, r)?),
        };
        // The same grid as `luz art --phantom` (margin 3), so that a coefficient file it
        // writes is in this volume's voxel coordinates.
        let grid = PhantomGrid::for_size(size, crate::art::PHANTOM_MARGIN)?;
        let binary = voxelize(shape.as_ref(), &grid)?;
        let gray = if gray {
            Some(voxelize_fraction(shape.as_ref(), &grid, 8)?)
        } else {
            None
        };
        Case::from_volumes(binary, gray, Some(shape))
    }

    fn from_volumes(
        binary: BinaryVolume,
        gray: Option<Volume<f32>>,
        shape: Option<Box<dyn AnalyticShape>>,
    ) -> anyhow::Result<Self> {
        let t = Instant::now();
        let mesh = track(&binary, Connectivity::Six)?;
        let track_seconds = t.elapsed().as_secs_f64();
        if mesh.vertices.is_empty() {
            bail!("the binary volume has no surface (no object voxel)");
        }
        Ok(Case {
            binary,
            gray,
            mesh,
            shape,
            track_seconds,
        })
    }

    /// The estimators' source.
    pub fn source(&self) -> anyhow::Result<Source<'_>> {
        Ok(match &self.gray {
            None => Source::binary(&self.binary),
            Some(g) => Source::with_gray(&self.binary, g)?,
        })
    }
}

/// One measured run of an estimator.
pub struct Run {
    /// Estimator name.
    pub method: String,
    /// The normals.
    pub normals: luz_normals::VertexNormals,
    /// Error statistics (phantoms only).
    pub stats: Option<ErrorStats>,
    /// Best wall time of the normal computation over the repetitions.
    pub seconds: f64,
    /// CPU time (all threads) of the same best repetition, when the OS reports it.
    pub cpu_seconds: Option<f64>,
}

/// CPU time (on-CPU time of every thread of this process so far, from
/// `/proc/self/task/*/schedstat`); `None` where that is not available. On a loaded machine
/// it measures the work better than wall time.
pub fn cpu_seconds() -> Option<f64> {
    let mut total = 0u64;
    for e in std::fs::read_dir("/proc/self/task").ok()? {
        let s = std::fs::read_to_string(e.ok()?.path().join("schedstat")).ok()?;
        total += s.split_whitespace().next()?.parse::<u64>().ok()?;
    }
    Some(total as f64 * 1e-9)
}

/// Runs `estimator` `repeat` times (best time kept) and measures the error if a shape is known.
pub fn measure(case: &Case, estimator: &dyn NormalEstimator, repeat: usize) -> anyhow::Result<Run> {
    let source = case.source()?;
    let mut best = f64::INFINITY;
    let mut best_cpu = None;
    let mut normals = None;
    for _ in 0..repeat.max(1) {
        let c0 = cpu_seconds();
        let t = Instant::now();
        let n = estimator.estimate(&source, &case.mesh)?;
        let wall = t.elapsed().as_secs_f64();
        if wall < best {
            best = wall;
            best_cpu = c0.zip(cpu_seconds()).map(|(a, b)| b - a);
        }
        normals = Some(n);
    }
    let normals = normals.context("no estimate")?;
    let stats = match &case.shape {
        Some(s) => Some(ErrorStats::against_shape(
            &normals.normals,
            &case.mesh,
            s.as_ref(),
        )?),
        None => None,
    };
    Ok(Run {
        method: estimator.name(),
        normals,
        stats,
        seconds: best,
        cpu_seconds: best_cpu,
    })
}

/// Runs `luz normals`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let spec = match args.alpha {
        Some(a) if args.method == "gman" => format!("gman:{a}"),
        Some(_) => bail!("--alpha applies to --method gman only"),
        None => args.method.clone(),
    };
    let spec = match &args.coefficients {
        Some(f) if spec == "sman" => format!("sman:{}", f.display()),
        Some(_) => bail!("--coefficients applies to --method sman only"),
        None => spec,
    };
    let estimator = method_from_str(&spec)?;
    let case = match (&args.phantom, &args.volume) {
        (Some(kind), None) => Case::phantom(*kind, args.size, args.tube, args.gray)?,
        (None, Some(path)) => {
            let t = args
                .threshold
                .context("--volume needs --threshold t (object = value >= t)")?;
            let v = io::read_volume(path).with_context(|| format!("reading {}", path.display()))?;
            let binary = v.threshold(t);
            Case::from_volumes(binary, Some(v.to_f32()), None)?
        }
        _ => bail!("give either --phantom ball|torus --size D or --volume FILE --threshold t"),
    };
    let r = measure(&case, estimator.as_ref(), 1)?;
    if let Some(out) = &args.out {
        io::write_mesh(out, &case.mesh, Some(&r.normals.normals))
            .with_context(|| format!("writing {}", out.display()))?;
    }
    if args.json {
        let mut j = serde_json::json!({
            "method": r.method,
            "vertices": case.mesh.vertices.len(),
            "fallbacks": r.normals.fallbacks,
            "seconds": r.seconds,
            "cpu_seconds": r.cpu_seconds,
            "track_seconds": case.track_seconds,
            "source": if case.gray.is_some() { "gray" } else { "binary" },
        });
        if let Some(s) = r.stats {
            let o = j.as_object_mut().context("json object")?;
            for (k, v) in [
                ("ms", s.ms),
                ("rms", s.rms),
                ("mean_deg", s.mean_deg),
                ("p50_deg", s.p50_deg),
                ("p95_deg", s.p95_deg),
                ("p99_deg", s.p99_deg),
                ("max_deg", s.max_deg),
            ] {
                o.insert(k.into(), serde_json::json!(v));
            }
        }
        println!("{j}");
    } else {
        println!(
            "{}: {} vertices, {} fallbacks, {:.4} s (tracking {:.3} s)",
            r.method,
            case.mesh.vertices.len(),
            r.normals.fallbacks,
            r.seconds,
            case.track_seconds
        );
        if let Some(s) = r.stats {
            println!(
                "ms {:.6e}  rms {:.6e}  angle mean {:.4}° p50 {:.4}° p95 {:.4}° p99 {:.4}° max {:.4}°",
                s.ms, s.rms, s.mean_deg, s.p50_deg, s.p95_deg, s.p99_deg, s.max_deg
            );
        }
    }
    Ok(())
}

/// Arguments of `luz bench normals`.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// Directory for charts, CSV and JSON.
    #[arg(long, default_value = "out/bench")]
    pub out: std::path::PathBuf,
    /// Coarser sweeps for a quick look.
    #[arg(long)]
    pub quick: bool,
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
        run: &Run,
    ) -> anyhow::Result<Self> {
        Ok(Point {
            experiment,
            shape: shape_name(shape),
            size,
            source: if case.gray.is_some() {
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

fn shape_name(kind: PhantomKind) -> &'static str {
    match kind {
        PhantomKind::Ball => "ball",
        PhantomKind::Torus => "torus",
    }
}

fn write_csv(path: &Path, points: &[Point]) -> anyhow::Result<()> {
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
    std::fs::write(path, s).with_context(|| format!("writing {}", path.display()))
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
struct Bench {
    out: PathBuf,
    quick: bool,
    points: Vec<Point>,
    log: String,
}

impl Bench {
    fn say(&mut self, line: String) {
        eprintln!("{line}");
        self.log.push_str(&line);
        self.log.push('\n');
    }

    /// The thesis's reference numbers on the D = 421 ball, binary and gray.
    fn thesis(&mut self) -> anyhow::Result<()> {
        let d = 421;
        for gray in [false, true] {
            let case = Case::phantom(PhantomKind::Ball, d, None, gray)?;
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
    fn real_volumes(&mut self) -> anyhow::Result<()> {
        let data = crate::demo::data_dir();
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
            let v =
                io::read_volume(&path).with_context(|| format!("reading {}", path.display()))?;
            let binary = v.threshold(threshold);
            let gray = Case::from_volumes(binary.clone(), Some(v.to_f32()), None)?;
            let plain = Case::from_volumes(binary, None, None)?;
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
        std::fs::write(self.out.join("real_volumes.csv"), csv)?;
        Ok(())
    }

    /// GMAN ms against α on the D = 421 ball, with the Sobel levels.
    fn ms_vs_alpha(&mut self) -> anyhow::Result<()> {
        let d = 421;
        let mut chart = Chart {
            title: format!("GMAN ms vs α, D = {d} ball (a from the cubic relation)"),
            x_label: "α".into(),
            y_label: "ms (SPEC eq 3.5)".into(),
            x_log: false,
            y_log: true,
            series: Vec::new(),
        };
        for gray in [false, true] {
            let case = Case::phantom(PhantomKind::Ball, d, None, gray)?;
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
    fn sweeps(&mut self) -> anyhow::Result<()> {
        for kind in [PhantomKind::Ball, PhantomKind::Torus] {
            let mut rms: Vec<Vec<(f64, f64)>> = vec![Vec::new(); SWEEP_METHODS.len() + 2];
            let mut time: Vec<Vec<(f64, f64)>> = vec![Vec::new(); SWEEP_METHODS.len() + 2];
            let sizes = sweep_sizes(self.quick);
            for (k, &d) in sizes.iter().enumerate() {
                let case = Case::phantom(kind, d, None, false)?;
                let mut line = format!(
                    "{} D = {d}: {} vertices",
                    shape_name(kind),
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
                    let case = Case::phantom(kind, d, None, true)?;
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
            let name = shape_name(kind);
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
            mk(format!("rms vs D, {name}"), "rms (SPEC eq 3.5)", &rms)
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
    fn frontier(&mut self) -> anyhow::Result<()> {
        for (kind, d) in [(PhantomKind::Torus, 401), (PhantomKind::Ball, 421)] {
            let case = Case::phantom(kind, d, None, false)?;
            let name = shape_name(kind);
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
                y_label: "rms (SPEC eq 3.5)".into(),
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

/// Runs `luz bench normals`.
pub fn bench(args: BenchArgs) -> anyhow::Result<()> {
    std::fs::create_dir_all(&args.out)?;
    let mut b = Bench {
        out: args.out.clone(),
        quick: args.quick,
        points: Vec::new(),
        log: String::new(),
    };
    let started = Instant::now();
    b.thesis()?;
    b.frontier()?;
    b.ms_vs_alpha()?;
    b.sweeps()?;
    b.real_volumes()?;
    write_csv(&args.out.join("normals.csv"), &b.points)?;
    let log = b.log.clone();
    std::fs::write(args.out.join("normals.txt"), log)?;
    eprintln!(
        "luz bench normals: {} points in {:.1} s, written to {}",
        b.points.len(),
        started.elapsed().as_secs_f64(),
        args.out.display()
    );
    Ok(())
}

/// Figures this part contributes to `luz demo`: ball and torus errors, and the charts.
pub fn demo(ctx: &DemoContext) -> anyhow::Result<Vec<Figure>> {
    let d = if ctx.quick { 101 } else { 201 };
    let mut figures = Vec::new();
    for kind in [PhantomKind::Ball, PhantomKind::Torus] {
        let case = Case::phantom(kind, d, None, false)?;
        let name = shape_name(kind);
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
            y_label: "rms (SPEC eq 3.5)".into(),
            x_log: true,
            y_log: true,
            series,
        }
        .write(&stem)?;
        let mut fig = Figure::new(
            "Normals",
            &file,
            &format!("Normal estimators on the D = {d} {name}"),
            "Each point is one estimator (GMAN for α from 10 to 90, a from the cubic relation): \
             time for the normals alone against the rms error of SPEC eq 3.5 against the \
             analytic normals. Lower left is better.",
            &format!("luz normals --phantom {name} --size {d} --method gman --json"),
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
fn bench_figures(ctx: &DemoContext) -> anyhow::Result<Vec<Figure>> {
    let out = ctx.file("normals/bench/normals.csv")?;
    let dir = out.parent().context("bench directory")?.to_path_buf();
    bench(BenchArgs {
        out: dir,
        quick: true,
    })?;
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
            "Seconds for the normals alone (2 cores, best of 3) against rms (SPEC eq 3.5) for \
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
