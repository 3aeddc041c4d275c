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
//! scale = 0.01              # and rotate / translate; centre = true centres the volume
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
use luz_trace::scene_file::{self, Keys, ShapeExtension};
use luz_trace::{Mesh, Scene, TraceError};
use std::path::{Path, PathBuf};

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
#[derive(Debug, Clone)]
struct PhantomDesc {
    kind: String,
    size: usize,
    tube: Option<f64>,
    margin: Option<usize>,
    gray: Option<bool>,
}

/// `sman = { … }` of a volume shape.
#[derive(Debug, Clone, Default)]
struct SmanDesc {
    iterations: Option<usize>,
    lambda: Option<f64>,
    band: Option<usize>,
    smooth: Option<f64>,
}

/// The fields of a `type = "volume"` shape (besides the placement fields).
#[derive(Debug, Clone)]
struct VolumeDesc {
    file: Option<String>,
    phantom: Option<PhantomDesc>,
    threshold: Option<f64>,
    normals: Option<String>,
    surface: Option<String>,
    sman: Option<SmanDesc>,
}

/// The widest band of an SMAN fit to voxels (`sman.band`), in voxels.
pub const MAX_SMAN_BAND: usize = 64;

/// The largest smoothing radius of an SMAN fit (`sman.smooth`), in voxels.
pub const MAX_SMAN_SMOOTH: f64 = 64.0;

impl VolumeDesc {
    /// Reads the entry key by key (luz-trace's [`Keys`]): a wrong type, an unknown key
    /// or a value out of range is an error naming the key as the file writes it.
    fn read(fields: toml::Table, field: &str) -> std::result::Result<Self, TraceError> {
        let mut k = Keys::of(fields, field);
        k.accept("type");
        for key in scene_file::Placement::FIELDS {
            k.accept(key);
        }
        let phantom = match k.table("phantom")? {
            Some(mut p) => {
                let d = PhantomDesc {
                    kind: p.require("kind")?,
                    size: p.require("size")?,
                    tube: p.get("tube")?,
                    margin: p.get("margin")?,
                    gray: p.get("gray")?,
                };
                p.finish()?;
                Some(d)
            }
            None => None,
        };
        let sman = match k.table("sman")? {
            Some(mut m) => {
                let d = SmanDesc {
                    iterations: m.get("iterations")?,
                    lambda: m.get("lambda")?,
                    band: m.get("band")?,
                    smooth: m.get("smooth")?,
                };
                let path = m.path().to_string();
                m.finish()?;
                d.check(&path)?;
                Some(d)
            }
            None => None,
        };
        let d = VolumeDesc {
            file: k.get("file")?,
            phantom,
            threshold: k.get("threshold")?,
            normals: k.get("normals")?,
            surface: k.get("surface")?,
            sman,
        };
        if let Some(t) = d.threshold
            && !t.is_finite()
        {
            return Err(TraceError::invalid(
                format!("{field}.threshold"),
                t,
                "must be finite",
            ));
        }
        k.finish()?;
        Ok(d)
    }
}

impl SmanDesc {
    /// Checks each value with its key before it reaches the fit (where it would be
    /// named by the solver's or the blob's own names).
    fn check(&self, field: &str) -> std::result::Result<(), TraceError> {
        let f = |key: &str| format!("{field}.{key}");
        if let Some(i) = self.iterations
            && !(1..=luz_art::solver::MAX_ITERATIONS).contains(&i)
        {
            return Err(TraceError::invalid(
                f("iterations"),
                i,
                &format!(
                    "must lie in 1..={} (ART sweeps)",
                    luz_art::solver::MAX_ITERATIONS
                ),
            ));
        }
        if let Some(l) = self.lambda
            && !(l > 0.0 && l < 2.0)
        {
            return Err(TraceError::invalid(
                f("lambda"),
                l,
                "must lie in (0, 2) (the ART relaxation)",
            ));
        }
        if let Some(b) = self.band
            && b > MAX_SMAN_BAND
        {
            return Err(TraceError::invalid(
                f("band"),
                b,
                &format!("must lie in 0..={MAX_SMAN_BAND} voxels (0: every voxel)"),
            ));
        }
        if let Some(r) = self.smooth
            && !(r.is_finite() && (0.0..=MAX_SMAN_SMOOTH).contains(&r))
        {
            return Err(TraceError::invalid(
                f("smooth"),
                r,
                &format!("must lie in [0, {MAX_SMAN_SMOOTH}] voxels (0: no smoothing)"),
            ));
        }
        Ok(())
    }
}

/// The `type = "volume"` extension of luz-trace's scene files.
pub struct VolumeShapes;

impl VolumeShapes {
    fn build(d: VolumeDesc, base: &Path, field: &str) -> Result<Mesh> {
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
        let d = VolumeDesc::read(fields, field)?;
        VolumeShapes::build(d, base, field).map_err(|e| TraceError::Extension {
            field: field.to_string(),
            message: e.to_string(),
        })
    }

    fn inputs(&self, fields: &toml::Table, base: &Path) -> Vec<PathBuf> {
        let mut files = Vec::new();
        if let Some(file) = fields.get("file").and_then(toml::Value::as_str) {
            let path = base.join(file);
            files.push(luz_surface::io::sidecar_path(&path));
            files.insert(0, path);
        }
        if let Some(spec) = fields.get("normals").and_then(toml::Value::as_str)
            && let Ok(Method::SmanFile(path)) = Method::parse(spec, "normals")
        {
            files.push(base.join(path));
        }
        files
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
