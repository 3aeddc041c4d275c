//! SMAN's support: vertices outside the coefficients' lattice are refused with an error
//! naming the vertex, and a surface from a volume of other dimensions than the fit is
//! reported.

use glam::{DVec3, IVec3};
use luz_blob::BlobExpansion;
use luz_normals::{NormalEstimator, NormalsError, Sman, Source};
use luz_surface::{Ball, Connectivity, PhantomGrid, track, voxelize};

fn setup() -> (luz_surface::BinaryVolume, luz_surface::QuadMesh, Sman) {
    let ball = Ball::of_size(11).unwrap();
    let volume = voxelize(&ball, &PhantomGrid::for_size(11, 2).unwrap()).unwrap();
    let mesh = track(&volume, Connectivity::Six).unwrap();
    let lattice = Sman::thesis_lattice();
    let items: Vec<(IVec3, f64)> = lattice
        .indices_in_box(DVec3::splat(-1.0), DVec3::splat(20.0))
        .into_iter()
        .map(|k| {
            (
                k,
                (9.0 - lattice.point(k).distance(DVec3::splat(7.0))).max(0.0),
            )
        })
        .filter(|(_, c)| *c > 0.0)
        .collect();
    let sman = Sman::new(BlobExpansion::new(lattice, Sman::thesis_blob(), items).unwrap()).unwrap();
    (volume, mesh, sman)
}

#[test]
fn vertices_inside_the_lattice_are_accepted() {
    let (volume, mesh, sman) = setup();
    let n = volume.dims()[0] as f64;
    let sman = sman
        .with_support(DVec3::splat(-1.0), DVec3::splat(n))
        .unwrap();
    let n = sman.estimate(&Source::binary(&volume), &mesh).unwrap();
    assert_eq!(n.normals.len(), mesh.vertices.len());
}

#[test]
fn vertices_outside_the_lattice_are_refused_by_name() {
    let (volume, mesh, sman) = setup();
    // A lattice that covers only the lower half of the ball.
    let n = volume.dims()[0] as f64;
    let sman = sman
        .with_support(DVec3::splat(-1.0), DVec3::new(n, n, n / 2.0))
        .unwrap();
    let e = sman.estimate(&Source::binary(&volume), &mesh).unwrap_err();
    assert!(
        matches!(e, NormalsError::BadParameter { name: "vertex", .. }),
        "{e}"
    );
    assert!(
        e.to_string().contains("outside the coefficient lattice"),
        "{e}"
    );
}

#[test]
fn a_fit_to_other_dimensions_is_reported() {
    let (_, _, sman) = setup();
    assert!(
        sman.grid_mismatch([13, 13, 13]).is_none(),
        "nothing recorded"
    );
    let sman = sman.with_fitted_dims([13, 13, 13]);
    assert!(sman.grid_mismatch([13, 13, 13]).is_none());
    let w = sman.grid_mismatch([41, 41, 41]).unwrap();
    assert!(w.contains("13×13×13") && w.contains("41×41×41"), "{w}");
    assert!(sman.with_support(DVec3::ONE, DVec3::ZERO).is_err());
}
