//! The normal-comparison renders of `luz demo` (docs/theory.md §4): one tracked surface shaded with
//! the vertex normals of every estimator — face average, Sobel (trilinear and tricubic),
//! GMAN and SMAN — under the same camera, the same single point light and the thesis's
//! local Phong model without ambient term (κ_d = 0.8, κ_s = 0.5, γ = 20), side by side.
//!
//! Two objects: a tracked torus phantom (whose analytic normals give each method's error)
//! and the tracked CT volume of a tooth from `data/`, whose Sobel and GMAN normals are
//! computed from the gray levels. The camera distance is fitted to the mesh so that the
//! object fills the frame.
//!
//! Each object is also shown in the page's linked WebGL viewers ([`super::viewer`]) with
//! the face-average, GMAN and SMAN normals computed here for the still renders (and
//! written as `.glb` files beside them).

use super::viewer::{self, Variant};
use super::{DemoContext, Figure};
use crate::Context as _;
use crate::panel::write_grid;
use glam::DVec3;
use luz_normals::{FaceAverage, Gman, NormalEstimator, Sobel};
use luz_pipeline::comparison::{View, render_panels};
use luz_pipeline::{Dataset, FitSettings, fit, sman_for};
use luz_surface::{Phantom, PhantomKind, QuadMesh};
use luz_trace::ToneMap;
use std::time::Instant;

/// The slug of this part (`luz demo --only comparisons`).
pub const PART: &str = "comparisons";

const SECTION: &str = "Normals in renders";
/// Side of one panel (pixels) in quick mode.
const PANEL: u32 = 320;
/// Side of one panel (pixels) in full mode.
const PANEL_FULL: u32 = 480;

/// Panels per row of a comparison figure: five estimators in rows of three and two, so
/// that each panel is shown at its own size across the page.
const COLUMNS: usize = 3;

/// Side of one panel for this run.
fn panel_size(ctx: &DemoContext) -> u32 {
    if ctx.quick { PANEL } else { PANEL_FULL }
}
/// ART iterations behind the SMAN panels, chosen so that reconstruction plus estimate
/// stays under about 20 s on 2 cores: (torus quick, torus full, tooth).
const SMAN_ITERATIONS: (usize, usize, usize) = (15, 8, 5);
/// Gray threshold of the tooth volume.
const TOOTH_THRESHOLD: f64 = 120.0;

/// Figures this part contributes to `luz demo`: the torus and the tooth, each as one
/// side-by-side image of the estimators followed by its interactive viewers.
pub fn demo(ctx: &DemoContext) -> crate::Result<Vec<Figure>> {
    let d = if ctx.quick { 61 } else { 121 };
    let mut figures = torus(ctx, d)?;
    figures.extend(tooth(ctx)?);
    Ok(figures)
}

/// The panels shown in the interactive viewers, by file stem.
const VIEWER_STEMS: [&str; 3] = ["face", "gman", "sman"];

/// The linked viewers of `mesh` with the face-average, GMAN and SMAN normals of `panels`
/// (reused from the still renders), labelled with their rms error where known.
fn viewer_figure(
    ctx: &DemoContext,
    name: &str,
    title: &str,
    what: &str,
    mesh: &QuadMesh,
    panels: &[Panel],
    view: &View,
) -> crate::Result<Figure> {
    let variants = VIEWER_STEMS
        .iter()
        .map(|stem| {
            let p = panels
                .iter()
                .find(|p| p.stem == *stem)
                .with_context(|| format!("no {stem} panel"))?;
            Ok(Variant {
                label: &p.label,
                stem: p.stem,
                normals: &p.normals,
                error: p
                    .error
                    .map(|(rms, deg)| format!("rms {rms:.4}, mean angle {deg:.2}°")),
            })
        })
        .collect::<crate::Result<Vec<_>>>()?;
    let caption = format!(
        "{what}, the same tracked surface and vertex normals as the still renders above, in three linked WebGL viewers (three.js): drag to turn, wheel to zoom, right-drag to pan; turning one turns all three. Left to right: face average, GMAN, SMAN{}. Lit by one directional light that moves with the camera and a dim sky light; glossy material (three.js MeshStandardMaterial, roughness 0.3), the same in all three. Positions and triangles are shared by the three; each variant is also a .glb file to download (positions, normals, indices; opens in Blender and any glTF viewer).",
        if panels.iter().any(|p| p.error.is_some()) {
            ", each labelled with its error against the analytic normals"
        } else {
            ""
        }
    );
    viewer::write(
        ctx,
        name,
        Figure::new(SECTION, "", title, &caption, &ctx.remake(PART)),
        mesh,
        &variants,
        view,
    )
}

/// One estimator's normals and what they cost.
struct Panel {
    /// Label shown above the panel.
    label: String,
    /// File stem of the single panel.
    stem: &'static str,
    /// Unit normal per vertex.
    normals: Vec<DVec3>,
    /// Seconds the estimate took.
    seconds: f64,
    /// rms and mean angle against the analytic normals (phantoms).
    error: Option<(f64, f64)>,
}

/// Normals of `mesh` by `estimator` on `data`, timed.
fn estimate(
    data: &Dataset,
    estimator: &dyn NormalEstimator,
    label: &str,
    stem: &'static str,
    mesh: &QuadMesh,
) -> crate::Result<Panel> {
    let run = data
        .estimate(estimator, mesh, 1)
        .with_context(|| format!("{label} normals"))?;
    Ok(Panel {
        label: label.into(),
        stem,
        normals: run.normals.normals,
        seconds: run.seconds,
        error: run.stats.map(|s| (s.rms, s.mean_deg)),
    })
}

/// Face average, Sobel trilinear and tricubic, and GMAN normals of `mesh`.
fn standard_panels(data: &Dataset, mesh: &QuadMesh) -> crate::Result<Vec<Panel>> {
    Ok(vec![
        estimate(data, &FaceAverage, "face average", "face", mesh)?,
        estimate(
            data,
            &Sobel::trilinear(),
            "Sobel trilinear",
            "sobel_trilinear",
            mesh,
        )?,
        estimate(
            data,
            &Sobel::tricubic(),
            "Sobel tricubic",
            "sobel_tricubic",
            mesh,
        )?,
        estimate(data, &Gman::thesis()?, "GMAN", "gman", mesh)?,
    ])
}

/// SMAN normals from ART coefficients fitted to `data`'s voxel values (band of 6 voxels
/// around the threshold, λ = 0.1, `iterations` sweeps), measured against `reference`
/// (whose source and shape give the error); the panel's seconds include the fit.
fn sman_panel(
    data: &Dataset,
    reference: &Dataset,
    mesh: &QuadMesh,
    iterations: usize,
) -> crate::Result<Panel> {
    let t = Instant::now();
    let settings = FitSettings::voxels(FitSettings::DEFAULT_BAND, iterations);
    let out = fit(data, &settings, |_, _| {})?;
    let sman = sman_for(mesh, &out.coefficients, out.smoothing.as_ref())?;
    let mut panel = estimate(reference, &sman, "SMAN", "sman", mesh)?;
    panel.seconds = t.elapsed().as_secs_f64();
    Ok(panel)
}

/// The torus phantom of size `d`: its comparison row and its viewers.
fn torus(ctx: &DemoContext, d: usize) -> crate::Result<Vec<Figure>> {
    let phantom = Phantom::new(PhantomKind::Torus, d)?;
    let data = Dataset::phantom(&phantom, false)?;
    let mesh = data.track()?.mesh;
    let mut panels = standard_panels(&data, &mesh)?;
    // SMAN fitted to the binary voxels reproduces their staircase; the thesis fits it to
    // partial-volume (gray) voxels of the same phantom, whose binary volume is the same.
    let fractions = Dataset::phantom(&phantom, true)?;
    let iterations = if ctx.quick {
        SMAN_ITERATIONS.0
    } else {
        SMAN_ITERATIONS.1
    };
    let sman = sman_panel(&fractions, &data, &mesh, iterations)?;
    let sman_note = format!(
        "SMAN: coefficients from {iterations} ART iterations on the partial-volume voxels of the same torus (8³ subsamples per voxel; band 6, λ = 0.1; fitted to the binary voxels it would reproduce their staircase), {:.1} s.",
        sman.seconds
    );
    panels.push(sman);
    let (file, render_seconds) = render_row(ctx, "torus", &mesh, &panels, &View::torus())?;
    let order: Vec<&str> = panels.iter().map(|p| p.label.as_str()).collect();
    let caption = format!(
        "Torus phantom D = {d} (R = D/3, r = D/6), voxelized and tracked with 6-connectivity ({} quads, {} vertices), shaded with the local Phong model without ambient term (κ_d 0.8, κ_s 0.5, γ 20), one point light, no shadows; same camera for every panel, each labelled above it; in reading order: {}. Sobel and GMAN read the binary voxels. {sman_note} The face average shows the voxel staircase as facets; Sobel and GMAN from the binary voxels soften it to faint terraces; SMAN from the partial-volume voxels is the smoothest. The numbers are each method's error against the analytic torus normals (rms of theory eq 3.5, mean angle) and its time.",
        mesh.face_count(),
        mesh.vertices.len(),
        order.join(", ")
    );
    let mut fig = Figure::new(
        SECTION,
        &file,
        &format!("Normal estimators on a tracked torus, D = {d}"),
        &caption,
        &ctx.remake(PART),
    )
    .wide();
    for p in &panels {
        let (rms, mean_deg) = p.error.context("phantom error")?;
        fig = fig
            .number(&format!("rms {}", p.label), format!("{rms:.4}"))
            .number(
                &format!("mean angle {}", p.label),
                format!("{mean_deg:.2}°"),
            );
    }
    for p in &panels {
        fig = fig.number(
            &format!("estimate s {}", p.label),
            format!("{:.3}", p.seconds),
        );
    }
    let fig = fig.number(
        &format!("render s ({} panels {}²)", panels.len(), panel_size(ctx)),
        format!("{render_seconds:.2}"),
    );
    let viewers = viewer_figure(
        ctx,
        "torus",
        &format!("Turn the torus, D = {d}: face average, GMAN, SMAN"),
        &format!("Torus phantom D = {d}"),
        &mesh,
        &panels,
        &View::torus(),
    )?;
    Ok(vec![fig, viewers])
}

/// The tooth CT volume of `data/`, thresholded at [`TOOTH_THRESHOLD`]: its comparison row
/// and its viewers.
fn tooth(ctx: &DemoContext) -> crate::Result<Vec<Figure>> {
    let path = ctx.data.join("tooth_103x94x161_uint8.raw");
    let data = Dataset::read(&path, Some(TOOTH_THRESHOLD))?;
    let mesh = data.track()?.mesh;
    let mut panels = standard_panels(&data, &mesh)?;
    let iterations = SMAN_ITERATIONS.2;
    let sman = sman_panel(&data, &data, &mesh, iterations)?;
    let sman_note = format!(
        "SMAN: coefficients from {iterations} ART iterations on the gray voxels (band 6, λ = 0.1), {:.1} s.",
        sman.seconds
    );
    panels.push(sman);
    let (file, render_seconds) = render_row(ctx, "tooth", &mesh, &panels, &View::oblique())?;
    let order: Vec<&str> = panels.iter().map(|p| p.label.as_str()).collect();
    let [nx, ny, nz] = data.dims();
    let caption = format!(
        "Tooth CT volume ({nx}×{ny}×{nz}, 8 bit) thresholded at {TOOTH_THRESHOLD} and tracked with 6-connectivity ({} quads, {} vertices, {} surfaces), shaded as the torus; in reading order: {}. Sobel and GMAN read the gray levels normalised to [0, 1]. {sman_note}",
        mesh.face_count(),
        mesh.vertices.len(),
        mesh.components.len(),
        order.join(", ")
    );
    let mut fig = Figure::new(
        SECTION,
        &file,
        "Normal estimators on a tracked CT volume (tooth)",
        &caption,
        &ctx.remake(PART),
    )
    .wide();
    for p in &panels {
        fig = fig.number(
            &format!("estimate s {}", p.label),
            format!("{:.3}", p.seconds),
        );
    }
    let fig = fig.number(
        &format!("render s ({} panels {}²)", panels.len(), panel_size(ctx)),
        format!("{render_seconds:.2}"),
    );
    let viewers = viewer_figure(
        ctx,
        "tooth",
        "Turn the tooth: face average, GMAN, SMAN",
        &format!("Tooth CT volume thresholded at {TOOTH_THRESHOLD}"),
        &mesh,
        &panels,
        &View::oblique(),
    )?;
    Ok(vec![fig, viewers])
}

/// Renders `mesh` once per panel with one framing camera and light, writes each panel and
/// the labelled row `compare/NAME.png`; returns that file (relative to the output) and the
/// render seconds.
fn render_row(
    ctx: &DemoContext,
    name: &str,
    mesh: &QuadMesh,
    panels: &[Panel],
    view: &View,
) -> crate::Result<(String, f64)> {
    let normals: Vec<&[DVec3]> = panels.iter().map(|p| p.normals.as_slice()).collect();
    let renders = render_panels(mesh, &normals, view, panel_size(ctx))?;
    let tone = ToneMap::Clamp { exposure: 1.0 };
    let mut images = Vec::with_capacity(panels.len());
    let mut seconds = 0.0;
    for (p, (image, stats)) in panels.iter().zip(&renders) {
        seconds += stats.seconds;
        let single = format!("compare/{name}_{}.png", p.stem);
        image.write_png(&ctx.file(&single)?, tone)?;
        images.push(image.to_srgb8(tone));
    }
    let labels: Vec<&str> = panels.iter().map(|p| p.label.as_str()).collect();
    let file = format!("compare/{name}.png");
    write_grid(
        &ctx.file(&file)?,
        &images,
        &labels,
        panel_size(ctx),
        COLUMNS,
    )?;
    Ok((file, seconds))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_torus_renders_every_panel() {
        let out = std::env::temp_dir().join(format!("luz-compare-test-{}", std::process::id()));
        let ctx = crate::gallery::test_context(&out);
        let figures = torus(&ctx, 21).unwrap();
        let fig = &figures[0];
        let img = image::open(out.join(&fig.file)).unwrap().to_rgb8();
        assert_eq!(
            img.height(),
            2 * (PANEL + crate::panel::LABEL + crate::panel::GAP)
        );
        assert!(img.width() >= 3 * PANEL);
        assert!(fig.wide);
        let rms: Vec<f64> = fig
            .numbers
            .iter()
            .filter(|(k, _)| k.starts_with("rms "))
            .map(|(_, v)| v.parse().unwrap())
            .collect();
        assert!(rms.len() >= 4);
        // GMAN beats the face average on a phantom.
        assert!(rms[3] < rms[0], "{rms:?}");
        // The viewers reuse the face, GMAN and SMAN normals and write one .glb for each.
        let viewers = &figures[1];
        assert_eq!(viewers.file, "viewer/torus.viewer.js");
        assert_eq!(
            viewers.links,
            [
                "viewer/torus_face.glb",
                "viewer/torus_gman.glb",
                "viewer/torus_sman.glb"
            ]
        );
        let script = std::fs::read_to_string(out.join(&viewers.file)).unwrap();
        assert!(script.contains("\"label\":\"GMAN\"") && script.contains("rms 0."));
        let _ = std::fs::remove_dir_all(out);
    }
}
