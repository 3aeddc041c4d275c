//! The "Smooth surfaces" part of `luz demo`: the voxel surface against the smooth one
//! (vertices placed on the blob expansion's level set, docs/theory.md §4.6) on a torus, gray and
//! binary, and on a label map made from the tooth; the speed × accuracy chart against VTK,
//! scikit-image and ITK from the committed CSV of `benches/surfaces_peers.py`; and a WebGL
//! viewer of the smooth torus.

use super::viewer::{self, Variant};
use super::{DemoContext, Figure};
use crate::Context as _;
use crate::chart::{Chart, Series, Style};
use luz_pipeline::comparison::{View, render_panels};
use luz_pipeline::{Dataset, Method, SurfaceKind};
use luz_surface::{AnalyticShape, AnyVolume, Phantom, PhantomKind, QuadMesh, Volume};
use luz_trace::ToneMap;
use std::sync::Arc;

/// The slug of this part (`luz demo --only smooth`).
pub const PART: &str = "smooth";

/// The page section.
const SECTION: &str = "Smooth surfaces";

/// The peer measurements `benches/surfaces_peers.py` writes (one row per method, shape,
/// size and input), compiled in so the chart needs no file at run time.
const PEERS_CSV: &str = include_str!("../../../../docs/normals/surfaces_peers.csv");

/// Figures this part contributes to `luz demo`.
pub fn demo(ctx: &DemoContext) -> crate::Result<Vec<Figure>> {
    let d = if ctx.quick { 61 } else { 101 };
    let mut figures = Vec::new();
    for gray in [true, false] {
        figures.push(torus_row(ctx, d, gray)?);
    }
    figures.push(tooth_labels(ctx)?);
    figures.extend(peer_charts(ctx)?);
    figures.push(smooth_viewer(ctx, d)?);
    Ok(figures)
}

/// Side of each panel in pixels.
fn panel_size(ctx: &DemoContext) -> u32 {
    if ctx.quick { 320 } else { 480 }
}

/// Mean and largest distance (voxels) of the mesh's vertices from `shape`'s surface.
fn distances(mesh: &QuadMesh, shape: &dyn AnalyticShape) -> (f64, f64) {
    let spacing = mesh.spacing.min_element();
    let d: Vec<f64> = mesh
        .vertices
        .iter()
        .map(|&p| shape.signed_distance(p).abs() / spacing)
        .collect();
    let mean = d.iter().sum::<f64>() / d.len().max(1) as f64;
    (mean, d.iter().copied().fold(0.0, f64::max))
}

/// One rendered panel per (surface, normals) pair, each framed alone, in rows of
/// `columns`.
fn render_row(
    ctx: &DemoContext,
    file: &str,
    meshes: &[(&QuadMesh, &[glam::DVec3], String)],
    view: &View,
    columns: usize,
) -> crate::Result<String> {
    let size = panel_size(ctx);
    let mut images = Vec::new();
    for (mesh, normals, _) in meshes {
        let (image, _) = render_panels(mesh, &[normals], view, size)?
            .into_iter()
            .next()
            .context("one panel")?;
        images.push(image.to_srgb8(ToneMap::Clamp { exposure: 1.0 }));
    }
    let labels: Vec<&str> = meshes.iter().map(|m| m.2.as_str()).collect();
    crate::panel::write_grid(&ctx.file(file)?, &images, &labels, size, columns)?;
    Ok(file.to_string())
}

/// The torus of size `d`, voxel surface against smooth surface, both with GMAN normals.
fn torus_row(ctx: &DemoContext, d: usize, gray: bool) -> crate::Result<Figure> {
    let phantom = Phantom::new(PhantomKind::Torus, d)?;
    let data = Dataset::phantom(&phantom, gray)?;
    let shape = phantom.shape()?;
    let gman = Method::Gman(None);
    let voxel = data.surface(SurfaceKind::Voxel)?;
    let voxel_normals = data.normals(&gman, &voxel)?;
    let smooth = data.surface(SurfaceKind::Smooth)?;
    let smooth_normals = data.normals(&gman, &smooth)?;
    let input = if gray { "gray" } else { "binary" };
    let file = format!("smooth/torus_{input}_{d}.png");
    let render = render_row(
        ctx,
        &file,
        &[
            (
                &voxel.mesh,
                &voxel_normals.normals.normals,
                "voxel surface, GMAN".into(),
            ),
            (
                &smooth.mesh,
                &smooth_normals.normals.normals,
                "smooth surface".into(),
            ),
        ],
        &View::torus(),
        2,
    )?;
    let held = smooth.placement.as_ref().map_or(0, |p| p.held.total());
    let mut fig = Figure::new(
        SECTION,
        &render,
        &format!("Voxel and smooth surface of the torus, D = {d}, {input} voxels"),
        &format!(
            "The same tracked quads twice, under one camera and one light (Phong without ambient, no shadows). Left: vertices at the voxel corners, GMAN normals from the {input} voxels: smooth shading inside a staircase outline. Right: every vertex moved inside its cell onto the curvature-corrected level set of the blob expansion of the {input} voxels, with that field's normal at the moved vertex (docs/theory.md §4.6); the outline follows the torus. Same quads, Euler characteristic and components; {held} vertices held back. Which method for which input (docs/normals.md): gman on the smooth surface for gray or binary voxels of thick structures; gman or sobel-tricubic on the voxel surface for thin ones; sman from `luz art --source projections` when there are projections and no voxels."
        ),
        &ctx.remake(PART),
    )
    .wide();
    for (name, mesh, run) in [
        ("voxel", &voxel.mesh, &voxel_normals),
        ("smooth", &smooth.mesh, &smooth_normals),
    ] {
        let (mean, max) = distances(mesh, &shape);
        let s = run.stats.as_ref().context("phantom stats")?;
        fig = fig
            .number(
                &format!("{name}: vertex distance mean / max (voxels)"),
                format!("{mean:.3} / {max:.3}"),
            )
            .number(
                &format!("{name}: normal error mean / p95"),
                format!("{:.2}° / {:.2}°", s.mean_deg, s.p95_deg),
            );
    }
    Ok(fig.number(
        "seconds: track + placement",
        format!("{:.3} + {:.3}", smooth.seconds, smooth.surface_seconds),
    ))
}

/// A label map made from the tooth (1 = dentin, 2 = enamel), each label's voxel and
/// smooth surface.
fn tooth_labels(ctx: &DemoContext) -> crate::Result<Figure> {
    let path = ctx.data.join("tooth_103x94x161_uint8.raw");
    let tooth =
        luz_surface::read_volume(&path).with_context(|| format!("reading {}", path.display()))?;
    let AnyVolume::U8(values) = &tooth else {
        crate::error::bail!("{}: expected uint8 voxels", path.display());
    };
    // The thresholds of data/README.md: 120 = whole tooth, 200 = enamel.
    let labels: Volume<u8> = values.map(|&v| match v {
        200.. => 2,
        120..200 => 1,
        _ => 0,
    });
    let map = Arc::new(AnyVolume::U8(labels));
    let mut row = Vec::new();
    let mut numbers = Vec::new();
    for (label, name) in [(1, "dentin"), (2, "enamel")] {
        let data = Dataset::label("tooth labels", &map, label)?;
        for kind in [SurfaceKind::Voxel, SurfaceKind::Smooth] {
            let s = data.surface(kind)?;
            let n = data.normals(&Method::Gman(None), &s)?;
            let held = s
                .placement
                .as_ref()
                .map_or(String::new(), |p| format!(", {} held back", p.held.total()));
            numbers.push((
                format!("label {label} ({name}), {}", kind.name()),
                format!(
                    "{} vertices, Euler {}, {} components{held}",
                    s.mesh.vertices.len(),
                    s.mesh.euler(),
                    s.mesh.components.len()
                ),
            ));
            row.push((
                s.mesh,
                n.normals.normals,
                format!("{name}, {}", kind.name()),
            ));
        }
    }
    let panels: Vec<(&QuadMesh, &[glam::DVec3], String)> = row
        .iter()
        .map(|(m, n, l)| (m, n.as_slice(), l.clone()))
        .collect();
    let file = render_row(ctx, "smooth/tooth_labels.png", &panels, &View::oblique(), 2)?;
    let mut fig = Figure::new(
        SECTION,
        &file,
        "A label map: the tooth's dentin and enamel",
        "The tooth CT (data/) turned into a label map: 1 = dentin (120 ≤ value < 200), 2 = enamel (value ≥ 200). Each label is its own surface, tracked from its own indicator; its smooth surface is placed against what lies outside each vertex (the other label or the background), so the boundary the two labels share is placed alike from both sides. Top row: dentin, voxel and smooth surface; bottom row: enamel, the same; each with GMAN normals and framed alone. The speckles on the smooth dentin are where that label is only a voxel or two thick (the band of values between the two thresholds that wraps the enamel): the placement's wide binary blob cannot place those vertices on a level set inside their cells and holds them back (their count is below).",
        &ctx.remake(PART),
    )
    .wide();
    for (k, v) in numbers {
        fig = fig.number(&k, v);
    }
    Ok(fig)
}

/// One row of the peer CSV.
struct PeerRow {
    shape: String,
    size: usize,
    input: String,
    tool: String,
    method: String,
    seconds: f64,
    normal_mean: f64,
    pos_mean: f64,
}

/// The rows of the peer CSV, and its date, machine and versions (from the first row).
fn peer_rows() -> crate::Result<(Vec<PeerRow>, String)> {
    let mut lines = PEERS_CSV.lines();
    let header: Vec<&str> = lines.next().context("empty peer CSV")?.split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .with_context(|| format!("peer CSV has no column {name}"))
    };
    let (date, cpu, ext, versions) = (
        col("date")?,
        col("cpu")?,
        col("vector_ext")?,
        col("versions")?,
    );
    let mut rows = Vec::new();
    let mut about = String::new();
    for line in lines.filter(|l| !l.trim().is_empty()) {
        let f: Vec<&str> = line.split(',').collect();
        let get = |name: &str| -> crate::Result<&str> {
            f.get(col(name)?).copied().context("short peer CSV row")
        };
        let num = |name: &str| -> crate::Result<f64> {
            get(name)?
                .parse::<f64>()
                .with_context(|| format!("peer CSV {name}"))
        };
        if about.is_empty() {
            about = format!(
                "measured {} on {} ({}); {}",
                f.get(date).copied().unwrap_or("").get(..10).unwrap_or(""),
                f.get(cpu).copied().unwrap_or(""),
                f.get(ext).copied().unwrap_or(""),
                f.get(versions).copied().unwrap_or("")
            );
        }
        rows.push(PeerRow {
            shape: get("shape")?.into(),
            size: get("size")?.parse().context("peer CSV size")?,
            input: get("input")?.into(),
            tool: get("tool")?.into(),
            method: get("method")?.into(),
            seconds: num("seconds")?,
            normal_mean: num("normal_mean_deg")?,
            pos_mean: num("pos_mean")?,
        });
    }
    Ok((rows, about))
}

/// Time against normal error and against position error, one point per method and size,
/// for the torus (gray and binary inputs in one chart).
fn peer_charts(ctx: &DemoContext) -> crate::Result<Vec<Figure>> {
    let (rows, about) = peer_rows()?;
    let sizes: Vec<String> = {
        let mut s: Vec<usize> = rows.iter().map(|r| r.size).collect();
        s.sort_unstable();
        s.dedup();
        s.iter().map(usize::to_string).collect()
    };
    let mut figures = Vec::new();
    for (what, y_label, pick) in [
        (
            "normal",
            "mean normal error (degrees)",
            (|r: &PeerRow| r.normal_mean) as fn(&PeerRow) -> f64,
        ),
        (
            "position",
            "mean vertex distance to the surface (voxels)",
            |r: &PeerRow| r.pos_mean,
        ),
    ] {
        let mut series: Vec<Series> = Vec::new();
        for r in rows.iter().filter(|r| r.shape == "torus") {
            let label = format!("{} {} ({})", r.tool, r.method, r.input);
            let point = (r.seconds.max(1e-5), pick(r).max(1e-4));
            match series.iter_mut().find(|s| s.label == label) {
                Some(s) => s.points.push(point),
                None => series.push(Series::new(label, vec![point], Style::LineMarkers)),
            }
        }
        let file = format!("smooth/peers_{what}.png");
        Chart {
            title: format!("torus, D = {}: time against {what} error", sizes.join(", ")),
            x_label: "seconds (surface and normals, best of 3)".into(),
            y_label: y_label.into(),
            x_log: true,
            y_log: true,
            series,
        }
        .write(&ctx.file(&file)?.with_extension(""))?;
        figures.push(Figure::new(
            SECTION,
            &file,
            &format!("Surfaces against VTK, scikit-image and ITK: {what} error"),
            &format!(
                "One point per method and size (sizes joined by a line, smallest first), on luz's torus phantom: gray partial-volume voxels at iso-level 0.5 for VTK FlyingEdges3D, scikit-image marching_cubes, ITK cuberille (vertices projected) and luz; the binary voxels for VTK SurfaceNets3D and luz. Errors against the analytic torus at every output vertex. Lower left is better. {about}. The chart is drawn from docs/normals/surfaces_peers.csv, which `python3 benches/surfaces_peers.py` regenerates."
            ),
            &ctx.remake(PART),
        ));
    }
    Ok(figures)
}

/// The smooth gray torus in a WebGL viewer.
fn smooth_viewer(ctx: &DemoContext, d: usize) -> crate::Result<Figure> {
    let phantom = Phantom::new(PhantomKind::Torus, d)?;
    let data = Dataset::phantom(&phantom, true)?;
    let smooth = data.surface(SurfaceKind::Smooth)?;
    let run = data.normals(&Method::Gman(None), &smooth)?;
    let error = run
        .stats
        .as_ref()
        .map(|s| format!("rms {:.4}, mean angle {:.2}°", s.rms, s.mean_deg));
    viewer::write(
        ctx,
        "torus_smooth",
        Figure::new(
            SECTION,
            "",
            &format!("Turn the smooth torus, D = {d}"),
            &format!(
                "The smooth surface of the gray torus (vertices on the curvature-corrected level set, normals of the same field) in a WebGL viewer (three.js): drag to turn, wheel to zoom, right-drag to pan. The .glb file holds the moved positions and their normals; the mesh alone: `luz normals --phantom torus --size {d} --gray --surface smooth --out torus.glb`."
            ),
            &ctx.remake(PART),
        ),
        &smooth.mesh,
        &[Variant {
            label: "smooth surface",
            stem: "smooth",
            normals: &run.normals.normals,
            error,
        }],
        &View::torus(),
    )
}
