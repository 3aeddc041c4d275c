//! `luz`: the command-line tool over the luz libraries.
//!
//! The tool only parses, calls the libraries and prints. One module per command in
//! [`commands`] (its clap `Args` and `run`, one library call); the experiments of `luz
//! bench` and the gallery of `luz demo` are luz-lab's, the tool gives them a [`progress`]
//! report that draws bars on a terminal. Shared input options are in [`input`].
#![forbid(unsafe_code)]

mod commands;
mod input;
mod progress;
mod stages;

use clap::{Parser, Subcommand};
use commands::{art, bench, blob, demo, normals, pattern, polar, render, surface};

/// luz — better computer-generated images by changing the illumination model.
#[derive(Parser)]
#[command(name = "luz", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Track the boundary surfaces of a binary volume or phantom (Artzy et al.).
    #[command(allow_negative_numbers = true)]
    Surface(surface::Args),
    /// Kaiser–Bessel blob parameters and values.
    #[command(subcommand)]
    Blob(blob::Command),
    /// Assign vertex normals to a tracked surface and measure them.
    #[command(allow_negative_numbers = true)]
    Normals(normals::Args),
    /// Reconstruct blob coefficients on a bcc grid with ART.
    #[command(allow_negative_numbers = true)]
    Art(art::Args),
    /// Compute a Fraunhofer diffraction pattern of an aperture.
    #[command(allow_negative_numbers = true)]
    Pattern(pattern::Args),
    /// Polarization: Fresnel matrices and Mueller chains.
    #[command(subcommand)]
    Polar(polar::Command),
    /// Render a scene file, a built-in scene, or a volume with the luz ray tracer.
    #[command(allow_negative_numbers = true)]
    Render(render::Args),
    /// Benchmarks that write JSON, CSV and charts.
    #[command(subcommand)]
    Bench(bench::Command),
    /// Run everything end to end and write a gallery to out/.
    Demo(demo::Args),
}

fn main() {
    // A write past the file-size limit then fails with an error (its temporary file
    // removed, the previous file kept) instead of killing the process.
    luz_io::ignore_file_size_signal();
    // An interrupt (Ctrl-C, SIGTERM, SIGHUP) removes the temporary files of unfinished
    // atomic writes before the process ends by the signal.
    luz_io::clean_up_on_signals();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Surface(a) => surface::run(a),
        Command::Blob(c) => blob::run(c),
        Command::Normals(a) => normals::run(a),
        Command::Art(a) => art::run(a),
        Command::Pattern(a) => pattern::run(a),
        Command::Polar(c) => polar::run(c),
        Command::Render(a) => render::run(a),
        Command::Bench(c) => bench::run(c),
        Command::Demo(a) => demo::run(a),
    };
    if let Err(e) = result {
        eprintln!("luz: error: {e:#}");
        std::process::exit(1);
    }
}
