//! Blob expansions: evaluation against brute force, parallel evaluation, partition of unity
//! (theory §2 parameter relations, §4).

use glam::{DVec3, IVec3};
use luz_blob::{Blob, BlobError, BlobExpansion, Grid, Lattice};

/// All coefficients 1 on the lattice points of a box reaching `margin` beyond [−1, 1]³.
fn constant_expansion(lattice: Lattice, blob: Blob) -> BlobExpansion {
    let reach = DVec3::splat(1.0 + blob.a() + 0.5);
    let idx = lattice.indices_in_box(-reach, reach);
    BlobExpansion::new(lattice, blob, idx.into_iter().map(|k| (k, 1.0))).unwrap()
}

/// Relative peak-to-peak variation of v over a grid of points in the unit cube.
fn ripple(v: &BlobExpansion) -> f64 {
    let mut pts = Vec::new();
    for i in 0..7 {
        for j in 0..7 {
            for k in 0..7 {
                pts.push(DVec3::new(i as f64, j as f64, k as f64) / 6.0 * 1.0 - 0.5 + 0.013);
            }
        }
    }
    let vals = v.values(&pts);
    let max = vals.iter().cloned().fold(f64::MIN, f64::max);
    let min = vals.iter().cloned().fold(f64::MAX, f64::min);
    let mean = vals.iter().sum::<f64>() / vals.len() as f64;
    // The constant is the blob integral times the lattice density.
    let level = v.blob().integral() * v.lattice().density();
    assert!(
        (mean - level).abs() < 0.01 * level,
        "mean {mean} vs {level}"
    );
    (max - min) / mean
}

#[test]
fn partition_of_unity_on_cubic_lattice_with_cubic_relation() {
    let lattice = Lattice::cubic(1.0).unwrap();
    let a = 2.0;
    let alpha = lattice.alpha_for(a, 2).unwrap();
    let on = ripple(&constant_expansion(
        lattice,
        Blob::new(2, alpha, a).unwrap(),
    ));
    let off = ripple(&constant_expansion(
        lattice,
        Blob::new(2, alpha - 3.0, a).unwrap(),
    ));
    let off2 = ripple(&constant_expansion(
        lattice,
        Blob::new(2, alpha + 3.0, a).unwrap(),
    ));
    // Measured: on ≈ 4.5e-4, α − 3 ≈ 3.2e-3, α + 3 ≈ 5.4e-2 (see docs/blob.md).
    assert!(on < 1e-3, "on-relation ripple {on}");
    assert!(
        off > 5.0 * on && off2 > 5.0 * on,
        "on {on}, off {off} / {off2}"
    );
}

#[test]
fn partition_of_unity_on_bcc_lattice_with_bcc_relation() {
    let lattice = Lattice::bcc(1.0 / 2f64.sqrt()).unwrap();
    let alpha = lattice.alpha_for(2.40, 2).unwrap();
    let on = ripple(&constant_expansion(
        lattice,
        Blob::new(2, alpha, 2.40).unwrap(),
    ));
    let off = ripple(&constant_expansion(
        lattice,
        Blob::new(2, alpha - 3.0, 2.40).unwrap(),
    ));
    let cubic_alpha = Lattice::cubic(1.0 / 2f64.sqrt())
        .unwrap()
        .alpha_for(2.40, 2)
        .unwrap();
    let wrong_relation = ripple(&constant_expansion(
        lattice,
        Blob::new(2, cubic_alpha, 2.40).unwrap(),
    ));
    // Measured: on ≈ 1.5e-5, α − 3 ≈ 8.1e-4, cubic relation's α ≈ 7.7e-2.
    assert!(on < 5e-5, "on-relation ripple {on}");
    assert!(off > 5.0 * on, "on {on}, off {off}");
    assert!(
        wrong_relation > 5.0 * on,
        "on {on}, cubic relation {wrong_relation}"
    );
}

#[test]
fn expansion_matches_brute_force_sum() {
    for grid in [Grid::Cubic, Grid::Bcc, Grid::Fcc] {
        let lattice = Lattice::new(grid, 0.8).unwrap();
        let blob = Blob::new(2, 11.0, 2.1).unwrap();
        let idx = lattice.indices_in_box(DVec3::splat(-3.0), DVec3::splat(3.0));
        let coeffs: Vec<(IVec3, f64)> = idx
            .iter()
            .enumerate()
            .map(|(n, k)| (*k, ((n * 37) % 11) as f64 - 4.0))
            .collect();
        let v = BlobExpansion::new(lattice, blob, coeffs.clone()).unwrap();
        for x in [
            DVec3::ZERO,
            DVec3::new(0.3, -0.7, 1.1),
            DVec3::new(2.9, 2.5, -2.0),
        ] {
            let mut val = 0.0;
            let mut grad = DVec3::ZERO;
            for (k, c) in &coeffs {
                val += c * blob.value((x - lattice.point(*k)).length());
                grad += *c * blob.gradient(x, lattice.point(*k));
            }
            let (gv, gg) = v.value_and_gradient(x);
            assert!((gv - val).abs() < 1e-12 * (1.0 + val.abs()), "{grid}");
            assert!(
                (gg - grad).length() < 1e-12 * (1.0 + grad.length()),
                "{grid}"
            );
            assert_eq!(v.value(x), gv);
            assert_eq!(v.gradient(x), gg);
        }
    }
}

#[test]
fn parallel_evaluation_equals_pointwise() {
    let lattice = Lattice::bcc(1.0 / 2f64.sqrt()).unwrap();
    let blob = Blob::new(2, 13.3633, 2.40).unwrap();
    let v = constant_expansion(lattice, blob);
    let pts: Vec<DVec3> = (0..200)
        .map(|i| {
            DVec3::new(
                (i as f64 * 0.37).sin(),
                (i as f64 * 0.11).cos(),
                0.01 * i as f64 - 1.0,
            )
        })
        .collect();
    let vals = v.values(&pts);
    let grads = v.gradients(&pts);
    for (i, p) in pts.iter().enumerate() {
        assert_eq!(vals[i], v.value(*p));
        assert_eq!(grads[i], v.gradient(*p));
    }
}

#[test]
fn sampling_onto_cubic_grid_orders_x_fastest() {
    let lattice = Lattice::cubic(1.0).unwrap();
    let blob = Blob::new(2, 10.4, 2.0).unwrap();
    let v = BlobExpansion::new(lattice, blob, [(IVec3::new(1, 0, 0), 1.0)]).unwrap();
    let s = v.sample_cubic(DVec3::ZERO, 0.5, [5, 3, 2]).unwrap();
    assert_eq!(s.len(), 30);
    assert_eq!(s[2], 1.0); // x = 1.0
    assert_eq!(s[2 + 5 * 2], v.value(DVec3::new(1.0, 1.0, 0.0)));
    assert_eq!(s[4 + 5 * (1 + 3)], v.value(DVec3::new(2.0, 0.5, 0.5)));
    assert!(matches!(
        v.sample_cubic(DVec3::ZERO, 0.5, [0, 3, 2]),
        Err(BlobError::Dimensions(_))
    ));
    assert!(v.sample_cubic(DVec3::ZERO, -1.0, [1, 1, 1]).is_err());
}

#[test]
fn tabulated_expansion_is_close_to_exact() {
    let lattice = Lattice::bcc(1.0 / 2f64.sqrt()).unwrap();
    let blob = Blob::new(2, 13.3633, 2.40).unwrap();
    let exact = constant_expansion(lattice, blob);
    let fast = exact.clone().with_table(4096).unwrap();
    let x = DVec3::new(0.2, 0.1, -0.3);
    let t = fast.table().unwrap();
    // At most ~40 blobs reach x; each contributes at most the table error.
    let n = lattice.indices_within(x, blob.a()).len() as f64;
    assert!((fast.value(x) - exact.value(x)).abs() <= n * t.max_value_error() * 1.5);
    assert!((fast.gradient(x) - exact.gradient(x)).length() <= n * t.max_derivative_error() * 1.5);
}

#[test]
fn expansion_rejects_bad_coefficients() {
    let lattice = Lattice::bcc(1.0).unwrap();
    let blob = Blob::new(2, 10.0, 2.0).unwrap();
    assert!(matches!(
        BlobExpansion::new(lattice, blob, [(IVec3::new(1, 0, 0), 1.0)]),
        Err(BlobError::NotALatticePoint { .. })
    ));
    assert!(matches!(
        BlobExpansion::new(lattice, blob, [(IVec3::ZERO, f64::NAN)]),
        Err(BlobError::Coefficient { .. })
    ));
    let v = BlobExpansion::new(
        lattice,
        blob,
        [(IVec3::ZERO, 0.0), (IVec3::ONE, 2.0), (IVec3::ONE, -2.0)],
    )
    .unwrap();
    assert!(v.is_empty());
}

#[test]
fn sparse_and_dense_storage_give_the_same_expansion() {
    // Two far-apart coefficients: the bounding box is far too empty for a dense block.
    let lattice = Lattice::cubic(1.0).unwrap();
    let blob = Blob::new(2, 10.4, 2.0).unwrap();
    let far = [(IVec3::ZERO, 1.5), (IVec3::new(400, 0, 0), 2.0)];
    let sparse = BlobExpansion::new(lattice, blob, far).unwrap();
    let near = BlobExpansion::new(lattice, blob, [(IVec3::ZERO, 1.5)]).unwrap();
    for x in [
        DVec3::ZERO,
        DVec3::new(0.5, 0.7, -0.2),
        DVec3::new(1.9, 0.0, 0.0),
    ] {
        assert_eq!(sparse.value(x), near.value(x));
        assert_eq!(sparse.gradient(x), near.gradient(x));
    }
    let x = DVec3::new(400.3, 0.2, 0.0);
    assert_eq!(
        sparse.value(x),
        2.0 * blob.value((x - DVec3::new(400.0, 0.0, 0.0)).length())
    );
}
