//! `[camera]`: where the camera stands and what it sees.

use super::*;

pub(super) fn default_up() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}
pub(super) fn default_fov() -> f32 {
    40.0
}
pub(super) fn default_width() -> u32 {
    640
}
pub(super) fn default_height() -> u32 {
    420
}

/// `[camera]`.
#[derive(Debug, Clone)]
pub struct CameraDesc {
    /// Eye position.
    pub position: [f32; 3],
    /// Point looked at.
    pub look_at: [f32; 3],
    /// Up direction (default +y).
    pub up: [f32; 3],
    /// Vertical field of view, degrees (default 40).
    pub fov: f32,
    /// Width in pixels (default 640).
    pub width: u32,
    /// Height in pixels (default 420).
    pub height: u32,
}

impl CameraDesc {
    pub(super) fn read(mut k: Keys) -> Result<Self> {
        let d = CameraDesc {
            position: k.require("position")?,
            look_at: k.require("look_at")?,
            up: k.get("up")?.unwrap_or_else(default_up),
            fov: k.get("fov")?.unwrap_or_else(default_fov),
            width: k.get("width")?.unwrap_or_else(default_width),
            height: k.get("height")?.unwrap_or_else(default_height),
        };
        k.finish()?;
        Ok(d)
    }
}
