//! The pinhole camera (theory §8): look-at placement, vertical field of view, any resolution.

/// The largest image a camera renders, in pixels (8192²): a polarized film of that size
/// already takes 8 GB (docs/limits.md).
pub const MAX_PIXELS: u64 = 1 << 26;

use crate::error::{Result, TraceError, direction, finite, positive};
use crate::ray::Ray;
use glam::Vec3;

/// A pinhole camera looking from `position` towards `look_at`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Eye position.
    pub position: Vec3,
    /// Unit viewing direction (towards the image centre).
    pub forward: Vec3,
    /// Unit image-right direction.
    pub right: Vec3,
    /// Unit image-up direction.
    pub up: Vec3,
    /// Vertical field of view in degrees.
    pub fov_deg: f32,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    tan_half: f32,
}

impl Camera {
    /// A camera at `position` looking at `look_at`, with `up` roughly upwards, a vertical
    /// field of view `fov_deg` in (0, 180) degrees and a `width`×`height` image.
    pub fn look_at(
        position: Vec3,
        look_at: Vec3,
        up: Vec3,
        fov_deg: f32,
        width: u32,
        height: u32,
    ) -> Result<Self> {
        let position = finite("camera.position", position)?;
        let forward = direction("camera.look_at - camera.position", look_at - position)?;
        let up = direction("camera.up", up)?;
        let right = forward.cross(up);
        if right.length_squared() < 1e-10 {
            return Err(TraceError::invalid(
                "camera.up",
                format!("{up:?}"),
                "must not be parallel to the viewing direction",
            ));
        }
        let right = right.normalize();
        let up = right.cross(forward);
        positive("camera.fov", fov_deg)?;
        if fov_deg >= 180.0 {
            return Err(TraceError::invalid(
                "camera.fov",
                fov_deg,
                "must be < 180 degrees",
            ));
        }
        if width == 0 || height == 0 || width > 1 << 15 || height > 1 << 15 {
            return Err(TraceError::invalid(
                "camera.width/height",
                format!("{width}x{height}"),
                "must be between 1 and 32768",
            ));
        }
        if u64::from(width) * u64::from(height) > MAX_PIXELS {
            return Err(TraceError::invalid(
                "camera.width/height",
                format!("{width}x{height}"),
                "at most 8192² = 67 108 864 pixels (a larger film needs over 8 GB for Stokes images; docs/limits.md)",
            ));
        }
        Ok(Camera {
            position,
            forward,
            right,
            up,
            fov_deg,
            width,
            height,
            tan_half: (fov_deg.to_radians() * 0.5).tan(),
        })
    }

    /// The ray through image position `(px, py)` in pixels (x right, y down; the centre of
    /// pixel (i, j) is (i + 0.5, j + 0.5)).
    pub fn ray(&self, px: f32, py: f32) -> Ray {
        let aspect = self.width as f32 / self.height as f32;
        let sx = (2.0 * px / self.width as f32 - 1.0) * self.tan_half * aspect;
        let sy = (1.0 - 2.0 * py / self.height as f32) * self.tan_half;
        let d = (self.forward + sx * self.right + sy * self.up).normalize();
        Ray::new(self.position, d)
    }

    /// The rays through the image positions `points` (pixels, as [`Camera::ray`]) into
    /// `out`, eight at a time in AVX2 lanes where the CPU has them, with the same
    /// arithmetic as [`Camera::ray`] (so the same rays, bit for bit).
    ///
    /// # Panics
    /// If `out` is shorter than `points`.
    pub fn rays(&self, points: &[(f32, f32)], out: &mut [Ray]) {
        assert!(out.len() >= points.len(), "room for every ray");
        for (p, o) in points.chunks(8).zip(out.chunks_mut(8)) {
            let d = self.directions(p);
            for (k, o) in o.iter_mut().enumerate().take(p.len()) {
                *o = Ray::new(self.position, Vec3::new(d[0][k], d[1][k], d[2][k]));
            }
        }
    }

    /// The unit directions of the rays through up to eight image positions `points`
    /// ([`Camera::ray`]'s, bit for bit), one array per axis, lane `k` for `points[k]`; the
    /// lanes past the points hold the direction through the image's top-left pixel
    /// centre. In AVX2 lanes where the CPU has them.
    ///
    /// # Panics
    /// If there are more than eight points.
    pub fn directions(&self, points: &[(f32, f32)]) -> [[f32; 8]; 3] {
        assert!(points.len() <= 8, "at most eight points");
        #[cfg(target_arch = "x86_64")]
        if crate::accel::simd::avx2() {
            // SAFETY: the CPU has AVX2.
            return unsafe { self.directions8(points) };
        }
        let mut d = [[0.0f32; 8]; 3];
        let padded = points.iter().copied().chain(std::iter::repeat((0.5, 0.5)));
        for (k, (px, py)) in padded.take(8).enumerate() {
            let dir = self.ray(px, py).dir;
            for (axis, v) in d.iter_mut().zip(dir.to_array()) {
                axis[k] = v;
            }
        }
        d
    }

    /// [`Camera::directions`] in AVX2 lanes.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn directions8(&self, points: &[(f32, f32)]) -> [[f32; 8]; 3] {
        use crate::accel::simd::F32x8;
        let (mut px, mut py) = ([0.5f32; 8], [0.5f32; 8]);
        for (k, &(x, y)) in points.iter().enumerate() {
            (px[k], py[k]) = (x, y);
        }
        let s1 = F32x8::splat;
        let (w, h) = (self.width as f32, self.height as f32);
        let aspect = w / h;
        let (x, y) = (F32x8::load(&px), F32x8::load(&py));
        let sx = s1(2.0) * x / s1(w);
        let sx = (sx - s1(1.0)) * s1(self.tan_half) * s1(aspect);
        let sy = s1(2.0) * y / s1(h);
        let sy = (s1(1.0) - sy) * s1(self.tan_half);
        let (f, r, u) = (self.forward, self.right, self.up);
        let axis = |f: f32, r: f32, u: f32| s1(f) + sx * s1(r) + sy * s1(u);
        let (dx, dy, dz) = (
            axis(f.x, r.x, u.x),
            axis(f.y, r.y, u.y),
            axis(f.z, r.z, u.z),
        );
        let recip = s1(1.0) / (dx * dx + dy * dy + dz * dz).sqrt();
        [dx * recip, dy * recip, dz * recip].map(F32x8::to_array)
    }

    /// Projects a world point to image coordinates in pixels (`None` if behind the camera).
    pub fn project(&self, p: Vec3) -> Option<(f32, f32)> {
        let v = p - self.position;
        let z = v.dot(self.forward);
        if z <= 0.0 {
            return None;
        }
        let aspect = self.width as f32 / self.height as f32;
        let sx = v.dot(self.right) / z / (self.tan_half * aspect);
        let sy = v.dot(self.up) / z / self.tan_half;
        Some((
            (sx + 1.0) * 0.5 * self.width as f32,
            (1.0 - sy) * 0.5 * self.height as f32,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_ray_points_at_target_and_projection_inverts_rays() {
        let c = Camera::look_at(
            Vec3::new(1.0, 2.0, 5.0),
            Vec3::ZERO,
            Vec3::Y,
            40.0,
            640,
            420,
        )
        .unwrap();
        let r = c.ray(320.0, 210.0);
        assert!((r.dir - (-c.position).normalize()).length() < 1e-6);
        for (px, py) in [(0.5, 0.5), (100.0, 300.0), (639.5, 419.5)] {
            let p = c.ray(px, py).at(3.0);
            let (qx, qy) = c.project(p).unwrap();
            assert!((qx - px).abs() < 1e-3 && (qy - py).abs() < 1e-3);
        }
    }

    proptest::proptest! {
        /// The lane-wise rays and directions are the single rays', bit for bit, for any
        /// camera and any number of points.
        #[test]
        fn rays_in_lanes_are_the_single_rays(
            eye in proptest::array::uniform3(-50.0f32..50.0), fov in 1.0f32..170.0,
            w in 1u32..4000, h in 1u32..4000, n in 0usize..20, seed in 0u64..1000,
        ) {
            let position = Vec3::from_array(eye);
            let Ok(c) = Camera::look_at(position, position + Vec3::new(0.3, -0.2, -1.0), Vec3::Y, fov, w, h) else {
                return Ok(());
            };
            let mut s = crate::Sampler::new(seed, 0);
            let points: Vec<(f32, f32)> =
                (0..n).map(|_| (s.next_f32() * w as f32, s.next_f32() * h as f32)).collect();
            let mut out = vec![Ray::new(Vec3::ZERO, Vec3::Z); n];
            c.rays(&points, &mut out);
            for (&(x, y), r) in points.iter().zip(&out) {
                proptest::prop_assert_eq!(*r, c.ray(x, y));
            }
            // The directions in lanes, the padding lanes through the first pixel's centre.
            let first = &points[..n.min(8)];
            let d = c.directions(first);
            for (k, ((x, y), dx)) in first.iter().copied().chain(std::iter::repeat((0.5, 0.5))).zip(d[0]).enumerate() {
                let lane = Vec3::new(dx, d[1][k], d[2][k]);
                proptest::prop_assert_eq!(lane, c.ray(x, y).dir);
            }
        }
    }

    #[test]
    fn vertical_fov_spans_the_image_height() {
        let c = Camera::look_at(Vec3::ZERO, -Vec3::Z, Vec3::Y, 90.0, 100, 50).unwrap();
        let top = c.ray(50.0, 0.0).dir;
        assert!((top.y.atan2(-top.z).to_degrees() - 45.0).abs() < 1e-4);
    }

    #[test]
    fn bad_camera_values_name_the_field() {
        let e = Camera::look_at(Vec3::ZERO, Vec3::Y, Vec3::Y, 40.0, 10, 10).unwrap_err();
        assert!(e.to_string().contains("camera.up"));
        let e = Camera::look_at(Vec3::ZERO, -Vec3::Z, Vec3::Y, -3.0, 10, 10).unwrap_err();
        assert!(e.to_string().contains("camera.fov"));
        let e = Camera::look_at(Vec3::ZERO, -Vec3::Z, Vec3::Y, 30.0, 0, 10).unwrap_err();
        assert!(e.to_string().contains("width"));
    }
}
