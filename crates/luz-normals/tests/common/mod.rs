//! Helpers shared by the integration tests: phantoms, tracking and small random volumes.
#![allow(dead_code)]

use glam::DVec3;
use luz_surface::{
    AnalyticShape, Ball, BinaryVolume, Connectivity, PhantomGrid, QuadMesh, Torus, Volume, track,
    voxelize, voxelize_fraction,
};
use ndarray::Array3;

/// A binary phantom of size `d` with a background margin, and its surface.
pub fn phantom<S: AnalyticShape>(shape: &S, d: usize, margin: usize) -> (BinaryVolume, QuadMesh) {
    let grid = PhantomGrid::for_size(d, margin).expect("grid");
    let volume = voxelize(shape, &grid).expect("voxelize");
    let mesh = track(&volume, Connectivity::Six).expect("track");
    (volume, mesh)
}

/// The gray-level (partial-volume, 8³ samples) phantom on the same grid.
pub fn gray_phantom<S: AnalyticShape>(shape: &S, d: usize, margin: usize) -> Volume<f32> {
    let grid = PhantomGrid::for_size(d, margin).expect("grid");
    voxelize_fraction(shape, &grid, 8).expect("voxelize_fraction")
}

/// Ball of size `d` with margin 2.
pub fn ball(d: usize) -> (Ball, BinaryVolume, QuadMesh) {
    let shape = Ball::of_size(d).expect("ball");
    let (v, m) = phantom(&shape, d, 2);
    (shape, v, m)
}

/// Torus of size `d` with margin 2.
pub fn torus(d: usize) -> (Torus, BinaryVolume, QuadMesh) {
    let shape = Torus::of_size(d).expect("torus");
    let (v, m) = phantom(&shape, d, 2);
    (shape, v, m)
}

/// A small deterministic pseudo-random generator (xorshift64*).
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A volume from a function of the voxel (x, y, z), indexed `[z, y, x]`.
pub fn volume_from<T: Clone>(
    dims: [usize; 3],
    mut f: impl FnMut(usize, usize, usize) -> T,
) -> Volume<T> {
    let [nx, ny, nz] = dims;
    let data = Array3::from_shape_fn((nz, ny, nx), |(z, y, x)| f(x, y, z));
    Volume::new(data).expect("volume")
}

/// Whether every vector is finite and of unit length to `tol`.
pub fn all_unit(n: &[DVec3], tol: f64) -> bool {
    n.iter()
        .all(|v| v.is_finite() && (v.length() - 1.0).abs() <= tol)
}
