//! `[[lights]]`: point lights and their polarization.

use super::*;

/// `[[lights]]`.
#[derive(Debug, Clone)]
pub enum LightDesc {
    /// Point light.
    Point {
        /// Position.
        position: [f32; 3],
        /// Intensity per channel.
        intensity: [f32; 3],
        /// Optional linear polarization.
        polarization: Option<PolarizationDesc>,
    },
}

/// `polarization = { angle = …, axis = […] }`.
#[derive(Debug, Clone)]
pub struct PolarizationDesc {
    /// Angle in degrees from the axis.
    pub angle: f32,
    /// Reference axis (default world x).
    pub axis: Option<[f32; 3]>,
}

impl LightDesc {
    pub(super) fn read(k: &mut Keys) -> Result<Self> {
        let kind = k.kind("type", &["point"])?;
        match kind.as_str() {
            "point" => Ok(LightDesc::Point {
                position: k.require("position")?,
                intensity: k.require("intensity")?,
                polarization: match k.table("polarization")? {
                    Some(mut p) => {
                        let d = PolarizationDesc {
                            angle: p.require("angle")?,
                            axis: p.get("axis")?,
                        };
                        p.finish()?;
                        Some(d)
                    }
                    None => None,
                },
            }),
            other => Err(unknown_type(k, other, &["point"])),
        }
    }
}
