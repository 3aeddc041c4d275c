//! Shadows on smooth-normal voxel surfaces (docs/trace.md, "Shadow terminator").
//!
//! A torus of size D is voxelized, tracked (6-connectivity) and shaded with normals at its
//! vertices, then rendered by `whitted` with shadows under a light from the side. The
//! reference is a fine triangle mesh of the analytic torus with its analytic normals, under
//! the same camera and light. Away from the silhouette (both object masks, eroded by 2
//! pixels) we count the object pixels darker than half the reference: those are the
//! shadows that a voxel staircase casts on itself, which the smooth object does not have.
//!
//! Besides the voxel surface (vertices at voxel corners) it measures the smooth surface of
//! luz-pipeline (`Dataset::surface(SurfaceKind::Smooth)`: every vertex moved inside its
//! cell onto the level set of the voxels' blob expansion) with its own normals (`gman` on
//! it: the placement's field at the placed vertices), from the partial-volume gray levels
//! of the luz torus phantom and from its binary voxels.
//!
//! The tests check the analytic-normal case on the voxel surface and the smooth surface
//! from gray levels with its own normals (both < 0.5 % at D = 61); `cargo test --release
//! --test shadow_terminator -- --ignored --nocapture` prints the table of docs/trace.md
//! (D = 61 and 121: analytic and GMAN normals on the voxel surface, the smooth surface
//! from gray and from binary voxels) and, with `LUZ_TERMINATOR_PNG=file.png`, writes the
//! side-by-side image (reference, voxel surface with analytic normals, with GMAN), its
//! dark-pixel maps (`file_dark.png`) and the same for the smooth surfaces
//! (`file_smooth.png`: reference, smooth from gray, smooth from binary; `file_smooth_dark.png`);
//! with `LUZ_TERMINATOR_SMAN_DIR=dir` holding `t61_sman.obj` and `t121_sman.obj` from
//! `luz normals --phantom torus --size D --gray --method sman --out FILE` it adds SMAN.

use glam::{DVec3, Vec3};
use luz::normals::{Gman, NormalEstimator, Source};
use luz::pipeline::{Dataset, Method, SurfaceKind};
use luz::surface::{
    AnalyticShape, Connectivity, Phantom, PhantomGrid, PhantomKind, QuadMesh, Torus, track,
    voxelize,
};
use luz::trace::{
    Camera, Image, IntegratorKind, Material, Mesh, PointLight, Primitive, RenderSettings, Scene,
    SceneBuilder, ToneMap, render,
};

/// Image edge in pixels.
const SIZE: u32 = 320;

/// A triangle mesh of the torus with `nu` segments around the axis and `nv` around the
/// tube, with the analytic normals at its vertices.
fn torus_mesh(t: &Torus, nu: u32, nv: u32) -> Mesh {
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    for i in 0..nu {
        let u = i as f64 / nu as f64 * std::f64::consts::TAU;
        for j in 0..nv {
            let v = j as f64 / nv as f64 * std::f64::consts::TAU;
            let n = DVec3::new(v.cos() * u.cos(), v.cos() * u.sin(), v.sin());
            let c = DVec3::new(u.cos(), u.sin(), 0.0) * t.major;
            positions.push((t.centre + c + n * t.minor).as_vec3());
            normals.push(n.as_vec3());
        }
    }
    let id = |i: u32, j: u32| (i % nu) * nv + (j % nv);
    let mut triangles = Vec::new();
    for i in 0..nu {
        for j in 0..nv {
            // (∂/∂u × ∂/∂v) points outwards: counter-clockwise seen from outside.
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    Mesh::new(positions, Some(normals), triangles, Vec::new()).expect("torus mesh")
}

/// A tracked surface (the voxel surface or a smooth one) with the given vertex normals as a
/// luz-trace mesh.
fn voxel_mesh(mesh: &QuadMesh, normals: &[DVec3]) -> Mesh {
    Mesh::new(
        mesh.vertices.iter().map(|v| v.as_vec3()).collect(),
        Some(normals.iter().map(|n| n.as_vec3()).collect()),
        Vec::new(),
        mesh.quads.clone(),
    )
    .expect("voxel mesh")
}

/// Camera and light for a torus of size `d` at the origin: seen from above at an angle,
/// lit from the side (the light grazes most of the visible surface).
fn view(d: usize) -> (Camera, Vec3) {
    let forward = Vec3::new(0.0, 1.0, -0.85).normalize();
    let fov = 30.0f32;
    let dist = 0.5 * d as f32 * 1.12 / (0.5 * fov.to_radians()).tan();
    let eye = -forward * dist;
    let cam = Camera::look_at(eye, Vec3::ZERO, Vec3::Z, fov, SIZE, SIZE).expect("camera");
    let light = Vec3::new(1.0, 0.25, 0.45).normalize() * 3.0 * dist;
    (cam, light)
}

/// The mesh under the light: `whitted` with shadows, or (`shadows` false) the local model
/// without them.
fn scene(mesh: Mesh, cam: Camera, light: Vec3, shadows: bool) -> Scene {
    let integrator = if shadows {
        IntegratorKind::Whitted
    } else {
        IntegratorKind::Local
    };
    let mut b = SceneBuilder::new(cam).settings(RenderSettings {
        integrator,
        max_depth: 1,
        spp: 1,
        shadows,
        ..RenderSettings::default()
    });
    let m = b
        .material(Material::Matte {
            albedo: Vec3::splat(0.8),
        })
        .expect("material");
    b.shape(Primitive::Mesh(mesh), m, None).expect("shape");
    b.point_light(PointLight::new(light, Vec3::splat(light.length_squared())).expect("light"));
    b.build().expect("scene")
}

/// Object pixels seen by both scenes, eroded by `r` pixels.
fn mask(a: &Scene, b: &Scene, r: i32) -> Vec<bool> {
    let cam = &a.camera;
    let n = SIZE as i32;
    let hit: Vec<bool> = (0..n * n)
        .map(|i| {
            let ray = cam.ray((i % n) as f32 + 0.5, (i / n) as f32 + 0.5);
            a.intersect(&ray).is_some() && b.intersect(&ray).is_some()
        })
        .collect();
    (0..n * n)
        .map(|i| {
            let (x, y) = (i % n, i / n);
            (-r..=r).all(|dy| {
                (-r..=r).all(|dx| {
                    let (u, v) = (x + dx, y + dy);
                    u >= 0 && v >= 0 && u < n && v < n && hit[(v * n + u) as usize]
                })
            })
        })
        .collect()
}

/// The masked pixels of `img` darker than half of `reference` in red, other masked pixels
/// in gray.
fn dark_map(img: &Image, reference: &Image, mask: &[bool]) -> Image {
    let rgb = (0..mask.len())
        .map(|i| {
            let (x, y) = (i as u32 % SIZE, i as u32 / SIZE);
            if !mask[i] {
                Vec3::ZERO
            } else if img.pixel(x, y).element_sum() < 0.5 * reference.pixel(x, y).element_sum() {
                Vec3::new(1.0, 0.0, 0.0)
            } else {
                Vec3::splat(0.3)
            }
        })
        .collect();
    Image {
        width: SIZE,
        height: SIZE,
        rgb,
        stokes: None,
    }
}

/// Fraction of the masked pixels of `img` darker than half of `reference`.
fn dark_fraction(img: &Image, reference: &Image, mask: &[bool]) -> f64 {
    let (mut dark, mut total) = (0usize, 0usize);
    for (i, &m) in mask.iter().enumerate() {
        if !m {
            continue;
        }
        let (x, y) = (i as u32 % SIZE, i as u32 / SIZE);
        total += 1;
        if img.pixel(x, y).element_sum() < 0.5 * reference.pixel(x, y).element_sum() {
            dark += 1;
        }
    }
    dark as f64 / total.max(1) as f64
}

/// The torus of size `d`: its tracked surface, the volume's GMAN normals, the reference
/// scene, camera and light.
struct Setup {
    torus: Torus,
    mesh: QuadMesh,
    binary: luz::surface::BinaryVolume,
    reference: Scene,
    reference_image: Image,
    /// The reference without shadows (local model).
    unshadowed_image: Image,
    cam: Camera,
    light: Vec3,
}

fn setup(d: usize) -> Setup {
    let torus = Torus::of_size(d).expect("torus");
    let grid = PhantomGrid::for_size(d, 2).expect("grid");
    let binary = voxelize(&torus, &grid).expect("voxelize");
    let mesh = track(&binary, Connectivity::Six).expect("track");
    let (cam, light) = view(d);
    let reference = scene(torus_mesh(&torus, 720, 360), cam, light, true);
    let (reference_image, _) = render(&reference);
    let unshadowed = scene(torus_mesh(&torus, 720, 360), cam, light, false);
    let (unshadowed_image, _) = render(&unshadowed);
    Setup {
        torus,
        mesh,
        binary,
        reference,
        reference_image,
        unshadowed_image,
        cam,
        light,
    }
}

/// Renders the voxel surface with `normals`; returns the image, its dark fraction and the
/// map of its dark pixels.
fn measure(s: &Setup, normals: &[DVec3]) -> (Image, f64, Image) {
    measure_mesh(s, &s.mesh, normals)
}

/// As [`measure`] for any surface of the torus (the voxel surface or a smooth one).
fn measure_mesh(s: &Setup, mesh: &QuadMesh, normals: &[DVec3]) -> (Image, f64, Image) {
    let sc = scene(voxel_mesh(mesh, normals), s.cam, s.light, true);
    let (img, _) = render(&sc);
    let m = mask(&s.reference, &sc, 2);
    let f = dark_fraction(&img, &s.reference_image, &m);
    let map = dark_map(&img, &s.reference_image, &m);
    (img, f, map)
}

/// The dark fraction without shadows (local model on both sides): what the normals alone
/// darken, a floor for the shadowed figure.
fn measure_unshadowed(s: &Setup, normals: &[DVec3]) -> f64 {
    measure_unshadowed_mesh(s, &s.mesh, normals)
}

/// As [`measure_unshadowed`] for any surface of the torus.
fn measure_unshadowed_mesh(s: &Setup, mesh: &QuadMesh, normals: &[DVec3]) -> f64 {
    let sc = scene(voxel_mesh(mesh, normals), s.cam, s.light, false);
    let (img, _) = render(&sc);
    dark_fraction(&img, &s.unshadowed_image, &mask(&s.reference, &sc, 2))
}

/// The smooth surface of the luz torus phantom of size `d` (the same solid and world
/// coordinates as [`setup`]'s torus; its partial-volume gray levels when `gray`, else its
/// binary voxels) with its own normals: the placement's field at the placed vertices.
fn smooth_surface(d: usize, gray: bool) -> (QuadMesh, Vec<DVec3>) {
    let phantom = Phantom::new(PhantomKind::Torus, d).expect("phantom");
    let data = Dataset::phantom(&phantom, gray).expect("dataset");
    let surface = data.surface(SurfaceKind::Smooth).expect("smooth surface");
    let normals = data
        .normals(&Method::Gman(None), &surface)
        .expect("smooth surface normals");
    (surface.mesh, normals.normals.normals)
}

fn analytic_normals(s: &Setup) -> Vec<DVec3> {
    s.mesh.vertices.iter().map(|&p| s.torus.normal(p)).collect()
}

fn gman_normals(s: &Setup) -> Vec<DVec3> {
    Gman::thesis()
        .expect("gman")
        .estimate(&Source::binary(&s.binary), &s.mesh)
        .expect("gman normals")
        .normals
}

/// SMAN normals of the mesh's vertices from an OBJ file written by `luz normals --phantom
/// torus --size D --gray --method sman --out FILE` (matched by position), if it exists.
fn sman_normals(s: &Setup, path: &std::path::Path) -> Option<Vec<DVec3>> {
    let text = std::fs::read_to_string(path).ok()?;
    let parse = |l: &str| -> Option<DVec3> {
        let v: Vec<f64> = l
            .split_whitespace()
            .skip(1)
            .map(|x| x.parse().ok())
            .collect::<Option<_>>()?;
        (v.len() == 3).then(|| DVec3::new(v[0], v[1], v[2]))
    };
    let key = |p: DVec3| (p * 2.0).round().as_ivec3().to_array();
    let (mut pos, mut nrm) = (Vec::new(), Vec::new());
    for l in text.lines() {
        if l.starts_with("v ") {
            pos.push(parse(l)?);
        } else if l.starts_with("vn ") {
            nrm.push(parse(l)?);
        }
    }
    if pos.len() != nrm.len() {
        return None;
    }
    let map: std::collections::HashMap<[i32; 3], DVec3> =
        pos.iter().zip(&nrm).map(|(p, n)| (key(*p), *n)).collect();
    s.mesh
        .vertices
        .iter()
        .map(|p| map.get(&key(*p)).copied())
        .collect()
}

#[test]
fn tracked_torus_with_analytic_normals_has_no_staircase_shadows() {
    let s = setup(61);
    let (_, f, _) = measure(&s, &analytic_normals(&s));
    assert!(
        f < 0.005,
        "{:.3} % of the object pixels are dark",
        f * 100.0
    );
}

/// The smooth surface is no voxel staircase to the tracer (its faces are not axis-aligned),
/// so only Hanika's lift moves its shadow-ray origins; from gray levels at D = 61 it
/// stays at the analytic case's level (0.33 % with shadows, 0.21 % without; at D = 121,
/// 0.83 % and 0.32 %: speckles along the terminator, not checked here).
#[test]
fn smooth_gray_torus_with_its_own_normals_has_few_dark_pixels() {
    let s = setup(61);
    let (mesh, normals) = smooth_surface(61, true);
    let (_, f, _) = measure_mesh(&s, &mesh, &normals);
    assert!(
        f < 0.005,
        "smooth surface (gray levels, its own normals): {:.3} % of the object pixels are dark",
        f * 100.0
    );
}

/// Pastes images side by side with a 4-pixel white gap and writes an sRGB PNG.
fn write_row(path: &str, images: &[&Image]) {
    let gap = 4;
    let w = SIZE * images.len() as u32 + gap * (images.len() as u32 - 1);
    let mut rgb = vec![Vec3::ONE; (w * SIZE) as usize];
    for (k, img) in images.iter().enumerate() {
        for y in 0..SIZE {
            for x in 0..SIZE {
                rgb[(y * w + k as u32 * (SIZE + gap) + x) as usize] = img.pixel(x, y);
            }
        }
    }
    let row = Image {
        width: w,
        height: SIZE,
        rgb,
        stokes: None,
    };
    row.write_png(std::path::Path::new(path), ToneMap::Clamp { exposure: 1.0 })
        .expect("png");
}

#[test]
#[ignore = "report: prints the docs/trace.md table (a few seconds)"]
fn report() {
    let png = std::env::var("LUZ_TERMINATOR_PNG").ok();
    for d in [61, 121] {
        let s = setup(d);
        let (an, gn) = (analytic_normals(&s), gman_normals(&s));
        let (a_img, a, a_map) = measure(&s, &an);
        let (g_img, g, g_map) = measure(&s, &gn);
        let (a0, g0) = (measure_unshadowed(&s, &an), measure_unshadowed(&s, &gn));
        println!(
            "D = {d}: {} quads; dark pixels with shadows (without): analytic normals {:.3} % ({:.3} %), GMAN {:.3} % ({:.3} %)",
            s.mesh.quads.len(),
            a * 100.0,
            a0 * 100.0,
            g * 100.0,
            g0 * 100.0
        );
        let sman_file = std::env::var("LUZ_TERMINATOR_SMAN_DIR")
            .map(|dir| std::path::Path::new(&dir).join(format!("t{d}_sman.obj")));
        if let Some(sn) = sman_file.ok().and_then(|f| sman_normals(&s, &f)) {
            let (_, f, _) = measure(&s, &sn);
            let f0 = measure_unshadowed(&s, &sn);
            println!(
                "D = {d}: SMAN (gray voxels) {:.3} % ({:.3} % without shadows)",
                f * 100.0,
                f0 * 100.0
            );
        }
        let mut smooth = Vec::new();
        for (label, gray) in [("gray levels", true), ("binary voxels", false)] {
            let (mesh, normals) = smooth_surface(d, gray);
            let (img, f, map) = measure_mesh(&s, &mesh, &normals);
            let f0 = measure_unshadowed_mesh(&s, &mesh, &normals);
            println!(
                "D = {d}: smooth surface from {label}, its own normals {:.3} % ({:.3} % without shadows)",
                f * 100.0,
                f0 * 100.0
            );
            smooth.push((img, map));
        }
        if let (Some(p), 61) = (&png, d) {
            write_row(p, &[&s.reference_image, &a_img, &g_img]);
            write_row(&p.replace(".png", "_dark.png"), &[&a_map, &g_map]);
            write_row(
                &p.replace(".png", "_smooth.png"),
                &[&s.reference_image, &smooth[0].0, &smooth[1].0],
            );
            write_row(
                &p.replace(".png", "_smooth_dark.png"),
                &[&smooth[0].1, &smooth[1].1],
            );
        }
    }
}
