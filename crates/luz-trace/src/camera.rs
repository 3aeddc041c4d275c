//! The pinhole camera (SPEC §8): look-at placement, vertical field of view, any resolution.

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
