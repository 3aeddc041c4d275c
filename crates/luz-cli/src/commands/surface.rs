//! `luz surface`: Artzy surface tracking of a phantom or a volume file (SPEC §1), with
//! mesh output and a JSON summary.

use crate::input::InputArgs;
use anyhow::Context as _;
use luz_surface::{BinaryVolume, Connectivity, QuadMesh, track};
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `luz surface`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub input: InputArgs,
    /// Object connectivity: 6 (faces) or 18 (faces and edges).
    #[arg(long, default_value_t = 6)]
    pub connectivity: u32,
    /// Write the mesh (with face-average normals): .obj, .ply (binary) or .glb (glTF 2.0).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print one JSON object with the counts and the tracking time.
    #[arg(long)]
    pub json: bool,
}

/// Counts of a tracked surface and the time it took.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Summary {
    /// Number of vertices.
    pub vertices: usize,
    /// Number of quads.
    pub faces: usize,
    /// Number of distinct edges.
    pub edges: usize,
    /// Number of connected surfaces.
    pub components: usize,
    /// V − E + F summed over components.
    pub euler: i64,
    /// Seconds spent tracking (not voxelising, reading or writing).
    pub seconds: f64,
}

impl Summary {
    /// The counts of `mesh`, tracked in `seconds`.
    pub fn of(mesh: &QuadMesh, seconds: f64) -> Self {
        Summary {
            vertices: mesh.vertices.len(),
            faces: mesh.quads.len(),
            edges: mesh.edge_count(),
            components: mesh.components.len(),
            euler: mesh.euler(),
            seconds,
        }
    }
}

/// The binary volume `luz surface` tracks: the phantom (its partial-volume levels
/// thresholded at 0.5 with `--gray`), or the file segmented by the threshold rule.
pub fn binary_volume(input: &InputArgs) -> anyhow::Result<BinaryVolume> {
    match (input.phantom()?, &input.volume) {
        (Some(p), None) if input.gray => Ok(luz_surface::segment(&p.gray()?, Some(0.5))?.0),
        _ => Ok(input.dataset()?.binary),
    }
}

/// Tracks `volume`, timed.
pub fn timed_track(volume: &BinaryVolume, conn: Connectivity) -> anyhow::Result<(QuadMesh, f64)> {
    let t = Instant::now();
    let mesh = track(volume, conn)?;
    Ok((mesh, t.elapsed().as_secs_f64()))
}

/// Runs `luz surface`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let conn = Connectivity::from_number(args.connectivity)?;
    if let Some(out) = &args.out {
        args.input.check_output(out)?;
    }
    let volume = binary_volume(&args.input)?;
    let (mesh, seconds) = timed_track(&volume, conn)?;
    if let Some(out) = &args.out {
        luz_surface::write_mesh(out, &mesh, None)
            .with_context(|| format!("writing {}", out.display()))?;
    }
    let s = Summary::of(&mesh, seconds);
    if args.json {
        println!("{}", serde_json::to_string(&s)?);
    } else {
        println!(
            "{} vertices, {} quads, {} edges, {} component(s), Euler characteristic {}, tracked in {:.3} s",
            s.vertices, s.faces, s.edges, s.components, s.euler, s.seconds
        );
        if let Some(out) = &args.out {
            println!("wrote {}", out.display());
        }
    }
    Ok(())
}
