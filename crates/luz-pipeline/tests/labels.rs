//! Label maps (theory §4.6, "Label maps"): each label's smooth surface is placed against
//! the label or background outside it, so a boundary two labels share gets the same
//! vertex positions from both sides, and the topology of every label is the voxel
//! surface's.

use glam::DVec3;
use luz_pipeline::{Dataset, SurfaceKind};
use luz_surface::{AnyVolume, Volume};
use ndarray::Array3;
use std::collections::HashMap;
use std::sync::Arc;

/// A ball split by the plane z = 13.5 into label 1 (below) and label 2 (above), and a
/// block of label 7 touching label 2.
fn label_map() -> Arc<AnyVolume> {
    let n = 32;
    let data = Array3::from_shape_fn((n, n, n), |(z, y, x)| {
        let p = DVec3::new(x as f64, y as f64, z as f64) - DVec3::new(14.3, 14.6, 13.9);
        if p.length() < 11.0 {
            if z <= 13 { 1u8 } else { 2 }
        } else if (20..27).contains(&x) && (3..12).contains(&y) && (16..22).contains(&z) {
            7
        } else {
            0
        }
    });
    Arc::new(AnyVolume::U8(Volume::new(data).unwrap()))
}

#[test]
fn a_shared_boundary_is_placed_alike_from_both_sides() {
    let labels = label_map();
    let surface = |l: i64| {
        let d = Dataset::label("labels", &labels, l).unwrap();
        (
            d.surface(SurfaceKind::Voxel).unwrap(),
            d.surface(SurfaceKind::Smooth).unwrap(),
        )
    };
    let (voxel_a, a) = surface(1);
    let (voxel_b, b) = surface(2);
    for (v, s) in [(&voxel_a, &a), (&voxel_b, &b)] {
        assert_eq!(v.mesh.quads, s.mesh.quads);
        assert_eq!(v.mesh.euler(), s.mesh.euler());
        assert!(s.mesh.max_corner_offset() <= 0.5);
    }
    let at: HashMap<[i32; 3], DVec3> = b
        .mesh
        .corners
        .iter()
        .enumerate()
        .map(|(i, &c)| (c, b.mesh.vertex_voxel(i)))
        .collect();
    let mut shared = 0;
    for (i, c) in a.mesh.corners.iter().enumerate() {
        let p = a.mesh.vertex_voxel(i);
        let r = (DVec3::new(p.x, p.y, 0.0) - DVec3::new(14.3, 14.6, 0.0)).length();
        if c[2] == 14 && r < 8.0 {
            let q = at[c];
            assert!((p - q).length() < 1e-9, "{c:?}: {p} against {q}");
            // A flat boundary between two labels: the vertices stay near its plane (the
            // background within the blob's reach bends the level a little near the rim).
            assert!((p.z - 13.5).abs() < 1e-2, "{p}");
            shared += 1;
        }
    }
    assert!(shared > 100, "{shared}");
}

/// The tooth CT as a label map (1 = dentin, 120 ≤ value < 200; 2 = enamel, ≥ 200): both
/// smooth surfaces keep their voxel topology, and where the two labels meet with nothing
/// else near, their shared corners are placed alike.
#[test]
fn the_tooth_as_a_label_map_meets_itself_consistently() {
    let path = std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../data/tooth_103x94x161_uint8.raw"
    ));
    let tooth = luz_surface::read_volume(path).unwrap();
    let AnyVolume::U8(v) = &tooth else {
        panic!("the tooth is uint8")
    };
    let labels = Arc::new(AnyVolume::U8(v.map(|&x| match x {
        200.. => 2u8,
        120..200 => 1,
        _ => 0,
    })));
    let mut placed = Vec::new();
    for l in [1, 2] {
        let d = Dataset::label("tooth", &labels, l).unwrap();
        let voxel = d.surface(SurfaceKind::Voxel).unwrap();
        let smooth = d.surface(SurfaceKind::Smooth).unwrap();
        assert_eq!(voxel.mesh.quads, smooth.mesh.quads);
        assert_eq!(voxel.mesh.euler(), smooth.mesh.euler());
        assert_eq!(voxel.mesh.components.len(), smooth.mesh.components.len());
        placed.push(smooth.mesh);
    }
    let at: HashMap<[i32; 3], DVec3> = placed[1]
        .corners
        .iter()
        .enumerate()
        .map(|(i, &c)| (c, placed[1].vertex_voxel(i)))
        .collect();
    let (mut common, mut alike) = (0, 0);
    for (i, c) in placed[0].corners.iter().enumerate() {
        if let Some(q) = at.get(c) {
            common += 1;
            if (placed[0].vertex_voxel(i) - *q).length() < 1e-9 {
                alike += 1;
            }
        }
    }
    eprintln!("{alike} of {common} shared corners placed alike");
    assert!(common > 1000, "{common}");
    // 32,327 of 33,826 when written; the others see the background within reach.
    assert!(alike * 10 > common * 9, "{alike} of {common}");
}
