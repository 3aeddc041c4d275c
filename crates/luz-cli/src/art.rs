//! `luz art`: ART/SIRT reconstruction of blob coefficients on the bcc grid (SPEC §5) from
//! voxels or projections of a phantom or a volume file, with SMAN normal errors for
//! phantoms; and `luz bench sman`: SMAN rms vs D and ART convergence charts.
//!
//! Everything runs in the voxel coordinates of the volume (voxel (i, j, k) centred at
//! (i, j, k)), the coordinates SMAN evaluates its expansion in.

use crate::chart::{Chart, Series, Style};
use crate::demo::{DemoContext, Figure};
use anyhow::{Context, bail};
use glam::DVec3;
use luz_art::{
    Band, BccGrid, Coefficients, LinearSystem, Order, ParallelBeam, Params, ProjectionSystem,
    Projections, Report, Smoothing, VoxelData, VoxelSystem, hemisphere_directions,
};
use luz_normals::{ErrorStats, Gman, Interpolation, NormalEstimator, Sman, Sobel, Source};
use luz_surface::{
    AnalyticShape, BinaryVolume, Connectivity, PhantomGrid, QuadMesh, Volume, track, voxelize,
    voxelize_fraction,
};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Phantom shapes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PhantomKind {
    /// Ball of diameter D.
    Ball,
    /// Torus of outer diameter D (R = D/3, r = D/6).
    Torus,
}

/// Where the coefficients are fitted from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DataSource {
    /// The voxel values (binary, or gray with --gray / a volume file).
    Voxels,
    /// Parallel-beam projections (exact chords of a phantom, or a volume file traversed).
    Projections,
}

/// Solvers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Solver {
    /// Kaczmarz ART (SPEC §5).
    Art,
    /// Simultaneous iterative reconstruction.
    Sirt,
}

/// Arguments of `luz art`.
#[derive(clap::Args)]
pub struct Args {
    /// Analytic phantom.
    #[arg(long, value_enum, conflicts_with = "volume")]
    pub phantom: Option<PhantomKind>,
    /// Phantom size D.
    #[arg(long, default_value_t = 61)]
    pub size: usize,
    /// Fit the gray-level (partial-volume) phantom instead of the binary one.
    #[arg(long)]
    pub gray: bool,
    /// A volume file (NRRD, or raw with a JSON sidecar).
    #[arg(long)]
    pub volume: Option<PathBuf>,
    /// Threshold for --volume (object iff value >= t); default: middle of the value range.
    #[arg(long)]
    pub threshold: Option<f64>,
    /// Data the coefficients are fitted to.
    #[arg(long, value_enum, default_value = "voxels")]
    pub source: DataSource,
    /// Number of projection directions (hemisphere, quasi-uniform).
    #[arg(long, default_value_t = 200)]
    pub projections: usize,
    /// Detector width = height in unit pixels (default: the volume's largest side + 8).
    #[arg(long)]
    pub detector: Option<usize>,
    /// Iterations (0 with --source voxels: the weighted-average initialisation only).
    #[arg(long, default_value_t = 25)]
    pub iterations: usize,
    /// Relaxation λ in (0, 2) (default 0.1 for voxels, 0.5 for projections).
    #[arg(long)]
    pub lambda: Option<f64>,
    /// Equation order: sequential, random[:SEED] or spread.
    #[arg(long, default_value = "spread")]
    pub order: String,
    /// Solver.
    #[arg(long, value_enum, default_value = "art")]
    pub solver: Solver,
    /// Voxel source: solve only a band of this half-width (voxels) around the surface; 0 =
    /// every voxel.
    #[arg(long, default_value_t = 6)]
    pub band: usize,
    /// Radius R of the lattice smoothing applied to the coefficients before SMAN (0 = none;
    /// docs/art.md). Default: 0 for the weighted average alone (--iterations 0), else 4.
    #[arg(long)]
    pub smooth: Option<f64>,
    /// Write the coefficients SMAN uses (smoothed if --smooth > 0; NRRD with luz keys,
    /// docs/art.md).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print a JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// The default smoothing radius of `luz art` (docs/art.md "Smoothing"): none for the
/// weighted average alone, which is already a blob-weighted smoothing of the voxels; R = 4
/// after ART iterations, which sharpen the fit.
pub fn default_smoothing(iterations: usize) -> f64 {
    if iterations == 0 {
        0.0
    } else {
        Smoothing::DEFAULT_RADIUS
    }
}

/// The smoothing of radius `radius` on the SMAN lattice, or None for radius 0.
pub fn smoothing(radius: f64) -> anyhow::Result<Option<Smoothing>> {
    if radius == 0.0 {
        return Ok(None);
    }
    Ok(Some(Smoothing::new(
        radius,
        luz_normals::sman::SMAN_SPACING,
    )?))
}

/// Empty voxels around a phantom on every side (room for the blobs of the fit; `luz normals
/// --phantom` uses the same grid, so coefficient files of phantoms apply to both).
pub const PHANTOM_MARGIN: usize = 3;

/// A reconstruction problem: volumes in voxel coordinates and, for phantoms, the solid.
pub struct Problem {
    /// The binary volume the surface is tracked on.
    pub binary: BinaryVolume,
    /// The values fitted in voxel mode (0/1, or gray levels).
    pub values: Vec<f32>,
    /// Band threshold on `values`.
    pub threshold: f64,
    /// The analytic shape (world coordinates of the surface crate).
    pub shape: Option<Box<dyn AnalyticShape>>,
    /// The same solid for exact projections, in voxel coordinates.
    pub solid: Option<Box<dyn luz_art::Solid>>,
}

impl Problem {
    /// A phantom of size `d` with a 3-voxel margin; gray values on request.
    pub fn phantom(kind: PhantomKind, d: usize, gray: bool) -> anyhow::Result<Self> {
        let grid = PhantomGrid::for_size(d, PHANTOM_MARGIN)?;
        let centre = -grid.origin; // the world origin in voxel coordinates
        let (shape, solid): (Box<dyn AnalyticShape>, Box<dyn luz_art::Solid>) = match kind {
            PhantomKind::Ball => {
                let b = luz_surface::Ball::of_size(d)?;
                (
                    Box::new(b),
                    Box::new(luz_art::solid::Ball::new(centre, b.radius)?),
                )
            }
            PhantomKind::Torus => {
                let t = luz_surface::Torus::of_size(d)?;
                (
                    Box::new(t),
                    Box::new(luz_art::solid::Torus::new(centre, t.major, t.minor)?),
                )
            }
        };
        let binary = voxelize(shape.as_ref(), &grid)?;
        let values = if gray {
            voxelize_fraction(shape.as_ref(), &grid, 8)?
                .as_slice()
                .to_vec()
        } else {
            binary
                .as_slice()
                .iter()
                .map(|&b| f32::from(u8::from(b)))
                .collect()
        };
        Ok(Problem {
            binary,
            values,
            threshold: 0.5,
            shape: Some(shape),
            solid: Some(solid),
        })
    }

    /// A volume file, thresholded at `threshold` (default: mid-range).
    pub fn volume(path: &Path, threshold: Option<f64>) -> anyhow::Result<Self> {
        let v: Volume<f32> = luz_surface::io::read_volume(path)
            .with_context(|| format!("reading {}", path.display()))?
            .to_f32();
        let (lo, hi) = v.min_max();
        let t = threshold.unwrap_or(0.5 * (lo + hi));
        let binary = v.threshold(t as f32);
        Ok(Problem {
            binary,
            values: v.as_slice().to_vec(),
            threshold: t,
            shape: None,
            solid: None,
        })
    }

    fn dims(&self) -> [usize; 3] {
        self.binary.dims()
    }

    fn data(&self) -> anyhow::Result<VoxelData<'_>> {
        Ok(VoxelData::new(
            &self.values,
            self.dims(),
            DVec3::ZERO,
            DVec3::ONE,
        )?)
    }

    /// The bcc grid (Δβ = 1/√2) covering the volume and one blob radius around it.
    pub fn grid(&self) -> anyhow::Result<BccGrid> {
        let [nx, ny, nz] = self.dims();
        let a = Sman::thesis_blob().a();
        Ok(BccGrid::covering(
            DVec3::splat(-a),
            DVec3::new(nx as f64, ny as f64, nz as f64) - 1.0 + a,
            luz_normals::sman::SMAN_SPACING,
        )?)
    }
}

/// Reconstruction settings.
#[derive(Debug, Clone, Copy)]
pub struct Settings {
    /// Data source.
    pub source: DataSource,
    /// Projection directions.
    pub projections: usize,
    /// Detector side (pixels); None = largest side + 8.
    pub detector: Option<usize>,
    /// Solver parameters.
    pub params: Params,
    /// Solver.
    pub solver: Solver,
    /// Band half-width (voxel source), 0 = all voxels.
    pub band: usize,
    /// Radius of the lattice smoothing before SMAN (0 = none).
    pub smooth: f64,
}

/// The result of a reconstruction.
pub struct Outcome {
    /// Coefficients on the bcc grid.
    pub coefficients: Coefficients,
    /// Solver report.
    pub report: Report,
    /// Unknowns solved for.
    pub active: usize,
    /// Equations.
    pub equations: usize,
    /// Seconds for data and system setup (projections, band, initialisation).
    pub setup_seconds: f64,
}

/// Reconstructs coefficients, calling `observe(iteration, coefficients)` after each
/// iteration.
pub fn reconstruct(
    problem: &Problem,
    s: &Settings,
    observe: impl FnMut(usize, &[f64]),
) -> anyhow::Result<Outcome> {
    let t = Instant::now();
    let blob = Sman::thesis_blob();
    let grid = problem.grid()?;
    let data = problem.data()?;
    let solve = |system: &dyn LinearSystem,
                 c: &mut [f64],
                 observe: &mut dyn FnMut(usize, &[f64])|
     -> anyhow::Result<Report> {
        if s.params.iterations == 0 {
            // The starting coefficients alone (weighted average of the voxels).
            return Ok(Report {
                iterations: 0,
                initial_residual: luz_art::residual(system, c),
                residuals: Vec::new(),
                iteration_seconds: Vec::new(),
                seconds: 0.0,
            });
        }
        Ok(match s.solver {
            Solver::Art => luz_art::art_observed(system, &s.params, c, observe)?,
            Solver::Sirt => luz_art::sirt_observed(system, &s.params, c, observe)?,
        })
    };
    let mut observe = observe;
    let (c, report, active, equations) = match s.source {
        DataSource::Voxels => {
            let band = (s.band > 0).then_some(Band {
                threshold: problem.threshold,
                width: s.band,
            });
            let system = VoxelSystem::new(data, grid, blob, band)?;
            let mut c = system.weighted_average(true);
            let report = solve(&system, &mut c, &mut observe)?;
            (
                c,
                report,
                system.active_count(),
                system.equation_voxels().len(),
            )
        }
        DataSource::Projections => {
            if s.params.iterations == 0 {
                bail!("reconstruction from projections needs at least one iteration");
            }
            let [nx, ny, nz] = problem.dims();
            let side = s.detector.unwrap_or(nx.max(ny).max(nz) + 8);
            let centre = DVec3::new(nx as f64 - 1.0, ny as f64 - 1.0, nz as f64 - 1.0) / 2.0;
            let beam = ParallelBeam::new(
                hemisphere_directions(s.projections)?,
                side,
                side,
                1.0,
                centre,
            )?;
            let proj = match &problem.solid {
                Some(solid) => Projections::of_solid(beam, solid.as_ref()),
                None => Projections::of_voxels(beam, &data),
            };
            let system = ProjectionSystem::new(proj, grid, blob)?;
            let mut c = vec![0.0; grid.len()];
            let equations = system.projections().values().len();
            let report = solve(&system, &mut c, &mut observe)?;
            (c, report, grid.len(), equations)
        }
    };
    let setup_seconds = (t.elapsed().as_secs_f64() - report.seconds).max(0.0);
    Ok(Outcome {
        coefficients: Coefficients::from_values(grid, blob, c)?,
        report,
        active,
        equations,
        setup_seconds,
    })
}

/// SMAN normals of `mesh` from `coefficients` (see [`sman_for`]) and their error against
/// the problem's shape: (stats, seconds of the smoothing and normal computation).
pub fn sman_error(
    problem: &Problem,
    mesh: &QuadMesh,
    coefficients: &Coefficients,
    smoothing: Option<&Smoothing>,
) -> anyhow::Result<(Option<ErrorStats>, f64)> {
    let t = Instant::now();
    let n = sman_normals(mesh, coefficients, smoothing)?;
    let seconds = t.elapsed().as_secs_f64();
    let stats = match &problem.shape {
        Some(s) => Some(ErrorStats::against_shape(&n, mesh, s.as_ref())?),
        None => None,
    };
    Ok((stats, seconds))
}

/// The SMAN estimator of `mesh` from `coefficients`: smoothed near the vertices first
/// when a smoothing is given, then restricted to the blobs within reach of the vertices.
pub fn sman_for(
    mesh: &QuadMesh,
    coefficients: &Coefficients,
    smoothing: Option<&Smoothing>,
) -> anyhow::Result<Sman> {
    let points: Vec<DVec3> = (0..mesh.vertices.len())
        .map(|i| mesh.vertex_voxel(i))
        .collect();
    let smoothed;
    let c = match smoothing {
        Some(k) => {
            smoothed = k.apply_near(coefficients, &points);
            &smoothed
        }
        None => coefficients,
    };
    Ok(Sman::new(c.to_expansion_near(&points)?.with_table(4096)?)?)
}

/// SMAN normals of `mesh` from `coefficients` (see [`sman_for`]).
pub fn sman_normals(
    mesh: &QuadMesh,
    coefficients: &Coefficients,
    smoothing: Option<&Smoothing>,
) -> anyhow::Result<Vec<DVec3>> {
    let sman = sman_for(mesh, coefficients, smoothing)?;
    Ok(luz_normals::expansion_normals(sman.expansion(), mesh)?.normals)
}

/// `--method sman[:FILE]` of `luz normals`: SMAN from a coefficient file, or, without one,
/// from coefficients reconstructed from the source's voxels first (weighted average and 25
/// ART iterations, λ = 0.1, band 6, then the default smoothing), printing both times.
pub struct SmanMethod {
    /// The coefficient file, if given.
    pub file: Option<PathBuf>,
}

impl NormalEstimator for SmanMethod {
    fn name(&self) -> String {
        match &self.file {
            Some(f) => format!("sman(file={})", f.display()),
            None => format!(
                "sman(voxels, art 25 x 0.1, smooth {})",
                Smoothing::DEFAULT_RADIUS
            ),
        }
    }

    fn estimate(
        &self,
        source: &Source<'_>,
        mesh: &QuadMesh,
    ) -> Result<luz_normals::VertexNormals, luz_normals::NormalsError> {
        let fail = |e: anyhow::Error| luz_normals::NormalsError::BadParameter {
            name: "sman",
            value: format!("{e:#}"),
            rule: "the SMAN coefficients could not be made",
        };
        let sman = match &self.file {
            // A file from `luz art --out` holds the coefficients SMAN uses (smoothed there).
            Some(path) => {
                let c = Coefficients::read(path).map_err(|e| fail(e.into()))?;
                sman_for(mesh, &c, None).map_err(fail)?
            }
            None => {
                let t = Instant::now();
                let [nx, ny, nz] = source.dims();
                let values: Vec<f32> = (0..nx * ny * nz)
                    .map(|i| {
                        let (x, y, z) = (i % nx, (i / nx) % ny, i / (nx * ny));
                        source.value(x as i64, y as i64, z as i64) as f32
                    })
                    .collect();
                let problem = Problem {
                    binary: source.binary_volume().clone(),
                    values,
                    threshold: 0.5,
                    shape: None,
                    solid: None,
                };
                let settings = voxel_settings(6, 25);
                let out = reconstruct(&problem, &settings, |_, _| {}).map_err(fail)?;
                let k = smoothing(settings.smooth).map_err(fail)?;
                let sman = sman_for(mesh, &out.coefficients, k.as_ref()).map_err(fail)?;
                eprintln!(
                    "sman: coefficients from the voxels in {:.3} s ({} ART iterations)",
                    t.elapsed().as_secs_f64(),
                    out.report.iterations
                );
                sman
            }
        };
        let t = Instant::now();
        let n = sman.estimate(source, mesh);
        eprintln!("sman: normals in {:.3} s", t.elapsed().as_secs_f64());
        n
    }
}

fn parse_order(s: &str) -> anyhow::Result<Order> {
    s.parse::<Order>().map_err(|e| anyhow::anyhow!(e))
}

/// Runs `luz art`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let problem = match (&args.phantom, &args.volume) {
        (Some(k), None) => Problem::phantom(*k, args.size, args.gray)?,
        (None, Some(p)) => Problem::volume(p, args.threshold)?,
        _ => bail!("give exactly one of --phantom ball|torus or --volume FILE"),
    };
    let lambda = args.lambda.unwrap_or(match args.source {
        DataSource::Voxels => 0.1,
        DataSource::Projections => 0.5,
    });
    let settings = Settings {
        source: args.source,
        projections: args.projections,
        detector: args.detector,
        params: Params {
            lambda,
            iterations: args.iterations,
            tolerance: None,
            order: parse_order(&args.order)?,
        },
        solver: args.solver,
        band: args.band,
        smooth: args
            .smooth
            .unwrap_or_else(|| default_smoothing(args.iterations)),
    };
    // Built before the reconstruction so that a bad --smooth fails at once.
    let kernel = smoothing(settings.smooth).context("--smooth")?;
    let total = Instant::now();
    let out = reconstruct(&problem, &settings, |_, _| {})?;
    let seconds = total.elapsed().as_secs_f64();
    if let Some(path) = &args.out {
        match &kernel {
            Some(k) => k.apply(&out.coefficients).write(path)?,
            None => out.coefficients.write(path)?,
        }
    }
    let mesh = track(&problem.binary, Connectivity::Six)?;
    let (stats, normal_seconds) = if mesh.vertices.is_empty() {
        (None, 0.0)
    } else {
        sman_error(&problem, &mesh, &out.coefficients, kernel.as_ref())?
    };
    if args.json {
        let mut j = serde_json::json!({
            "coefficients": args.out.as_ref().map(|p| p.display().to_string()),
            "blobs": out.coefficients.grid().len(),
            "active": out.active,
            "equations": out.equations,
            "iterations": out.report.iterations,
            "lambda": lambda,
            "order": settings.params.order.to_string(),
            "smooth": settings.smooth,
            "initial_residual": out.report.initial_residual,
            "residuals": out.report.residuals,
            "seconds_per_iteration": out.report.iteration_seconds,
            "seconds": seconds,
            "setup_seconds": out.setup_seconds,
            "vertices": mesh.vertices.len(),
            "sman_seconds": normal_seconds,
        });
        if let Some(s) = stats {
            j["rms"] = s.rms.into();
            j["ms"] = s.ms.into();
            j["mean_deg"] = s.mean_deg.into();
            j["p95_deg"] = s.p95_deg.into();
            j["max_deg"] = s.max_deg.into();
        }
        println!("{}", serde_json::to_string_pretty(&j)?);
    } else {
        println!(
            "{} blobs ({} solved for), {} equations, {} iterations in {:.2} s (setup {:.2} s)",
            out.coefficients.grid().len(),
            out.active,
            out.equations,
            out.report.iterations,
            out.report.seconds,
            out.setup_seconds
        );
        match out.report.residuals.last() {
            Some(last) => println!(
                "residual ‖y − Ac‖/‖y‖: {:.4e} → {last:.4e}",
                out.report.initial_residual
            ),
            None => println!(
                "residual ‖y − Ac‖/‖y‖: {:.4e} (no iterations)",
                out.report.initial_residual
            ),
        }
        if let Some(s) = stats {
            println!(
                "SMAN (smoothing R = {}) on {} vertices in {:.3} s: rms {:.4e}, mean {:.3}°, p95 {:.3}°, max {:.3}°",
                settings.smooth,
                mesh.vertices.len(),
                normal_seconds,
                s.rms,
                s.mean_deg,
                s.p95_deg,
                s.max_deg
            );
        }
        if let Some(p) = &args.out {
            println!("coefficients written to {}", p.display());
        }
    }
    Ok(())
}

/// Arguments of `luz bench sman`.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// Directory for charts, CSV and JSON.
    #[arg(long, default_value = "out/bench")]
    pub out: std::path::PathBuf,
    /// Coarser sweeps for a quick look.
    #[arg(long)]
    pub quick: bool,
}

/// One point of the rms-vs-D sweep.
struct Point {
    shape: &'static str,
    d: usize,
    method: String,
    rms: f64,
    seconds: f64,
}

fn baseline(
    problem: &Problem,
    mesh: &QuadMesh,
    est: &dyn NormalEstimator,
) -> anyhow::Result<(f64, f64)> {
    let t = Instant::now();
    let n = est.estimate(&Source::binary(&problem.binary), mesh)?;
    let s = t.elapsed().as_secs_f64();
    let shape = problem.shape.as_ref().context("phantom")?;
    Ok((
        ErrorStats::against_shape(&n.normals, mesh, shape.as_ref())?.rms,
        s,
    ))
}

/// Settings for fitting voxel values: the thesis's ART (λ = 0.1, spread order) on a band of
/// `band` voxels around the threshold, `iterations` sweeps, the default smoothing.
pub fn voxel_settings(band: usize, iterations: usize) -> Settings {
    Settings {
        source: DataSource::Voxels,
        projections: 0,
        detector: None,
        params: Params {
            lambda: 0.1,
            iterations,
            tolerance: None,
            order: Order::Spread,
        },
        solver: Solver::Art,
        band,
        smooth: default_smoothing(iterations),
    }
}

fn projection_settings(views: usize, iterations: usize) -> Settings {
    Settings {
        source: DataSource::Projections,
        projections: views,
        detector: None,
        params: Params {
            lambda: 0.5,
            iterations,
            tolerance: None,
            order: Order::Spread,
        },
        solver: Solver::Art,
        band: 0,
        smooth: Smoothing::DEFAULT_RADIUS,
    }
}

/// rms vs D for Sobel+tricubic, GMAN and SMAN (binary voxels, gray voxels, projections).
fn sweep(
    out: &Path,
    sizes: &[usize],
    projection_sizes: &[usize],
    views: usize,
    iterations: usize,
    log: &mut String,
) -> anyhow::Result<Vec<Point>> {
    let mut points = Vec::new();
    for (kind, name) in [(PhantomKind::Ball, "ball"), (PhantomKind::Torus, "torus")] {
        for &d in sizes {
            let binary = Problem::phantom(kind, d, false)?;
            let gray = Problem::phantom(kind, d, true)?;
            let mesh = track(&binary.binary, Connectivity::Six)?;
            let mut push = |method: &str, rms: f64, seconds: f64, log: &mut String| {
                let _ = writeln!(log, "{name} D={d} {method}: rms {rms:.4e} ({seconds:.3} s)");
                eprintln!("{name} D={d} {method}: rms {rms:.4e} ({seconds:.3} s)");
                points.push(Point {
                    shape: name,
                    d,
                    method: method.into(),
                    rms,
                    seconds,
                });
            };
            let (r, s) = baseline(&binary, &mesh, &Sobel::new(Interpolation::Tricubic))?;
            push("sobel-tricubic", r, s, log);
            let (r, s) = baseline(&binary, &mesh, &Gman::thesis()?)?;
            push("gman", r, s, log);
            for (label, problem) in [("sman-binary-voxels", &binary), ("sman-gray-voxels", &gray)] {
                let settings = voxel_settings(6, iterations);
                let o = reconstruct(problem, &settings, |_, _| {})?;
                let k = smoothing(settings.smooth)?;
                let (st, s) = sman_error(problem, &mesh, &o.coefficients, k.as_ref())?;
                let per_it = o.report.seconds / o.report.iterations as f64;
                let _ = writeln!(
                    log,
                    "  {label}: {} equations, {} unknowns, {per_it:.3} s per ART iteration",
                    o.equations, o.active
                );
                push(label, st.context("phantom")?.rms, s, log);
            }
            if projection_sizes.contains(&d) {
                let settings = projection_settings(views, iterations);
                let o = reconstruct(&binary, &settings, |_, _| {})?;
                let k = smoothing(settings.smooth)?;
                let (st, s) = sman_error(&binary, &mesh, &o.coefficients, k.as_ref())?;
                let per_it = o.report.seconds / o.report.iterations as f64;
                let _ = writeln!(
                    log,
                    "  sman-projections: {views} views, {} rays, {} unknowns, {per_it:.3} s per ART iteration",
                    o.equations, o.active
                );
                push("sman-projections", st.context("phantom")?.rms, s, log);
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
    std::fs::write(out.join("sman_rms_vs_d.csv"), csv)?;
    for shape in ["ball", "torus"] {
        let mut methods: Vec<String> = points.iter().map(|p| p.method.clone()).collect();
        methods.dedup();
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

/// ART convergence on a torus: residual and SMAN rms vs iteration for several λ and orders
/// (`quick`: projections in the spread order only, the costliest runs).
fn convergence(
    out: &Path,
    d: usize,
    iterations: usize,
    quick: bool,
    log: &mut String,
) -> anyhow::Result<Vec<(String, f64)>> {
    let problem = Problem::phantom(PhantomKind::Torus, d, true)?;
    let mesh = track(&problem.binary, Connectivity::Six)?;
    let mut residual = Vec::new();
    let mut rms = Vec::new();
    let mut finals = Vec::new();
    let mut cases: Vec<(String, Settings)> = Vec::new();
    for lambda in [0.05, 0.1, 0.5, 1.0] {
        let mut s = voxel_settings(6, iterations);
        s.params.lambda = lambda;
        cases.push((format!("voxels λ={lambda}"), s));
    }
    for order in [Order::Sequential, Order::Random { seed: 1 }] {
        let mut s = voxel_settings(6, iterations);
        s.params.order = order;
        cases.push((format!("voxels λ=0.1 {order}"), s));
    }
    let projection_orders: &[Order] = if quick {
        &[Order::Spread]
    } else {
        &[Order::Sequential, Order::Random { seed: 1 }, Order::Spread]
    };
    for &order in projection_orders {
        let mut s = projection_settings(60, iterations);
        s.params.order = order;
        s.params.lambda = 0.5;
        cases.push((format!("projections λ=0.5 {order}"), s));
    }
    let binary_problem = Problem::phantom(PhantomKind::Torus, d, false)?;
    for (label, s) in cases {
        let p = if s.source == DataSource::Projections {
            &binary_problem
        } else {
            &problem
        };
        let mut curve = Vec::new();
        let grid = p.grid()?;
        let blob = Sman::thesis_blob();
        let k = smoothing(s.smooth)?;
        let o = reconstruct(p, &s, |it, c| {
            if let Ok(coeffs) = Coefficients::from_values(grid, blob, c.to_vec()) {
                if let Ok((Some(st), _)) = sman_error(p, &mesh, &coeffs, k.as_ref()) {
                    curve.push((it as f64, st.rms));
                }
            }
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
        finals.push((label.clone(), last));
        residual.push(Series::new(label.clone(), res, Style::Line));
        rms.push(Series::new(label, curve, Style::Line));
    }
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
    Ok(finals)
}

/// Runs `luz bench sman`.
pub fn bench(args: BenchArgs) -> anyhow::Result<()> {
    std::fs::create_dir_all(&args.out)?;
    let mut log = String::new();
    let (sizes, proj, views, conv): (Vec<usize>, Vec<usize>, usize, usize) = if args.quick {
        (vec![41, 61, 81], vec![41, 61], 100, 31)
    } else {
        (vec![231, 281, 331, 381, 421], vec![], 200, 61)
    };
    convergence(&args.out, conv, 25, false, &mut log)?;
    sweep(&args.out, &sizes, &proj, views, 25, &mut log)?;
    if !args.quick {
        sweep(
            &args.out.join("projections"),
            &[81, 121, 161],
            &[81, 121, 161],
            200,
            25,
            &mut log,
        )?;
    }
    std::fs::write(args.out.join("sman_bench.txt"), &log)?;
    print!("{log}");
    Ok(())
}

/// Figures this part contributes to `luz demo`: the ART convergence chart and the SMAN
/// rms-vs-D chart.
pub fn demo(ctx: &DemoContext) -> anyhow::Result<Vec<Figure>> {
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
    let finals = convergence(&dir, conv, iters, ctx.quick, &mut log)?;
    let points = sweep(&dir, &sizes, &proj, 60, iters, &mut log)?;
    std::fs::write(dir.join("sman_demo.txt"), &log)?;
    let mut figures = vec![
        Figure::new(
            "ART and SMAN",
            "art/art_convergence_residual.png",
            "ART convergence: residual",
            "Relative residual ‖y − Ac‖/‖y‖ per iteration on a gray-level torus (voxel data, band of 6 voxels) for λ ∈ {0.05, 0.1, 0.5, 1}, and for the three equation orders, plus ART from 60 exact parallel projections.",
            "luz bench sman --quick",
        ),
        Figure::new(
            "ART and SMAN",
            "art/art_convergence_rms.png",
            "ART convergence: SMAN normal rms",
            "SMAN normal rms (SPEC eq 3.5) of the same reconstructions after every iteration.",
            "luz bench sman --quick",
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
            "Normal rms vs D: Sobel+tricubic and GMAN from the binary voxels; SMAN from ART coefficients fitted to the binary voxels, to the gray-level (partial-volume) voxels, and to exact projections, smoothed on the lattice (R = 4, docs/art.md) before the normals.",
            "luz bench sman --quick",
        );
        let dmax = sizes.iter().copied().max().unwrap_or(0);
        for p in points.iter().filter(|p| p.shape == shape && p.d == dmax) {
            f = f.number(&format!("{} D={}", p.method, p.d), format!("{:.3e}", p.rms));
        }
        figures.push(f);
    }
    Ok(figures)
}
