//! Lattices: membership, neighbourhood queries, density and reciprocal lattice (theory §3).

use glam::{DVec3, IVec3};
use luz_blob::{Grid, Lattice};
use proptest::prelude::*;

const GRIDS: [Grid; 3] = [Grid::Cubic, Grid::Bcc, Grid::Fcc];

fn brute_force(l: &Lattice, x: DVec3, radius: f64) -> Vec<IVec3> {
    let r = (radius / l.spacing()).ceil() as i32 + 2;
    let c = (x / l.spacing()).round().as_ivec3();
    let mut v = Vec::new();
    for i in -r..=r {
        for j in -r..=r {
            for k in -r..=r {
                let idx = c + IVec3::new(i, j, k);
                if l.contains(idx) && (l.point(idx) - x).length_squared() <= radius * radius {
                    v.push(idx);
                }
            }
        }
    }
    v.sort_by_key(|k| (k.x, k.y, k.z));
    v
}

proptest! {
    #[test]
    fn points_within_radius_match_brute_force(
        g in 0usize..3, spacing in 0.3f64..2.0, radius in 0.0f64..4.0,
        x in -10.0f64..10.0, y in -10.0f64..10.0, z in -10.0f64..10.0
    ) {
        let l = Lattice::new(GRIDS[g], spacing).unwrap();
        let p = DVec3::new(x, y, z);
        let mut got = l.indices_within(p, radius);
        got.sort_by_key(|k| (k.x, k.y, k.z));
        prop_assert_eq!(got, brute_force(&l, p, radius));
    }
}

#[test]
fn densities_match_counts_in_a_large_box() {
    for grid in GRIDS {
        let l = Lattice::new(grid, 0.7).unwrap();
        let side = 14.0;
        let n = l
            .indices_in_box(DVec3::ZERO, DVec3::splat(side - 1e-9))
            .len() as f64;
        let expected = l.density() * side.powi(3);
        assert!(
            (n - expected).abs() / expected < 1e-9,
            "{grid}: {n} vs {expected}"
        );
    }
    let bcc = Lattice::bcc(1.0 / 2f64.sqrt()).unwrap();
    assert!((bcc.density() - 1.0 / (4.0 * bcc.spacing().powi(3))).abs() < 1e-15);
}

#[test]
fn nearest_neighbour_counts_and_distances() {
    // Coordination numbers: cubic 6, bcc 8, fcc 12.
    for (grid, count) in [(Grid::Cubic, 6), (Grid::Bcc, 8), (Grid::Fcc, 12)] {
        let l = Lattice::new(grid, 1.3).unwrap();
        let d = l.nearest_neighbour_distance();
        let shell = l.indices_within(DVec3::ZERO, d * 1.0001).len() - 1;
        assert_eq!(shell, count, "{grid}");
        assert_eq!(l.indices_within(DVec3::ZERO, d * 0.9999).len(), 1);
    }
}

#[test]
fn reciprocal_lattice_has_integer_products_and_is_an_involution() {
    for grid in GRIDS {
        let l = Lattice::new(grid, 0.9).unwrap();
        let r = l.reciprocal();
        let back = r.reciprocal();
        assert_eq!(back.grid(), grid);
        assert!((back.spacing() - 0.9).abs() < 1e-15);
        let ps = l.indices_in_box(DVec3::splat(-2.0), DVec3::splat(2.0));
        let gs = r.indices_in_box(DVec3::splat(-1.2), DVec3::splat(1.2));
        for p in &ps {
            for g in &gs {
                let dot = l.point(*p).dot(r.point(*g));
                assert!((dot - dot.round()).abs() < 1e-12, "{grid}");
            }
        }
        // Density of the reciprocal lattice is the inverse.
        assert!((l.density() * r.density() - 1.0).abs() < 1e-12, "{grid}");
        let nearest = luz_blob::params::nearest_reciprocal_distance(grid, 0.9);
        assert!((r.nearest_neighbour_distance() - nearest).abs() < 1e-14);
    }
}

#[test]
fn membership_rules() {
    assert!(Grid::Bcc.contains(IVec3::new(1, -1, 3)));
    assert!(!Grid::Bcc.contains(IVec3::new(1, 0, 1)));
    assert!(Grid::Fcc.contains(IVec3::new(1, -1, 0)));
    assert!(!Grid::Fcc.contains(IVec3::new(1, 0, 0)));
    let l = Lattice::bcc(1.0).unwrap();
    assert!(l.check(IVec3::new(1, 0, 0)).is_err());
    assert!(Lattice::cubic(0.0).is_err());
    assert!(Lattice::fcc(f64::NAN).is_err());
    assert!("bcc".parse::<Grid>().is_ok() && "hex".parse::<Grid>().is_err());
}
