//! Property tests against analytic normals: on random balls and tori, GMAN beats the face
//! average, every normal is a unit vector, and the rms stays below a measured bound.
//!
//! The bound: GMAN's rms on binary phantoms is a digitisation error that barely depends on
//! size (≈ 0.0099 on the D = 421 ball, 0.012–0.014 on tori of D 231…421, see
//! docs/normals.md) and is somewhat larger on the small phantoms drawn here (D 21…45);
//! 0.03 leaves a margin while still failing for a broken kernel (the face average sits at
//! ≈ 0.08 at every size).

mod common;

use luz_normals::{ErrorStats, FaceAverage, Gman, NormalEstimator, Source};
use luz_surface::{Ball, Torus};
use proptest::prelude::*;

fn check<S: luz_surface::AnalyticShape>(shape: &S, d: usize) -> Result<(), TestCaseError> {
    let (vol, mesh) = common::phantom(shape, d, 2);
    let source = Source::binary(&vol);
    let g = Gman::thesis().unwrap().estimate(&source, &mesh).unwrap();
    let f = FaceAverage.estimate(&source, &mesh).unwrap();
    prop_assert!(common::all_unit(&g.normals, 1e-12));
    let eg = ErrorStats::against_shape(&g.normals, &mesh, shape).unwrap();
    let ef = ErrorStats::against_shape(&f.normals, &mesh, shape).unwrap();
    prop_assert!(eg.rms < ef.rms, "gman {} face {}", eg.rms, ef.rms);
    prop_assert!(eg.rms < 0.03, "D = {d}: gman rms {}", eg.rms);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(6))]
    #[test]
    fn gman_on_random_balls(d in 21usize..45) {
        check(&Ball::of_size(d).unwrap(), d)?;
    }

    #[test]
    fn gman_on_random_tori(d in 30usize..45, tube in 0.2f64..0.3) {
        let torus = Torus::of_size_with_tube(d, tube * d as f64 / 1.2).unwrap();
        check(&torus, d)?;
    }
}
