//! The "Surface tracking" part of `luz demo`: tracked ball, torus and two real volumes,
//! each with a preview, its mesh and counts, plus a markdown and a JSON report.

use super::{DemoContext, Figure};
use crate::preview;
use luz_pipeline::{Dataset, track_timed};
use luz_surface::{BinaryVolume, Connectivity, Phantom, PhantomKind, QuadMesh};
use std::fmt::Write as _;

/// The slug of this part (`luz demo --only surface`).
pub const PART: &str = "surface";

/// What the previews share (the page shows it once, above them).
const PREVIEW_LEAD: &str = "Tracked voxel surfaces (object 6-connectivity), each as an orthographic preview shaded by face normal (colour = face axis): the staircase is the unsmoothed surface the normal estimators start from. Drawn with 4×4 samples per pixel and filtered, so steps finer than a pixel blend into their mean colour; ring patterns on a large object are the staircase's own terraces (they look the same drawn at four times the size), not aliasing.";

/// The counts of a tracked surface in the report (the fields of `luz surface --json` for
/// a voxel surface).
#[derive(serde::Serialize)]
struct Summary {
    threshold: f64,
    vertices: usize,
    faces: usize,
    edges: usize,
    components: usize,
    euler: i64,
    seconds: f64,
    surface: &'static str,
    surface_seconds: f64,
}

impl Summary {
    /// The counts of `mesh`, tracked in `seconds`.
    fn of(mesh: &QuadMesh, seconds: f64) -> Self {
        Summary {
            threshold: 0.5,
            vertices: mesh.vertices.len(),
            faces: mesh.quads.len(),
            edges: mesh.edge_count(),
            components: mesh.components.len(),
            euler: mesh.euler(),
            seconds,
            surface: "voxel",
            surface_seconds: 0.0,
        }
    }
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
pub fn demo(ctx: &DemoContext) -> crate::Result<Vec<Figure>> {
    let (ball_d, torus_d) = if ctx.quick { (61, 61) } else { (421, 401) };
    let mut cases = Vec::new();
    cases.push(Case {
        name: "ball",
        title: format!("Ball, D = {ball_d}"),
        command: format!("luz surface --phantom ball --size {ball_d} --out ball.ply --json"),
        volume: Phantom::new(PhantomKind::Ball, ball_d)?.binary()?,
        note: format!("Voxel-centre rule, radius {}", ball_d as f64 / 2.0),
    });
    cases.push(Case {
        name: "torus",
        title: format!("Torus, D = {torus_d}"),
        command: format!("luz surface --phantom torus --size {torus_d} --out torus.ply --json"),
        volume: Phantom::new(PhantomKind::Torus, torus_d)?.binary()?,
        note: format!(
            "Major radius R = {:.2}, tube radius r = {:.2}",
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
        match Dataset::read(&path, Some(t)) {
            Ok(Dataset { binary: volume, .. }) => cases.push(Case {
                name: file.split('_').next().unwrap_or(file),
                title: label.to_string(),
                command: format!("luz surface --volume data/{file} --threshold {t} --json"),
                volume,
                note: format!("data/{file}, thresholded at {t}"),
            }),
            Err(e) => ctx.report.line(&format!(
                "luz demo: surface: skipping {file}: {}",
                crate::message(&e)
            )),
        }
    }

    let mut figures = Vec::new();
    let mut md = String::from(
        "# Surface tracking\n\nArtzy–Frieder–Herman tracking, object 6-connectivity; counts of the tracked \
         quad meshes. `seconds` is tracking alone.\n\n| object | vertices | quads | edges | components | V−E+F | brute-force surfels | seconds |\n|---|---|---|---|---|---|---|---|\n",
    );
    let mut json = Vec::new();
    for case in &cases {
        let (mesh, seconds) = track_timed(&case.volume, Connectivity::Six)?;
        let s = Summary::of(&mesh, seconds);
        let surfels = case.volume.count_surfels();
        crate::error::ensure!(
            surfels == s.faces,
            "{}: tracked {} quads but the volume has {surfels} surfels",
            case.name,
            s.faces
        );
        let mesh_file = format!("surface/{}.ply", case.name);
        luz_surface::write_mesh(ctx.file(&mesh_file)?, &mesh, None)?;
        let png = format!("surface/{}.png", case.name);
        crate::paths::write_png(&ctx.file(&png)?, &preview::render(&mesh, 640, 30.0, 25.0))?;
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
                    "{}. Mesh: {mesh_file}; the mesh and its counts alone: `{}`.",
                    case.note, case.command
                ),
                &ctx.remake(PART),
            )
            .lead(PREVIEW_LEAD)
            .number("vertices", s.vertices)
            .number("quads", s.faces)
            .number("components", s.components)
            .number("V − E + F", s.euler)
            .number("tracking seconds", format!("{:.4}", s.seconds)),
        );
    }
    crate::paths::write(ctx.file("surface/report.md")?, md)?;
    crate::paths::write(
        ctx.file("surface/report.json")?,
        serde_json::to_string_pretty(&json)?,
    )?;
    figures.push(Figure::new(
        "Surface tracking",
        "surface/report.md",
        "Tracking report",
        "Counts for every tracked object; the quad count equals a brute-force count of (object, background) face pairs.",
        &ctx.remake(PART),
    ));
    Ok(figures)
}
