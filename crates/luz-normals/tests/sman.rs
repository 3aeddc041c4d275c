//! SMAN: the GMAN code path over bcc coefficients (theory §4).

use glam::{DVec3, IVec3};
use luz_blob::BlobExpansion;
use luz_normals::{
    ErrorStats, FaceAverage, NormalEstimator, NormalsError, Sman, Source, expansion_normals,
};
use luz_surface::{Ball, BinaryVolume, Connectivity, PhantomGrid, Torus, track, voxelize};

/// Coefficients on the thesis's bcc lattice from the voxel indicator by the weighted
/// average of theory §5 (no ART): a valid SMAN expansion built without the ART crate.
fn weighted_average_expansion(volume: &BinaryVolume) -> BlobExpansion {
    let lattice = Sman::thesis_lattice();
    let blob = Sman::thesis_blob();
    let [nx, ny, nz] = volume.dims();
    let hi = DVec3::new(nx as f64, ny as f64, nz as f64);
    let items: Vec<(IVec3, f64)> = lattice
        .indices_in_box(DVec3::splat(-1.0), hi)
        .into_iter()
        .filter_map(|k| {
            let p = lattice.point(k);
            let (mut num, mut den) = (0.0, 0.0);
            for z in (p.z - 2.4).ceil() as i64..=(p.z + 2.4).floor() as i64 {
                for y in (p.y - 2.4).ceil() as i64..=(p.y + 2.4).floor() as i64 {
                    for x in (p.x - 2.4).ceil() as i64..=(p.x + 2.4).floor() as i64 {
                        let w = blob.value(p.distance(DVec3::new(x as f64, y as f64, z as f64)));
                        den += w;
                        if volume.is_object(x, y, z) {
                            num += w;
                        }
                    }
                }
            }
            (den > 0.0 && num > 0.0).then(|| (k, num / den))
        })
        .collect();
    BlobExpansion::new(lattice, blob, items).unwrap()
}

#[test]
fn sman_is_the_expansion_gradient_path_and_beats_face_average_on_a_ball() {
    let ball = Ball::of_size(19).unwrap();
    let volume = voxelize(&ball, &PhantomGrid::for_size(19, 3).unwrap()).unwrap();
    let mesh = track(&volume, Connectivity::Six).unwrap();
    let source = Source::binary(&volume);
    let expansion = weighted_average_expansion(&volume);
    let sman = Sman::new(expansion.clone()).unwrap();
    let n = sman.estimate(&source, &mesh).unwrap();
    assert_eq!(n, expansion_normals(&expansion, &mesh).unwrap());
    assert_eq!(n.fallbacks, 0);
    assert!(n.normals.iter().all(|v| (v.length() - 1.0).abs() < 1e-12));
    let e_sman = ErrorStats::against_shape(&n.normals, &mesh, &ball).unwrap();
    let face = FaceAverage.estimate(&source, &mesh).unwrap();
    let e_face = ErrorStats::against_shape(&face.normals, &mesh, &ball).unwrap();
    assert!(
        e_sman.rms < e_face.rms,
        "sman {} face {}",
        e_sman.rms,
        e_face.rms
    );
}

#[test]
fn sman_normals_point_outward_on_a_torus() {
    let torus = Torus::of_size(24).unwrap();
    let volume = voxelize(&torus, &PhantomGrid::for_size(24, 3).unwrap()).unwrap();
    let mesh = track(&volume, Connectivity::Six).unwrap();
    let sman = Sman::new(weighted_average_expansion(&volume)).unwrap();
    let n = sman.estimate(&Source::binary(&volume), &mesh).unwrap();
    let analytic = luz_normals::analytic_normals(&mesh, &torus);
    assert!(
        n.normals
            .iter()
            .zip(&analytic)
            .all(|(a, b)| a.dot(*b) > 0.5)
    );
}

#[test]
fn sman_rejects_empty_expansions_and_foreign_meshes() {
    let empty = BlobExpansion::new(Sman::thesis_lattice(), Sman::thesis_blob(), []).unwrap();
    assert!(matches!(
        Sman::new(empty),
        Err(NormalsError::BadParameter { .. })
    ));
    let big = voxelize(
        &Ball::of_size(15).unwrap(),
        &PhantomGrid::for_size(15, 2).unwrap(),
    )
    .unwrap();
    let small = voxelize(
        &Ball::of_size(5).unwrap(),
        &PhantomGrid::for_size(5, 1).unwrap(),
    )
    .unwrap();
    let mesh = track(&big, Connectivity::Six).unwrap();
    let sman = Sman::new(weighted_average_expansion(&small)).unwrap();
    assert!(matches!(
        sman.estimate(&Source::binary(&small), &mesh),
        Err(NormalsError::MeshOutsideVolume { .. })
    ));
}
