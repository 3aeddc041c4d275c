//! Parameter relations (theory §2, eqs 3.4 and 3.7) and zeros of J_(n+1/2).

use luz_blob::{BlobError, Grid, Lattice, bessel, params, zeros};

#[test]
fn first_zeros_match_published_values() {
    // Abramowitz & Stegun / DLMF zeros of J_(5/2), J_(7/2), J_(9/2).
    let expect = [
        5.763_459_196_894_549,
        6.987_932_000_500_519,
        8.182_561_452_571_243,
    ];
    for (m, x1) in (1..=3).zip(expect) {
        let z = params::first_zero(m);
        assert!((z - x1).abs() < 1e-13, "m={m}: {z}");
        assert!(bessel::j_half(m + 1, z).abs() < 1e-15);
    }
}

#[test]
fn zeros_are_increasing_and_separated_by_about_pi() {
    for n in 0..=9 {
        let z = zeros::j_half_zeros(n, 8);
        assert_eq!(z.len(), 8);
        assert!(z[0] > f64::from(n) + 0.5);
        for w in z.windows(2) {
            let gap = w[1] - w[0];
            assert!(
                gap > std::f64::consts::PI - 1e-12 && gap < 4.5,
                "n={n}: gap {gap}"
            );
        }
        // J_(1/2) = √(2/πx) sin x: zeros at kπ.
        if n == 0 {
            for (k, x) in z.iter().enumerate() {
                assert!((x - (k + 1) as f64 * std::f64::consts::PI).abs() < 1e-14 * x);
            }
        }
    }
}

#[test]
fn thesis_gman_parameters_satisfy_cubic_relation() {
    let alpha = params::alpha_for(Grid::Cubic, 1.0, 4.9416, 2).unwrap();
    assert!((alpha - 30.25).abs() < 0.01, "{alpha}");
    assert!((alpha - 30.2523).abs() < 1e-3, "{alpha}");
}

#[test]
fn thesis_sman_parameters_satisfy_bcc_relation() {
    let spacing = 1.0 / 2f64.sqrt();
    let alpha = params::alpha_for(Grid::Bcc, spacing, 2.40, 2).unwrap();
    assert!((alpha - 13.363).abs() < 0.01, "{alpha}");
    let a = params::a_for(Grid::Bcc, spacing, 13.3633, 2).unwrap();
    assert!((a - 2.40).abs() < 1e-4, "{a}");
}

#[test]
fn alpha_and_a_are_inverse_for_every_grid_and_order() {
    for grid in [Grid::Cubic, Grid::Bcc, Grid::Fcc] {
        for m in 0..=8 {
            let lattice = Lattice::new(grid, 0.8).unwrap();
            let alpha = lattice.alpha_for(3.0, m).unwrap();
            let a = lattice.a_for(alpha, m).unwrap();
            assert!((a - 3.0).abs() < 1e-13, "{grid} m={m}");
        }
    }
}

#[test]
fn relation_puts_fourier_zero_on_nearest_reciprocal_point() {
    for grid in [Grid::Cubic, Grid::Bcc, Grid::Fcc] {
        let lattice = Lattice::new(grid, 1.0).unwrap();
        let a = 2.5;
        let alpha = lattice.alpha_for(a, 2).unwrap();
        let b = luz_blob::Blob::new(2, alpha, a).unwrap();
        let rho = params::nearest_reciprocal_distance(grid, 1.0);
        assert!(b.fourier(rho).abs() < 1e-13 * b.fourier(0.0), "{grid}");
    }
}

#[test]
fn relation_rejects_too_small_radius_and_bad_input() {
    let e = params::alpha_for(Grid::Cubic, 1.0, 1.0, 2).unwrap_err();
    assert!(matches!(e, BlobError::RadiusTooSmall { .. }));
    assert!(e.to_string().contains("a = 1"));
    assert!(params::alpha_for(Grid::Cubic, 0.0, 4.0, 2).is_err());
    assert!(params::alpha_for(Grid::Cubic, 1.0, f64::NAN, 2).is_err());
    assert!(params::alpha_for(Grid::Cubic, 1.0, 4.0, 9).is_err());
    assert!(params::a_for(Grid::Bcc, 1.0, -1.0, 2).is_err());
}
