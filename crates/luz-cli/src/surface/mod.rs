//! `luz surface`: Artzy surface tracking of a phantom or a volume file (SPEC §1), with mesh
//! output, a JSON summary, and the "Surface tracking" part of `luz demo`.

mod preview;

use crate::demo::{DemoContext, Figure};
use anyhow::Context as _;
use luz_surface::{
    AnalyticShape, Ball, BinaryVolume, Connectivity, PhantomGrid, QuadMesh, Torus, read_volume,
    track, voxelize, voxelize_fraction,
};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Which analytic phantom to voxelise.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Phantom {
    /// Ball of diameter D (radius D/2), centred on the grid centre.
    Ball,
    /// Torus with axis z fitting a D³ grid: R = D/3, r = D/6 (or R = D/2 − r with --tube).
    Torus,
}

/// Arguments of `luz surface`.
#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("input").required(true).args(["phantom", "volume"])))]
pub struct Args {
    /// Analytic phantom to voxelise (voxel-centre rule).
    #[arg(long, value_enum, requires = "size")]
    pub phantom: Option<Phantom>,
    /// Phantom size D: lattice points along a diameter; the grid is D³ (plus --margin).
    #[arg(long)]
    pub size: Option<usize>,
    /// Torus tube radius r in voxels (then R = D/2 − r); default r = D/6, R = D/3.
    #[arg(long, requires = "phantom")]
    pub tube: Option<f64>,
    /// Background voxels added on every side of a phantom grid.
    #[arg(long, default_value_t = 0)]
    pub margin: usize,
    /// Voxelise the phantom as a partial-volume gray-level volume (8³ samples per voxel) and
    /// threshold it at 0.5, as a scanned object would be, instead of the voxel-centre rule.
    #[arg(long, requires = "phantom")]
    pub gray: bool,
    /// Volume file: NRRD (.nrrd/.nhdr) or raw with a JSON sidecar (name.json).
    #[arg(long, conflicts_with_all = ["phantom", "size"])]
    pub volume: Option<PathBuf>,
    /// Threshold: a voxel is object iff value ≥ t (default: midway between min and max).
    #[arg(long, requires = "volume")]
    pub threshold: Option<f64>,
    /// Object connectivity: 6 (faces) or 18 (faces and edges).
    #[arg(long, default_value_t = 6)]
    pub connectivity: u32,
    /// Write the mesh (with face-average normals): .obj or .ply (binary).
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
    fn of(mesh: &QuadMesh, seconds: f64) -> Self {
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

fn phantom_volume(
    p: Phantom,
    size: usize,
    tube: Option<f64>,
    margin: usize,
    gray: bool,
) -> anyhow::Result<BinaryVolume> {
    let grid = PhantomGrid::for_size(size, margin)?;
    let shape: Box<dyn AnalyticShape> = match (p, tube) {
        (Phantom::Ball, None) => Box::new(Ball::of_size(size)?),
        (Phantom::Ball, Some(_)) => anyhow::bail!("--tube applies to the torus only"),
        (Phantom::Torus, None) => Box::new(Torus::of_size(size)?),
        (Phantom::Torus, Some(r)) => Box::new(Torus::of_size_with_tube(size, r)?),
    };
    Ok(if gray {
        voxelize_fraction(shape.as_ref(), &grid, 8)?.threshold(0.5)
    } else {
        voxelize(shape.as_ref(), &grid)?
    })
}

fn file_volume(path: &Path, threshold: Option<f64>) -> anyhow::Result<(BinaryVolume, f64)> {
    let v = read_volume(path).with_context(|| format!("reading {}", path.display()))?;
    let t = threshold.unwrap_or_else(|| {
        let (lo, hi) = v.min_max();
        (lo + hi) / 2.0
    });
    Ok((v.threshold(t), t))
}

/// Tracks and times.
fn timed_track(v: &BinaryVolume, conn: Connectivity) -> anyhow::Result<(QuadMesh, f64)> {
    let t = Instant::now();
    let mesh = track(v, conn)?;
    Ok((mesh, t.elapsed().as_secs_f64()))
}

/// Runs `luz surface`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let conn = Connectivity::from_number(args.connectivity)?;
    let volume = match (&args.volume, args.phantom) {
        (Some(path), _) => file_volume(path, args.threshold)?.0,
        (None, Some(p)) => {
            let size = args.size.context("--phantom needs --size D")?;
            phantom_volume(p, size, args.tube, args.margin, args.gray)?
        }
        (None, None) => anyhow::bail!("give --phantom ball|torus --size D, or --volume FILE"),
    };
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

/// One demo case: a name, how to make its volume, and the command that reproduces it.
struct Case {
    name: &'static str,
    title: String,
    command: String,
    volume: BinaryVolume,
    note: String,
}

/// Figures this part contributes to `luz demo`: tracked ball, torus and two real volumes,
/// each with a preview, its mesh and counts; plus a markdown and a JSON report.
pub fn demo(ctx: &DemoContext) -> anyhow::Result<Vec<Figure>> {
    let (ball_d, torus_d) = if ctx.quick { (61, 61) } else { (421, 401) };
    let mut cases = Vec::new();
    cases.push(Case {
        name: "ball",
        title: format!("Ball, D = {ball_d}"),
        command: format!("luz surface --phantom ball --size {ball_d} --out ball.ply --json"),
        volume: phantom_volume(Phantom::Ball, ball_d, None, 0, false)?,
        note: format!("voxel-centre rule, radius {}", ball_d as f64 / 2.0),
    });
    cases.push(Case {
        name: "torus",
        title: format!("Torus, D = {torus_d}"),
        command: format!("luz surface --phantom torus --size {torus_d} --out torus.ply --json"),
        volume: phantom_volume(Phantom::Torus, torus_d, None, 0, false)?,
        note: format!(
            "R = {:.2}, r = {:.2}",
            torus_d as f64 / 3.0,
            torus_d as f64 / 6.0
        ),
    });
    for (file, t, label) in [
        (
            "neghip_64x64x64_uint8.raw",
            88.0,
            "Neghip (64³), threshold 88",
        ),
        (
            "tooth_103x94x161_uint8.raw",
            120.0,
            "Tooth CT (103×94×161), threshold 120",
        ),
    ] {
        let path = ctx.data.join(file);
        match file_volume(&path, Some(t)) {
            Ok((volume, _)) => cases.push(Case {
                name: file.split('_').next().unwrap_or(file),
                title: label.to_string(),
                command: format!("luz surface --volume data/{file} --threshold {t} --json"),
                volume,
                note: format!("data/{file}"),
            }),
            Err(e) => eprintln!("luz demo: surface: skipping {file}: {e:#}"),
        }
    }

    let mut figures = Vec::new();
    let mut md = String::from(
        "# Surface tracking\n\nArtzy–Frieder–Herman tracking, object 6-connectivity; counts of the tracked \
         quad meshes. `seconds` is tracking alone.\n\n| object | vertices | quads | edges | components | V−E+F | brute-force surfels | seconds |\n|---|---|---|---|---|---|---|---|\n",
    );
    let mut json = Vec::new();
    for case in &cases {
        let (mesh, seconds) = timed_track(&case.volume, Connectivity::Six)?;
        let s = Summary::of(&mesh, seconds);
        let surfels = case.volume.count_surfels();
        anyhow::ensure!(
            surfels == s.faces,
            "{}: tracked {} quads but the volume has {surfels} surfels",
            case.name,
            s.faces
        );
        let mesh_file = format!("surface/{}.ply", case.name);
        luz_surface::write_mesh(ctx.file(&mesh_file)?, &mesh, None)?;
        let png = format!("surface/{}.png", case.name);
        preview::render(&mesh, 640, 30.0, 25.0).save(ctx.file(&png)?)?;
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {:.4} |",
            case.title, s.vertices, s.faces, s.edges, s.components, s.euler, surfels, s.seconds
        );
        json.push(serde_json::json!({ "object": case.name, "title": case.title, "summary": s, "mesh": mesh_file }));
        figures.push(
            Figure::new(
                "Surface tracking",
                &png,
                &case.title,
                &format!(
                    "Tracked voxel surface ({}), orthographic preview shaded by face normal (colour = face axis): \
                     the staircase is the unsmoothed surface the normal estimators start from. Mesh: {mesh_file}.",
                    case.note
                ),
                &case.command,
            )
            .number("vertices", s.vertices)
            .number("quads", s.faces)
            .number("components", s.components)
            .number("V − E + F", s.euler)
            .number("tracking seconds", format!("{:.4}", s.seconds)),
        );
    }
    std::fs::write(ctx.file("surface/report.md")?, md)?;
    std::fs::write(
        ctx.file("surface/report.json")?,
        serde_json::to_string_pretty(&json)?,
    )?;
    figures.push(Figure::new(
        "Surface tracking",
        "surface/report.md",
        "Tracking report",
        "Counts for every tracked object; the quad count equals a brute-force count of (object, background) face pairs.",
        "luz demo",
    ));
    Ok(figures)
}
