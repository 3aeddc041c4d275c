//! `luz bench …`: the experiments that write charts, CSV and logs.

pub mod normals;
pub mod projections;
pub mod sman;

/// Benchmarks.
#[derive(clap::Subcommand)]
pub enum Command {
    /// The normal-estimation experiments of docs/theory.md §4 (charts + CSV).
    #[command(allow_negative_numbers = true)]
    Normals(normals::Args),
    /// SMAN rms vs D and ART convergence (charts + CSV).
    #[command(allow_negative_numbers = true)]
    Sman(sman::Args),
}

/// Runs a benchmark.
pub fn run(command: Command) -> anyhow::Result<()> {
    match command {
        Command::Normals(a) => normals::run(a),
        Command::Sman(a) => sman::run(a),
    }
}
