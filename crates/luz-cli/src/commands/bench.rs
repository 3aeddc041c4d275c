//! `luz bench …`: the experiments that write charts, CSV and logs (luz-lab's
//! [`luz_lab::experiments`]); this module parses, checks the options and prints.

use crate::input::{check_input_dir, check_input_file, refuse_unused};
use crate::progress::Bars;
use luz_lab::experiments::sman::{CSV, Part, SmanBench};
use std::path::PathBuf;

/// Benchmarks.
#[derive(clap::Subcommand)]
pub enum Command {
    /// The normal-estimation experiments of docs/theory.md §4 (charts + CSV).
    #[command(allow_negative_numbers = true)]
    Normals(NormalsArgs),
    /// SMAN rms vs D and ART convergence (charts + CSV).
    #[command(allow_negative_numbers = true)]
    Sman(SmanArgs),
}

/// Arguments of `luz bench normals`.
#[derive(clap::Args)]
pub struct NormalsArgs {
    /// Directory for charts, CSV and JSON.
    #[arg(long, default_value = "out/bench")]
    pub out: PathBuf,
    /// Coarser sweeps for a quick look.
    #[arg(long)]
    pub quick: bool,
}

/// Arguments of `luz bench sman`.
#[derive(clap::Args)]
pub struct SmanArgs {
    /// Directory for charts, CSV and JSON.
    #[arg(long, default_value = "out/bench")]
    pub out: PathBuf,
    /// Coarser sweeps for a quick look (the projection sweep stops at D = 41).
    #[arg(long)]
    pub quick: bool,
    /// Largest D of the sweep from projections (torus, ≈ 2.5·D views, one SART
    /// iteration; sizes 41, 61, 81, 121, 161, 201 up to it). Default 41 with `--quick`,
    /// else 121; `--max-size 201` is the full sweep (the thesis's kind of experiment: 500
    /// views), tens of CPU-minutes.
    #[arg(long, value_name = "D")]
    pub max_size: Option<usize>,
    /// Smallest D of the sweep from projections (to run its largest sizes on their own;
    /// default 0).
    #[arg(long, value_name = "D")]
    pub min_size: Option<usize>,
    /// Row-action ART (one sweep) runs next to SART in the projection sweep up to this D
    /// (default 121).
    #[arg(long, value_name = "D")]
    pub art_max_size: Option<usize>,
    /// Points of earlier projection sweeps to chart with this one: the `sman_projections.csv`
    /// in each DIR (e.g. the largest size run on its own with `--min-size`).
    #[arg(long = "with", value_name = "DIR")]
    pub with: Vec<PathBuf>,
    /// Run only these parts (comma-separated); all by default.
    #[arg(long, value_enum, value_delimiter = ',', value_name = "PART")]
    pub only: Vec<PartArg>,
}

/// The parts of `luz bench sman`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PartArg {
    /// ART convergence: residual and SMAN rms per iteration.
    Convergence,
    /// SMAN from voxels (binary and gray) and projections (25 ART sweeps) against GMAN
    /// and Sobel+tricubic, ball and torus.
    Voxels,
    /// SMAN from projections of the torus against D (`--max-size`).
    Projections,
}

/// Runs a benchmark.
pub fn run(command: Command) -> anyhow::Result<()> {
    let bars = Bars::new(true);
    match command {
        Command::Normals(a) => {
            let r = luz_lab::experiments::normals::run(&a.out, a.quick, &bars)?;
            eprintln!(
                "luz bench normals: {} points in {:.1} s, written to {}",
                r.points,
                r.seconds,
                a.out.display()
            );
        }
        Command::Sman(a) => {
            let bench = sman_bench(a)?;
            print!("{}", luz_lab::experiments::sman::run(&bench, &bars)?);
        }
    }
    Ok(())
}

/// The experiment of `luz bench sman`, after the checks that every option applies and
/// every `--with` input exists: a missing directory is an error at once, not after the
/// sweep.
fn sman_bench(args: SmanArgs) -> anyhow::Result<SmanBench> {
    let only: Vec<Part> = args
        .only
        .iter()
        .map(|p| match p {
            PartArg::Convergence => Part::Convergence,
            PartArg::Voxels => Part::Voxels,
            PartArg::Projections => Part::Projections,
        })
        .collect();
    let projections = only.is_empty() || only.contains(&Part::Projections);
    let why = "it belongs to the projections part (add projections to --only)";
    refuse_unused(!projections && !args.with.is_empty(), "--with", why)?;
    refuse_unused(!projections && args.max_size.is_some(), "--max-size", why)?;
    refuse_unused(!projections && args.min_size.is_some(), "--min-size", why)?;
    refuse_unused(
        !projections && args.art_max_size.is_some(),
        "--art-max-size",
        why,
    )?;
    let ours = args.out.join(CSV);
    for dir in &args.with {
        check_input_dir("--with", dir)?;
        let csv = dir.join(CSV);
        check_input_file("--with", &csv)?;
        luz_io::check_not_input(&ours, [&csv])
            .map_err(|e| anyhow::anyhow!("--with {}: {e}", dir.display()))?;
    }
    Ok(SmanBench {
        out: args.out,
        quick: args.quick,
        max_size: args.max_size,
        min_size: args.min_size,
        art_max_size: args.art_max_size,
        with: args.with,
        only,
    })
}
