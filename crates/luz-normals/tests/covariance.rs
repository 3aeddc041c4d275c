//! Covariance (integral-invariant) normals: the 3×3 eigen-solver, the row kernels and run
//! sums against brute force, analytic planes, balls and tori, and the failure cases.

use glam::DVec3;
use luz_normals::covariance::{
    CovarianceBlob, CovarianceNormal, IntegralInvariant, Moments, RowKernel, RowRuns, Sym3,
    VERTEX_PHASE, normal_from_moments,
};
use luz_normals::{ErrorStats, FaceAverage, NormalEstimator, Source};
use luz_surface::{
    AnalyticShape, Ball, BinaryVolume, Connectivity, PhantomGrid, QuadMesh, Torus, Volume, track,
    voxelize,
};
use nalgebra::{Matrix3, Rotation3, Vector3};
use ndarray::Array3;
use proptest::prelude::*;

fn to_na(a: &Sym3) -> Matrix3<f64> {
    Matrix3::new(a.xx, a.xy, a.xz, a.xy, a.yy, a.yz, a.xz, a.yz, a.zz)
}

fn from_na(m: &Matrix3<f64>) -> Sym3 {
    Sym3::new(
        m[(0, 0)],
        m[(0, 1)],
        m[(0, 2)],
        m[(1, 1)],
        m[(1, 2)],
        m[(2, 2)],
    )
}

/// R diag(l) Rᵀ for the rotation of axis-angle `axis`·`angle`.
fn rotated(l: [f64; 3], axis: DVec3, angle: f64) -> (Sym3, Matrix3<f64>) {
    let r = Rotation3::from_axis_angle(
        &nalgebra::Unit::new_normalize(Vector3::new(axis.x, axis.y, axis.z)),
        angle,
    )
    .into_inner();
    let d = Matrix3::from_diagonal(&Vector3::new(l[0], l[1], l[2]));
    (from_na(&(r * d * r.transpose())), r)
}

fn col(r: &Matrix3<f64>, i: usize) -> DVec3 {
    DVec3::new(r[(0, i)], r[(1, i)], r[(2, i)])
}

fn phantom<S: AnalyticShape>(shape: &S, d: usize) -> (BinaryVolume, QuadMesh) {
    let volume = voxelize(shape, &PhantomGrid::for_size(d, 2).unwrap()).unwrap();
    let mesh = track(&volume, Connectivity::Six).unwrap();
    (volume, mesh)
}

fn is_unit(v: DVec3) -> bool {
    v.is_finite() && (v.length() - 1.0).abs() < 1e-12
}

// ---------------------------------------------------------------------------------------
// Eigen-solver

#[test]
fn eigenvalues_of_diagonal_matrix_are_its_entries_sorted() {
    let a = Sym3::new(3.0, 0.0, 0.0, -1.0, 0.0, 2.0);
    let ev = a.eigenvalues();
    for (x, y) in ev.iter().zip([-1.0, 2.0, 3.0]) {
        assert!((x - y).abs() < 1e-14, "{ev:?}");
    }
    let e = a.smallest_eigen(DVec3::X);
    assert_eq!(e.multiplicity, 1);
    assert!((e.vector.dot(DVec3::Y).abs() - 1.0).abs() < 1e-15);
}

#[test]
fn isotropic_matrix_has_triple_eigenvalue_and_returns_the_hint() {
    let a = Sym3::new(2.5, 0.0, 0.0, 2.5, 0.0, 2.5);
    let e = a.smallest_eigen(DVec3::new(0.0, 3.0, 4.0));
    assert_eq!(e.multiplicity, 3);
    assert!((e.vector - DVec3::new(0.0, 0.6, 0.8)).length() < 1e-15);
    let zero = Sym3::default().smallest_eigen(DVec3::ZERO);
    assert_eq!(zero.multiplicity, 3);
    assert!(is_unit(zero.vector));
}

#[test]
fn double_smallest_eigenvalue_gives_eigenspace_vector_nearest_the_hint() {
    let (a, r) = rotated([1.0, 1.0, 5.0], DVec3::new(1.0, 2.0, 3.0), 0.7);
    let hint = DVec3::new(0.3, -0.2, 0.9);
    let e = a.smallest_eigen(hint);
    assert_eq!(e.multiplicity, 2);
    let big = col(&r, 2);
    let expect = (hint - big * big.dot(hint)).normalize();
    assert!(
        (e.vector - expect).length() < 1e-7,
        "{:?} vs {expect:?}",
        e.vector
    );
    assert!((e.value - 1.0).abs() < 1e-12);
}

#[test]
fn double_largest_eigenvalue_still_gives_the_simple_smallest_one_to_rounding() {
    // The spectrum of the integral invariant on a sphere: two equal tangent eigenvalues.
    let (a, r) = rotated([0.3, 2.0, 2.0], DVec3::new(-1.0, 0.5, 2.0), 1.3);
    let e = a.smallest_eigen(DVec3::Z);
    assert_eq!(e.multiplicity, 1);
    assert!((e.vector.dot(col(&r, 0)).abs() - 1.0).abs() < 1e-14);
    assert!((e.value - 0.3).abs() < 1e-13);
}

#[test]
fn nearly_double_smallest_eigenvalue_is_resolved_by_the_two_by_two_step() {
    let (a, r) = rotated([1.0, 1.0 + 1e-6, 3.0], DVec3::new(0.2, 1.0, -0.4), 2.1);
    let e = a.smallest_eigen(DVec3::Z);
    assert_eq!(e.multiplicity, 1);
    // Eigenvector error ~ rounding / gap = 1e-16 / 1e-6.
    assert!((e.vector.dot(col(&r, 0)).abs() - 1.0).abs() < 1e-8);
}

proptest! {
    #[test]
    fn smallest_eigenpair_matches_nalgebra(
        l in prop::array::uniform3(-10.0f64..10.0),
        axis in prop::array::uniform3(-1.0f64..1.0),
        angle in 0.0f64..6.3,
        scale_exp in -6i32..6,
    ) {
        let axis = DVec3::from_array(axis);
        prop_assume!(axis.length() > 0.1);
        let s = 10f64.powi(scale_exp);
        let (a, _) = rotated(l.map(|v| v * s), axis, angle);
        let e = a.smallest_eigen(DVec3::Z);
        let na = to_na(&a).symmetric_eigen();
        let (imin, lmin) = na.eigenvalues.iter().enumerate()
            .min_by(|x, y| x.1.total_cmp(y.1)).map(|(i, v)| (i, *v)).unwrap();
        let scale = 10.0 * s;
        prop_assert!((e.value - lmin).abs() <= 1e-12 * scale);
        prop_assert!(is_unit(e.vector));
        // Residual |A v − λ v| is at rounding level whatever the spectrum.
        let res = a.mul_vec(e.vector) - e.vector * e.value;
        prop_assert!(res.length() <= 1e-11 * scale, "residual {}", res.length());
        let mut sorted = l;
        sorted.sort_by(f64::total_cmp);
        if sorted[1] - sorted[0] > 1e-3 * 10.0 {
            let v = na.eigenvectors.column(imin);
            let v = DVec3::new(v[0], v[1], v[2]);
            prop_assert!((e.vector.dot(v).abs() - 1.0).abs() < 1e-9);
        }
    }
}

// ---------------------------------------------------------------------------------------
// Kernels and run sums

#[test]
fn ball_kernel_holds_exactly_the_half_integer_offsets_in_the_ball() {
    for r in [0.9, 1.0, 2.5, 3.0, 5.0, 7.3] {
        let k = IntegralInvariant { radius: r }
            .kernel(VERTEX_PHASE)
            .unwrap();
        let n = 10;
        let mut brute = Moments::default();
        for z in -n..n {
            for y in -n..n {
                for x in -n..n {
                    let o = DVec3::new(x as f64, y as f64, z as f64) + 0.5;
                    if o.length() <= r {
                        brute.add_point(1.0, o);
                    }
                }
            }
        }
        assert_eq!(k.offset_count() as f64, brute.m0, "r = {r}");
        assert_eq!(*k.total(), brute, "r = {r}");
        // Symmetric about the vertex: zero first moments, isotropic second moments.
        assert_eq!(k.total().m1, DVec3::ZERO);
        let m2 = k.total().m2;
        assert_eq!(m2[0], m2[3]);
        assert_eq!(m2[0], m2[5]);
        assert_eq!([m2[1], m2[2], m2[4]], [0.0; 3]);
    }
}

#[test]
fn bad_radii_are_rejected_with_the_value_named() {
    for r in [f64::NAN, f64::INFINITY, -1.0, 0.0, 0.5, 0.86, 1000.0] {
        let e = IntegralInvariant::new(r).unwrap_err();
        assert!(e.to_string().contains(&r.to_string()), "{e}");
    }
    assert!(IntegralInvariant::new(0.87).is_ok());
    assert!(CovarianceBlob::with_alpha(f64::NAN, 5.0).is_err());
    assert!(CovarianceBlob::with_alpha(3.0, -1.0).is_err());
    assert!(RowKernel::new(DVec3::splat(0.25), 3.0, |_| 1.0).is_err());
}

fn random_volume(dims: [usize; 3], bits: &[bool]) -> BinaryVolume {
    let [nx, ny, nz] = dims;
    Volume::new(Array3::from_shape_vec((nz, ny, nx), bits.to_vec()).unwrap()).unwrap()
}

fn brute_moments(
    v: &BinaryVolume,
    c: [i64; 3],
    phase: DVec3,
    reach: f64,
    w: impl Fn(DVec3) -> f64,
) -> Moments {
    let mut m = Moments::default();
    let n = reach.ceil() as i64 + 1;
    for z in -n..=n {
        for y in -n..=n {
            for x in -n..=n {
                let o = DVec3::new(x as f64, y as f64, z as f64) + phase;
                if o.length() <= reach && v.is_object(c[0] + x, c[1] + y, c[2] + z) {
                    m.add_point(w(o), o);
                }
            }
        }
    }
    m
}

fn close(a: &Moments, b: &Moments, tol: f64) -> bool {
    (a.m0 - b.m0).abs() <= tol
        && (a.m1 - b.m1).abs().max_element() <= tol
        && a.m2.iter().zip(b.m2).all(|(x, y)| (x - y).abs() <= tol)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn run_sums_equal_brute_force_moments_on_random_volumes(
        bits in prop::collection::vec(prop::bool::weighted(0.6), 9 * 8 * 7),
        c in prop::array::uniform3(-3i64..12),
        reach in 0.9f64..4.5,
        phase_bits in 0u8..8,
        smooth in any::<bool>(),
    ) {
        let v = random_volume([9, 8, 7], &bits);
        let runs = RowRuns::new(&v);
        let phase = DVec3::new(
            f64::from(phase_bits & 1) * 0.5,
            f64::from((phase_bits >> 1) & 1) * 0.5,
            f64::from((phase_bits >> 2) & 1) * 0.5,
        );
        let w = move |o: DVec3| if smooth { (1.0 - o.length_squared() / (reach * reach)).max(0.0) + 0.1 } else { 1.0 };
        let k = RowKernel::new(phase, reach, w);
        prop_assume!(k.is_ok());
        let k = k.unwrap();
        let fast = runs.moments(&k, c);
        let brute = brute_moments(&v, c, phase, reach, w);
        prop_assert!(close(&fast, &brute, 1e-9), "{fast:?} vs {brute:?}");
    }
}

#[test]
fn runs_of_a_row_are_its_maximal_object_intervals() {
    let bits = [
        true, true, false, true, false, false, true, true, true, //
        false, false, false, false, false, false, false, false, false,
    ];
    let v = random_volume([9, 2, 1], &bits);
    let runs = RowRuns::new(&v);
    assert_eq!(runs.row(0, 0), &[[0, 2], [3, 4], [6, 9]]);
    assert!(runs.row(1, 0).is_empty());
    assert!(runs.row(-1, 0).is_empty());
    assert!(runs.row(0, 1).is_empty());
    assert_eq!(runs.run_count(), 3);
}

// ---------------------------------------------------------------------------------------
// Analytic surfaces

/// The half-space z ≤ h (voxel centres) in a box: away from the box sides the ball is cut
/// by a plane exactly between two voxel layers, so the normal is exactly +z.
#[test]
fn half_space_gives_the_exact_plane_normal() {
    let (n, h) = (24usize, 10usize);
    let mut data = Array3::from_elem((n, n, n), false);
    for ((z, _, _), b) in data.indexed_iter_mut() {
        *b = z <= h;
    }
    let v = Volume::new(data).unwrap();
    let mesh = track(&v, Connectivity::Six).unwrap();
    let src = Source::binary(&v);
    for r in [2.0, 3.5, 5.0] {
        let out = IntegralInvariant { radius: r }
            .estimate(&src, &mesh)
            .unwrap();
        let mut checked = 0;
        for (i, k) in mesh.corners.iter().enumerate() {
            let interior =
                (0..2).all(|a| k[a] as f64 > r + 1.0 && ((n as i32 - k[a]) as f64) > r + 1.0);
            if k[2] == h as i32 + 1 && interior {
                assert!(
                    (out.normals[i] - DVec3::Z).length() < 1e-12,
                    "{:?}",
                    out.normals[i]
                );
                checked += 1;
            }
        }
        assert!(checked > 50);
    }
}

#[test]
fn ii_on_a_ball_beats_face_average_and_improves_with_radius_up_to_a_point() {
    let ball = Ball::of_size(41).unwrap();
    let (v, mesh) = phantom(&ball, 41);
    let src = Source::binary(&v);
    let face = ErrorStats::against_shape(
        &FaceAverage.estimate(&src, &mesh).unwrap().normals,
        &mesh,
        &ball,
    )
    .unwrap();
    let mut last = f64::INFINITY;
    for r in [2.0, 3.0, 5.0] {
        let out = IntegralInvariant { radius: r }
            .estimate(&src, &mesh)
            .unwrap();
        assert_eq!(out.fallbacks, 0);
        assert!(out.normals.iter().all(|&n| is_unit(n)));
        let e = ErrorStats::against_shape(&out.normals, &mesh, &ball).unwrap();
        assert!(
            e.rms < face.rms / 3.0,
            "r = {r}: {} vs face {}",
            e.rms,
            face.rms
        );
        assert!(e.rms < last, "r = {r}: {} not below {last}", e.rms);
        // Measured on D = 41: rms 1.5e-2 (r = 2), 2.0e-3 (r = 3), 2.7e-4 (r = 5); the
        // bounds leave 30% headroom.
        let bound = if r == 2.0 {
            2.0e-2
        } else if r == 3.0 {
            2.6e-3
        } else {
            3.5e-4
        };
        assert!(e.rms < bound && e.max_deg < 30.0, "r = {r}: {e:?}");
        last = e.rms;
    }
}

#[test]
fn ii_and_blob_window_on_a_torus_have_unit_outward_normals_and_small_error() {
    let torus = Torus::of_size(45).unwrap();
    let (v, mesh) = phantom(&torus, 45);
    let src = Source::binary(&v);
    let face = ErrorStats::against_shape(
        &FaceAverage.estimate(&src, &mesh).unwrap().normals,
        &mesh,
        &torus,
    )
    .unwrap();
    let estimators: Vec<Box<dyn NormalEstimator>> = vec![
        Box::new(IntegralInvariant::default()),
        Box::new(CovarianceBlob::default()),
    ];
    for est in estimators {
        let out = est.estimate(&src, &mesh).unwrap();
        assert_eq!(out.fallbacks, 0, "{}", est.name());
        assert!(out.normals.iter().all(|&n| is_unit(n)));
        let e = ErrorStats::against_shape(&out.normals, &mesh, &torus).unwrap();
        assert!(
            e.rms < face.rms / 2.0,
            "{}: {} vs {}",
            est.name(),
            e.rms,
            face.rms
        );
        assert!(e.max_deg < 30.0, "{}: {e:?}", est.name());
    }
}

#[test]
fn isotropic_spacing_does_not_change_the_normals() {
    let ball = Ball::of_size(21).unwrap();
    let (v, mesh) = phantom(&ball, 21);
    let mut v2 = v.clone();
    v2.set_spacing(DVec3::splat(0.37)).unwrap();
    let mesh2 = track(&v2, Connectivity::Six).unwrap();
    let a = IntegralInvariant::default()
        .estimate(&Source::binary(&v), &mesh)
        .unwrap();
    let b = IntegralInvariant::default()
        .estimate(&Source::binary(&v2), &mesh2)
        .unwrap();
    for (x, y) in a.normals.iter().zip(&b.normals) {
        assert!((*x - *y).length() < 1e-12);
    }
}

#[test]
fn orientation_points_away_from_the_centroid_and_else_follows_the_face_average() {
    let mut m = Moments::default();
    // A flat slab of points below the query point: smallest eigenvector ±z.
    for x in -3..=3 {
        for y in -3..=3 {
            m.add_point(1.0, DVec3::new(x as f64, y as f64, -1.0));
            m.add_point(1.0, DVec3::new(x as f64, y as f64, -2.0));
        }
    }
    let up = normal_from_moments(&m, DVec3::ONE);
    assert!(matches!(up, CovarianceNormal::Oriented(_)));
    let (n, fell_back) = up.resolve(DVec3::new(0.0, 0.6, -0.8));
    assert!(!fell_back);
    assert!((n - DVec3::Z).length() < 1e-12, "{n:?}");
    // The same slab centred on the query point: the centroid decides nothing.
    let mut centred = Moments::default();
    for x in -3..=3 {
        for y in -3..=3 {
            centred.add_point(1.0, DVec3::new(x as f64, y as f64, -0.5));
            centred.add_point(1.0, DVec3::new(x as f64, y as f64, 0.5));
        }
    }
    let c = normal_from_moments(&centred, DVec3::ONE);
    assert!(c.needs_reference());
    let (n, _) = c.resolve(DVec3::new(0.0, 0.6, -0.8));
    assert!((n + DVec3::Z).length() < 1e-12, "{n:?}");
    let empty = normal_from_moments(&Moments::default(), DVec3::ONE);
    assert_eq!(empty, CovarianceNormal::Degenerate);
    assert_eq!(empty.resolve(DVec3::Y), (DVec3::Y, true));
}

// ---------------------------------------------------------------------------------------
// Failure cases

#[test]
fn a_single_voxel_falls_back_to_the_face_average_at_every_vertex() {
    let mut data = Array3::from_elem((5, 5, 5), false);
    data[[2, 2, 2]] = true;
    let v = Volume::new(data).unwrap();
    let mesh = track(&v, Connectivity::Six).unwrap();
    let out = IntegralInvariant::default()
        .estimate(&Source::binary(&v), &mesh)
        .unwrap();
    assert_eq!(out.fallbacks, 8);
    assert_eq!(out.normals, mesh.face_average_normals());
}

/// A plate thinner than the kernel: the ball sees both sides. Away from its rim the two
/// sides' normals still point apart (the covariance of a slab is thinnest across it).
#[test]
fn thin_plate_sides_point_apart() {
    for thickness in [1usize, 2, 3] {
        let n = 30;
        let mut data = Array3::from_elem((n, n, n), false);
        for ((z, y, x), b) in data.indexed_iter_mut() {
            *b = (10..10 + thickness).contains(&z)
                && (3..n - 3).contains(&y)
                && (3..n - 3).contains(&x);
        }
        let v = Volume::new(data).unwrap();
        let mesh = track(&v, Connectivity::Six).unwrap();
        for r in [3.0, 5.0, 7.0] {
            let out = IntegralInvariant { radius: r }
                .estimate(&Source::binary(&v), &mesh)
                .unwrap();
            assert!(out.normals.iter().all(|&n| is_unit(n)));
            for (i, k) in mesh.corners.iter().enumerate() {
                let inner = (0..2).all(|a| (10..=20).contains(&k[a]));
                if inner && k[2] == 10 {
                    assert!(
                        (out.normals[i] + DVec3::Z).length() < 1e-9,
                        "{:?}",
                        out.normals[i]
                    );
                }
                if inner && k[2] == (10 + thickness) as i32 {
                    assert!((out.normals[i] - DVec3::Z).length() < 1e-9);
                }
            }
        }
    }
}

#[test]
fn noisy_ball_gives_finite_unit_normals_and_larger_error() {
    let ball = Ball::of_size(31).unwrap();
    let (clean, mesh_clean) = phantom(&ball, 31);
    let mut noisy = clean.clone();
    // 5% of the voxels flipped, chosen by a fixed integer hash.
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    for b in noisy.data_mut().iter_mut() {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        if state.is_multiple_of(20) {
            *b = !*b;
        }
    }
    let mesh = track(&noisy, Connectivity::Six).unwrap();
    let ii = IntegralInvariant::default();
    let out = ii.estimate(&Source::binary(&noisy), &mesh).unwrap();
    assert!(out.normals.iter().all(|&n| is_unit(n)));
    let clean_e = ErrorStats::against_shape(
        &ii.estimate(&Source::binary(&clean), &mesh_clean)
            .unwrap()
            .normals,
        &mesh_clean,
        &ball,
    )
    .unwrap();
    let noisy_e = ErrorStats::against_shape(&out.normals, &mesh, &ball).unwrap();
    assert!(noisy_e.rms > clean_e.rms);
}

#[test]
fn mesh_of_another_volume_is_rejected() {
    let (_, mesh) = phantom(&Ball::of_size(21).unwrap(), 21);
    let small = Volume::new(Array3::from_elem((4, 4, 4), true)).unwrap();
    assert!(
        IntegralInvariant::default()
            .estimate(&Source::binary(&small), &mesh)
            .is_err()
    );
}

#[test]
fn surfel_centred_normals_match_the_analytic_ball_and_sit_on_the_surface() {
    let ball = Ball::of_size(41).unwrap();
    let (v, mesh) = phantom(&ball, 41);
    let out = IntegralInvariant::default()
        .surfel_normals(&Source::binary(&v), &mesh)
        .unwrap();
    assert_eq!(out.normals.len(), mesh.quads.len());
    assert_eq!(out.fallbacks, 0);
    let reference: Vec<DVec3> = out.centres.iter().map(|&p| ball.normal(p)).collect();
    for (q, c) in out.centres.iter().enumerate() {
        // The centre is the mean of the quad's corners.
        let mean = mesh.quads[q]
            .iter()
            .map(|&i| mesh.vertices[i as usize])
            .sum::<DVec3>()
            / 4.0;
        assert!((*c - mean).length() < 1e-12);
    }
    let e = ErrorStats::compare(&out.normals, &reference).unwrap();
    // Measured: rms 5.8e-4 on D = 41 (at the vertices 2.7e-4; DGtal's own estimator at
    // the surfel centres: 3.7e-4).
    assert!(e.rms < 7.5e-4, "{e:?}");
}

/// The torus's inner equator when the kernel reaches across the hole: a torus with a hole
/// of radius 3 (R = 12, r = 9, so the far tube is 6 voxels away across the axis) and kernel
/// radii 3, 5 (inside the hole) and 7 (reaching the far tube). Measured
/// (docs/covariance.md): at r = 3 and 5 the inner equator is as good as elsewhere; at
/// r = 7 the mass across the hole stretches the covariance along the normal until the
/// smallest-variance axis is a tangent, and the covariance normals of the inner equator
/// are 90° wrong. The thin-part test catches them (the centroid is pulled to the tangent
/// plane): every inner-equator vertex is flagged `ThinPart` and gets its centroid normal,
/// better than GMAN's there; at r = 3 and 5 nothing is flagged anywhere. The outer equator
/// is unaffected throughout.
#[test]
fn torus_inner_equator_with_the_kernel_across_the_hole() {
    let torus = Torus::new(DVec3::ZERO, 12.0, 9.0).unwrap();
    let (v, mesh) = phantom(&torus, 42);
    let src = Source::binary(&v);
    let truth = luz_normals::analytic_normals(&mesh, &torus);
    let band = |inner: bool| -> Vec<usize> {
        (0..mesh.vertices.len())
            .filter(|&i| {
                let p = mesh.vertices[i];
                let rho = (p.x * p.x + p.y * p.y).sqrt();
                p.z.abs() < 1.0 && if inner { rho < 12.0 } else { rho > 12.0 }
            })
            .collect()
    };
    let (inner, outer) = (band(true), band(false));
    assert!(inner.len() > 20 && outer.len() > 20);
    let mean_deg = |normals: &[DVec3], idx: &[usize]| {
        idx.iter()
            .map(|&i| {
                normals[i]
                    .dot(truth[i])
                    .clamp(-1.0, 1.0)
                    .acos()
                    .to_degrees()
            })
            .sum::<f64>()
            / idx.len() as f64
    };
    let gman = luz_normals::Gman::thesis()
        .unwrap()
        .estimate(&src, &mesh)
        .unwrap()
        .normals;
    let runs = RowRuns::new(&v);
    let face = mesh.face_average_normals();
    let mut raw_inner = Vec::new();
    let mut inner_errors = Vec::new();
    for radius in [3.0, 5.0, 7.0] {
        let ii = IntegralInvariant::new(radius).unwrap();
        // The covariance direction without the thin-part test.
        let kernel = ii.kernel(VERTEX_PHASE).unwrap();
        let raw: Vec<DVec3> = mesh
            .corners
            .iter()
            .zip(&face)
            .map(|(c, &f)| {
                let m = runs.moments(&kernel, [c[0] as i64, c[1] as i64, c[2] as i64]);
                normal_from_moments(&m, mesh.spacing).resolve(f).0
            })
            .collect();
        let out = ii.estimate(&src, &mesh).unwrap();
        let n = &out.normals;
        assert!(n.iter().all(|&x| is_unit(x)));
        let thin = out.count(luz_normals::Reason::ThinPart);
        if radius < 7.0 {
            assert_eq!(thin, 0, "r = {radius}");
            assert_eq!(*n, raw, "r = {radius}");
        } else {
            // At least the inner equator, and few others (measured: 56 of 6168).
            assert!(
                thin >= inner.len() && thin < mesh.vertices.len() / 50,
                "{thin}"
            );
        }
        let (ei, eo) = (mean_deg(n, &inner), mean_deg(n, &outer));
        assert!(eo < 3.0, "outer equator at r = {radius}: {eo}°");
        raw_inner.push(mean_deg(&raw, &inner));
        inner_errors.push(ei);
    }
    let gi = mean_deg(&gman, &inner);
    assert!(
        inner_errors[0] < 3.0 && inner_errors[1] < 3.0,
        "{inner_errors:?}"
    );
    assert!(raw_inner[2] > 45.0, "{raw_inner:?}");
    assert!(
        gi < 5.0 && inner_errors[2] < 1.0 && inner_errors[2] < gi,
        "{inner_errors:?} vs GMAN {gi}"
    );
}
