//! `luz demo`: the gallery of luz-lab ([`luz_lab::gallery`]) written to a directory, with
//! the parts' progress on a terminal.

use crate::progress::Bars;
use std::path::PathBuf;

/// Arguments of `luz demo`.
#[derive(clap::Args)]
pub struct Args {
    /// Output directory (created if missing).
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Smaller sizes and coarser sweeps (finishes in under two minutes).
    #[arg(long)]
    pub quick: bool,
    /// Redo every part, even those whose inputs did not change since the last run.
    #[arg(long)]
    pub force: bool,
    /// Only these parts (comma-separated): surface, smooth, blobs, normals, art, patterns,
    /// polarization, rendering, comparisons. Each caption gives the one that remakes it.
    #[arg(long, value_delimiter = ',', value_name = "PART")]
    pub only: Vec<String>,
}

/// Runs `luz demo`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let settings = luz_lab::gallery::Settings {
        out: args.out,
        quick: args.quick,
        force: args.force,
        data: luz_lab::paths::data_dir(),
        only: args.only,
    };
    let outcome = luz_lab::gallery::run(&settings, &Bars::new(true))?;
    eprintln!(
        "luz demo: wrote {} ({} figures) in {:.1} s",
        outcome.index.display(),
        outcome.figures,
        outcome.seconds
    );
    anyhow::ensure!(
        outcome.failures.is_empty(),
        "{} demo part(s) failed; see the page",
        outcome.failures.len()
    );
    Ok(())
}
