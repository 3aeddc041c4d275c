//! A read-only view of a voxel volume and its exact line integrals (a voxel-traversal
//! projector), so users can reconstruct from their own data.

use crate::beam::Line;
use crate::error::{ArtError, positive};
use glam::DVec3;

/// A voxel volume as ART reads it: values indexed `x + nx·(y + ny·z)`, voxel (x, y, z)
/// being the box of edges `spacing` centred on `origin + spacing·(x, y, z)`.
#[derive(Debug, Clone, Copy)]
pub struct VoxelData<'a> {
    values: &'a [f32],
    dims: [usize; 3],
    origin: DVec3,
    spacing: DVec3,
}

impl<'a> VoxelData<'a> {
    /// A view over `values` (length nx·ny·nz, every value finite), with the world position
    /// `origin` of voxel (0, 0, 0)'s centre and positive finite `spacing`.
    pub fn new(
        values: &'a [f32],
        dims: [usize; 3],
        origin: DVec3,
        spacing: DVec3,
    ) -> Result<Self, ArtError> {
        let expected = dims.iter().try_fold(1usize, |a, &d| a.checked_mul(d));
        if expected != Some(values.len()) || values.is_empty() {
            return Err(ArtError::Length {
                what: "voxel array",
                dims,
                expected: expected.unwrap_or(usize::MAX),
                found: values.len(),
            });
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(ArtError::NonFinite {
                what: "voxel",
                index: i,
                value: f64::from(values[i]),
            });
        }
        for s in spacing.to_array() {
            positive("voxel spacing", s)?;
        }
        if !origin.is_finite() {
            return Err(ArtError::BadParameter {
                name: "origin",
                value: origin.to_string(),
                rule: "must be finite",
            });
        }
        Ok(VoxelData {
            values,
            dims,
            origin,
            spacing,
        })
    }

    /// The values.
    pub fn values(&self) -> &'a [f32] {
        self.values
    }

    /// `[nx, ny, nz]`.
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// Centre of voxel (0, 0, 0).
    pub fn origin(&self) -> DVec3 {
        self.origin
    }

    /// Voxel spacing.
    pub fn spacing(&self) -> DVec3 {
        self.spacing
    }

    /// World centre of voxel (x, y, z).
    #[inline]
    pub fn centre(&self, x: usize, y: usize, z: usize) -> DVec3 {
        self.origin + self.spacing * DVec3::new(x as f64, y as f64, z as f64)
    }

    /// The world box covered by the voxels: `(min corner, max corner)`.
    pub fn bounds(&self) -> (DVec3, DVec3) {
        let n = DVec3::new(
            self.dims[0] as f64,
            self.dims[1] as f64,
            self.dims[2] as f64,
        );
        let lo = self.origin - 0.5 * self.spacing;
        (lo, lo + n * self.spacing)
    }

    /// The line integral of the piecewise-constant volume along `ray`'s line: Σ value ×
    /// length of the line inside the voxel, by exact traversal of the voxels the line
    /// crosses (Amanatides & Woo 1987). Outside the volume the value is 0.
    pub fn line_integral(&self, ray: &Line) -> f64 {
        let (lo, hi) = self.bounds();
        let d = ray.direction;
        let o = ray.origin;
        let mut t0 = f64::NEG_INFINITY;
        let mut t1 = f64::INFINITY;
        for a in 0..3 {
            if d[a] == 0.0 {
                if o[a] < lo[a] || o[a] >= hi[a] {
                    return 0.0;
                }
            } else {
                let ta = (lo[a] - o[a]) / d[a];
                let tb = (hi[a] - o[a]) / d[a];
                t0 = t0.max(ta.min(tb));
                t1 = t1.min(ta.max(tb));
            }
        }
        if t1.is_nan() || t0.is_nan() || t1 <= t0 {
            return 0.0;
        }
        let entry = o + d * t0;
        let mut cell = [0i64; 3];
        let mut step = [0i64; 3];
        let mut t_max = [f64::INFINITY; 3];
        let mut t_delta = [f64::INFINITY; 3];
        for a in 0..3 {
            let n = self.dims[a] as i64;
            let rel = (entry[a] - lo[a]) / self.spacing[a];
            let mut c = rel.floor() as i64;
            // An entry exactly on the far face along a negative direction belongs to the
            // last cell.
            c = c.clamp(0, n - 1);
            cell[a] = c;
            if d[a] > 0.0 {
                step[a] = 1;
                let boundary = lo[a] + (c + 1) as f64 * self.spacing[a];
                t_max[a] = t0 + (boundary - entry[a]) / d[a];
                t_delta[a] = self.spacing[a] / d[a];
            } else if d[a] < 0.0 {
                step[a] = -1;
                let boundary = lo[a] + c as f64 * self.spacing[a];
                t_max[a] = t0 + (boundary - entry[a]) / d[a];
                t_delta[a] = -self.spacing[a] / d[a];
            }
        }
        let [nx, ny, nz] = self.dims;
        let mut t = t0;
        let mut sum = 0.0;
        loop {
            let a = if t_max[0] <= t_max[1] && t_max[0] <= t_max[2] {
                0
            } else if t_max[1] <= t_max[2] {
                1
            } else {
                2
            };
            let next = t_max[a].min(t1);
            let idx = cell[0] as usize + nx * (cell[1] as usize + ny * cell[2] as usize);
            sum += f64::from(self.values[idx]) * (next - t).max(0.0);
            t = next;
            if t >= t1 {
                break;
            }
            cell[a] += step[a];
            let limit = [nx, ny, nz][a] as i64;
            if cell[a] < 0 || cell[a] >= limit {
                break;
            }
            t_max[a] += t_delta[a];
        }
        sum
    }
}
