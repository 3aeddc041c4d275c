//! Volume readers and writers (raw + sidecar, NRRD) and mesh writers (OBJ, PLY).

use glam::DVec3;
use luz_surface::{
    AnyVolume, Ball, ByteOrder, Connectivity, NrrdEncoding, PhantomGrid, PlyFormat, SurfaceError,
    Volume, Voxel, VoxelType, read_nrrd, read_raw, read_raw_with_sidecar, read_volume, track,
    voxelize, write_mesh, write_nrrd, write_obj, write_ply, write_raw, write_raw_with_sidecar,
};
use ndarray::Array3;
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("luz-surface-io-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn sample<T: Voxel>(f: impl Fn(usize) -> T) -> Volume<T> {
    let (nz, ny, nx) = (3, 4, 5);
    let v: Vec<T> = (0..nx * ny * nz).map(f).collect();
    let mut vol = Volume::new(Array3::from_shape_vec((nz, ny, nx), v).unwrap()).unwrap();
    vol.set_spacing(DVec3::new(0.5, 1.25, 2.0)).unwrap();
    vol
}

fn round_trips<T: Voxel + std::fmt::Debug>(vol: Volume<T>, tag: &str) {
    let want = T::wrap(vol.clone());
    for order in [ByteOrder::Little, ByteOrder::Big] {
        let p = tmp(&format!("{tag}-{order:?}.raw"));
        write_raw_with_sidecar(&p, &vol, order).unwrap();
        let got = read_raw_with_sidecar(&p).unwrap();
        assert_eq!(got, want, "raw {tag} {order:?}");
        let got = read_raw(&p, vol.dims(), T::TYPE, order, vol.spacing()).unwrap();
        assert_eq!(got, want);
    }
    let mut vol = vol;
    vol.set_origin(DVec3::new(-1.5, 2.0, 0.25)).unwrap();
    let want = T::wrap(vol.clone());
    for enc in [NrrdEncoding::Raw, NrrdEncoding::Gzip] {
        for detached in [false, true] {
            let p = tmp(&format!(
                "{tag}-{enc:?}-{detached}.{}",
                if detached { "nhdr" } else { "nrrd" }
            ));
            write_nrrd(&p, &vol, enc, detached).unwrap();
            let got = read_volume(&p).unwrap();
            assert_eq!(got, want, "nrrd {tag} {enc:?} detached={detached}");
        }
    }
}

#[test]
fn every_type_round_trips_through_raw_and_nrrd() {
    round_trips(sample(|i| (i * 7 % 256) as u8), "u8");
    round_trips(sample(|i| (i * 977 % 65536) as u16), "u16");
    round_trips(sample(|i| (i as i16 - 30) * 511), "i16");
    round_trips(sample(|i| i as f32 * 0.37 - 4.0), "f32");
    round_trips(sample(|i| (i as f64).sin() * 1e10), "f64");
}

#[test]
fn shipped_volumes_read_with_their_sidecars() {
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data");
    let v = read_raw_with_sidecar(d.join("tooth_103x94x161_uint8.raw")).unwrap();
    assert_eq!(v.dims(), [103, 94, 161]);
    assert_eq!(v.voxel_type(), VoxelType::U8);
    let h = read_raw_with_sidecar(d.join("headsq_64x64x93_int16.raw")).unwrap();
    assert_eq!(h.voxel_type(), VoxelType::I16);
    assert_eq!(h.spacing(), DVec3::new(3.2, 3.2, 1.5));
    let (lo, hi) = h.min_max();
    assert_eq!((lo, hi), (0.0, 3926.0));
    let n = h.normalized().unwrap();
    assert_eq!(n.min_max(), (0.0, 1.0));
}

#[test]
fn hand_written_detached_big_endian_header_reads() {
    let v = read_nrrd(data("small_be.nhdr")).unwrap();
    let AnyVolume::I16(v) = v else {
        panic!("expected int16")
    };
    assert_eq!(v.dims(), [2, 3, 2]);
    assert_eq!(v.spacing(), DVec3::new(0.5, 0.5, 2.0));
    assert_eq!(v.as_slice(), &[-300, -2, -1, 0, 1, 2, 3, 4, 5, 6, 7, 1000]);
    // x fastest: voxel (1, 2, 1) is the last one.
    assert_eq!(v.get(1, 2, 1), Some(&1000));
    assert_eq!(v.data()[[1, 0, 0]], 3);
    assert_eq!(v.data()[[0, 1, 0]], -1);
}

#[test]
fn unknown_type_is_named() {
    let e = read_nrrd(data("unknown_type.nrrd")).unwrap_err();
    assert!(
        matches!(&e, SurfaceError::UnknownType { name } if name == "complex float"),
        "{e}"
    );
    assert!(VoxelType::parse("int64").is_err());
}

#[test]
fn truncated_attached_data_is_reported() {
    let e = read_nrrd(data("truncated.nrrd")).unwrap_err();
    assert!(
        matches!(
            e,
            SurfaceError::Truncated {
                expected: 4,
                found: 3,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn truncated_and_oversized_gzip_are_reported() {
    let vol = sample(|i| i as u16);
    let p = tmp("gz-trunc.nrrd");
    write_nrrd(&p, &vol, NrrdEncoding::Gzip, false).unwrap();
    let text = std::fs::read(&p).unwrap();
    // Claim more voxels than the stream holds.
    let bigger = String::from_utf8_lossy(&text).replacen("sizes: 5 4 3", "sizes: 5 4 4", 1);
    let mut bytes = bigger.as_bytes().to_vec();
    bytes.truncate(text.len());
    let header_len = text.windows(2).position(|w| w == b"\n\n").unwrap() + 2;
    let mut fixed = bigger.as_bytes()[..header_len].to_vec();
    fixed.extend_from_slice(&text[header_len..]);
    std::fs::write(&p, &fixed).unwrap();
    assert!(matches!(
        read_nrrd(&p).unwrap_err(),
        SurfaceError::Truncated { .. }
    ));
    // Claim fewer.
    let smaller =
        String::from_utf8_lossy(&text[..header_len]).replacen("sizes: 5 4 3", "sizes: 5 4 2", 1);
    let mut fixed = smaller.into_bytes();
    fixed.extend_from_slice(&text[header_len..]);
    std::fs::write(&p, &fixed).unwrap();
    assert!(matches!(
        read_nrrd(&p).unwrap_err(),
        SurfaceError::WrongSize { .. }
    ));
    // A corrupt stream is an I/O error, not garbage.
    let mut corrupt = text[..header_len].to_vec();
    corrupt.extend_from_slice(b"this is not gzip data");
    std::fs::write(&p, &corrupt).unwrap();
    assert!(matches!(
        read_nrrd(&p).unwrap_err(),
        SurfaceError::Io { .. }
    ));
}

#[test]
fn raw_of_wrong_size_is_reported() {
    let p = tmp("wrong.raw");
    std::fs::write(&p, vec![0u8; 100]).unwrap();
    let e = read_raw(&p, [5, 5, 5], VoxelType::U8, ByteOrder::Little, DVec3::ONE).unwrap_err();
    assert!(
        matches!(
            e,
            SurfaceError::Truncated {
                expected: 125,
                found: 100,
                ..
            }
        ),
        "{e}"
    );
    let e = read_raw(&p, [3, 3, 3], VoxelType::U8, ByteOrder::Little, DVec3::ONE).unwrap_err();
    assert!(
        matches!(
            e,
            SurfaceError::WrongSize {
                expected: 27,
                found: 100,
                ..
            }
        ),
        "{e}"
    );
    let e = read_raw(
        &p,
        [10, 5, 1],
        VoxelType::F32,
        ByteOrder::Little,
        DVec3::ONE,
    )
    .unwrap_err();
    assert!(
        matches!(e, SurfaceError::Truncated { expected: 200, .. }),
        "{e}"
    );
    let e = read_raw(
        &p,
        [10, 10, 1],
        VoxelType::U8,
        ByteOrder::Little,
        DVec3::new(1.0, 0.0, 1.0),
    )
    .unwrap_err();
    assert!(matches!(e, SurfaceError::BadSpacing { .. }), "{e}");
}

#[test]
fn absurd_dims_are_refused_before_allocating() {
    let p = tmp("absurd.raw");
    std::fs::write(&p, vec![0u8; 8]).unwrap();
    let e = read_raw(
        &p,
        [1 << 30, 1 << 30, 1 << 30],
        VoxelType::F64,
        ByteOrder::Little,
        DVec3::ONE,
    )
    .unwrap_err();
    assert!(matches!(e, SurfaceError::TooLarge { .. }), "{e}");
    let e = read_raw(&p, [0, 1, 1], VoxelType::U8, ByteOrder::Little, DVec3::ONE).unwrap_err();
    assert!(matches!(e, SurfaceError::BadDims { .. }), "{e}");
    let h = tmp("absurd.nrrd");
    std::fs::write(
        &h,
        "NRRD0004\ntype: double\ndimension: 3\nsizes: 100000 100000 100000\nencoding: gzip\n\n",
    )
    .unwrap();
    assert!(matches!(
        read_nrrd(&h).unwrap_err(),
        SurfaceError::TooLarge { .. }
    ));
}

#[test]
fn malformed_headers_are_reported() {
    let cases = [
        ("not-nrrd.nrrd", "P5 2 2 255\n"),
        (
            "dim2.nrrd",
            "NRRD0004\ntype: uchar\ndimension: 2\nsizes: 2 2\nencoding: raw\n\n",
        ),
        (
            "nosizes.nrrd",
            "NRRD0004\ntype: uchar\ndimension: 3\nencoding: raw\n\n",
        ),
        (
            "badenc.nrrd",
            "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 1 1 1\nencoding: bzip2\n\n",
        ),
        (
            "badsizes.nrrd",
            "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 1 x 1\nencoding: raw\n\n",
        ),
        (
            "oblique.nrrd",
            "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 1 1 1\nspace directions: (1,1,0) (0,1,0) (0,0,1)\nencoding: raw\n\n",
        ),
    ];
    for (name, text) in cases {
        let p = tmp(name);
        std::fs::write(&p, text).unwrap();
        let e = read_nrrd(&p).unwrap_err();
        assert!(matches!(e, SurfaceError::BadHeader { .. }), "{name}: {e}");
    }
    let p = tmp("bad.raw");
    std::fs::write(&p, [0u8; 8]).unwrap();
    std::fs::write(tmp("bad.json"), r#"{"dims":[2,2],"dtype":"uint8"}"#).unwrap();
    assert!(matches!(
        read_raw_with_sidecar(&p).unwrap_err(),
        SurfaceError::BadHeader { .. }
    ));
    std::fs::write(tmp("bad.json"), r#"{"dims":[2,2,2],"dtype":"int128"}"#).unwrap();
    assert!(matches!(
        read_raw_with_sidecar(&p).unwrap_err(),
        SurfaceError::UnknownType { .. }
    ));
    std::fs::write(tmp("bad.json"), "{not json").unwrap();
    assert!(matches!(
        read_raw_with_sidecar(&p).unwrap_err(),
        SurfaceError::BadHeader { .. }
    ));
    assert!(matches!(
        read_raw_with_sidecar(tmp("missing.raw")).unwrap_err(),
        SurfaceError::Io { .. }
    ));
}

fn small_mesh() -> luz_surface::QuadMesh {
    let grid = PhantomGrid::for_size(9, 1).unwrap();
    let v = voxelize(&Ball::of_size(9).unwrap(), &grid).unwrap();
    track(&v, Connectivity::Six).unwrap()
}

#[test]
fn obj_loads_back_with_tobj() {
    let mesh = small_mesh();
    let p = tmp("ball.obj");
    write_obj(&p, &mesh, None).unwrap();
    let opts = tobj::LoadOptions {
        single_index: true,
        triangulate: false,
        ..Default::default()
    };
    let (models, _) = tobj::load_obj(&p, &opts).unwrap();
    assert_eq!(models.len(), mesh.components.len());
    let m = &models[0].mesh;
    // tobj renumbers vertices in order of first use; compare through the faces.
    assert_eq!(m.positions.len(), 3 * mesh.vertices.len());
    assert_eq!(m.normals.len(), 3 * mesh.vertices.len());
    assert!(m.face_arities.iter().all(|&a| a == 4));
    assert_eq!(m.face_arities.len(), mesh.quads.len());
    let normals = mesh.face_average_normals();
    let at = |a: &[f32], i: u32| {
        let i = 3 * i as usize;
        DVec3::new(a[i] as f64, a[i + 1] as f64, a[i + 2] as f64)
    };
    for (k, &ti) in m.indices.iter().enumerate() {
        let ours = mesh.quads[k / 4][k % 4] as usize;
        assert!((at(&m.positions, ti) - mesh.vertices[ours]).length() < 1e-6);
        assert!((at(&m.normals, ti) - normals[ours]).length() < 1e-6);
    }
    // Same sharing: two face corners share a tobj vertex iff they share ours.
    let mut map = std::collections::HashMap::new();
    for (k, &ti) in m.indices.iter().enumerate() {
        let ours = mesh.quads[k / 4][k % 4];
        assert_eq!(*map.entry(ti).or_insert(ours), ours);
    }
    assert_eq!(map.len(), mesh.vertices.len());
}

#[test]
fn ply_binary_and_ascii_hold_the_mesh() {
    let mesh = small_mesh();
    let normals = mesh.face_average_normals();
    let p = tmp("ball.ply");
    write_ply(&p, &mesh, Some(&normals), PlyFormat::BinaryLittleEndian).unwrap();
    let bytes = std::fs::read(&p).unwrap();
    let end = bytes
        .windows(11)
        .position(|w| w == b"end_header\n")
        .unwrap()
        + 11;
    let header = String::from_utf8_lossy(&bytes[..end]);
    assert!(header.contains(&format!("element vertex {}", mesh.vertices.len())));
    assert!(header.contains("format binary_little_endian 1.0"));
    let body = &bytes[end..];
    assert_eq!(body.len(), mesh.vertices.len() * 24 + mesh.quads.len() * 17);
    let f = |o: usize| f32::from_le_bytes(body[o..o + 4].try_into().unwrap()) as f64;
    let v1 = 24;
    assert_eq!(f(v1), mesh.vertices[1].x);
    assert!((f(v1 + 12) - normals[1].x).abs() < 1e-6);
    let q0 = mesh.vertices.len() * 24;
    assert_eq!(body[q0], 4);
    let i = |o: usize| i32::from_le_bytes(body[o..o + 4].try_into().unwrap()) as u32;
    assert_eq!([i(q0 + 1), i(q0 + 5), i(q0 + 9), i(q0 + 13)], mesh.quads[0]);

    let a = tmp("ball-ascii.ply");
    write_ply(&a, &mesh, None, PlyFormat::Ascii).unwrap();
    let text = std::fs::read_to_string(&a).unwrap();
    let body: Vec<&str> = text.split("end_header\n").nth(1).unwrap().lines().collect();
    assert_eq!(body.len(), mesh.vertices.len() + mesh.quads.len());
    let last = body.last().unwrap();
    let q = mesh.quads.last().unwrap();
    assert_eq!(*last, format!("4 {} {} {} {}", q[0], q[1], q[2], q[3]));

    assert!(matches!(
        write_ply(&a, &mesh, Some(&normals[1..]), PlyFormat::Ascii).unwrap_err(),
        SurfaceError::NormalCount { .. }
    ));
    assert!(write_mesh(tmp("ball.stl"), &mesh, None).is_err());
    write_mesh(tmp("ball2.ply"), &mesh, None).unwrap();
}

#[test]
fn raw_writer_writes_x_fastest() {
    let v = sample(|i| i as u8);
    let p = tmp("order.raw");
    write_raw(&p, &v, ByteOrder::Little).unwrap();
    let b = std::fs::read(&p).unwrap();
    assert_eq!(b, (0..60u8).collect::<Vec<_>>());
}
