//! `luz surface`: Artzy surface tracking of a phantom or a volume file (docs/theory.md §1), with
//! mesh output and a JSON summary.

use crate::input::{ChunkArg, Input, InputArgs, SurfaceArg, labelled_path};
use crate::progress::spinner;
use crate::stages::Stages;
use anyhow::Context as _;
use luz_normals::HeldBack;
use luz_pipeline::{Dataset, SurfaceKind};
use luz_surface::{Connectivity, QuadMesh};
use std::path::PathBuf;

/// Arguments of `luz surface`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub input: InputArgs,
    #[command(flatten)]
    pub surface: SurfaceArg,
    #[command(flatten)]
    pub chunk: ChunkArg,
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
    /// The label of a label map (`--label`), if the surface is one label's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub label: Option<i64>,
    /// The threshold that segmented the volume (the label value for a label map, 0.5 for
    /// phantoms).
    pub threshold: f64,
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
    /// `voxel` or `smooth`.
    pub surface: &'static str,
    /// Seconds spent placing the vertices of a smooth surface (0 for the voxel surface).
    pub surface_seconds: f64,
    /// Vertices the placement held back (smooth surfaces).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub held_off_level: Option<usize>,
    /// Vertices the placement pulled back against folds (smooth surfaces).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub held_folds: Option<usize>,
    /// Vertices placed with the narrower thin-part blob (smooth surfaces).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub thin_parts: Option<usize>,
}

impl Summary {
    /// The counts of `mesh`, tracked in `seconds`.
    pub fn of(mesh: &QuadMesh, seconds: f64) -> Self {
        Summary {
            label: None,
            threshold: 0.5,
            vertices: mesh.vertices.len(),
            faces: mesh.quads.len(),
            edges: mesh.edge_count(),
            components: mesh.components.len(),
            euler: mesh.euler(),
            seconds,
            surface: "voxel",
            surface_seconds: 0.0,
            held_off_level: None,
            held_folds: None,
            thin_parts: None,
        }
    }

    /// The same counts for a smooth surface placed in `seconds` with `held` held back and
    /// `thin_parts` vertices placed by the thin-part blob.
    pub fn smooth(self, seconds: f64, held: HeldBack, thin_parts: usize) -> Self {
        Summary {
            surface: "smooth",
            surface_seconds: seconds,
            held_off_level: Some(held.off_level),
            held_folds: Some(held.folds),
            thin_parts: Some(thin_parts),
            ..self
        }
    }
}

/// The data `luz surface` tracks: `data` as the input options give it, except that a
/// gray phantom (`--gray`) is its partial-volume levels thresholded at 0.5.
pub fn surface_data(input: &InputArgs, mut data: Dataset) -> anyhow::Result<Dataset> {
    if let (Some(g), true) = (&data.gray, input.phantom.is_some()) {
        data.binary = luz_surface::segment(g, Some(0.5))?.0;
    }
    Ok(data)
}

/// Runs `luz surface`.
pub fn run(args: Args) -> anyhow::Result<()> {
    args.input.check()?;
    let conn = Connectivity::from_number(args.connectivity)?;
    if let Some(out) = &args.out {
        args.input.check_output(out)?;
    }
    let mut summaries = Vec::new();
    let show = !args.json;
    let mut st = Stages::start();
    let mut each = |label: Option<i64>, data: Dataset| -> anyhow::Result<()> {
        let data = surface_data(&args.input, data)?;
        st.lap("load");
        let (mut mesh, seconds) = spinner("luz surface: tracking", show, || {
            luz_pipeline::track_timed(&data.binary, conn)
        })?;
        st.lap("track");
        let placed = match args.surface.surface {
            SurfaceKind::Smooth => {
                let (seconds, placement) =
                    spinner("luz surface: placing", show, || data.place(&mut mesh))?;
                st.lap("place");
                Some((seconds, placement.held, placement.thin_parts))
            }
            SurfaceKind::Voxel => None,
        };
        let out = args.out.as_ref().map(|o| labelled_path(o, label));
        if let Some(out) = &out {
            args.input.check_output(out)?;
            luz_surface::write_mesh(out, &mesh, None)
                .with_context(|| format!("writing {}", out.display()))?;
            st.lap("write");
        }
        let mut s = Summary::of(&mesh, seconds);
        s.label = label;
        s.threshold = data.threshold;
        if let Some((t, held, thin)) = placed {
            s = s.smooth(t, held, thin);
        }
        if !args.json {
            print_summary(&s, out.as_deref(), &st);
        }
        let mut j = serde_json::to_value(&s)?;
        st.add_to(&mut j);
        summaries.push(j);
        st = Stages::start();
        Ok(())
    };
    match args.input.blocks_or_whole(&args.chunk)? {
        Input::Blocks(volume, side) => {
            st.lap("load");
            let j = in_blocks(&args, &volume, side, conn, &mut st)?;
            summaries.push(j);
        }
        Input::Whole(data) => each(None, data)?,
        Input::Each => args.input.each_dataset(each)?,
    }
    if args.json {
        match summaries.as_slice() {
            [j] if j.get("label").is_none() => println!("{j}"),
            all => println!("{}", serde_json::json!({ "labels": all })),
        }
    }
    Ok(())
}

/// `luz surface` on a volume file tracked in blocks of `side` voxels
/// ([`luz_pipeline::chunks`]): writes the mesh, prints the summary and returns its JSON.
fn in_blocks(
    args: &Args,
    volume: &crate::input::Blocks,
    side: usize,
    conn: Connectivity,
    st: &mut Stages,
) -> anyhow::Result<serde_json::Value> {
    use luz_pipeline::chunks::ChunkSettings;
    let kind = args.surface.surface;
    let settings = ChunkSettings::for_source(
        volume.source(),
        args.input.threshold,
        luz_pipeline::Method::FaceAverage,
        kind,
        conn,
    )?;
    let (chunked, seconds) =
        crate::input::in_blocks("luz surface", volume.source(), side, &settings, !args.json)?;
    st.lap("track");
    if let Some(out) = &args.out {
        luz_surface::write_mesh(out, &chunked.mesh, None)
            .with_context(|| format!("writing {}", out.display()))?;
        st.lap("write");
    }
    let mut s = Summary::of(&chunked.mesh, seconds);
    s.threshold = settings.threshold;
    if kind == SurfaceKind::Smooth {
        s.surface = "smooth";
        s.surface_seconds = chunked.placement_seconds;
    }
    if !args.json {
        print_summary(&s, args.out.as_deref(), st);
        println!("tracked in {} blocks of {side}³ voxels", chunked.tasks);
    }
    let mut j = serde_json::to_value(&s)?;
    j["blocks"] = chunked.tasks.into();
    j["block_side"] = side.into();
    st.add_to(&mut j);
    Ok(j)
}

/// The text summary of one surface.
fn print_summary(s: &Summary, out: Option<&std::path::Path>, st: &Stages) {
    if let Some(l) = s.label {
        print!("label {l}: ");
    }
    println!(
        "{} vertices, {} quads, {} edges, {} component(s), Euler characteristic {}, tracked in {:.3} s",
        s.vertices, s.faces, s.edges, s.components, s.euler, s.seconds
    );
    if let (Some(off), Some(folds)) = (s.held_off_level, s.held_folds) {
        println!(
            "smooth surface placed in {:.3} s ({off} vertices off level, {folds} held against folds, {} placed as thin parts)",
            s.surface_seconds,
            s.thin_parts.unwrap_or(0)
        );
    }
    if let Some(out) = out {
        println!("wrote {}", out.display());
    }
    println!("whole run {}", st.text());
}
