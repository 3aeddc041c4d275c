//! The thin-part test of the covariance estimators (docs/covariance.md, "Thin parts"):
//! where the kernel reaches the far side of a part thinner than itself the vertex is
//! flagged (`Reason::ThinPart`) and gets its centroid normal; on thick phantoms nothing is
//! flagged and the normals are those of the unchecked estimator, bit for bit.
//!
//! `cargo test --release -p luz-normals --test covariance_thin -- --ignored --nocapture`
//! prints the measurements the thresholds and the choice of fallback rest on.

use glam::DVec3;
use luz_normals::covariance::{
    CovarianceBlob, CovarianceNormal, FlatCap, IntegralInvariant, RowKernel, RowRuns,
    THIN_DEPTH_RATIO, THIN_TANGENT_RATIO, THIN_TEST_MIN_RADIUS, VERTEX_PHASE, normal_from_moments,
    normal_from_moments_checked, thin_part_ratios,
};
use luz_normals::{ErrorStats, NormalEstimator, Reason, Source, VertexNormals, analytic_normals};
use luz_surface::{
    AnalyticShape, BinaryVolume, Connectivity, Phantom, PhantomKind, PhantomShape, QuadMesh,
    Volume, track,
};
use ndarray::Array3;

/// The phantom's volume (voxel-centre rule, default margin 3 as `luz normals`), surface
/// and analytic shape.
fn phantom(p: Phantom) -> (BinaryVolume, QuadMesh, PhantomShape) {
    let v = p.binary().unwrap();
    let mesh = track(&v, Connectivity::Six).unwrap();
    (v, mesh, p.shape().unwrap())
}

fn thin_torus(tube: f64) -> (BinaryVolume, QuadMesh, PhantomShape) {
    phantom(
        Phantom::new(PhantomKind::Torus, 61)
            .unwrap()
            .with_tube(tube)
            .unwrap(),
    )
}

/// The estimators the tests run: ii:3, ii:5 and the default blob window.
fn estimators() -> Vec<(&'static str, Box<dyn NormalEstimator>, RowKernel)> {
    let ii = |r: f64| IntegralInvariant { radius: r };
    vec![
        (
            "ii:3",
            Box::new(ii(3.0)),
            ii(3.0).kernel(VERTEX_PHASE).unwrap(),
        ),
        (
            "ii:5",
            Box::new(ii(5.0)),
            ii(5.0).kernel(VERTEX_PHASE).unwrap(),
        ),
        (
            "covariance-blob",
            Box::new(CovarianceBlob::default()),
            CovarianceBlob::default().kernel(VERTEX_PHASE).unwrap(),
        ),
    ]
}

/// The normals of the estimator without the thin-part test (the code before it): the
/// covariance direction everywhere, the face average only where it is degenerate.
fn unchecked_normals(kernel: &RowKernel, v: &BinaryVolume, mesh: &QuadMesh) -> Vec<DVec3> {
    let runs = RowRuns::new(v);
    let face = mesh.face_average_normals();
    mesh.corners
        .iter()
        .zip(face)
        .map(|(c, f)| {
            let m = runs.moments(kernel, [c[0] as i64, c[1] as i64, c[2] as i64]);
            normal_from_moments(&m, mesh.spacing).resolve(f).0
        })
        .collect()
}

fn all_unit(n: &[DVec3]) -> bool {
    n.iter()
        .all(|v| v.is_finite() && (v.length() - 1.0).abs() < 1e-12)
}

fn mean_deg(normals: &[DVec3], mesh: &QuadMesh, shape: &dyn AnalyticShape) -> f64 {
    ErrorStats::against_shape(normals, mesh, shape)
        .unwrap()
        .mean_deg
}

fn check_counts(out: &VertexNormals, n: usize) {
    // Each vertex once, under its first reason; every flagged vertex got a fallback.
    let flagged: usize = out.reasons.iter().map(|(_, k)| k).sum();
    assert!(flagged <= n);
    assert_eq!(out.fallbacks, flagged, "{:?}", out.reasons);
    assert!(out.reasons.iter().all(|&(_, k)| k > 0));
}

// ---------------------------------------------------------------------------------------
// The thin tube

/// Torus D = 61 with a tube of radius 1.5 voxels: every kernel of radius ≥ 3 reaches the
/// far side of the tube. Measured (docs/covariance.md): mean error before → after
/// 26.74° → 2.97° (ii:3), 41.80° → 4.19° (ii:5), 25.05° → 2.45° (blob); every vertex
/// flagged.
#[test]
fn thin_tube_is_flagged_and_its_fallback_is_far_better_than_the_covariance() {
    let (v, mesh, shape) = thin_torus(1.5);
    let src = Source::binary(&v);
    let bounds = [("ii:3", 3.5), ("ii:5", 5.0), ("covariance-blob", 3.0)];
    for ((name, est, kernel), (bname, bound)) in estimators().into_iter().zip(bounds) {
        assert_eq!(name, bname);
        let out = est.estimate(&src, &mesh).unwrap();
        assert!(all_unit(&out.normals), "{name}");
        check_counts(&out, mesh.vertices.len());
        let thin = out.count(Reason::ThinPart);
        assert!(thin > 0, "{name}: {:?}", out.reasons);
        assert!(out.reasons.contains(&(Reason::ThinPart, thin)));
        // The tube is thin everywhere: at least 99% of the vertices are flagged.
        assert!(100 * thin >= 99 * mesh.vertices.len(), "{name}: {thin}");
        let before = mean_deg(&unchecked_normals(&kernel, &v, &mesh), &mesh, &shape);
        let after = mean_deg(&out.normals, &mesh, &shape);
        assert!(before > 20.0, "{name}: {before}");
        assert!(
            after < bound && after < before / 5.0,
            "{name}: {before} → {after}"
        );
    }
}

/// The fallback is better than the face average too (15.0° on this tube), so the flagged
/// vertices gain from it even where a user would otherwise switch methods.
#[test]
fn thin_tube_fallback_beats_the_face_average() {
    let (v, mesh, shape) = thin_torus(1.5);
    let src = Source::binary(&v);
    let face = mean_deg(&mesh.face_average_normals(), &mesh, &shape);
    for (name, est, _) in estimators() {
        let after = mean_deg(&est.estimate(&src, &mesh).unwrap().normals, &mesh, &shape);
        assert!(after < face / 2.5, "{name}: {after} vs face {face}");
    }
}

/// Tubes from 1 to 3 voxels and kernels up to r = 7: every normal finite and unit, counts
/// consistent, and the checked estimator never worse on average than the unchecked one.
#[test]
fn tubes_of_several_radii_give_unit_normals_and_never_a_worse_mean() {
    for tube in [1.0, 2.0, 3.0] {
        let (v, mesh, shape) = thin_torus(tube);
        let src = Source::binary(&v);
        let mut list = estimators();
        let ii7 = IntegralInvariant { radius: 7.0 };
        list.push(("ii:7", Box::new(ii7), ii7.kernel(VERTEX_PHASE).unwrap()));
        for (name, est, kernel) in list {
            let out = est.estimate(&src, &mesh).unwrap();
            assert!(all_unit(&out.normals), "tube {tube} {name}");
            check_counts(&out, mesh.vertices.len());
            let before = mean_deg(&unchecked_normals(&kernel, &v, &mesh), &mesh, &shape);
            let after = mean_deg(&out.normals, &mesh, &shape);
            assert!(
                after <= before + 1e-9,
                "tube {tube} {name}: {before} → {after}"
            );
        }
    }
}

/// Isotropic spacing changes neither the flags nor the normals (the test runs in voxel
/// units, the centroid normal is the gradient direction); anisotropic spacing still gives
/// unit normals and flags the tube.
#[test]
fn spacing_keeps_the_flags_and_normals_of_the_thin_tube() {
    let (v, mesh, _) = thin_torus(1.5);
    let ii = IntegralInvariant { radius: 3.0 };
    let a = ii.estimate(&Source::binary(&v), &mesh).unwrap();
    let mut v2 = v.clone();
    v2.set_spacing(DVec3::splat(0.37)).unwrap();
    let mesh2 = track(&v2, Connectivity::Six).unwrap();
    let b = ii.estimate(&Source::binary(&v2), &mesh2).unwrap();
    assert_eq!(a.reasons, b.reasons);
    assert_eq!(a.fallbacks, b.fallbacks);
    for (x, y) in a.normals.iter().zip(&b.normals) {
        assert!((*x - *y).length() < 1e-12, "{x:?} vs {y:?}");
    }
    let mut v3 = v.clone();
    v3.set_spacing(DVec3::new(1.0, 0.8, 1.3)).unwrap();
    let mesh3 = track(&v3, Connectivity::Six).unwrap();
    let c = ii.estimate(&Source::binary(&v3), &mesh3).unwrap();
    assert!(all_unit(&c.normals));
    check_counts(&c, mesh3.vertices.len());
    assert!(c.count(Reason::ThinPart) > mesh3.vertices.len() / 2);
}

// ---------------------------------------------------------------------------------------
// Thick objects: no false alarms, unchanged normals

/// Ball and torus D = 61 (default tube D/6): no vertex flagged, and the normals are
/// exactly those of the estimator without the test, so the errors are unchanged. The mean
/// errors are those `luz normals --json` printed before the test existed.
#[test]
fn thick_ball_and_torus_raise_no_flag_and_keep_their_normals_and_errors() {
    let cases = [
        (
            PhantomKind::Torus,
            [2.902456241702, 1.176547671293, 1.798987795732],
        ),
        (
            PhantomKind::Ball,
            [2.215630575962, 0.759590414181, 1.110950400412],
        ),
    ];
    for (kind, means) in cases {
        let (v, mesh, shape) = phantom(Phantom::new(kind, 61).unwrap());
        let src = Source::binary(&v);
        for ((name, est, kernel), mean) in estimators().into_iter().zip(means) {
            let out = est.estimate(&src, &mesh).unwrap();
            assert_eq!(out.count(Reason::ThinPart), 0, "{kind} {name}");
            assert_eq!(out.fallbacks, 0, "{kind} {name}");
            assert!(out.reasons.is_empty(), "{kind} {name}: {:?}", out.reasons);
            assert_eq!(
                out.normals,
                unchecked_normals(&kernel, &v, &mesh),
                "{kind} {name}"
            );
            let e = mean_deg(&out.normals, &mesh, &shape);
            assert!((e - mean).abs() < 1e-9, "{kind} {name}: {e} vs {mean}");
        }
    }
}

/// Thick phantoms keep a margin to both thresholds: the smallest ratios over every vertex
/// of the D = 21…101 balls and tori stay 0.1 above the tangent threshold and above twice
/// the depth threshold (0.6 both) for kernels of radius 3 to 7 and the default blob
/// window (measured: 0.632 and 0.621 at the least, both at r = 3).
#[test]
fn thick_phantoms_keep_a_margin_to_both_thresholds() {
    let phantoms = [
        Phantom::new(PhantomKind::Ball, 21).unwrap(),
        Phantom::new(PhantomKind::Ball, 61).unwrap(),
        Phantom::new(PhantomKind::Torus, 61).unwrap(),
        Phantom::new(PhantomKind::Torus, 101).unwrap(),
    ];
    let mut kernels: Vec<RowKernel> = [3.0, 5.0, 7.0]
        .iter()
        .map(|&r| {
            IntegralInvariant { radius: r }
                .kernel(VERTEX_PHASE)
                .unwrap()
        })
        .collect();
    kernels.push(CovarianceBlob::default().kernel(VERTEX_PHASE).unwrap());
    for p in phantoms {
        let (v, mesh, _) = phantom(p);
        let runs = RowRuns::new(&v);
        for k in &kernels {
            let (mut t, mut d) = (f64::INFINITY, f64::INFINITY);
            for c in &mesh.corners {
                let m = runs.moments(k, [c[0] as i64, c[1] as i64, c[2] as i64]);
                let r = thin_part_ratios(&m, DVec3::ONE, k.flat_cap()).unwrap();
                t = t.min(r.tangent);
                d = d.min(r.depth);
            }
            let label = format!("{} reach {}", p.label(), k.reach());
            assert!(t > THIN_TANGENT_RATIO + 0.1, "{label}: tangent {t}");
            assert!(d > 2.0 * THIN_DEPTH_RATIO, "{label}: depth {d}");
        }
    }
}

// ---------------------------------------------------------------------------------------
// The test's pieces

/// On the half-space z ≤ h, away from the box sides, the ball is cut exactly as the flat
/// cap is: both ratios are 1 (the tangent one to the rounding of the closed-form
/// eigenvalues of a double eigenvalue) and nothing is flagged.
#[test]
fn half_space_ratios_are_exactly_one() {
    let (n, h) = (28usize, 12usize);
    let mut data = Array3::from_elem((n, n, n), false);
    for ((z, _, _), b) in data.indexed_iter_mut() {
        *b = z <= h;
    }
    let v = Volume::new(data).unwrap();
    let runs = RowRuns::new(&v);
    let c = [14i64, 14, h as i64 + 1];
    for k in [
        IntegralInvariant { radius: 3.0 }
            .kernel(VERTEX_PHASE)
            .unwrap(),
        IntegralInvariant { radius: 7.0 }
            .kernel(VERTEX_PHASE)
            .unwrap(),
        CovarianceBlob::default().kernel(VERTEX_PHASE).unwrap(),
    ] {
        let m = runs.moments(&k, c);
        let r = thin_part_ratios(&m, DVec3::ONE, k.flat_cap()).unwrap();
        assert!(
            (r.tangent - 1.0).abs() < 1e-7 && (r.depth - 1.0).abs() < 1e-12,
            "{r:?}"
        );
        assert!(!r.is_thin());
        match normal_from_moments_checked(&m, DVec3::ONE, k.flat_cap()) {
            CovarianceNormal::Oriented(n) => assert!((n - DVec3::Z).length() < 1e-12, "{n:?}"),
            other => panic!("{other:?}"),
        }
    }
}

/// The ball kernel's flat cap tends to the continuous half-ball: depth 3r/8, tangent
/// variance r²/5, normal variance (1/5 − 9/64) r².
#[test]
fn flat_cap_of_a_large_ball_is_the_continuous_half_ball() {
    let r = 20.0;
    let k = IntegralInvariant { radius: r }
        .kernel(VERTEX_PHASE)
        .unwrap();
    let cap: FlatCap = *k.flat_cap();
    assert_eq!(cap.mass, k.offset_count() as f64 / 2.0);
    assert!((cap.depth / (3.0 * r / 8.0) - 1.0).abs() < 0.01, "{cap:?}");
    assert!(
        (cap.tangent_variance / (r * r / 5.0) - 1.0).abs() < 0.01,
        "{cap:?}"
    );
    let nv = (0.2 - 9.0 / 64.0) * r * r;
    assert!((cap.normal_variance / nv - 1.0).abs() < 0.02, "{cap:?}");
    assert!((cap.equivalent_radius() / r - 1.0).abs() < 0.01);
}

/// Kernels too small for the test (the staircase alone reaches the thresholds) skip it:
/// the r = 2 ball and the support-3 blob flag nothing even on the thin tube; the r = 3
/// ball and the default blob are large enough.
#[test]
fn small_kernels_skip_the_test() {
    let small = [
        IntegralInvariant { radius: 2.0 }
            .kernel(VERTEX_PHASE)
            .unwrap(),
        IntegralInvariant { radius: 2.9 }
            .kernel(VERTEX_PHASE)
            .unwrap(),
        CovarianceBlob::with_alpha(1.0, 3.0)
            .unwrap()
            .kernel(VERTEX_PHASE)
            .unwrap(),
    ];
    for k in &small {
        assert!(k.flat_cap().equivalent_radius() < THIN_TEST_MIN_RADIUS);
    }
    for k in [
        IntegralInvariant { radius: 3.0 }
            .kernel(VERTEX_PHASE)
            .unwrap(),
        CovarianceBlob::default().kernel(VERTEX_PHASE).unwrap(),
    ] {
        assert!(k.flat_cap().equivalent_radius() >= THIN_TEST_MIN_RADIUS);
    }
    let (v, mesh, _) = thin_torus(1.5);
    let out = IntegralInvariant { radius: 2.0 }
        .estimate(&Source::binary(&v), &mesh)
        .unwrap();
    assert_eq!(out.count(Reason::ThinPart), 0);
    assert!(all_unit(&out.normals));
}

/// A lone voxel is degenerate at its 8 vertices: counted once, under that reason.
#[test]
fn degenerate_vertices_keep_their_first_reason() {
    let mut data = Array3::from_elem((7, 7, 7), false);
    data[[3, 3, 3]] = true;
    let v = Volume::new(data).unwrap();
    let mesh = track(&v, Connectivity::Six).unwrap();
    let out = IntegralInvariant::default()
        .estimate(&Source::binary(&v), &mesh)
        .unwrap();
    assert_eq!(out.reasons, vec![(Reason::DegenerateCovariance, 8)]);
    assert_eq!(out.fallbacks, 8);
    assert_eq!(out.normals, mesh.face_average_normals());
}

/// A plate one voxel thick under r = 5: its two faces are flagged (the centroid is 0.5
/// deep, a quarter of the flat cap's 1.92) and get their centroid normals, exactly ±z
/// away from the rim; a 3×2 rod gets unit normals, flagged.
#[test]
fn thin_plate_and_rod_are_flagged_and_keep_sensible_normals() {
    let n = 30;
    let mut data = Array3::from_elem((n, n, n), false);
    for ((z, y, x), b) in data.indexed_iter_mut() {
        *b = z == 10 && (3..n - 3).contains(&y) && (3..n - 3).contains(&x);
    }
    let v = Volume::new(data).unwrap();
    let mesh = track(&v, Connectivity::Six).unwrap();
    let out = IntegralInvariant { radius: 5.0 }
        .estimate(&Source::binary(&v), &mesh)
        .unwrap();
    assert!(all_unit(&out.normals));
    check_counts(&out, mesh.vertices.len());
    assert!(out.count(Reason::ThinPart) > mesh.vertices.len() / 2);
    for (i, k) in mesh.corners.iter().enumerate() {
        if (0..2).all(|a| (10..=20).contains(&k[a])) {
            let expect = if k[2] == 10 { -DVec3::Z } else { DVec3::Z };
            assert!(
                (out.normals[i] - expect).length() < 1e-12,
                "{:?}",
                out.normals[i]
            );
        }
    }
    let mut rod = Array3::from_elem((30, 8, 8), false);
    for ((_, y, x), b) in rod.indexed_iter_mut() {
        *b = (3..6).contains(&y) && (3..5).contains(&x);
    }
    let mut rod = Volume::new(rod).unwrap();
    for z in [0, 1, 28, 29] {
        for y in 0..8 {
            for x in 0..8 {
                rod.data_mut()[[z, y, x]] = false;
            }
        }
    }
    let mesh = track(&rod, Connectivity::Six).unwrap();
    let out = IntegralInvariant { radius: 5.0 }
        .estimate(&Source::binary(&rod), &mesh)
        .unwrap();
    assert!(all_unit(&out.normals));
    check_counts(&out, mesh.vertices.len());
    assert!(out.count(Reason::ThinPart) > 0, "{:?}", out.reasons);
}

// ---------------------------------------------------------------------------------------
// Measurements behind docs/covariance.md (printed, not asserted)

fn angle(a: DVec3, b: DVec3) -> f64 {
    a.dot(b).clamp(-1.0, 1.0).acos().to_degrees()
}

fn range(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        })
}

/// Ranges of the two ratios over every vertex, thin and thick phantoms, each kernel.
#[test]
#[ignore]
fn measure_thin_part_ratios() {
    let mut cases: Vec<Phantom> = [1.0, 1.5, 2.0, 3.0, 4.0]
        .iter()
        .map(|&t| {
            Phantom::new(PhantomKind::Torus, 61)
                .unwrap()
                .with_tube(t)
                .unwrap()
        })
        .collect();
    for (kind, d) in [
        (PhantomKind::Ball, 11),
        (PhantomKind::Ball, 21),
        (PhantomKind::Ball, 61),
        (PhantomKind::Torus, 45),
        (PhantomKind::Torus, 61),
        (PhantomKind::Torus, 101),
    ] {
        cases.push(Phantom::new(kind, d).unwrap());
    }
    let mut kernels: Vec<(String, RowKernel)> = [2.0, 2.5, 2.9, 3.0, 5.0, 7.0]
        .iter()
        .map(|&r| {
            (
                format!("ii:{r}"),
                IntegralInvariant { radius: r }
                    .kernel(VERTEX_PHASE)
                    .unwrap(),
            )
        })
        .collect();
    for a in [3.0, 4.0, 5.0, 7.0] {
        let k = CovarianceBlob::with_alpha(1.0, a).unwrap();
        kernels.push((format!("blob:{a}"), k.kernel(VERTEX_PHASE).unwrap()));
    }
    for (name, k) in &kernels {
        println!(
            "{name}: cap {:?}, equivalent radius {:.2}",
            k.flat_cap(),
            k.flat_cap().equivalent_radius()
        );
    }
    for p in cases {
        let (v, mesh, _) = phantom(p);
        let runs = RowRuns::new(&v);
        for (name, k) in &kernels {
            let (mut t, mut d) = (vec![], vec![]);
            for c in &mesh.corners {
                let m = runs.moments(k, [c[0] as i64, c[1] as i64, c[2] as i64]);
                if let Some(r) = thin_part_ratios(&m, DVec3::ONE, k.flat_cap()) {
                    t.push(r.tangent);
                    d.push(r.depth);
                }
            }
            let ((t0, t1), (d0, d1)) = (range(&t), range(&d));
            let by_t = t.iter().filter(|&&t| t < THIN_TANGENT_RATIO).count();
            let by_d = d.iter().filter(|&&d| d < THIN_DEPTH_RATIO).count();
            let both = t
                .iter()
                .zip(&d)
                .filter(|&(&t, &d)| t < THIN_TANGENT_RATIO || d < THIN_DEPTH_RATIO)
                .count();
            println!(
                "{:18} {name:8} V {:6} tangent {t0:.3}..{t1:.3} depth {d0:.3}..{d1:.3} \
                 below: tangent {by_t} depth {by_d} either {both}",
                p.label(),
                mesh.vertices.len()
            );
        }
    }
}

/// The candidate fallbacks on the thin tubes, each applied at the flagged vertices only:
/// mean and max angle error over all vertices with the unchecked covariance, the centroid
/// normal (chosen), the face average, the covariance re-estimated with the largest smaller
/// kernel (radius or support in steps of ½) that is still large enough for the test and
/// passes it, else the face average, and the covariance of the r = 2 ball unconditionally.
#[test]
#[ignore]
fn measure_thin_part_fallbacks() {
    let blob = |a: f64| CovarianceBlob::with_alpha(1.0, a).unwrap();
    for tube in [1.5, 2.0, 3.0] {
        let (v, mesh, shape) = thin_torus(tube);
        let src = Source::binary(&v);
        let truth = analytic_normals(&mesh, &shape);
        let face = mesh.face_average_normals();
        let runs = RowRuns::new(&v);
        let r2 = IntegralInvariant { radius: 2.0 }
            .kernel(VERTEX_PHASE)
            .unwrap();
        let cases: Vec<(String, Box<dyn NormalEstimator>, Vec<RowKernel>)> = vec![
            (
                "ii:3".into(),
                Box::new(IntegralInvariant { radius: 3.0 }),
                vec![],
            ),
            (
                "ii:5".into(),
                Box::new(IntegralInvariant { radius: 5.0 }),
                [4.5, 4.0, 3.5, 3.0]
                    .map(|r| {
                        IntegralInvariant { radius: r }
                            .kernel(VERTEX_PHASE)
                            .unwrap()
                    })
                    .to_vec(),
            ),
            (
                "ii:7".into(),
                Box::new(IntegralInvariant { radius: 7.0 }),
                [6.5, 6.0, 5.5, 5.0, 4.5, 4.0, 3.5, 3.0]
                    .map(|r| {
                        IntegralInvariant { radius: r }
                            .kernel(VERTEX_PHASE)
                            .unwrap()
                    })
                    .to_vec(),
            ),
            (
                "blob:5".into(),
                Box::new(CovarianceBlob::default()),
                [4.5, 4.0]
                    .map(|a| blob(a).kernel(VERTEX_PHASE).unwrap())
                    .to_vec(),
            ),
        ];
        for (name, est, smaller) in cases {
            let out = est.estimate(&src, &mesh).unwrap();
            let kernel = match name.as_str() {
                "blob:5" => CovarianceBlob::default().kernel(VERTEX_PHASE).unwrap(),
                n => IntegralInvariant {
                    radius: n[3..].parse().unwrap(),
                }
                .kernel(VERTEX_PHASE)
                .unwrap(),
            };
            let flagged: Vec<bool> = mesh
                .corners
                .iter()
                .map(|c| {
                    let m = runs.moments(&kernel, [c[0] as i64, c[1] as i64, c[2] as i64]);
                    matches!(
                        normal_from_moments_checked(&m, mesh.spacing, kernel.flat_cap()),
                        CovarianceNormal::ThinPart(_)
                    )
                })
                .collect();
            assert_eq!(
                flagged.iter().filter(|&&f| f).count(),
                out.count(Reason::ThinPart)
            );
            let raw = unchecked_normals(&kernel, &v, &mesh);
            let at_flagged = |f: &dyn Fn(usize) -> DVec3| -> Vec<DVec3> {
                (0..raw.len())
                    .map(|i| if flagged[i] { f(i) } else { raw[i] })
                    .collect()
            };
            let corner = |i: usize| {
                let c = mesh.corners[i];
                [c[0] as i64, c[1] as i64, c[2] as i64]
            };
            let resized = at_flagged(&|i| {
                for k in &smaller {
                    let m = runs.moments(k, corner(i));
                    match normal_from_moments_checked(&m, mesh.spacing, k.flat_cap()) {
                        CovarianceNormal::ThinPart(_) | CovarianceNormal::Degenerate => {}
                        n => return n.resolve(face[i]).0,
                    }
                }
                face[i]
            });
            let small = at_flagged(&|i| {
                let m = runs.moments(&r2, corner(i));
                normal_from_moments(&m, mesh.spacing).resolve(face[i]).0
            });
            let stats = |n: &[DVec3]| {
                let e: Vec<f64> = n.iter().zip(&truth).map(|(&a, &b)| angle(a, b)).collect();
                (e.iter().sum::<f64>() / e.len() as f64, range(&e).1)
            };
            let row = [
                ("unchecked", stats(&raw)),
                ("centroid", stats(&out.normals)),
                ("face", stats(&at_flagged(&|i| face[i]))),
                ("smaller kernel", stats(&resized)),
                ("r = 2", stats(&small)),
            ];
            print!(
                "tube {tube} {name} flagged {}/{}:",
                out.count(Reason::ThinPart),
                mesh.vertices.len()
            );
            for (label, (mean, max)) in row {
                print!(" {label} {mean:.2}° (max {max:.1}°)");
            }
            println!();
        }
    }
}
