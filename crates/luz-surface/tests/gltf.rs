//! Binary glTF writer: files read back with the `gltf` crate (a second, independent reader)
//! give the mesh's vertices, normals and triangles; the GLB container is aligned; winding
//! agrees with the outward normals; bad input is refused and leaves no file behind.

use glam::{DVec3, Vec3};
use luz_surface::io::write_glb;
use luz_surface::{
    BinaryVolume, Connectivity, PhantomGrid, QuadMesh, SurfaceError, Torus, track, voxelize,
    write_mesh,
};
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("luz-surface-gltf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn one_voxel() -> QuadMesh {
    let mut v = BinaryVolume::zeros([3, 3, 3]).unwrap();
    v.data_mut()[[1, 1, 1]] = true;
    track(&v, Connectivity::Six).unwrap()
}

/// A torus on an anisotropic grid with an origin off zero, so world coordinates differ from
/// voxel coordinates in every axis.
fn torus() -> QuadMesh {
    let d = 15;
    let mut v = voxelize(
        &Torus::of_size(d).unwrap(),
        &PhantomGrid::for_size(d, 1).unwrap(),
    )
    .unwrap();
    v.set_spacing(DVec3::new(0.5, 1.25, 2.0)).unwrap();
    v.set_origin(DVec3::new(-3.0, 10.0, 0.25)).unwrap();
    track(&v, Connectivity::default()).unwrap()
}

/// What a second reader sees in a `.glb`: the document and the primitive's data.
struct Loaded {
    gltf: gltf::Gltf,
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    triangles: Vec<[u32; 3]>,
}

fn load(path: &std::path::Path) -> Loaded {
    let bytes = std::fs::read(path).unwrap();
    let gltf = gltf::Gltf::from_slice(&bytes).expect("the gltf crate reads and validates it");
    let blob = gltf.blob.clone().expect("a BIN chunk");
    let (positions, normals, triangles) = {
        let doc = &gltf.document;
        assert_eq!(doc.scenes().count(), 1);
        assert_eq!(doc.nodes().count(), 1);
        assert_eq!(doc.meshes().count(), 1);
        assert_eq!(doc.buffers().count(), 1);
        assert!(doc.default_scene().is_some());
        let node = doc.nodes().next().unwrap();
        assert!(node.mesh().is_some());
        let mesh = doc.meshes().next().unwrap();
        assert_eq!(mesh.primitives().count(), 1);
        let prim = mesh.primitives().next().unwrap();
        assert_eq!(prim.mode(), gltf::mesh::Mode::Triangles);
        let reader = prim.reader(|b| match b.source() {
            gltf::buffer::Source::Bin => Some(&blob[..]),
            gltf::buffer::Source::Uri(_) => None,
        });
        let positions: Vec<[f32; 3]> = reader.read_positions().unwrap().collect();
        let normals: Vec<[f32; 3]> = reader.read_normals().unwrap().collect();
        let indices = match reader.read_indices().unwrap() {
            gltf::mesh::util::ReadIndices::U32(i) => i.collect::<Vec<u32>>(),
            other => panic!("indices are not u32: {other:?}"),
        };
        assert_eq!(indices.len() % 3, 0);
        let triangles = indices.chunks(3).map(|t| [t[0], t[1], t[2]]).collect();
        (positions, normals, triangles)
    };
    Loaded {
        gltf,
        positions,
        normals,
        triangles,
    }
}

fn f32s(v: DVec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// Everything a reader needs from the mesh: counts, positions, normals, the triangles of
/// each quad and their winding.
fn check_matches(got: &Loaded, mesh: &QuadMesh, normals: &[DVec3]) {
    assert_eq!(got.positions.len(), mesh.vertices.len());
    assert_eq!(got.normals.len(), mesh.vertices.len());
    assert_eq!(got.triangles.len(), 2 * mesh.quads.len());
    for (p, v) in got.positions.iter().zip(&mesh.vertices) {
        // Positions are the f64 world coordinates rounded once to f32.
        assert_eq!(*p, f32s(*v));
        for (&got, want) in p.iter().zip(v.to_array()) {
            assert!((got as f64 - want).abs() <= want.abs() * f32::EPSILON as f64);
        }
    }
    for (n, want) in got.normals.iter().zip(normals) {
        let want = want.normalize();
        let n = Vec3::from_array(*n).as_dvec3();
        assert!((n - want).length() < 1e-6, "normal {n} != {want}");
        assert!((n.length() - 1.0).abs() < 1e-6);
    }
    for (q, quad) in mesh.quads.iter().enumerate() {
        let [a, b, c, d] = *quad;
        assert_eq!(got.triangles[2 * q], [a, b, c]);
        assert_eq!(got.triangles[2 * q + 1], [a, c, d]);
    }
    check_winding(got, mesh);
}

/// Every triangle is counter-clockwise seen from outside: its geometric normal points along
/// the outward normal of its quad.
fn check_winding(got: &Loaded, mesh: &QuadMesh) {
    for (t, n) in triangle_normals(got).iter().enumerate() {
        assert!(
            n.dot(mesh.face_normal(t / 2)) > 0.0,
            "triangle {t} faces inward"
        );
    }
}

/// Geometric (unnormalised) normal of each triangle, from the positions read back.
fn triangle_normals(got: &Loaded) -> Vec<DVec3> {
    got.triangles
        .iter()
        .map(|tri| {
            let p = tri.map(|i| Vec3::from_array(got.positions[i as usize]).as_dvec3());
            (p[1] - p[0]).cross(p[2] - p[0])
        })
        .collect()
}

/// On a surface without concave corners or pinches, each triangle also faces the way the
/// written normals of its corners point.
fn check_winding_against_normals(got: &Loaded) {
    for (t, (n, tri)) in triangle_normals(got).iter().zip(&got.triangles).enumerate() {
        let written: DVec3 = tri
            .iter()
            .map(|&i| Vec3::from_array(got.normals[i as usize]).as_dvec3())
            .sum();
        assert!(n.dot(written) > 0.0, "triangle {t} against its normals");
    }
}

#[test]
fn one_voxel_is_six_quads_eight_vertices_twelve_triangles() {
    let mesh = one_voxel();
    assert_eq!((mesh.quads.len(), mesh.vertices.len()), (6, 8));
    let p = tmp("voxel.glb");
    write_glb(&p, &mesh, None).unwrap();
    let got = load(&p);
    assert_eq!(got.positions.len(), 8);
    assert_eq!(got.triangles.len(), 12);
    check_matches(&got, &mesh, &mesh.face_average_normals());
    check_winding_against_normals(&got);
    // The face-average normal at a cube corner is the diagonal (±1, ±1, ±1)/√3, pointing
    // away from the voxel centre (1, 1, 1).
    for (p, n) in got.positions.iter().zip(&got.normals) {
        let out = (Vec3::from_array(*p) - Vec3::ONE).normalize();
        assert!((Vec3::from_array(*n) - out).length() < 1e-6);
    }
    // A closed surface: each directed triangle edge occurs once and its reverse once.
    let mut edges: Vec<(u32, u32)> = got
        .triangles
        .iter()
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .collect();
    edges.sort_unstable();
    assert!(edges.windows(2).all(|w| w[0] != w[1]));
    assert!(
        edges
            .iter()
            .all(|&(a, b)| edges.binary_search(&(b, a)).is_ok())
    );
}

#[test]
fn torus_with_given_normals_round_trips_within_f32() {
    let mesh = torus();
    // Normals not on the axes and not of unit length: the writer normalises them.
    let normals: Vec<DVec3> = mesh
        .face_average_normals()
        .iter()
        .zip(&mesh.vertices)
        .map(|(n, v)| (*n + 0.3 * v.normalize_or_zero()) * 2.5)
        .collect();
    let p = tmp("torus.glb");
    write_glb(&p, &mesh, Some(&normals)).unwrap();
    let got = load(&p);
    check_matches(&got, &mesh, &normals);
    check_winding_against_normals(&got);
    assert_eq!(mesh.euler(), 0);
    // Positions are world coordinates, and their min/max are the data's exact bounds.
    let doc = &got.gltf.document;
    let prim = doc.meshes().next().unwrap().primitives().next().unwrap();
    let bb = prim.bounding_box();
    for k in 0..3 {
        let lo = got
            .positions
            .iter()
            .map(|p| p[k])
            .fold(f32::INFINITY, f32::min);
        let hi = got
            .positions
            .iter()
            .map(|p| p[k])
            .fold(f32::NEG_INFINITY, f32::max);
        assert_eq!((bb.min[k], bb.max[k]), (lo, hi), "axis {k}");
    }
    // World coordinates: the lowest corner index k gives origin + spacing · (k − ½).
    for k in 0..3 {
        let c = mesh.corners.iter().map(|c| c[k]).min().unwrap() as f64;
        let want = mesh.origin.to_array()[k] + mesh.spacing.to_array()[k] * (c - 0.5);
        assert_eq!(bb.min[k], want as f32, "axis {k}");
    }
}

#[test]
fn document_and_container_follow_the_glb_layout() {
    let mesh = one_voxel();
    let p = tmp("layout.glb");
    write_glb(&p, &mesh, None).unwrap();
    let bytes = std::fs::read(&p).unwrap();
    let u32_at = |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().unwrap());
    assert_eq!(&bytes[0..4], b"glTF");
    assert_eq!(u32_at(4), 2);
    assert_eq!(u32_at(8) as usize, bytes.len());
    let json_len = u32_at(12) as usize;
    assert_eq!(&bytes[16..20], b"JSON");
    assert_eq!(json_len % 4, 0);
    let bin_at = 20 + json_len;
    assert_eq!(bin_at % 4, 0);
    let bin_len = u32_at(bin_at) as usize;
    assert_eq!(&bytes[bin_at + 4..bin_at + 8], b"BIN\0");
    assert_eq!(bin_len % 4, 0);
    assert_eq!(bin_at + 8 + bin_len, bytes.len());
    // 8 vertices × (position + normal) × 12 bytes + 36 indices × 4 bytes.
    assert_eq!(bin_len, 8 * 24 + 36 * 4);
    let json: serde_json::Value = serde_json::from_slice(&bytes[20..bin_at]).unwrap();
    assert_eq!(json["asset"]["version"], "2.0");
    assert!(
        json["asset"]["generator"]
            .as_str()
            .unwrap()
            .starts_with("luz-surface ")
    );
    assert_eq!(json["buffers"][0]["byteLength"], bin_len);
    let acc = &json["accessors"];
    let prim = &json["meshes"][0]["primitives"][0];
    let pos = &acc[prim["attributes"]["POSITION"].as_u64().unwrap() as usize];
    let nor = &acc[prim["attributes"]["NORMAL"].as_u64().unwrap() as usize];
    let idx = &acc[prim["indices"].as_u64().unwrap() as usize];
    for (a, ty, component) in [
        (pos, "VEC3", 5126),
        (nor, "VEC3", 5126),
        (idx, "SCALAR", 5125),
    ] {
        assert_eq!(a["type"], ty);
        assert_eq!(a["componentType"], component);
    }
    let min: Vec<f64> = serde_json::from_value(pos["min"].clone()).unwrap();
    let max: Vec<f64> = serde_json::from_value(pos["max"].clone()).unwrap();
    // The voxel (1, 1, 1) of a unit grid at the origin spans 0.5..1.5.
    assert_eq!((min, max), (vec![0.5; 3], vec![1.5; 3]));
    assert_eq!(idx["count"], 36);
}

#[test]
fn write_mesh_picks_glb_by_extension() {
    let mesh = one_voxel();
    for name in ["dispatch.glb", "dispatch.GLB"] {
        let p = tmp(name);
        write_mesh(&p, &mesh, None).unwrap();
        assert_eq!(&std::fs::read(&p).unwrap()[0..4], b"glTF", "{name}");
    }
    let e = write_mesh(tmp("dispatch.gltf"), &mesh, None).unwrap_err();
    assert!(e.to_string().contains(".glb"), "{e}");
}

#[test]
fn bad_normals_are_refused_and_leave_the_file_as_it_was() {
    let mesh = one_voxel();
    let p = tmp("refused.glb");
    let e = write_glb(&p, &mesh, Some(&[DVec3::X; 7])).unwrap_err();
    assert!(
        matches!(
            e,
            SurfaceError::NormalCount {
                expected: 8,
                found: 7
            }
        ),
        "{e}"
    );
    assert!(!p.exists());
    write_glb(&p, &mesh, None).unwrap();
    let before = std::fs::read(&p).unwrap();
    for bad in [DVec3::ZERO, DVec3::new(f64::NAN, 0.0, 1.0), DVec3::INFINITY] {
        let mut n = mesh.face_average_normals();
        n[5] = bad;
        let e = write_glb(&p, &mesh, Some(&n)).unwrap_err();
        assert!(e.to_string().contains("vertex 5"), "{e}");
        assert_eq!(
            std::fs::read(&p).unwrap(),
            before,
            "file changed by a refused write"
        );
    }
}

#[test]
fn empty_mesh_is_refused() {
    let mut mesh = one_voxel();
    mesh.vertices.clear();
    mesh.corners.clear();
    mesh.quads.clear();
    mesh.surfels.clear();
    mesh.components.clear();
    let p = tmp("empty.glb");
    let e = write_glb(&p, &mesh, None).unwrap_err();
    assert!(e.to_string().contains("at least one face"), "{e}");
    assert!(!p.exists());
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]

    /// Any voxel set in a 4³ volume, either connectivity: the file reads back as the mesh,
    /// every triangle faces outward and the triangles close up (each directed edge as often
    /// as its reverse).
    #[test]
    fn random_voxel_sets_read_back_closed_and_outward(
        bits in proptest::collection::vec(proptest::bool::weighted(0.4), 64),
        eighteen in proptest::bool::ANY,
    ) {
        let mut v = BinaryVolume::zeros([4, 4, 4]).unwrap();
        for (i, &b) in bits.iter().enumerate() {
            v.data_mut()[[i / 16, (i / 4) % 4, i % 4]] = b;
        }
        proptest::prop_assume!(bits.iter().any(|&b| b));
        let conn = if eighteen { Connectivity::Eighteen } else { Connectivity::Six };
        let mesh = track(&v, conn).unwrap();
        let p = tmp(&format!("random-{}.glb", eighteen as u8));
        write_glb(&p, &mesh, None).unwrap();
        let got = load(&p);
        check_matches(&got, &mesh, &mesh.face_average_normals());
        let mut edges: Vec<(u32, u32)> = got
            .triangles
            .iter()
            .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
            .collect();
        edges.sort_unstable();
        let count = |e: (u32, u32)| {
            edges.partition_point(|&x| x <= e) - edges.partition_point(|&x| x < e)
        };
        for &(a, b) in &edges {
            proptest::prop_assert_eq!(count((a, b)), count((b, a)));
        }
    }
}
