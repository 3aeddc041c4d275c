//! Tracked voxel surfaces as scene objects: [`VolumeShape`] (a volume or phantom, a
//! threshold and a normal method → a shaded mesh for luz-trace) and the `type = "volume"`
//! shapes of scene files, which [`VolumeShapes`] adds to luz-trace's scene reader:
//!
//! ```toml
//! [[shapes]]
//! type = "volume"
//! file = "tooth.raw"        # any volume luz reads; or: phantom = { kind = "torus", size = 61 }
//! threshold = 120.0         # object iff value >= threshold (files; default mid-range)
//! normals = "gman"          # any method of `luz normals --method`
//! surface = "smooth"        # or "voxel" (default): vertices moved onto the smooth surface
//! material = "bone"
//! scale = 0.01              # and rotate / translate; center = true centres the volume
//! ```
//!
//! SMAN's fit can be tuned with `sman = { iterations = 25, lambda = 0.1, band = 6,
//! smooth = 4.0 }`; a phantom's gray levels are used with `phantom = { …, gray = true }`.

use crate::dataset::Dataset;
use crate::error::{PipelineError, Result};
use crate::method::Method;
use crate::sman::SmanFromVoxels;
use crate::surface::SurfaceKind;
use luz_surface::{Phantom, PhantomKind};
use luz_trace::scene_file::{self, ShapeExtension};
use luz_trace::{Mesh, Scene, TraceError};
use serde::Deserialize;
use std::path::Path;

/// A voxel surface to render: the data, the surface and the normal method its vertices
/// get.
pub struct VolumeShape {
    /// The segmented volume or phantom.
    pub data: Dataset,
    /// The normal method.
    pub method: Method,
    /// The voxel surface or the smooth one.
    pub surface: SurfaceKind,
}

impl VolumeShape {
    /// Tracks the surface, places its vertices for a smooth surface and assigns its
    /// normals: the tracer's mesh (world coordinates, one normal per vertex).
    pub fn mesh(&self) -> Result<Mesh> {
        let surface = self.data.surface(self.surface)?;
        let normals = self.data.normals(&self.method, &surface)?;
        crate::comparison::trace_mesh(&surface.mesh, &normals.normals.normals)
    }
}

/// `phantom = { … }` of a volume shape.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct PhantomDesc {
    kind: String,
    size: usize,
    tube: Option<f64>,
    margin: Option<usize>,
    gray: Option<bool>,
}

/// `sman = { … }` of a volume shape.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct SmanDesc {
    iterations: Option<usize>,
    lambda: Option<f64>,
    band: Option<usize>,
    smooth: Option<f64>,
}

/// The fields of a `type = "volume"` shape (besides the placement fields).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct VolumeDesc {
    file: Option<String>,
    phantom: Option<PhantomDesc>,
    threshold: Option<f64>,
    normals: Option<String>,
    surface: Option<String>,
    sman: Option<SmanDesc>,
}

/// The `type = "volume"` extension of luz-trace's scene files.
pub struct VolumeShapes;

impl VolumeShapes {
    fn build(fields: toml::Table, base: &Path, field: &str) -> Result<Mesh> {
        let d: VolumeDesc = fields.try_into().map_err(|e: toml::de::Error| {
            PipelineError::invalid(field, "volume shape", e.to_string())
        })?;
        let data = match (&d.file, &d.phantom) {
            (Some(file), None) => Dataset::read(&base.join(file), d.threshold)?,
            (None, Some(p)) => {
                if d.threshold.is_some() {
                    return Err(PipelineError::invalid(
                        format!("{field}.threshold"),
                        d.threshold.unwrap_or_default(),
                        "a phantom has no threshold (its binary volume is the voxel-centre rule)",
                    ));
                }
                let kind: PhantomKind = p.kind.parse().map_err(|_| {
                    PipelineError::invalid(
                        format!("{field}.phantom.kind"),
                        &p.kind,
                        "must be `ball` or `torus`",
                    )
                })?;
                let mut phantom = Phantom::new(kind, p.size)?;
                if let Some(t) = p.tube {
                    phantom = phantom.with_tube(t)?;
                }
                if let Some(m) = p.margin {
                    phantom = phantom.with_margin(m)?;
                }
                Dataset::phantom(&phantom, p.gray.unwrap_or(false))?
            }
            _ => {
                return Err(PipelineError::invalid(
                    field,
                    "volume shape",
                    "give exactly one of `file` or `phantom`",
                ));
            }
        };
        let spec = d.normals.as_deref().unwrap_or("gman");
        let mut method = Method::parse(spec, &format!("{field}.normals"))?;
        match (&mut method, &d.sman) {
            (Method::Sman(SmanFromVoxels { settings }), Some(s)) => {
                if let Some(i) = s.iterations {
                    *settings = crate::fit::FitSettings::voxels(settings.band, i);
                }
                if let Some(l) = s.lambda {
                    settings.params.lambda = l;
                }
                if let Some(b) = s.band {
                    settings.band = b;
                }
                if let Some(r) = s.smooth {
                    settings.smooth = r;
                }
            }
            (_, Some(_)) => {
                return Err(PipelineError::invalid(
                    format!("{field}.sman"),
                    spec,
                    "applies to `normals = \"sman\"` (a fit to the voxels) only",
                ));
            }
            _ => {}
        }
        if let Method::SmanFile(path) = &mut method {
            *path = base.join(&*path);
        }
        let surface = match &d.surface {
            Some(s) => SurfaceKind::parse(s, &format!("{field}.surface"))?,
            None => SurfaceKind::default(),
        };
        VolumeShape {
            data,
            method,
            surface,
        }
        .mesh()
    }
}

impl ShapeExtension for VolumeShapes {
    fn kind(&self) -> &str {
        "volume"
    }

    fn mesh(
        &self,
        fields: toml::Table,
        base: &Path,
        field: &str,
    ) -> std::result::Result<Mesh, TraceError> {
        VolumeShapes::build(fields, base, field).map_err(|e| TraceError::Extension {
            field: field.to_string(),
            message: e.to_string(),
        })
    }
}

/// Loads a scene file whose shapes may include `type = "volume"`.
pub fn load_scene(path: &Path) -> Result<Scene> {
    Ok(scene_file::load_with(path, &[&VolumeShapes])?)
}

/// Parses scene text whose shapes may include `type = "volume"`; relative paths resolve
/// against `base`.
pub fn parse_scene(text: &str, base: &Path) -> Result<Scene> {
    Ok(scene_file::parse_with(text, base, &[&VolumeShapes])?)
}
