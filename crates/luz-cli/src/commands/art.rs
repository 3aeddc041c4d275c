//! `luz art`: ART/SIRT reconstruction of blob coefficients on the bcc grid (docs/theory.md §5) from
//! voxels or projections of a phantom or a volume file, with SMAN normal errors for
//! phantoms. The work is luz-pipeline's [`luz_pipeline::fit()`]; this module parses and prints.

use crate::input::{InputArgs, refuse_unused};
use crate::progress::{Bars, spinner};
use crate::stages::Stages;
use luz_art::Order;
use luz_pipeline::{FitSettings, Solver, fit, sman_for};
use std::path::PathBuf;
use std::time::Instant;

/// Where the coefficients are fitted from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SourceArg {
    /// The voxel values (binary, or gray with --gray / a volume file).
    Voxels,
    /// Parallel-beam projections (exact chords of a phantom, or a volume file traversed).
    Projections,
}

/// Solvers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SolverArg {
    /// Kaczmarz ART (docs/theory.md §5).
    Art,
    /// Simultaneous iterative reconstruction.
    Sirt,
    /// SART / OS-SART by blocks of --views-per-block views (projections only).
    Sart,
}

/// Arguments of `luz art`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub input: InputArgs,
    /// Data the coefficients are fitted to.
    #[arg(long, value_enum, default_value = "voxels")]
    pub source: SourceArg,
    /// Number of projection directions (hemisphere, quasi-uniform) of `--source
    /// projections` (default 200).
    #[arg(long)]
    pub projections: Option<usize>,
    /// Detector width = height in unit pixels of `--source projections` (default: the
    /// volume's largest side + 8).
    #[arg(long)]
    pub detector: Option<usize>,
    /// Iterations (0 with --source voxels: the weighted-average initialisation only).
    #[arg(long, default_value_t = 25)]
    pub iterations: usize,
    /// Relaxation λ in (0, 2) (default 0.1 for voxels, 0.5 for projections, 0.25 for SART).
    #[arg(long, value_parser = crate::input::positive)]
    pub lambda: Option<f64>,
    /// Equation order of `--solver art` and `sart`: sequential, random[:SEED] or spread
    /// (default spread; SIRT updates all equations at once).
    #[arg(long)]
    pub order: Option<String>,
    /// Solver.
    #[arg(long, value_enum, default_value = "art")]
    pub solver: SolverArg,
    /// Views per block of --solver sart (1, the default: SART; more: OS-SART).
    #[arg(long)]
    pub views_per_block: Option<usize>,
    /// `--source voxels`: solve only a band of this half-width (voxels) around the
    /// surface; 0 = every voxel (default FitSettings::DEFAULT_BAND, 6).
    #[arg(long)]
    pub band: Option<usize>,
    /// Radius R of the lattice smoothing applied to the coefficients before SMAN (0 = none;
    /// docs/art.md). Default: 0 for the weighted average alone (--iterations 0), else 4.
    #[arg(long, value_parser = crate::input::non_negative)]
    pub smooth: Option<f64>,
    /// Write the coefficients SMAN uses (smoothed if --smooth > 0; NRRD with luz keys,
    /// docs/art.md).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print a JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Refuses options that the source or the solver does not use (they would be dropped
/// silently otherwise).
fn check_applicable(args: &Args) -> anyhow::Result<()> {
    let voxels = args.source == SourceArg::Voxels;
    let why = "it belongs to --source projections";
    refuse_unused(voxels && args.projections.is_some(), "--projections", why)?;
    refuse_unused(voxels && args.detector.is_some(), "--detector", why)?;
    refuse_unused(
        !voxels && args.band.is_some(),
        "--band",
        "it belongs to --source voxels (projections constrain every blob)",
    )?;
    refuse_unused(
        args.solver != SolverArg::Sart && args.views_per_block.is_some(),
        "--views-per-block",
        "it belongs to --solver sart",
    )?;
    refuse_unused(
        args.solver == SolverArg::Sirt && args.order.is_some(),
        "--order",
        "SIRT updates every equation at once (the order is of --solver art and sart)",
    )?;
    refuse_unused(
        !voxels && args.input.gray,
        "--gray",
        "--source projections of a phantom are the exact chords of its solid (gray levels are of --source voxels)",
    )?;
    Ok(())
}

/// The fit settings of these arguments.
pub fn settings_of(args: &Args) -> anyhow::Result<FitSettings> {
    check_applicable(args)?;
    let mut s = match args.source {
        SourceArg::Voxels => FitSettings::voxels(
            args.band.unwrap_or(FitSettings::DEFAULT_BAND),
            args.iterations,
        ),
        SourceArg::Projections => {
            FitSettings::projections(args.projections.unwrap_or(200), args.iterations)
        }
    };
    s.detector = args.detector;
    if let Some(l) = args.lambda {
        anyhow::ensure!(
            l < 2.0,
            "--lambda {l}: the relaxation must lie in (0, 2), where ART and SIRT converge"
        );
        s.params.lambda = l;
    }
    if let Some(order) = &args.order {
        s.params.order = order
            .parse::<Order>()
            .map_err(|e| anyhow::anyhow!("--order {order}: {e}"))?;
    }
    s.solver = match args.solver {
        SolverArg::Art => Solver::Art,
        SolverArg::Sirt => Solver::Sirt,
        SolverArg::Sart => {
            anyhow::ensure!(
                args.source == SourceArg::Projections,
                "--solver sart works on projections: add --source projections"
            );
            let views_per_block = args.views_per_block.unwrap_or(1);
            anyhow::ensure!(
                views_per_block >= 1,
                "--views-per-block {views_per_block}: must be at least 1",
            );
            if args.lambda.is_none() {
                s.params.lambda = 0.25;
            }
            Solver::Sart { views_per_block }
        }
    };
    if let Some(r) = args.smooth {
        s.smooth = r;
    }
    // A bad --smooth fails here, before the reconstruction.
    s.smoothing()
        .map_err(|e| anyhow::anyhow!("--smooth: {e}"))?;
    Ok(s)
}

/// Runs `luz art`.
pub fn run(args: Args) -> anyhow::Result<()> {
    args.input.check()?;
    let settings = settings_of(&args)?;
    if let Some(out) = &args.out {
        args.input.check_output(out)?;
    }
    let show = !args.json;
    let mut st = Stages::start();
    let data = spinner("luz art: reading", show, || args.input.dataset())?;
    st.lap("load");
    let total = Instant::now();
    // The bar ticks through the setup (projections, the system) and moves per iteration.
    let bar = Bars::single(
        "luz art: fit",
        settings.params.iterations as u64,
        "iterations",
        show,
    );
    bar.enable_steady_tick(std::time::Duration::from_millis(200));
    let out = fit(&data, &settings, |it, _| bar.set_position(it as u64));
    bar.finish_and_clear();
    let out = out?;
    let seconds = total.elapsed().as_secs_f64();
    st.lap("fit");
    if let Some(path) = &args.out {
        out.smoothed().write(path)?;
        st.lap("write");
    }
    let mesh = spinner("luz art: tracking", show, || data.track())?.mesh;
    st.lap("track");
    let t = Instant::now();
    let sman = spinner("luz art: SMAN normals", show, || {
        sman_for(&mesh, &out.coefficients, out.smoothing.as_ref())
            .and_then(|sman| data.estimate(&sman, &mesh, 1))
    });
    let run = sman?;
    let normal_seconds = t.elapsed().as_secs_f64();
    st.lap("sman");
    let stats = run.stats;
    let order = settings.params.order.to_string();
    if args.json {
        let mut j = serde_json::json!({
            "coefficients": args.out.as_ref().map(|p| p.display().to_string()),
            "blobs": out.coefficients.grid().len(),
            "active": out.active,
            "equations": out.equations,
            "iterations": out.report.iterations,
            "lambda": settings.params.lambda,
            "order": order,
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
            for (k, v) in s.fields() {
                j[k] = v.into();
            }
        }
        st.add_to(&mut j);
        println!("{}", serde_json::to_string_pretty(&j)?);
        return Ok(());
    }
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
    println!("whole run {}", st.text());
    Ok(())
}
