//! The normal-comparison renders of `luz demo` (SPEC §4): one tracked surface shaded with
//! the vertex normals of every estimator — face average, Sobel (trilinear and tricubic),
//! GMAN and SMAN — under the same camera, the same single point light and the thesis's
//! local Phong model without ambient term (κ_d = 0.8, κ_s = 0.5, γ = 20), side by side.
//!
//! Two objects: a tracked torus phantom (whose analytic normals give each method's error)
//! and the tracked CT volume of a tooth from `data/`, whose Sobel and GMAN normals are
//! computed from the gray levels. The camera distance is fitted to the mesh so that the
//! object fills the frame.

use crate::art::{PhantomKind, Problem};
use crate::demo::{DemoContext, Figure};
use anyhow::Context as _;
use glam::{DVec3, Vec3};
use luz_normals::{ErrorStats, FaceAverage, Gman, NormalEstimator, Sobel, Source};
use luz_surface::{AnalyticShape, Connectivity, QuadMesh, track};
use luz_trace::{
    Camera, IntegratorKind, Material, Mesh, PointLight, Primitive, RenderSettings, SceneBuilder,
    ToneMap,
};
use plotters::prelude::*;
use std::path::Path;
use std::time::Instant;

const SECTION: &str = "Normals in renders";
const COMMAND: &str = "luz demo --quick";
/// Side of one panel (pixels) in quick mode.
const PANEL: u32 = 320;
/// Side of one panel (pixels) in full mode.
const PANEL_FULL: u32 = 480;

/// Side of one panel for this run.
fn panel_size(ctx: &DemoContext) -> u32 {
    if ctx.quick { PANEL } else { PANEL_FULL }
}
/// Height of the label strip above the panels (pixels).
const LABEL: u32 = 26;
/// ART iterations behind the SMAN panels, chosen so that reconstruction plus estimate
/// stays under about 20 s on 2 cores: (torus quick, torus full, tooth).
const SMAN_ITERATIONS: (usize, usize, usize) = (15, 8, 5);
/// Gray threshold of the tooth volume.
const TOOTH_THRESHOLD: f64 = 120.0;

/// Figures this part contributes to `luz demo`: the torus and the tooth, each as one
/// side-by-side image of the estimators.
pub fn demo(ctx: &DemoContext) -> anyhow::Result<Vec<Figure>> {
    let d = if ctx.quick { 61 } else { 121 };
    Ok(vec![torus(ctx, d)?, tooth(ctx)?])
}

/// A camera direction and a light direction relative to it.
#[derive(Debug, Clone, Copy)]
struct View {
    /// Viewing direction (from the camera towards the object).
    forward: Vec3,
    /// Roughly upwards in the image.
    up: Vec3,
    /// Vertical field of view (degrees).
    fov_deg: f32,
    /// Light direction from the object towards the light, in camera axes
    /// (right, up, towards the camera).
    light: Vec3,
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
}

/// Normals of `mesh` by `estimator`, timed.
fn estimate(
    estimator: &dyn NormalEstimator,
    label: &str,
    stem: &'static str,
    source: &Source<'_>,
    mesh: &QuadMesh,
) -> anyhow::Result<Panel> {
    let t = Instant::now();
    let n = estimator
        .estimate(source, mesh)
        .with_context(|| format!("{label} normals"))?;
    Ok(Panel {
        label: label.into(),
        stem,
        normals: n.normals,
        seconds: t.elapsed().as_secs_f64(),
    })
}

/// Face average, Sobel trilinear and tricubic, and GMAN normals of `mesh`.
fn standard_panels(source: &Source<'_>, mesh: &QuadMesh) -> anyhow::Result<Vec<Panel>> {
    Ok(vec![
        estimate(&FaceAverage, "face average", "face", source, mesh)?,
        estimate(
            &Sobel::trilinear(),
            "Sobel trilinear",
            "sobel_trilinear",
            source,
            mesh,
        )?,
        estimate(
            &Sobel::tricubic(),
            "Sobel tricubic",
            "sobel_tricubic",
            source,
            mesh,
        )?,
        estimate(&Gman::thesis()?, "GMAN", "gman", source, mesh)?,
    ])
}

/// SMAN normals from ART coefficients fitted to `problem`'s voxel values (band of 6 voxels
/// around the threshold, λ = 0.1, `iterations` sweeps); the panel's seconds include the
/// reconstruction.
fn sman_panel(problem: &Problem, mesh: &QuadMesh, iterations: usize) -> anyhow::Result<Panel> {
    let t = Instant::now();
    let settings = crate::art::voxel_settings(6, iterations);
    let out = crate::art::reconstruct(problem, &settings, |_, _| {})?;
    let kernel = crate::art::smoothing(settings.smooth)?;
    let normals = crate::art::sman_normals(mesh, &out.coefficients, kernel.as_ref())?;
    Ok(Panel {
        label: "SMAN".into(),
        stem: "sman",
        normals,
        seconds: t.elapsed().as_secs_f64(),
    })
}

/// The torus phantom of size `d`.
fn torus(ctx: &DemoContext, d: usize) -> anyhow::Result<Figure> {
    let problem = Problem::phantom(PhantomKind::Torus, d, false)?;
    let shape = luz_surface::Torus::of_size(d)?;
    let mesh = track(&problem.binary, Connectivity::Six)?;
    let source = Source::binary(&problem.binary);
    let mut panels = standard_panels(&source, &mesh)?;
    // SMAN fitted to the binary voxels reproduces their staircase; the thesis fits it to
    // partial-volume (gray) voxels of the same phantom, whose binary volume is the same.
    let fractions = Problem::phantom(PhantomKind::Torus, d, true)?;
    anyhow::ensure!(
        fractions.binary == problem.binary,
        "gray and binary torus phantoms differ"
    );
    let iterations = if ctx.quick {
        SMAN_ITERATIONS.0
    } else {
        SMAN_ITERATIONS.1
    };
    let sman = sman_panel(&fractions, &mesh, iterations)?;
    let sman_note = format!(
        "SMAN: coefficients from {iterations} ART iterations on the partial-volume voxels of the same torus (8³ subsamples per voxel; band 6, λ = 0.1; fitted to the binary voxels it would reproduce their staircase), {:.1} s.",
        sman.seconds
    );
    panels.push(sman);
    let view = View {
        forward: Vec3::new(0.0, 1.0, -0.85).normalize(),
        up: Vec3::Z,
        fov_deg: 30.0,
        light: Vec3::new(-0.5, 0.6, 0.65).normalize(),
    };
    let (file, render_seconds) = render_row(ctx, "torus", &mesh, &panels, &view)?;
    let order: Vec<&str> = panels.iter().map(|p| p.label.as_str()).collect();
    let caption = format!(
        "Torus phantom D = {d} (R = D/3, r = D/6), voxelized and tracked with 6-connectivity ({} quads, {} vertices), shaded with the local Phong model without ambient term (κ_d 0.8, κ_s 0.5, γ 20), one point light, no shadows; same camera for every panel. Left to right: {}. Sobel and GMAN read the binary voxels. {sman_note} The face average shows the voxel staircase as facets; Sobel and GMAN from the binary voxels soften it to faint terraces; SMAN from the partial-volume voxels is the smoothest. The numbers are each method's error against the analytic torus normals (rms of SPEC eq 3.5, mean angle) and its time.",
        mesh.face_count(),
        mesh.vertices.len(),
        order.join(", ")
    );
    let mut fig = Figure::new(
        SECTION,
        &file,
        &format!("Normal estimators on a tracked torus, D = {d}"),
        &caption,
        COMMAND,
    );
    for p in &panels {
        let e = ErrorStats::against_shape(&p.normals, &mesh, &shape as &dyn AnalyticShape)?;
        fig = fig
            .number(&format!("rms {}", p.label), format!("{:.4}", e.rms))
            .number(
                &format!("mean angle {}", p.label),
                format!("{:.2}°", e.mean_deg),
            );
    }
    for p in &panels {
        fig = fig.number(
            &format!("estimate s {}", p.label),
            format!("{:.3}", p.seconds),
        );
    }
    Ok(fig.number(
        &format!("render s ({} panels {}²)", panels.len(), panel_size(ctx)),
        format!("{render_seconds:.2}"),
    ))
}

/// The tooth CT volume of `data/`, thresholded at [`TOOTH_THRESHOLD`].
fn tooth(ctx: &DemoContext) -> anyhow::Result<Figure> {
    let path = ctx.data.join("tooth_103x94x161_uint8.raw");
    let gray = luz_surface::io::read_raw_with_sidecar(&path)
        .with_context(|| format!("reading {}", path.display()))?
        .to_f32();
    let problem = Problem::volume(&path, Some(TOOTH_THRESHOLD))?;
    let mesh = track(&problem.binary, Connectivity::Six)?;
    let source = Source::with_gray(&problem.binary, &gray)?;
    let mut panels = standard_panels(&source, &mesh)?;
    let iterations = SMAN_ITERATIONS.2;
    let sman = sman_panel(&problem, &mesh, iterations)?;
    let sman_note = format!(
        "SMAN: coefficients from {iterations} ART iterations on the gray voxels (band 6, λ = 0.1), {:.1} s.",
        sman.seconds
    );
    panels.push(sman);
    let view = View {
        forward: Vec3::new(0.6, 1.0, -0.25).normalize(),
        up: Vec3::Z,
        fov_deg: 30.0,
        light: Vec3::new(-0.35, 0.45, 0.85).normalize(),
    };
    let (file, render_seconds) = render_row(ctx, "tooth", &mesh, &panels, &view)?;
    let order: Vec<&str> = panels.iter().map(|p| p.label.as_str()).collect();
    let [nx, ny, nz] = problem.binary.dims();
    let caption = format!(
        "Tooth CT volume ({nx}×{ny}×{nz}, 8 bit) thresholded at {TOOTH_THRESHOLD} and tracked with 6-connectivity ({} quads, {} vertices, {} surfaces), shaded as the torus. Left to right: {}. Sobel and GMAN read the gray levels normalised to [0, 1]. {sman_note}",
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
        COMMAND,
    );
    for p in &panels {
        fig = fig.number(
            &format!("estimate s {}", p.label),
            format!("{:.3}", p.seconds),
        );
    }
    Ok(fig.number(
        &format!("render s ({} panels {}²)", panels.len(), panel_size(ctx)),
        format!("{render_seconds:.2}"),
    ))
}

/// A camera looking along `view.forward` at the centre of `points`, at the distance that
/// just fits them into a square image of `size` pixels (8% margin).
fn fit_camera(points: &[Vec3], view: &View, size: u32) -> anyhow::Result<(Camera, Vec3, f32)> {
    let (lo, hi) = points.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    anyhow::ensure!(
        lo.is_finite() && hi.is_finite(),
        "empty mesh: nothing to render"
    );
    let centre = 0.5 * (lo + hi);
    let forward = view.forward.normalize();
    let right = forward.cross(view.up).normalize();
    let up = right.cross(forward);
    let t = (0.5 * view.fov_deg.to_radians()).tan() / 1.08;
    // A point at offset (u, v, w) from the centre fits if max(|u|, |v|) ≤ t·(dist + w).
    let dist = points
        .iter()
        .map(|p| {
            let q = *p - centre;
            q.dot(right).abs().max(q.dot(up).abs()) / t - q.dot(forward)
        })
        .fold(0.0f32, f32::max)
        .max(1e-3);
    let eye = centre - dist * forward;
    let cam = Camera::look_at(eye, centre, up, view.fov_deg, size, size)?;
    let l = view.light.normalize();
    let light = centre + 3.0 * dist * (l.x * right + l.y * up - l.z * forward);
    Ok((cam, light, dist))
}

/// Renders `mesh` once per panel, writes each panel and the labelled row
/// `compare/NAME.png`; returns that file (relative to the output) and the render seconds.
fn render_row(
    ctx: &DemoContext,
    name: &str,
    mesh: &QuadMesh,
    panels: &[Panel],
    view: &View,
) -> anyhow::Result<(String, f64)> {
    let positions: Vec<Vec3> = mesh.vertices.iter().map(|v| v.as_vec3()).collect();
    let (camera, light, _) = fit_camera(&positions, view, panel_size(ctx))?;
    let mut images = Vec::with_capacity(panels.len());
    let mut seconds = 0.0;
    for p in panels {
        let normals = p.normals.iter().map(|n| n.as_vec3()).collect();
        let m = Mesh::new(
            positions.clone(),
            Some(normals),
            Vec::new(),
            mesh.quads.clone(),
        )?;
        let mut b = SceneBuilder::new(camera).settings(RenderSettings {
            integrator: IntegratorKind::Local,
            shadows: false,
            background: Vec3::splat(0.02),
            ..RenderSettings::default()
        });
        let mat = b.material(Material::thesis_phong())?;
        b.shape(Primitive::Mesh(m), mat, None)?;
        b.point_light(PointLight::new(light, Vec3::ONE)?);
        let scene = b.build()?;
        let (image, stats) = luz_trace::render(&scene);
        seconds += stats.seconds;
        let single = format!("compare/{name}_{}.png", p.stem);
        image.write_png(&ctx.file(&single)?, ToneMap::Clamp { exposure: 1.0 })?;
        images.push(image.to_srgb8(ToneMap::Clamp { exposure: 1.0 }));
    }
    let labels: Vec<&str> = panels.iter().map(|p| p.label.as_str()).collect();
    let file = format!("compare/{name}.png");
    write_row(&ctx.file(&file)?, &images, &labels, panel_size(ctx))?;
    Ok((file, seconds))
}

/// Pastes square RGB panels of side `size` into one row with a 4-pixel gap and writes it
/// with each panel's label above it.
fn write_row(path: &Path, panels: &[Vec<u8>], labels: &[&str], size: u32) -> anyhow::Result<()> {
    const GAP: u32 = 4;
    let n = panels.len() as u32;
    let width = n * size + (n + 1) * GAP;
    let height = size + LABEL + GAP;
    let mut buf = vec![255u8; (width * height * 3) as usize];
    for (i, panel) in panels.iter().enumerate() {
        anyhow::ensure!(
            panel.len() == (size * size * 3) as usize,
            "panel {i} has {} bytes, expected {size}²·3",
            panel.len()
        );
        let x0 = GAP + i as u32 * (size + GAP);
        for y in 0..size {
            let src = (y * size * 3) as usize;
            let dst = (((y + LABEL) * width + x0) * 3) as usize;
            buf[dst..dst + (size * 3) as usize]
                .copy_from_slice(&panel[src..src + (size * 3) as usize]);
        }
    }
    crate::chart::register_font();
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        let style = TextStyle::from(("sans-serif", 18).into_font())
            .color(&BLACK)
            .pos(plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Center,
                plotters::style::text_anchor::VPos::Center,
            ));
        for (i, label) in labels.iter().enumerate() {
            let cx = GAP + i as u32 * (size + GAP) + size / 2;
            root.draw_text(label, &style, (cx as i32, (LABEL / 2) as i32))
                .map_err(|e| anyhow::anyhow!("drawing label {label}: {e}"))?;
        }
        root.present()
            .map_err(|e| anyhow::anyhow!("drawing labels: {e}"))?;
    }
    image::RgbImage::from_raw(width, height, buf)
        .context("row buffer size")?
        .save(path)
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fitted_camera_sees_every_vertex_inside_the_frame() {
        let pts: Vec<Vec3> = (0..200)
            .map(|i| {
                let a = i as f32 * 0.1;
                Vec3::new(10.0 * a.cos(), 6.0 * a.sin(), (i % 7) as f32 - 3.0)
            })
            .collect();
        let view = View {
            forward: Vec3::new(0.0, 1.0, -0.85).normalize(),
            up: Vec3::Z,
            fov_deg: 30.0,
            light: Vec3::Z,
        };
        let (cam, _, _) = fit_camera(&pts, &view, 100).unwrap();
        let mut touches = false;
        for p in &pts {
            let (x, y) = cam.project(*p).expect("in front of the camera");
            assert!(
                (0.0..100.0).contains(&x) && (0.0..100.0).contains(&y),
                "{x} {y}"
            );
            touches |= !(6.0..=94.0).contains(&x) || !(6.0..=94.0).contains(&y);
        }
        assert!(touches, "the object should fill the frame");
    }

    #[test]
    fn small_torus_renders_every_panel() {
        let out = std::env::temp_dir().join(format!("luz-compare-test-{}", std::process::id()));
        let ctx = DemoContext {
            out: out.clone(),
            quick: true,
            data: crate::demo::data_dir(),
        };
        let fig = torus(&ctx, 21).unwrap();
        let img = image::open(out.join(&fig.file)).unwrap().to_rgb8();
        assert_eq!(img.height(), PANEL + LABEL + 4);
        assert!(img.width() >= 5 * PANEL);
        let rms: Vec<f64> = fig
            .numbers
            .iter()
            .filter(|(k, _)| k.starts_with("rms "))
            .map(|(_, v)| v.parse().unwrap())
            .collect();
        assert!(rms.len() >= 4);
        // GMAN beats the face average on a phantom.
        assert!(rms[3] < rms[0], "{rms:?}");
        let _ = std::fs::remove_dir_all(out);
    }
}
