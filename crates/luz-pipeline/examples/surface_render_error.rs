//! How far renders of luz's surfaces are from the render of the true torus.
//!
//! The luz torus phantom of size D (default 101: R = D/3, r = D/6, partial-volume gray
//! levels, 3 voxels of margin) is rendered with one camera and one side light:
//!
//! * **reference**: a fine triangle mesh of the analytic torus (1440 × 720 segments) with
//!   the analytic normals at its vertices;
//! * **voxel + GMAN**: the tracked voxel surface (vertices at voxel corners) with GMAN
//!   normals of the gray levels, and the same from the binary voxels;
//! * **smooth, gray**: the smooth surface (`Dataset::surface(SurfaceKind::Smooth)`, the
//!   vertices placed on the level set of the gray levels' blob expansion) with its own
//!   normals (`Dataset::normals(gman)`, the placement's field at the placed vertices);
//! * **smooth, binary**: the same from the binary phantom (the placement's binary blob);
//! * two controls: the voxel and the smooth (gray) surface with the *analytic* normals at
//!   their vertices, which separate what the geometry and the tracer's interpolation cost
//!   from what the estimated normals cost.
//!
//! The camera is luz-pipeline's [`framing_camera`] for the torus view (from above the
//! equator, z up, 30°) framing the reference mesh; the shading is [`comparison_scene`]'s:
//! the thesis's Phong material (κ_d 0.8, κ_s 0.5, γ 20) without ambient term, the local
//! model without shadows and without fall-off, background 0.02. The one white point light
//! is not the comparison's light near the camera but a side light: at three camera
//! distances in the direction (0.9, 0.45, 0.1) of the camera axes (right, up, towards the
//! camera), the grazing light of tests/shadow_terminator.rs, under which the terminator
//! runs across the visible surface. One sample per pixel, at the pixel centre.
//!
//! **The measure.** A pixel's intensity I is the mean of its linear RGB (all gray here). A
//! pixel is *off* when `|I − I_ref| > 0.1 · max(I_ref, FLOOR)` with `FLOOR` = 0.05 (a
//! fully lit diffuse pixel is 0.8, the highlight reaches 1.3; the floor keeps the
//! terminator and unlit pixels, where I_ref → 0, from counting differences below 0.005;
//! `--floor F` changes it). Each image's *object boundary* is the set of pixels whose
//! centre ray hits the object while a 4-neighbour's misses or the other way round, or
//! whose hit lies more than 0.03·D (3 voxels at D = 101) nearer or farther than a
//! 4-neighbour's (an occluding contour inside the object: the near tube in front of the
//! far inner wall). The **band** is every pixel within 3 px (Euclidean, centre to centre)
//! of either image's boundary, plus every pixel one image covers and the other does not
//! (background against object counts there, as a silhouette error). The **interior** is
//! every pixel both images cover, outside the band. The table gives, per luz mesh, the
//! share of the band's pixels and of the interior's pixels that are off (the band's share
//! counts all its pixels, background in both included), and the mean |I − I_ref| over the
//! interior. It also counts each render's *leak pixels*: all four neighbours hit the object
//! and this pixel's ray misses it or hits more than 0.03·D behind every neighbour, a ray
//! that went through a crack of the mesh (a few per image, in the reference's triangles
//! and in luz's quads alike); their 3-pixel discs fall in the band.
//!
//! At D = 101, 480², floor 0.05 (band and interior off; the interior's mean |ΔI|):
//!
//! | mesh | band | interior | mean \|ΔI\| |
//! |---|---|---|---|
//! | voxel + GMAN, gray | 25.3 % | 5.34 % | 0.0041 |
//! | smooth, gray | 0.50 % | 0.155 % | 0.0009 |
//! | voxel + GMAN, binary | 29.7 % | 38.4 % | 0.0280 |
//! | smooth, binary | 3.81 % | 12.0 % | 0.0084 |
//! | voxel + analytic normals | 25.3 % | 1.70 % | 0.0026 |
//! | smooth (gray) + analytic normals | 0.52 % | 0.000 % | 0.0002 |
//!
//! The smooth surface's outline is right (under 1 % of the band off, against a quarter for
//! the voxel surface), and so is its interior: what its own normals leave (mean error
//! 0.14°) is off along the terminators, where I_ref < 0.05 makes the tolerance 0.005. With
//! the α = 35 placement blob alone (normal mean 0.34°; this example at commit 62793e1) the
//! interior was 2.32 % off.
//!
//! ```text
//! cargo run --release -p luz-pipeline --example surface_render_error
//! cargo run --release -p luz-pipeline --example surface_render_error -- --png DIR
//! ```
//!
//! Options: `--size D` (default 101), `--resolution N` (square image side in pixels,
//! default 480), `--floor F` (default 0.05), `--png DIR` writes into DIR (created if
//! missing):
//! * `render_gray.png`: reference | voxel + GMAN (gray) | smooth (gray);
//! * `render_binary.png`: reference | voxel + GMAN (binary) | smooth (binary);
//! * `difference.png`: one panel per luz mesh (voxel gray, smooth gray, voxel binary,
//!   smooth binary): interior pixels within tolerance dark gray, band pixels within
//!   tolerance dark blue, off pixels red (interior) or yellow (band);
//! * `abs_difference.png`: the same panels as |I − I_ref| × 5 in gray (sRGB-encoded, which
//!   lifts small differences).

use glam::{DVec3, Vec3};
use luz_pipeline::comparison::{View, comparison_scene, framing_camera, trace_mesh};
use luz_pipeline::{Dataset, Method, SurfaceKind};
use luz_surface::{AnalyticShape, Phantom, PhantomKind, Torus};
use luz_trace::{Camera, Image, Mesh, Scene, ToneMap, render};
use std::path::{Path, PathBuf};

/// Default floor of the relative tolerance (linear intensity).
const FLOOR: f64 = 0.05;
/// Relative tolerance.
const TOLERANCE: f64 = 0.1;
/// Width of the silhouette band (pixels).
const BAND: i32 = 3;
/// A depth jump between 4-neighbours larger than this times D is an occluding contour.
const JUMP: f32 = 0.03;

type Res<T> = Result<T, Box<dyn std::error::Error>>;

struct Options {
    size: usize,
    resolution: u32,
    floor: f64,
    png: Option<PathBuf>,
}

fn options() -> Res<Options> {
    let mut o = Options {
        size: 101,
        resolution: 480,
        floor: FLOOR,
        png: None,
    };
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().ok_or_else(|| format!("{a} needs a value"));
        match a.as_str() {
            "--size" => o.size = value()?.parse()?,
            "--resolution" => o.resolution = value()?.parse()?,
            "--floor" => o.floor = value()?.parse()?,
            "--png" => o.png = Some(PathBuf::from(value()?)),
            _ => {
                return Err(format!(
                    "unknown argument {a}; options: --size D, --resolution N, --floor F, --png DIR"
                )
                .into());
            }
        }
    }
    if !(9..=401).contains(&o.size) {
        return Err(format!("--size {}: must lie in 9..=401", o.size).into());
    }
    if !(64..=4096).contains(&o.resolution) {
        return Err(format!("--resolution {}: must lie in 64..=4096", o.resolution).into());
    }
    if !(o.floor.is_finite() && o.floor >= 0.0) {
        return Err(format!("--floor {}: must be finite and >= 0", o.floor).into());
    }
    Ok(o)
}

/// A triangle mesh of the torus with `nu` segments around the axis and `nv` around the
/// tube, with the analytic normals at its vertices (as tests/shadow_terminator.rs).
fn torus_mesh(t: &Torus, nu: u32, nv: u32) -> Res<Mesh> {
    let mut positions = Vec::with_capacity((nu * nv) as usize);
    let mut normals = Vec::with_capacity((nu * nv) as usize);
    for i in 0..nu {
        let u = f64::from(i) / f64::from(nu) * std::f64::consts::TAU;
        for j in 0..nv {
            let v = f64::from(j) / f64::from(nv) * std::f64::consts::TAU;
            let n = DVec3::new(v.cos() * u.cos(), v.cos() * u.sin(), v.sin());
            let c = DVec3::new(u.cos(), u.sin(), 0.0) * t.major;
            positions.push((t.centre + c + n * t.minor).as_vec3());
            normals.push(n.as_vec3());
        }
    }
    let id = |i: u32, j: u32| (i % nu) * nv + (j % nv);
    let mut triangles = Vec::with_capacity((2 * nu * nv) as usize);
    for i in 0..nu {
        for j in 0..nv {
            // (∂/∂u × ∂/∂v) points outwards: counter-clockwise seen from outside.
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    Ok(Mesh::new(positions, Some(normals), triangles, Vec::new())?)
}

/// One rendered mesh: its image, the intensity of every pixel and, where the centre ray
/// hits the object, the hit distance.
struct Render {
    image: Image,
    intensity: Vec<f64>,
    depth: Vec<Option<f32>>,
}

fn render_mesh(mesh: Mesh, camera: Camera, light: Vec3) -> Res<Render> {
    let scene: Scene = comparison_scene(mesh, camera, light)?;
    let (image, _) = render(&scene);
    let (w, h) = (camera.width, camera.height);
    let depth = (0..w * h)
        .map(|i| {
            let ray = scene.camera.ray((i % w) as f32 + 0.5, (i / w) as f32 + 0.5);
            scene.intersect(&ray).map(|hit| hit.t)
        })
        .collect();
    let intensity = image
        .rgb
        .iter()
        .map(|c| f64::from(c.element_sum()) / 3.0)
        .collect();
    Ok(Render {
        image,
        intensity,
        depth,
    })
}

/// The pixels of `r`'s object boundary (module docs).
fn boundary(r: &Render, w: i32, h: i32, jump: f32) -> Vec<bool> {
    let mut b = vec![false; (w * h) as usize];
    let differ = |p: Option<f32>, q: Option<f32>| match (p, q) {
        (Some(a), Some(c)) => (a - c).abs() > jump,
        (None, None) => false,
        _ => true,
    };
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            for (u, v) in [(x + 1, y), (x, y + 1)] {
                if u < w && v < h {
                    let j = (v * w + u) as usize;
                    if differ(r.depth[i], r.depth[j]) {
                        b[i] = true;
                        b[j] = true;
                    }
                }
            }
        }
    }
    b
}

/// Pixels whose centre ray went through the surface: all four neighbours hit the object
/// and this ray misses it or hits it more than `jump` farther than every neighbour (a ray
/// through a crack of the mesh, seen on the far side of the object or not at all).
fn leaks(r: &Render, w: i32, h: i32, jump: f32) -> usize {
    let mut n = 0;
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let at = |u: i32, v: i32| r.depth[(v * w + u) as usize];
            let near = [at(x - 1, y), at(x + 1, y), at(x, y - 1), at(x, y + 1)];
            if near.iter().any(Option::is_none) {
                continue;
            }
            let far = near.iter().flatten().fold(0.0f32, |a, &b| a.max(b)) + jump;
            if at(x, y).is_none_or(|t| t > far) {
                n += 1;
            }
        }
    }
    n
}

/// Where a pixel is: background in both images outside the band, the band, the interior.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Region {
    Outside,
    Band,
    Interior,
}

fn regions(reference: &Render, other: &Render, w: i32, h: i32, jump: f32) -> Vec<Region> {
    let (b0, b1) = (boundary(reference, w, h, jump), boundary(other, w, h, jump));
    let mut band = vec![false; (w * h) as usize];
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            if !(b0[i] || b1[i]) {
                continue;
            }
            for dy in -BAND..=BAND {
                for dx in -BAND..=BAND {
                    let (u, v) = (x + dx, y + dy);
                    if dx * dx + dy * dy <= BAND * BAND && u >= 0 && v >= 0 && u < w && v < h {
                        band[(v * w + u) as usize] = true;
                    }
                }
            }
        }
    }
    (0..(w * h) as usize)
        .map(|i| {
            let (a, b) = (reference.depth[i].is_some(), other.depth[i].is_some());
            if band[i] || a != b {
                Region::Band
            } else if a && b {
                Region::Interior
            } else {
                Region::Outside
            }
        })
        .collect()
}

/// The measure of one luz mesh against the reference.
struct Measure {
    band: usize,
    band_off: usize,
    interior: usize,
    interior_off: usize,
    interior_abs: f64,
    /// Per pixel: region and off.
    map: Vec<(Region, bool)>,
}

fn measure(reference: &Render, other: &Render, w: i32, h: i32, jump: f32, floor: f64) -> Measure {
    let reg = regions(reference, other, w, h, jump);
    let mut m = Measure {
        band: 0,
        band_off: 0,
        interior: 0,
        interior_off: 0,
        interior_abs: 0.0,
        map: Vec::with_capacity(reg.len()),
    };
    for (i, &r) in reg.iter().enumerate() {
        let (a, b) = (reference.intensity[i], other.intensity[i]);
        let off = (b - a).abs() > TOLERANCE * a.max(floor);
        match r {
            Region::Band => {
                m.band += 1;
                m.band_off += usize::from(off);
            }
            Region::Interior => {
                m.interior += 1;
                m.interior_off += usize::from(off);
                m.interior_abs += (b - a).abs();
            }
            Region::Outside => {}
        }
        m.map.push((r, off && r != Region::Outside));
    }
    m.interior_abs /= m.interior.max(1) as f64;
    m
}

fn percent(n: usize, of: usize) -> f64 {
    100.0 * n as f64 / of.max(1) as f64
}

/// Pastes images of one size side by side with 4-pixel white gaps and writes an sRGB PNG.
fn write_row(path: &Path, images: &[&Image]) -> Res<()> {
    let gap = 4;
    let (w, h) = (images[0].width, images[0].height);
    let n = images.len() as u32;
    let width = w * n + gap * (n - 1);
    let mut rgb = vec![Vec3::ONE; (width * h) as usize];
    for (k, img) in images.iter().enumerate() {
        for y in 0..h {
            for x in 0..w {
                rgb[(y * width + k as u32 * (w + gap) + x) as usize] = img.pixel(x, y);
            }
        }
    }
    let row = Image {
        width,
        height: h,
        rgb,
        stokes: None,
    };
    row.write_png(path, ToneMap::Clamp { exposure: 1.0 })?;
    println!("wrote {}", path.display());
    Ok(())
}

/// The map of a measure: off pixels red (interior) or yellow (band), the rest of the
/// interior dark gray, the rest of the band dark blue.
fn off_map(m: &Measure, w: u32, h: u32) -> Image {
    let rgb = m
        .map
        .iter()
        .map(|&(r, off)| match (r, off) {
            (Region::Interior, true) => Vec3::new(1.0, 0.0, 0.0),
            (Region::Band, true) => Vec3::new(1.0, 0.85, 0.0),
            (Region::Interior, false) => Vec3::splat(0.12),
            (Region::Band, false) => Vec3::new(0.02, 0.03, 0.2),
            (Region::Outside, _) => Vec3::ZERO,
        })
        .collect();
    Image {
        width: w,
        height: h,
        rgb,
        stokes: None,
    }
}

/// |I − I_ref| × 5 in gray.
fn abs_map(reference: &Render, other: &Render, w: u32, h: u32) -> Image {
    let rgb = reference
        .intensity
        .iter()
        .zip(&other.intensity)
        .map(|(a, b)| Vec3::splat((5.0 * (b - a).abs()).min(1.0) as f32))
        .collect();
    Image {
        width: w,
        height: h,
        rgb,
        stokes: None,
    }
}

fn main() -> Res<()> {
    let o = options()?;
    let t0 = std::time::Instant::now();
    let d = o.size;
    let phantom = Phantom::new(PhantomKind::Torus, d)?;
    let torus = Torus::of_size(d)?;
    let reference_mesh = torus_mesh(&torus, 1440, 720)?;
    let view = View {
        light: Vec3::new(0.9, 0.45, 0.1).normalize(),
        ..View::torus()
    };
    // The camera framing the reference; the light at three camera distances from the
    // centre in the direction `view.light`.
    let (camera, light) =
        framing_camera(&reference_mesh.positions, &view, o.resolution, o.resolution)?;

    let (w, h) = (o.resolution as i32, o.resolution as i32);
    let jump = JUMP * d as f32;
    let reference = render_mesh(reference_mesh, camera, light)?;

    let gray = Dataset::phantom(&phantom, true)?;
    let binary = Dataset::phantom(&phantom, false)?;
    let gman = Method::Gman(None);
    let shape = phantom.shape()?;
    // (label, render, note); the last two rows are controls: the voxel and the smooth
    // (gray) surface with the analytic normals at their vertices.
    let mut rows: Vec<(String, Render, String)> = Vec::new();
    for (label, data, kind, analytic) in [
        ("voxel + GMAN, gray", &gray, SurfaceKind::Voxel, false),
        ("smooth, gray", &gray, SurfaceKind::Smooth, false),
        ("voxel + GMAN, binary", &binary, SurfaceKind::Voxel, false),
        ("smooth, binary", &binary, SurfaceKind::Smooth, false),
        ("voxel + analytic n.", &gray, SurfaceKind::Voxel, true),
        ("smooth gray + anal. n.", &gray, SurfaceKind::Smooth, true),
    ] {
        let surface = data.surface(kind)?;
        let mut note = format!("{} quads", surface.mesh.quads.len());
        if let Some(p) = &surface.placement {
            note += &format!(
                ", held back {} off level, {} folds",
                p.held.off_level, p.held.folds
            );
        }
        let normals = if analytic {
            surface
                .mesh
                .vertices
                .iter()
                .map(|&p| shape.normal(p))
                .collect()
        } else {
            let n = data.normals(&gman, &surface)?;
            if let Some(s) = &n.stats {
                note += &format!(", normals mean {:.3}° p95 {:.3}°", s.mean_deg, s.p95_deg);
            }
            n.normals.normals
        };
        let mesh = trace_mesh(&surface.mesh, &normals)?;
        rows.push((label.to_string(), render_mesh(mesh, camera, light)?, note));
    }

    println!(
        "torus D = {d} (R = {:.2}, r = {:.2}), {}² pixels, side light; off: |I − I_ref| > {} · max(I_ref, {}); band: {BAND} px around either boundary (depth jump > {jump:.2})",
        torus.major, torus.minor, o.resolution, TOLERANCE, o.floor
    );
    println!(
        "{:22} {:>10} {:>9} {:>10} {:>10} {:>12}",
        "mesh", "band px", "band off", "interior", "int. off", "int. mean|ΔI|"
    );
    let mut measures = Vec::new();
    for (label, r, note) in &rows {
        let m = measure(&reference, r, w, h, jump, o.floor);
        let note = format!("{note}, {} leak px", leaks(r, w, h, jump));
        println!(
            "{:22} {:>10} {:>8.3}% {:>10} {:>9.3}% {:>12.4}   ({note})",
            label,
            m.band,
            percent(m.band_off, m.band),
            m.interior,
            percent(m.interior_off, m.interior),
            m.interior_abs
        );
        measures.push(m);
    }
    println!(
        "(reference: {} leak px: rays through cracks of its triangle mesh)",
        leaks(&reference, w, h, jump)
    );
    let s = &measures[1];
    let (band, interior) = (
        percent(s.band_off, s.band),
        percent(s.interior_off, s.interior),
    );
    println!(
        "goal (smooth, gray): band {band:.3} % < 1.5 % {}, interior {interior:.3} % < 0.2 % {}",
        if band < 1.5 { "met" } else { "NOT met" },
        if interior < 0.2 { "met" } else { "NOT met" }
    );

    if let Some(dir) = &o.png {
        std::fs::create_dir_all(dir)?;
        let img = |k: usize| &rows[k].1.image;
        write_row(
            &dir.join("render_gray.png"),
            &[&reference.image, img(0), img(1)],
        )?;
        write_row(
            &dir.join("render_binary.png"),
            &[&reference.image, img(2), img(3)],
        )?;
        let (uw, uh) = (o.resolution, o.resolution);
        let maps: Vec<Image> = measures[..4].iter().map(|m| off_map(m, uw, uh)).collect();
        write_row(
            &dir.join("difference.png"),
            &maps.iter().collect::<Vec<_>>(),
        )?;
        let abs: Vec<Image> = rows[..4]
            .iter()
            .map(|(_, r, _)| abs_map(&reference, r, uw, uh))
            .collect();
        write_row(
            &dir.join("abs_difference.png"),
            &abs.iter().collect::<Vec<_>>(),
        )?;
    }
    println!("{:.1} s", t0.elapsed().as_secs_f64());
    Ok(())
}
