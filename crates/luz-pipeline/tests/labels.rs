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
