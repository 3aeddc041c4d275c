//! The Sobel baseline (theory §4): the 3×3×3 Sobel gradient of the voxel field at the voxel
//! centres, interpolated to each vertex, normal = −gradient normalised.
//!
//! Sobel, x component, at voxel p: `G_x(p) = Σ_{e∈{−1,0,1}³} e_x s(e_y) s(e_z) f(p + e)`
//! with the smoothing `s = [1, 2, 1]` (derivative `[−1, 0, 1]` ⊗ `[1, 2, 1]` ⊗ `[1, 2, 1]`),
//! likewise for y and z. A vertex sits at the centre of 2×2×2 voxel centres, so:
//!
//! * **trilinear** interpolation gives every one of the 8 surrounding centres weight 1/8
//!   (the mean of their gradients);
//! * **tricubic** interpolation uses the 4×4×4 surrounding centres with the separable
//!   **Catmull–Rom** cubic (the cubic convolution kernel with a = −½, Keys 1981), whose
//!   weights at the half-way point are `[−1, 9, 9, −1] / 16` per axis;
//! * **tricubic B-spline** uses the same 4×4×4 centres with the cubic B-spline
//!   `[1, 23, 23, 1] / 48` — an approximating (smoothing) cubic rather than an
//!   interpolating one, offered because "tricubic" in the literature means either.
//!
//! All are linear in the field, so each is one [`VertexKernel`] (reach 2 or 3).

use crate::error::NormalsError;
use crate::estimator::{NormalEstimator, VertexNormals};
use crate::gradient::normals_from_gradients;
use crate::kernel::VertexKernel;
use crate::source::Source;
use glam::{DVec3, IVec3};
use luz_surface::QuadMesh;

/// How the voxel-centre Sobel gradients are interpolated to a vertex.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Interpolation {
    /// Trilinear: the mean of the 8 surrounding centres.
    Trilinear,
    /// Tricubic with the Catmull–Rom kernel over the 4×4×4 surrounding centres.
    Tricubic,
    /// Tricubic with the cubic B-spline over the 4×4×4 surrounding centres.
    TricubicBSpline,
}

impl Interpolation {
    /// The 1D weights of the centres at offsets `j + ½` from the vertex for `j` in
    /// `first..first + weights.len()`: `(first, weights)`.
    pub fn weights(self) -> (i32, &'static [f64]) {
        match self {
            Interpolation::Trilinear => (-1, &[0.5, 0.5]),
            Interpolation::Tricubic => (-2, &[-1.0 / 16.0, 9.0 / 16.0, 9.0 / 16.0, -1.0 / 16.0]),
            Interpolation::TricubicBSpline => {
                (-2, &[1.0 / 48.0, 23.0 / 48.0, 23.0 / 48.0, 1.0 / 48.0])
            }
        }
    }

    /// The name used by the tool: `trilinear`, `tricubic` or `tricubic-bspline`.
    pub fn name(self) -> &'static str {
        match self {
            Interpolation::Trilinear => "trilinear",
            Interpolation::Tricubic => "tricubic",
            Interpolation::TricubicBSpline => "tricubic-bspline",
        }
    }
}

/// Sobel gradient at voxel centres, interpolated to the vertices (module docs).
/// Zero gradients (e.g. a vertex between two symmetric structures) fall back to the face
/// average.
#[derive(Debug, Clone, PartialEq)]
pub struct Sobel {
    interpolation: Interpolation,
    kernel: VertexKernel,
}

/// The Sobel weight of voxel offset `e ∈ {−1, 0, 1}³` for the three gradient components.
pub fn sobel_weight(e: IVec3) -> DVec3 {
    let s = |t: i32| match t {
        0 => 2.0,
        -1 | 1 => 1.0,
        _ => 0.0,
    };
    let d = |t: i32| match t {
        -1..=1 => f64::from(t),
        _ => 0.0,
    };
    DVec3::new(
        d(e.x) * s(e.y) * s(e.z),
        s(e.x) * d(e.y) * s(e.z),
        s(e.x) * s(e.y) * d(e.z),
    )
}

impl Sobel {
    /// Sobel with the given interpolation.
    pub fn new(interpolation: Interpolation) -> Self {
        let (first, w) = interpolation.weights();
        let n = w.len() as i32;
        let reach = -first + 1;
        // Weight of voxel k + d: Σ over interpolation centres k + j of λ(j) · S(d − j).
        let weight = |d: IVec3| {
            let mut sum = DVec3::ZERO;
            for jz in 0..n {
                for jy in 0..n {
                    for jx in 0..n {
                        let j = IVec3::new(first + jx, first + jy, first + jz);
                        let lambda = w[jx as usize] * w[jy as usize] * w[jz as usize];
                        sum += lambda * sobel_weight(d - j);
                    }
                }
            }
            sum
        };
        let kernel = match VertexKernel::from_fn(reach, weight) {
            Ok(k) => k,
            // Reach 2 or 3 and finite weights: construction cannot fail.
            Err(e) => unreachable!("Sobel kernel construction failed: {e}"),
        };
        Sobel {
            interpolation,
            kernel,
        }
    }

    /// Sobel + trilinear.
    pub fn trilinear() -> Self {
        Sobel::new(Interpolation::Trilinear)
    }

    /// Sobel + tricubic (Catmull–Rom).
    pub fn tricubic() -> Self {
        Sobel::new(Interpolation::Tricubic)
    }

    /// The interpolation.
    pub fn interpolation(&self) -> Interpolation {
        self.interpolation
    }

    /// The combined vertex kernel (Sobel convolved with the interpolation).
    pub fn kernel(&self) -> &VertexKernel {
        &self.kernel
    }
}

impl NormalEstimator for Sobel {
    fn name(&self) -> String {
        format!("sobel-{}", self.interpolation.name())
    }

    fn estimate(
        &self,
        source: &Source<'_>,
        mesh: &QuadMesh,
    ) -> Result<VertexNormals, NormalsError> {
        let g = self.kernel.gradients(source.field(), source.dims(), mesh)?;
        normals_from_gradients(mesh, &g, 1e-10 * self.kernel.total_weight())
    }
}
