//! Cross-crate tests: a volume through the whole pipeline — tracking (luz-surface), a fit
//! (luz-art), SMAN and GMAN normals (luz-normals), a scene object and a render (luz-trace)
//! — composed by luz-pipeline, on phantoms with analytic normals and on the shipped CT
//! volume.

use luz::normals::{Gman, NormalEstimator};
use luz::pipeline::comparison::{View, render_panels, trace_mesh};
use luz::pipeline::{Dataset, FitSettings, Method, fit, parse_scene, sman_for};
use luz::surface::{Phantom, PhantomKind};
use std::path::Path;

fn data_dir() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/data"))
}

/// theory §4–5: SMAN from the gray voxels of a torus beats GMAN from its binary voxels, and
/// both give one finite unit normal per vertex.
#[test]
fn sman_from_gray_voxels_beats_gman_from_binary_voxels_on_a_torus() {
    let phantom = Phantom::new(PhantomKind::Torus, 31).unwrap();
    let gray = Dataset::phantom(&phantom, true).unwrap();
    let binary = Dataset::phantom(&phantom, false).unwrap();
    let mesh = binary.track().unwrap().mesh;
    assert_eq!(mesh.euler(), 0);
    let fitted = fit(&gray, &FitSettings::voxels(6, 2), |_, _| {}).unwrap();
    assert_eq!(fitted.report.iterations, 2);
    let sman = sman_for(&mesh, &fitted.coefficients, fitted.smoothing.as_ref()).unwrap();
    let s = gray.estimate(&sman, &mesh, 1).unwrap();
    let g = binary.estimate(&Gman::thesis().unwrap(), &mesh, 1).unwrap();
    for n in &s.normals.normals {
        assert!(n.is_finite() && (n.length() - 1.0).abs() < 1e-9);
    }
    let (s, g) = (s.stats.unwrap(), g.stats.unwrap());
    assert!(s.rms < 0.5 * g.rms, "SMAN {} vs GMAN {}", s.rms, g.rms);
}

/// Every method parses by name and runs on the shipped tooth CT volume at its threshold.
#[test]
fn every_method_runs_on_the_tooth_volume() {
    let data = Dataset::read(&data_dir().join("tooth_103x94x161_uint8.raw"), Some(120.0)).unwrap();
    let mesh = data.track().unwrap().mesh;
    assert_eq!(mesh.vertices.len(), 63890);
    for spec in [
        "face-average",
        "sobel-tricubic",
        "gman",
        "ii:3",
        "covariance-blob:3",
    ] {
        let est = Method::parse(spec, "method").unwrap().estimator().unwrap();
        let n = est.estimate(&data.source().unwrap(), &mesh).unwrap();
        assert_eq!(n.normals.len(), mesh.vertices.len(), "{spec}");
        assert!(n.normals.iter().all(|v| v.is_finite()), "{spec}");
    }
}

/// Volume → normals → tracer mesh → render: the comparison panels are lit where the
/// object is and dark elsewhere, with smoother normals giving a different image.
#[test]
fn a_tracked_surface_renders_with_its_normals() {
    let data = Dataset::phantom(&Phantom::new(PhantomKind::Ball, 21).unwrap(), false).unwrap();
    let mesh = data.track().unwrap().mesh;
    let face = data.estimate(&luz::normals::FaceAverage, &mesh, 1).unwrap();
    let gman = data.estimate(&Gman::thesis().unwrap(), &mesh, 1).unwrap();
    let normals = [
        face.normals.normals.as_slice(),
        gman.normals.normals.as_slice(),
    ];
    let panels = render_panels(&mesh, &normals, &View::oblique(), 64).unwrap();
    assert_eq!(panels.len(), 2);
    let lum =
        |i: &luz::trace::Image| -> Vec<f32> { i.rgb.iter().map(|p| p.x + p.y + p.z).collect() };
    let (a, b) = (lum(&panels[0].0), lum(&panels[1].0));
    assert!(a.iter().chain(&b).all(|v| v.is_finite()));
    let centre = 32 * 64 + 32;
    assert!(
        a[centre] > 0.3 && b[centre] > 0.3,
        "the ball fills the centre"
    );
    assert!(a[0] < 0.1, "the corner is background");
    assert!(
        a.iter().zip(&b).any(|(x, y)| (x - y).abs() > 0.05),
        "normals change the shading"
    );
    let m = trace_mesh(&mesh, &gman.normals.normals).unwrap();
    assert_eq!(m.quads.len(), mesh.quads.len());
}

/// A scene file with a `type = "volume"` shape: tracked, given normals, placed and rendered.
#[test]
fn scene_files_take_volume_shapes() {
    let text = r#"
        [camera]
        position = [0.0, -60.0, 20.0]
        look_at = [0.0, 0.0, 0.0]
        up = [0.0, 0.0, 1.0]
        width = 48
        height = 32

        [materials.bone]
        type = "plastic"
        diffuse = [0.8, 0.8, 0.7]
        specular = [0.3, 0.3, 0.3]
        exponent = 20.0

        [[shapes]]
        type = "volume"
        phantom = { kind = "torus", size = 21 }
        normals = "gman"
        material = "bone"
        center = true

        [[lights]]
        type = "point"
        position = [0.0, -60.0, 40.0]
        intensity = [3000.0, 3000.0, 3000.0]
    "#;
    let scene = parse_scene(text, Path::new(".")).unwrap();
    let (image, _) = luz::trace::render(&scene);
    assert!(image.rgb.iter().any(|p| p.x > 0.05), "the torus is lit");
    // The same torus with its smooth surface renders too, and differs.
    let smooth = text.replace(
        "normals = \"gman\"",
        "normals = \"gman\"\nsurface = \"smooth\"",
    );
    let (smooth_image, _) = luz::trace::render(&parse_scene(&smooth, Path::new(".")).unwrap());
    assert!(
        smooth_image.rgb.iter().any(|p| p.x > 0.05),
        "the smooth torus is lit"
    );
    assert_ne!(smooth_image.rgb, image.rgb);

    for (bad, needle) in [
        ("normals = \"gman\"", "normals = \"gmann\""),
        (
            "phantom = { kind = \"torus\", size = 21 }",
            "phantom = { kind = \"cube\", size = 21 }",
        ),
        ("center = true", "center = true\nthreshold = 3.0"),
        ("normals = \"gman\"", "normals = \"gman\"\ncolour = 1"),
        (
            "normals = \"gman\"",
            "normals = \"gman\"\nsurface = \"smoothed\"",
        ),
    ] {
        let broken = text.replace(bad, needle);
        let e = parse_scene(&broken, Path::new("."))
            .unwrap_err()
            .to_string();
        assert!(e.contains("shapes[0]"), "{e}");
    }
}

/// The built-in scene with volume shapes builds through luz-pipeline's scene reader.
#[test]
fn the_built_in_volume_scene_builds() {
    let path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/crates/luz-trace/scenes/tooth-volume.toml"
    ));
    let scene = luz::pipeline::load_scene(path).unwrap();
    assert!(scene.primitive_count() >= 3);
}

/// The smooth surface of real volumes keeps the tracked topology, every vertex in its cell
/// and every quad facing out (theory §4.6): the tooth at its two thresholds and the CT
/// head at skin and bone.
#[test]
fn smooth_surfaces_of_real_volumes_keep_their_topology() {
    use luz::pipeline::{Dataset, SurfaceKind};
    let data = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/data"));
    for (file, threshold) in [
        ("tooth_103x94x161_uint8.raw", 120.0),
        ("tooth_103x94x161_uint8.raw", 200.0),
        ("headsq_64x64x93_int16.raw", 500.0),
        ("headsq_64x64x93_int16.raw", 1150.0),
    ] {
        let d = Dataset::read(&data.join(file), Some(threshold)).unwrap();
        let voxel = d.surface(SurfaceKind::Voxel).unwrap();
        let smooth = d.surface(SurfaceKind::Smooth).unwrap();
        assert_eq!(voxel.mesh.quads, smooth.mesh.quads, "{file} {threshold}");
        assert_eq!(voxel.mesh.euler(), smooth.mesh.euler());
        assert_eq!(voxel.mesh.components.len(), smooth.mesh.components.len());
        assert!(smooth.mesh.max_corner_offset() <= 0.5 + 1e-9);
        let m = &smooth.mesh;
        for (q, s) in m.quads.iter().zip(&m.surfels) {
            let p = q.map(|v| m.vertex_voxel(v as usize));
            let out = s.direction.vector();
            assert!(
                luz::surface::fan_faces_out(p, out, 0) || luz::surface::fan_faces_out(p, out, 1),
                "{file} {threshold}: {q:?} turned over"
            );
        }
        // Thin parts (the skull of this quarter-resolution head at 1150 is two to three
        // voxels thick) are held back, placed by their voxels' own threshold crossings.
        let placement = smooth.placement.as_ref().unwrap();
        assert!(placement.positions.iter().all(|p| p.is_finite()));
        assert!(
            placement.held.folds < m.vertices.len() / 100,
            "{file}: {:?}",
            placement.held
        );
    }
}
