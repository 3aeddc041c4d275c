//! TOML scene files, read key by key: every field of a camera, the render settings, named
//! materials, shapes and lights. Unknown fields, unknown types and unknown material names
//! are errors that name the field; file paths are relative to the scene file.
//!
//! ```toml
//! [camera]
//! position = [0.0, 1.0, 5.0]
//! look_at = [0.0, 0.0, 0.0]
//! fov = 40.0              # vertical, degrees
//! width = 640
//! height = 420
//!
//! [render]
//! integrator = "whitted"  # or "local"
//! max_depth = 5
//! spp = 1
//! area_samples = 16
//! seed = 0
//! polarization = "auto"   # "on", "off"
//!
//! [materials.white]
//! type = "matte"
//! albedo = [0.8, 0.8, 0.8]
//!
//! [materials.disc]
//! type = "diffraction"
//! base = "white"
//! pattern = { airy = 0.05 }   # or a PNG/EXR path, or { gaussian = 0.02 }
//! scale = 1.0
//!
//! [materials.cd]             # Stam's physical mapping: features at the optics' angles
//! type = "diffraction"
//! base = "white"
//! pattern = { grating = 1.6 }   # period in µm; or { disc = 20.0 } (diameter in µm),
//!                               # or any pattern with pitch_um = aperture pixel pitch
//! wavelengths_nm = [645.0, 526.0, 444.0]
//! tracks_centre = [0.0, 0.0, 0.0]   # circular tracks (a CD)
//! fresnel_radius_um = 50.0          # size with distance (Fresnel number)
//! spectral_samples = 16             # a continuous rainbow instead of one λ per channel
//!
//! [materials.plate]         # polarizing elements (angles from the object's reference axis)
//! type = "retarder"          # or "polarizer", "diattenuator" (t_x, t_y), "wire-grid"
//! angle = 30.0
//! retardance = 90.0          # quarter-wave (180: half-wave)
//!
//! [materials.lamp]
//! type = "emissive"
//! radiance = [4.0, 4.0, 4.0]
//! polarization = { angle = 0.0 }   # a polarized area light
//!
//! [[shapes]]
//! type = "sphere"
//! centre = [0.0, 0.0, 0.0]
//! radius = 1.0
//! material = "disc"
//!
//! [[lights]]
//! type = "point"
//! position = [2.0, 4.0, 3.0]
//! intensity = [20.0, 20.0, 20.0]
//! polarization = { angle = 0.0, axis = [1.0, 0.0, 0.0] }
//! ```

use crate::camera::Camera;
use crate::error::{Result, TraceError};
use crate::light::{LinearPolarization, PointLight};
use crate::material::{Diffraction, Material, PhysicalMapping, SpectralSamples};
use crate::mesh::Mesh;
use crate::pattern::PatternTexture;
use crate::scene::{
    IntegratorKind, MaterialId, PolarizationMode, Primitive, RenderSettings, Scene, SceneBuilder,
};
use glam::{EulerRot, Mat4, Quat, Vec3};
use std::collections::BTreeMap;
use std::f32::consts::PI;
use std::path::{Path, PathBuf};
use std::sync::Arc;

mod build;
mod camera;
mod keys;
mod lights;
mod materials;
mod patterns;
mod render;
mod shapes;

pub use camera::*;
pub use keys::{Keys, kind_of, schema_error};
pub use lights::*;
pub use materials::*;
pub use patterns::*;
pub use render::*;
pub use shapes::*;

/// The whole file.
#[derive(Debug, Clone)]
pub struct SceneFile {
    /// What the scene shows (name, one-line description, caption): for scene lists and
    /// galleries; not used to render.
    pub about: AboutDesc,
    /// The camera.
    pub camera: CameraDesc,
    /// Render settings.
    pub render: RenderDesc,
    /// Materials by name.
    pub materials: BTreeMap<String, MaterialDesc>,
    /// Shapes.
    pub shapes: Vec<ShapeDesc>,
    /// Lights.
    pub lights: Vec<LightDesc>,
    /// Shapes of types that a [`ShapeExtension`] built (index in `[[shapes]]`, placement
    /// fields, object-space mesh); filled by [`parse_with`], empty otherwise.
    pub extension_shapes: Vec<ExtensionShape>,
    /// The index in the file's `[[shapes]]` of each entry of `shapes` (extension shapes
    /// stand between them), for messages.
    pub shape_index: Vec<usize>,
    /// The files read so far: the scene file ([`read`]) and what extension shapes read.
    pub inputs: Vec<PathBuf>,
}

/// `[about]`: what a scene shows, for `luz render --list` and the demo gallery.
#[derive(Debug, Clone, Default)]
pub struct AboutDesc {
    /// The scene's name (default: the file stem).
    pub name: Option<String>,
    /// One line saying what the scene is.
    pub description: Option<String>,
    /// A caption saying what to look for in the image.
    pub caption: Option<String>,
}

/// The longest scene file read, in bytes (16 MiB): scene files are short texts.
pub const MAX_SCENE_BYTES: u64 = 16 << 20;

/// Loads and builds a scene file.
pub fn load(path: &Path) -> Result<Scene> {
    load_with(path, &[])
}

/// Loads and builds a scene file whose `[[shapes]]` may use the types of `extensions`.
pub fn load_with(path: &Path, extensions: &[&dyn ShapeExtension]) -> Result<Scene> {
    Ok(load_reporting(path, extensions)?.0)
}

/// [`load_with`], and every file the scene read: the scene file first, then its meshes,
/// their material libraries, pattern textures and what the extensions' shapes read
/// (volumes, coefficient files). A caller that writes a file refuses one of these as its
/// output before it starts.
pub fn load_reporting(
    path: &Path,
    extensions: &[&dyn ShapeExtension],
) -> Result<(Scene, Vec<PathBuf>)> {
    let file = read(path, extensions)?;
    let mut inputs = file.inputs.clone();
    let scene = file.build_reporting(path.parent().unwrap_or(Path::new(".")), &mut inputs)?;
    Ok((scene, inputs))
}

/// The files a scene file names, found without building anything: the scene file
/// itself, mesh files, pattern textures and what the shapes of `extensions` read
/// ([`ShapeExtension::inputs`]). A writer checks its output against these before any work
/// starts, and against the full list of [`load_reporting`] (which adds the material
/// libraries the meshes name) before it writes. Entries that do not parse are skipped:
/// the loader reports them.
pub fn named_inputs(path: &Path, extensions: &[&dyn ShapeExtension]) -> Result<Vec<PathBuf>> {
    let text = luz_io::read_to_string_limited(path, MAX_SCENE_BYTES)
        .map_err(|e| TraceError::read("scene", path, e))?;
    let base = path.parent().unwrap_or(Path::new("."));
    let mut files = vec![path.to_path_buf()];
    let Ok(table) = toml::from_str::<toml::Table>(&text) else {
        return Ok(files);
    };
    let str_of =
        |t: &toml::Table, key: &str| t.get(key).and_then(toml::Value::as_str).map(str::to_string);
    if let Some(toml::Value::Table(materials)) = table.get("materials") {
        for m in materials.values().filter_map(toml::Value::as_table) {
            if let Some(f) = str_of(m, "pattern") {
                files.push(base.join(f));
            }
        }
    }
    if let Some(toml::Value::Array(shapes)) = table.get("shapes") {
        for shape in shapes.iter().filter_map(toml::Value::as_table) {
            let kind = str_of(shape, "type").unwrap_or_default();
            if kind == "mesh" {
                files.extend(str_of(shape, "file").map(|f| base.join(f)));
            } else if let Some(ext) = extensions.iter().find(|e| e.kind() == kind) {
                files.extend(ext.inputs(shape, base));
            }
        }
    }
    Ok(files)
}

/// Reads a scene file (without building it), building the shapes of `extensions`. The
/// file must be a regular file of at most [`MAX_SCENE_BYTES`].
pub fn read(path: &Path, extensions: &[&dyn ShapeExtension]) -> Result<SceneFile> {
    let text = luz_io::read_to_string_limited(path, MAX_SCENE_BYTES)
        .map_err(|e| TraceError::read("scene", path, e))?;
    let base = path.parent().unwrap_or(Path::new("."));
    let mut file = parse_file(&text, base, extensions).map_err(|e| match e {
        TraceError::Parse { message, .. } => TraceError::Parse {
            path: path.into(),
            message,
        },
        other => other,
    })?;
    file.inputs.insert(0, path.to_path_buf());
    Ok(file)
}

/// Parses scene text; relative paths are resolved against `base`.
pub fn parse(text: &str, base: &Path) -> Result<Scene> {
    parse_with(text, base, &[])
}

/// Parses scene text whose `[[shapes]]` may use the types of `extensions`.
pub fn parse_with(text: &str, base: &Path, extensions: &[&dyn ShapeExtension]) -> Result<Scene> {
    parse_file(text, base, extensions)?.build(base)
}

/// Parses scene text into a [`SceneFile`], building the shapes of `extensions`. Every
/// table is read key by key: a value of the wrong type names its key's path
/// (`shapes[2].smooth`), an unknown key is an error listing the keys its table accepts,
/// and shapes keep their index in the text's `[[shapes]]` whatever their type.
pub fn parse_file(
    text: &str,
    base: &Path,
    extensions: &[&dyn ShapeExtension],
) -> Result<SceneFile> {
    let table: toml::Table = toml::from_str(text).map_err(|e| TraceError::Parse {
        path: "<text>".into(),
        message: e.to_string(),
    })?;
    let mut top = Keys::of(table, "");
    let about = match top.table("about")? {
        Some(k) => AboutDesc::read(k)?,
        None => AboutDesc::default(),
    };
    let camera = match top.table("camera")? {
        Some(k) => CameraDesc::read(k)?,
        None => return Err(schema_error("camera", "missing (a scene needs a [camera])")),
    };
    let render = match top.table("render")? {
        Some(k) => RenderDesc::read(k)?,
        None => RenderDesc::default(),
    };
    let mut materials = BTreeMap::new();
    if let Some(k) = top.table("materials")? {
        for (name, value) in k.into_table() {
            let field = format!("materials.{name}");
            materials.insert(name, MaterialDesc::read(Keys::new(value, field)?)?);
        }
    }
    let mut file = SceneFile {
        about,
        camera,
        render,
        materials,
        shapes: Vec::new(),
        lights: Vec::new(),
        extension_shapes: Vec::new(),
        shape_index: Vec::new(),
        inputs: Vec::new(),
    };
    for (index, entry) in array(top.value("shapes"), "shapes")?
        .into_iter()
        .enumerate()
    {
        let field = format!("shapes[{index}]");
        let mut k = Keys::new(entry, field.clone())?;
        let mut known: Vec<&str> = SHAPES.to_vec();
        known.extend(extensions.iter().map(|e| e.kind()));
        let kind = k.kind("type", &known)?;
        if let Some(ext) = extensions.iter().find(|e| e.kind() == kind) {
            let mut placed = Keys::of(toml::Table::new(), field.clone());
            for key in Placement::FIELDS {
                if let Some(v) = k.value(key) {
                    placed.insert(key, v);
                }
            }
            let placement = Placement::read(placed)?;
            let fields = k.into_table();
            file.inputs.extend(ext.inputs(&fields, base));
            let mesh = ext.mesh(fields, base, &field)?;
            file.extension_shapes.push(ExtensionShape {
                index,
                placement,
                mesh,
            });
            continue;
        }
        file.shapes.push(ShapeDesc::read(&kind, k, extensions)?);
        file.shape_index.push(index);
    }
    for (index, entry) in array(top.value("lights"), "lights")?
        .into_iter()
        .enumerate()
    {
        let mut k = Keys::new(entry, format!("lights[{index}]"))?;
        file.lights.push(LightDesc::read(&mut k)?);
        k.finish()?;
    }
    top.finish()?;
    Ok(file)
}

/// The array at `field`, empty when absent.
pub(super) fn array(v: Option<toml::Value>, field: &str) -> Result<Vec<toml::Value>> {
    match v {
        None => Ok(Vec::new()),
        Some(toml::Value::Array(a)) => Ok(a),
        Some(other) => Err(schema_error(
            field,
            format!(
                "expected an array of tables ([[{field}]]), found {}",
                keys::kind_of(&other)
            ),
        )),
    }
}

/// `type = "…"` value that names none of `known`.
pub(super) fn unknown_type(k: &Keys, name: &str, known: &[&str]) -> TraceError {
    TraceError::Unknown {
        field: k.path_of("type"),
        kind: "type",
        name: name.to_string(),
        known: known.join(", "),
    }
}

impl AboutDesc {
    fn read(mut k: Keys) -> Result<Self> {
        let d = AboutDesc {
            name: k.get("name")?,
            description: k.get("description")?,
            caption: k.get("caption")?,
        };
        k.finish()?;
        Ok(d)
    }
}

pub(super) fn v3(a: [f32; 3]) -> Vec3 {
    Vec3::from_array(a)
}

pub(super) fn prefix(e: TraceError, field: &str) -> TraceError {
    match e {
        TraceError::BadParameter {
            field: f,
            value,
            rule,
        } => TraceError::BadParameter {
            field: format!(
                "{field}.{}",
                f.trim_start_matches("light.")
                    .trim_start_matches("polarization.")
            ),
            value,
            rule,
        },
        other => other,
    }
}

/// `e` with the leading `from` of its field (a builder's name) replaced by `to` (the
/// key in the file).
pub(super) fn rename_field(e: TraceError, from: &str, to: &str) -> TraceError {
    rename_fields(e, &[(from.to_string(), to.to_string())])
}

/// `e` with its field renamed by the first pair `(from, to)` of `names` that matches it.
pub(super) fn rename_fields(e: TraceError, names: &[(String, String)]) -> TraceError {
    let rename = |f: String| {
        for (from, to) in names {
            if let Some(rest) = f.strip_prefix(from.as_str())
                && (rest.is_empty() || rest.starts_with('.'))
            {
                return format!("{to}{rest}");
            }
        }
        f
    };
    match e {
        TraceError::BadParameter { field, value, rule } => TraceError::BadParameter {
            field: rename(field),
            value,
            rule,
        },
        TraceError::Unknown {
            field,
            kind,
            name,
            known,
        } => TraceError::Unknown {
            field: rename(field),
            kind,
            name,
            known,
        },
        other => other,
    }
}

/// `value` at `field` lies in `lo..=hi`, or an error stating the range and `why`.
pub(super) fn within(field: &str, value: f32, lo: f32, hi: f32, why: &str) -> Result<()> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(TraceError::invalid(
            field,
            value,
            &format!("must lie in [{lo}, {hi}] ({why})"),
        ))
    }
}
