//! Chunked tracking gives the surface of the in-memory run: the same quads, components
//! and Euler characteristic, every vertex at the same place with the same normal, for
//! every local method, both surfaces and any chunk size.

use glam::DVec3;
use luz_pipeline::chunks::{ChunkPlan, ChunkSettings, halo_for, track_in_chunks, vertex_keys};
use luz_pipeline::{Dataset, Method, SurfaceKind};
use luz_surface::{AnyVolume, Connectivity, Phantom, PhantomKind, QuadMesh, Volume};
use proptest::prelude::*;
use std::collections::HashMap;

/// Each vertex's key with its voxel position and normal.
fn by_key(mesh: &QuadMesh, normals: &[DVec3]) -> HashMap<i64, (DVec3, DVec3)> {
    let keys = vertex_keys(mesh, [0; 3]).unwrap();
    keys.into_iter()
        .enumerate()
        .map(|(v, k)| {
            (
                k,
                ((mesh.vertices[v] - mesh.origin) / mesh.spacing, normals[v]),
            )
        })
        .collect()
}

fn compare(gray: &Volume<f32>, method: Method, surface: SurfaceKind, chunk: usize) {
    let data = Dataset::volume("torus", &AnyVolume::F32(gray.clone()), None).unwrap();
    let whole = data.surface(surface).unwrap();
    let estimate = data.normals(&method, &whole).unwrap();
    let settings =
        ChunkSettings::for_volume(gray, None, method.clone(), surface, Connectivity::Six).unwrap();
    assert_eq!(settings.threshold, data.threshold);
    let chunked = track_in_chunks(gray, chunk, &settings, &|_, _| {}).unwrap();
    let (a, b) = (&whole.mesh, &chunked.mesh);
    assert_eq!(
        a.quads.len(),
        b.quads.len(),
        "{method:?} {surface:?} chunk {chunk}"
    );
    assert_eq!(a.euler(), b.euler());
    assert_eq!(a.components.len(), b.components.len());
    assert!(b.is_closed_and_oriented());
    let (ka, kb) = (
        by_key(a, &estimate.normals.normals),
        by_key(b, &chunked.normals),
    );
    assert_eq!(ka.len(), kb.len());
    for (k, (pa, na)) in &ka {
        let (pb, nb) = kb[k];
        assert!(
            (*pa - pb).length() < 1e-9,
            "{method:?} {surface:?}: vertex {k} at {pa} vs {pb}"
        );
        assert!(
            (*na - nb).length() < 1e-9,
            "{method:?} {surface:?}: normal {na} vs {nb}"
        );
    }
}

#[test]
fn every_local_method_on_both_surfaces_equals_the_whole_volume() {
    let gray = Phantom::new(PhantomKind::Torus, 33)
        .unwrap()
        .gray()
        .unwrap();
    for method in [
        Method::FaceAverage,
        Method::Sobel(luz_normals::Interpolation::Tricubic),
        Method::Gman(None),
        Method::IntegralInvariant(3.0),
    ] {
        for surface in [SurfaceKind::Voxel, SurfaceKind::Smooth] {
            compare(&gray, method.clone(), surface, 11);
        }
    }
}

#[test]
fn the_world_placement_is_the_volumes() {
    let mut gray = Phantom::new(PhantomKind::Ball, 21).unwrap().gray().unwrap();
    gray.set_spacing(DVec3::new(0.5, 2.0, 1.0)).unwrap();
    gray.set_origin(DVec3::new(-3.0, 4.0, 10.0)).unwrap();
    let settings = ChunkSettings::for_volume(
        &gray,
        None,
        Method::FaceAverage,
        SurfaceKind::Voxel,
        Connectivity::Six,
    )
    .unwrap();
    let chunked = track_in_chunks(&gray, 8, &settings, &|_, _| {}).unwrap();
    let whole = luz_surface::track(
        &luz_surface::segment(&gray, None).unwrap().0,
        Connectivity::Six,
    )
    .unwrap();
    let mut a: Vec<[i64; 3]> = whole
        .vertices
        .iter()
        .map(|v| (*v * 4.0).round().as_i64vec3().to_array())
        .collect();
    let mut b: Vec<[i64; 3]> = chunked
        .mesh
        .vertices
        .iter()
        .map(|v| (*v * 4.0).round().as_i64vec3().to_array())
        .collect();
    a.sort_unstable();
    b.sort_unstable();
    assert_eq!(a, b);
    assert_eq!(chunked.mesh.spacing, gray.spacing());
}

#[test]
fn a_volume_without_a_surface_gives_an_empty_one_and_a_bad_chunk_an_error() {
    let gray = Volume::new(ndarray::Array3::from_elem((6, 6, 6), 1f32)).unwrap();
    assert!(
        ChunkSettings::for_volume(
            &gray,
            None,
            Method::Gman(None),
            SurfaceKind::Voxel,
            Connectivity::Six
        )
        .is_err()
    );
    let settings = ChunkSettings::for_volume(
        &gray,
        Some(2.0),
        Method::FaceAverage,
        SurfaceKind::Voxel,
        Connectivity::Six,
    )
    .unwrap();
    let out = track_in_chunks(&gray, 3, &settings, &|_, _| {}).unwrap();
    assert!(out.mesh.quads.is_empty());
    assert!(track_in_chunks(&gray, 0, &settings, &|_, _| {}).is_err());
    assert!(ChunkPlan::regular([6, 6, 6], 0, 2).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(6))]
    /// Any chunk size, down to blocks smaller than the halo, gives the same surface.
    #[test]
    fn any_chunk_size_gives_the_same_surface(chunk in 2usize..24, smooth: bool, d in 13usize..25) {
        let gray = Phantom::new(PhantomKind::Torus, d).unwrap().gray().unwrap();
        let surface = if smooth { SurfaceKind::Smooth } else { SurfaceKind::Voxel };
        compare(&gray, Method::Gman(None), surface, chunk);
        prop_assert!(halo_for(&Method::Gman(None), surface).unwrap() >= 2);
    }
}
