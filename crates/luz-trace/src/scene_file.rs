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
//! tracks_center = [0.0, 0.0, 0.0]   # circular tracks (a CD)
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
//! center = [0.0, 0.0, 0.0]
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

mod keys;
pub use keys::{Keys, kind_of, schema_error};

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

/// Where a mesh goes in the world: the placement fields shared by `mesh` shapes and the
/// shapes of extensions (theory §8 scenes; applied as scale, then rotation, then translation).
#[derive(Debug, Clone, Default)]
pub struct Placement {
    /// Material name.
    pub material: String,
    /// Uniform scale (default 1).
    pub scale: Option<f32>,
    /// Rotation in degrees about x, y, z (applied in that order).
    pub rotate: Option<[f32; 3]>,
    /// Translation.
    pub translate: Option<[f32; 3]>,
    /// Move the centre of the mesh's bounding box to the origin before scaling.
    pub center: Option<bool>,
    /// Reference axis in object space (default x), rotated with the object.
    pub axis: Option<[f32; 3]>,
}

impl Placement {
    /// The fields of a `[[shapes]]` entry that [`Placement`] holds.
    pub const FIELDS: [&'static str; 6] =
        ["material", "scale", "rotate", "translate", "center", "axis"];
}

/// A shape built by a [`ShapeExtension`], waiting to be placed and added.
#[derive(Debug, Clone)]
pub struct ExtensionShape {
    /// Index in `[[shapes]]` (for error messages).
    pub index: usize,
    /// Material and placement.
    pub placement: Placement,
    /// The mesh in object space.
    pub mesh: Mesh,
}

/// A `[[shapes]]` type that luz-trace does not know, built into a mesh by the caller: this
/// is how a composing crate adds, for example, `type = "volume"` (a tracked voxel surface
/// with computed normals) without the tracer knowing about voxels.
pub trait ShapeExtension {
    /// The `type` value this extension handles.
    fn kind(&self) -> &str;
    /// Builds the mesh in object space from the entry's own fields (the [`Placement`]
    /// fields and `type` are taken out first). Relative paths resolve against `base`;
    /// `field` (e.g. `shapes[2]`) is the entry, for messages. Unknown fields must be errors.
    fn mesh(&self, fields: toml::Table, base: &Path, field: &str) -> Result<Mesh>;
    /// The files the entry with `fields` reads (relative paths resolved against `base`),
    /// so that callers can refuse to write over them; none by default.
    fn inputs(&self, fields: &toml::Table, base: &Path) -> Vec<PathBuf> {
        let _ = (fields, base);
        Vec::new()
    }
}

fn default_up() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}
fn default_fov() -> f32 {
    40.0
}
fn default_width() -> u32 {
    640
}
fn default_height() -> u32 {
    420
}
fn one() -> f32 {
    1.0
}
fn ones() -> [f32; 3] {
    [1.0; 3]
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

/// `[render]`.
#[derive(Debug, Clone, Default)]
pub struct RenderDesc {
    /// `"whitted"` (default) or `"local"`.
    pub integrator: Option<String>,
    /// Maximum specular depth.
    pub max_depth: Option<u32>,
    /// Samples per pixel.
    pub spp: Option<u32>,
    /// Samples per area light.
    pub area_samples: Option<u32>,
    /// Shadow rays in the local integrator.
    pub shadows: Option<bool>,
    /// Sampler seed.
    pub seed: Option<u64>,
    /// Background radiance.
    pub background: Option<[f32; 3]>,
    /// `"auto"`, `"on"` or `"off"`.
    pub polarization: Option<String>,
}

/// A pattern source: an image file, or an analytic pattern.
#[derive(Debug, Clone)]
pub enum PatternDesc {
    /// PNG or EXR file (relative to the scene file), corner-centred.
    File(String),
    /// Airy pattern `(2J₁(x)/x)²` with its first dark ring at `airy` texture widths.
    Airy {
        /// Radius of the first dark ring, in texture widths.
        airy: f32,
        /// Texture size in texels (default 256).
        size: Option<usize>,
    },
    /// Gaussian peak of standard deviation `gaussian` texture widths.
    Gaussian {
        /// Standard deviation in texture widths.
        gaussian: f32,
        /// Texture size in texels (default 256).
        size: Option<usize>,
    },
    /// The far field of a line grating of period `grating` µm (CD tracks: 1.6), its lines
    /// across the frame's t axis; physical mapping implied (see [`grating_pattern`]).
    Grating {
        /// Period in µm.
        grating: f32,
        /// Texture size in texels (default 1024).
        size: Option<usize>,
        /// Open fraction of a period (default 0.3), which weights the orders.
        duty: Option<f32>,
        /// Width (standard deviation) of each order in texels (default 1.5).
        width: Option<f32>,
    },
    /// The Airy pattern of a disc of diameter `disc` µm; physical mapping implied.
    Disc {
        /// Aperture diameter in µm.
        disc: f32,
        /// Texture size in texels (default 1024).
        size: Option<usize>,
    },
}

impl PatternDesc {
    /// The aperture pitch (m) a built-in physical pattern implies, if any.
    fn implied_pitch(&self) -> Option<f32> {
        match *self {
            PatternDesc::Grating { grating, .. } => Some(grating * 1e-6 / GRATING_PIXELS),
            PatternDesc::Disc { disc, .. } => Some(DISC_RING * disc * 1e-6 / AIRY_RING_SINE),
            _ => None,
        }
    }
}

/// Aperture pixels per period of the built-in grating pattern.
const GRATING_PIXELS: f32 = 16.0;
/// Where the built-in disc pattern puts its first dark ring, in texture widths.
const DISC_RING: f32 = 0.08;
/// sin θ of the Airy pattern's first dark ring times D/λ: 3.8317/π (theory §6).
const AIRY_RING_SINE: f32 = 1.219_67;

/// `[materials.NAME]`.
#[derive(Debug, Clone)]
pub enum MaterialDesc {
    /// Lambertian.
    Matte {
        /// Albedo.
        albedo: [f32; 3],
    },
    /// Diffuse + normalized Phong.
    Plastic {
        /// κ_d.
        diffuse: [f32; 3],
        /// κ_s.
        specular: [f32; 3],
        /// γ.
        exponent: f32,
    },
    /// Fresnel conductor.
    Conductor {
        /// Real index per channel.
        eta: [f32; 3],
        /// Extinction per channel.
        k: [f32; 3],
    },
    /// Ideal mirror.
    Mirror {
        /// Reflectance.
        reflectance: [f32; 3],
    },
    /// Dielectric.
    Glass {
        /// Index of refraction.
        ior: f32,
        /// Transmission colour.
        color: [f32; 3],
    },
    /// Thin linear polarizer.
    Polarizer {
        /// Transmission axis angle from the object's reference axis, degrees.
        angle: f32,
        /// Polarized channels, a subset of "rgb" (default all).
        channels: Option<String>,
        /// Transmittance along the axis (default 1).
        transmittance: f32,
    },
    /// Diffraction material (theory §8).
    Diffraction {
        /// Name of the base (matte or plastic) material.
        base: String,
        /// The pattern.
        pattern: PatternDesc,
        /// Pattern scale.
        scale: f32,
        /// Pattern strength.
        strength: f32,
        /// Falloff start.
        inner: Option<f32>,
        /// Falloff end.
        outer: Option<f32>,
        /// Per-channel coordinate scales.
        channel_scales: [f32; 3],
        /// Stam's physical mapping: the aperture pixel pitch of the pattern in µm
        /// (implied by `grating` and `disc` patterns).
        pitch_um: Option<f32>,
        /// Wavelengths of the red, green and blue channels in nm (default 645, 526, 444).
        wavelengths_nm: Option<[f32; 3]>,
        /// Centre of circular tracks (physical mapping): the grating turns around it.
        tracks_center: Option<[f32; 3]>,
        /// Radius of the coherently lit patch in µm: the pattern's size then changes with
        /// the light's and viewer's distances through the Fresnel number.
        fresnel_radius_um: Option<f32>,
        /// Wavelength samples over 400–700 nm summed into RGB (2 to 32) instead of one
        /// wavelength per channel: a continuous rainbow.
        spectral_samples: Option<usize>,
    },
    /// Emitter (area light).
    Emissive {
        /// Radiance.
        radiance: [f32; 3],
        /// Linear polarization `{ angle = … }`, degrees from the object's reference axis.
        polarization: Option<EmitterPolarizationDesc>,
    },
    /// Thin linear retarder (wave plate).
    Retarder {
        /// Fast axis angle from the object's reference axis, degrees.
        angle: f32,
        /// Retardance in degrees (default 90: quarter-wave; 180: half-wave).
        retardance: f32,
    },
    /// Thin linear diattenuator.
    Diattenuator {
        /// Angle of its x axis from the object's reference axis, degrees.
        angle: f32,
        /// Intensity transmittance along x.
        t_x: f32,
        /// Intensity transmittance along y.
        t_y: f32,
    },
    /// Reflective wire-grid polarizer.
    WireGrid {
        /// Wire direction from the object's reference axis in the surface, degrees.
        angle: f32,
    },
}

fn quarter_wave() -> f32 {
    90.0
}

/// `polarization = { angle = … }` of an emitter.
#[derive(Debug, Clone)]
pub struct EmitterPolarizationDesc {
    /// Angle in degrees from the object's reference axis.
    pub angle: f32,
}

/// `[[shapes]]`.
#[derive(Debug, Clone)]
pub enum ShapeDesc {
    /// Sphere.
    Sphere {
        /// Centre.
        center: [f32; 3],
        /// Radius.
        radius: f32,
        /// Material name.
        material: String,
        /// Reference axis.
        axis: Option<[f32; 3]>,
    },
    /// Parallelogram.
    Quad {
        /// Corner.
        corner: [f32; 3],
        /// First edge.
        u: [f32; 3],
        /// Second edge.
        v: [f32; 3],
        /// Material name.
        material: String,
        /// Reference axis (default `u`).
        axis: Option<[f32; 3]>,
    },
    /// Square plane patch centred at `point` with the given normal and side.
    Plane {
        /// Centre.
        point: [f32; 3],
        /// Normal.
        normal: [f32; 3],
        /// Side length.
        size: f32,
        /// Material name.
        material: String,
    },
    /// OBJ mesh.
    Mesh {
        /// OBJ file relative to the scene file.
        file: String,
        /// Material name.
        material: String,
        /// Uniform scale (default 1).
        scale: f32,
        /// Rotation in degrees about x, y, z (applied in that order).
        rotate: Option<[f32; 3]>,
        /// Translation.
        translate: Option<[f32; 3]>,
        /// Compute smooth vertex normals when the file has none (default true).
        smooth: Option<bool>,
        /// Move the centre of the mesh's bounding box to the origin before scaling.
        center: Option<bool>,
        /// Reference axis in object space (default x), rotated with the object.
        axis: Option<[f32; 3]>,
    },
}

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
fn array(v: Option<toml::Value>, field: &str) -> Result<Vec<toml::Value>> {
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
fn unknown_type(k: &Keys, name: &str, known: &[&str]) -> TraceError {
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

impl Placement {
    fn read(mut k: Keys) -> Result<Self> {
        let d = Placement {
            material: k.require("material")?,
            scale: k.get("scale")?,
            rotate: k.get("rotate")?,
            translate: k.get("translate")?,
            center: k.get("center")?,
            axis: k.get("axis")?,
        };
        k.finish()?;
        Ok(d)
    }
}

impl CameraDesc {
    fn read(mut k: Keys) -> Result<Self> {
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

impl RenderDesc {
    fn read(mut k: Keys) -> Result<Self> {
        let d = RenderDesc {
            integrator: k.get("integrator")?,
            max_depth: k.get("max_depth")?,
            spp: k.get("spp")?,
            area_samples: k.get("area_samples")?,
            shadows: k.get("shadows")?,
            seed: k.get("seed")?,
            background: k.get("background")?,
            polarization: k.get("polarization")?,
        };
        k.finish()?;
        Ok(d)
    }
}

/// The analytic patterns, by the key that names each, with the keys each also takes.
const PATTERNS: [(&str, &[&str]); 4] = [
    ("airy", &["size"]),
    ("gaussian", &["size"]),
    ("grating", &["size", "duty", "width"]),
    ("disc", &["size"]),
];

impl PatternDesc {
    /// `pattern = "file.png"` or `pattern = { airy = … }` (one of [`PATTERNS`]).
    fn read(v: toml::Value, field: &str) -> Result<Self> {
        let forms = "a PNG/EXR file name, or one of { airy = RING }, { gaussian = SIGMA }, \
                     { grating = PERIOD_UM }, { disc = DIAMETER_UM } (each with an optional \
                     size; grating also duty and width)";
        let mut k = match v {
            toml::Value::String(f) => return Ok(PatternDesc::File(f)),
            toml::Value::Table(t) => Keys::of(t, field),
            other => {
                return Err(schema_error(
                    field,
                    format!("expected {forms}; found {}", keys::kind_of(&other)),
                ));
            }
        };
        let named: Vec<&str> = PATTERNS
            .iter()
            .map(|(n, _)| *n)
            .filter(|n| k.has(n))
            .collect();
        let (name, extra) = match named.as_slice() {
            [one] => PATTERNS
                .iter()
                .find(|(n, _)| n == one)
                .copied()
                .unwrap_or(PATTERNS[0]),
            [] => {
                let given: Vec<&str> = k.remaining().collect();
                return Err(schema_error(
                    field,
                    format!(
                        "no pattern named by {{ {} }}: expected {forms}",
                        given.join(", ")
                    ),
                ));
            }
            several => {
                return Err(schema_error(
                    field,
                    format!(
                        "names several patterns ({}): give exactly one; accepted: {forms}",
                        several.join(", ")
                    ),
                ));
            }
        };
        for key in extra {
            k.accept(key);
        }
        let d = match name {
            "airy" => PatternDesc::Airy {
                airy: k.require("airy")?,
                size: k.get("size")?,
            },
            "gaussian" => PatternDesc::Gaussian {
                gaussian: k.require("gaussian")?,
                size: k.get("size")?,
            },
            "grating" => PatternDesc::Grating {
                grating: k.require("grating")?,
                size: k.get("size")?,
                duty: k.get("duty")?,
                width: k.get("width")?,
            },
            _ => PatternDesc::Disc {
                disc: k.require("disc")?,
                size: k.get("size")?,
            },
        };
        k.finish()?;
        Ok(d)
    }
}

/// The material types, as `type` names them.
const MATERIALS: [&str; 11] = [
    "matte",
    "plastic",
    "conductor",
    "mirror",
    "glass",
    "polarizer",
    "diffraction",
    "emissive",
    "retarder",
    "diattenuator",
    "wire-grid",
];

impl MaterialDesc {
    fn read(mut k: Keys) -> Result<Self> {
        let kind = k.kind("type", &MATERIALS)?;
        let d = match kind.as_str() {
            "matte" => MaterialDesc::Matte {
                albedo: k.require("albedo")?,
            },
            "plastic" => MaterialDesc::Plastic {
                diffuse: k.require("diffuse")?,
                specular: k.require("specular")?,
                exponent: k.require("exponent")?,
            },
            "conductor" => MaterialDesc::Conductor {
                eta: k.require("eta")?,
                k: k.require("k")?,
            },
            "mirror" => MaterialDesc::Mirror {
                reflectance: k.get("reflectance")?.unwrap_or_else(ones),
            },
            "glass" => MaterialDesc::Glass {
                ior: k.require("ior")?,
                color: k.get("color")?.unwrap_or_else(ones),
            },
            "polarizer" => MaterialDesc::Polarizer {
                angle: k.require("angle")?,
                channels: k.get("channels")?,
                transmittance: k.get("transmittance")?.unwrap_or_else(one),
            },
            "diffraction" => {
                let field = k.path_of("pattern");
                let base = k.require("base")?;
                let pattern = match k.value("pattern") {
                    Some(v) => PatternDesc::read(v, &field)?,
                    None => {
                        return Err(schema_error(
                            field,
                            "missing (this key is required: a file name or { airy = … })",
                        ));
                    }
                };
                MaterialDesc::Diffraction {
                    base,
                    pattern,
                    scale: k.get("scale")?.unwrap_or_else(one),
                    strength: k.get("strength")?.unwrap_or_else(one),
                    inner: k.get("inner")?,
                    outer: k.get("outer")?,
                    channel_scales: k.get("channel_scales")?.unwrap_or_else(ones),
                    pitch_um: k.get("pitch_um")?,
                    wavelengths_nm: k.get("wavelengths_nm")?,
                    tracks_center: k.get("tracks_center")?,
                    fresnel_radius_um: k.get("fresnel_radius_um")?,
                    spectral_samples: k.get("spectral_samples")?,
                }
            }
            "emissive" => MaterialDesc::Emissive {
                radiance: k.require("radiance")?,
                polarization: match k.table("polarization")? {
                    Some(mut p) => {
                        let d = EmitterPolarizationDesc {
                            angle: p.require("angle")?,
                        };
                        p.finish()?;
                        Some(d)
                    }
                    None => None,
                },
            },
            "retarder" => MaterialDesc::Retarder {
                angle: k.require("angle")?,
                retardance: k.get("retardance")?.unwrap_or_else(quarter_wave),
            },
            "diattenuator" => MaterialDesc::Diattenuator {
                angle: k.require("angle")?,
                t_x: k.require("t_x")?,
                t_y: k.require("t_y")?,
            },
            "wire-grid" => MaterialDesc::WireGrid {
                angle: k.require("angle")?,
            },
            other => return Err(unknown_type(&k, other, &MATERIALS)),
        };
        k.finish()?;
        Ok(d)
    }
}

/// The shape types luz-trace knows, as `type` names them.
const SHAPES: [&str; 4] = ["sphere", "quad", "plane", "mesh"];

impl ShapeDesc {
    fn read(kind: &str, mut k: Keys, extensions: &[&dyn ShapeExtension]) -> Result<Self> {
        let d = match kind {
            "sphere" => ShapeDesc::Sphere {
                center: k.require("center")?,
                radius: k.require("radius")?,
                material: k.require("material")?,
                axis: k.get("axis")?,
            },
            "quad" => ShapeDesc::Quad {
                corner: k.require("corner")?,
                u: k.require("u")?,
                v: k.require("v")?,
                material: k.require("material")?,
                axis: k.get("axis")?,
            },
            "plane" => ShapeDesc::Plane {
                point: k.require("point")?,
                normal: k.require("normal")?,
                size: k.require("size")?,
                material: k.require("material")?,
            },
            "mesh" => ShapeDesc::Mesh {
                file: k.require("file")?,
                material: k.require("material")?,
                scale: k.get("scale")?.unwrap_or_else(one),
                rotate: k.get("rotate")?,
                translate: k.get("translate")?,
                smooth: k.get("smooth")?,
                center: k.get("center")?,
                axis: k.get("axis")?,
            },
            other => {
                let mut known: Vec<&str> = SHAPES.to_vec();
                known.extend(extensions.iter().map(|e| e.kind()));
                return Err(unknown_type(&k, other, &known));
            }
        };
        k.accept("type");
        k.finish()?;
        Ok(d)
    }
}

impl LightDesc {
    fn read(k: &mut Keys) -> Result<Self> {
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

/// Places `mesh` as `p` says (scale, rotation, translation, centring) and returns it with
/// its world reference axis.
fn place(mut mesh: Mesh, p: &Placement, field: &str) -> Result<(Mesh, Vec3)> {
    let scale = crate::error::positive(&format!("{field}.scale"), p.scale.unwrap_or(1.0))?;
    let r = p.rotate.unwrap_or([0.0; 3]);
    if !r.iter().all(|x| x.is_finite()) {
        return Err(TraceError::invalid(
            format!("{field}.rotate"),
            format!("{r:?}"),
            "must be finite",
        ));
    }
    let q = Quat::from_euler(
        EulerRot::ZYX,
        r[2].to_radians(),
        r[1].to_radians(),
        r[0].to_radians(),
    );
    let t = crate::error::finite(
        &format!("{field}.translate"),
        v3(p.translate.unwrap_or([0.0; 3])),
    )?;
    if p.center.unwrap_or(false) {
        let (lo, hi) = mesh.bounds();
        mesh.transform(Mat4::from_translation(-0.5 * (lo + hi)));
    }
    mesh.transform(Mat4::from_scale_rotation_translation(
        Vec3::splat(scale),
        q,
        t,
    ));
    let axis = q * p.axis.map(v3).unwrap_or(Vec3::X);
    Ok((mesh, axis))
}

fn v3(a: [f32; 3]) -> Vec3 {
    Vec3::from_array(a)
}

impl SceneFile {
    /// Builds the scene (validating every value).
    pub fn build(&self, base: &Path) -> Result<Scene> {
        self.build_reporting(base, &mut Vec::new())
    }

    /// [`SceneFile::build`], adding the files it reads (meshes, their material libraries,
    /// pattern textures) to `inputs`.
    pub fn build_reporting(&self, base: &Path, inputs: &mut Vec<PathBuf>) -> Result<Scene> {
        let c = &self.camera;
        let camera = Camera::look_at(
            v3(c.position),
            v3(c.look_at),
            v3(c.up),
            c.fov,
            c.width,
            c.height,
        )?;
        let mut b = SceneBuilder::new(camera);
        let settings = self.render.settings()?;
        crate::scene::check_camera_samples(c.width, c.height, settings.spp, "render.spp")?;
        *b.settings_mut() = settings;
        // Materials: bases first, so diffraction can refer to them.
        let mut ids: BTreeMap<&str, MaterialId> = BTreeMap::new();
        let known = || {
            self.materials
                .keys()
                .cloned()
                .collect::<Vec<_>>()
                .join(", ")
        };
        for (name, m) in &self.materials {
            if matches!(m, MaterialDesc::Diffraction { .. }) {
                continue;
            }
            let field = format!("materials.{name}");
            let mat = simple_material(m, &field)?;
            mat.validate(&field)?;
            ids.insert(name, b.material(mat)?);
        }
        for (name, m) in &self.materials {
            let MaterialDesc::Diffraction {
                base: base_name,
                pattern,
                scale,
                strength,
                inner,
                outer,
                channel_scales,
                pitch_um,
                wavelengths_nm,
                tracks_center,
                fresnel_radius_um,
                spectral_samples,
            } = m
            else {
                continue;
            };
            let field = format!("materials.{name}");
            let base_desc = self
                .materials
                .get(base_name)
                .ok_or_else(|| TraceError::Unknown {
                    field: format!("{field}.base"),
                    kind: "material",
                    name: base_name.clone(),
                    known: known(),
                })?;
            if !matches!(
                base_desc,
                MaterialDesc::Matte { .. } | MaterialDesc::Plastic { .. }
            ) {
                let kind = simple_material(base_desc, &format!("{field}.base"))
                    .map(|m| m.kind())
                    .unwrap_or("diffraction");
                return Err(TraceError::invalid(
                    format!("{field}.base"),
                    format!("\"{base_name}\" (a {kind} material)"),
                    "must name a matte or plastic material",
                ));
            }
            let base_mat = simple_material(base_desc, &format!("{field}.base"))?;
            check_diffraction(m, &field)?;
            let pattern_field = format!("{field}.pattern");
            if let PatternDesc::File(f) = pattern {
                inputs.push(base.join(f));
            }
            let texture = load_pattern(pattern, base, &pattern_field)?;
            let mut d = Diffraction::new(base_mat, Arc::new(texture), 1.0)?;
            d.scale = *scale;
            d.strength = *strength;
            if let Some(i) = inner {
                d.inner = *i;
            }
            if let Some(o) = outer {
                d.outer = *o;
            }
            d.channel_scales = v3(*channel_scales);
            let pitch = pitch_um.map(|p| p * 1e-6).or(pattern.implied_pitch());
            if let Some(pitch) = pitch {
                d.physical = Some(Box::new(PhysicalMapping {
                    pitch,
                    wavelengths: wavelengths_nm
                        .map(|w| v3(w) * 1e-9)
                        .unwrap_or(Vec3::new(645e-9, 526e-9, 444e-9)),
                    tracks_center: tracks_center.map(v3),
                    fresnel_radius: fresnel_radius_um.map(|a| a * 1e-6),
                    spectral: spectral_samples
                        .map(SpectralSamples::visible)
                        .transpose()
                        .map_err(|e| prefix(e, &field))?,
                }));
            } else if wavelengths_nm.is_some()
                || spectral_samples.is_some()
                || tracks_center.is_some()
                || fresnel_radius_um.is_some()
            {
                return Err(TraceError::invalid(
                    format!("{field}.pitch_um"),
                    "missing",
                    "wavelengths_nm, tracks_center and fresnel_radius_um need the physical \
                     mapping: give pitch_um or a grating/disc pattern",
                ));
            }
            let mat = Material::Diffraction(d);
            mat.validate(&field)?;
            ids.insert(name, b.material(mat)?);
        }
        let lookup = |name: &str, field: String| -> Result<MaterialId> {
            ids.get(name).copied().ok_or_else(|| TraceError::Unknown {
                field,
                kind: "material",
                name: name.into(),
                known: known(),
            })
        };
        // The builder's name of each shape and its key in the file.
        let mut names: Vec<(String, String)> = Vec::new();
        for (i, s) in self.shapes.iter().enumerate() {
            let field = format!("shapes[{}]", self.shape_index.get(i).copied().unwrap_or(i));
            let (shape, material, axis) = match s {
                ShapeDesc::Sphere {
                    center,
                    radius,
                    material,
                    axis,
                } => (
                    Primitive::Sphere {
                        center: v3(*center),
                        radius: *radius,
                    },
                    lookup(material, format!("{field}.material"))?,
                    axis.map(v3),
                ),
                ShapeDesc::Quad {
                    corner,
                    u,
                    v,
                    material,
                    axis,
                } => (
                    Primitive::Quad {
                        corner: v3(*corner),
                        u: v3(*u),
                        v: v3(*v),
                    },
                    lookup(material, format!("{field}.material"))?,
                    axis.map(v3),
                ),
                ShapeDesc::Plane {
                    point,
                    normal,
                    size,
                    material,
                } => {
                    let n = crate::error::direction(&format!("{field}.normal"), v3(*normal))?;
                    let size = crate::error::positive(&format!("{field}.size"), *size)?;
                    let (t, bt) = crate::ray::orthonormal_basis(n);
                    let (u, v) = (t * size, bt * size);
                    (
                        Primitive::Quad {
                            corner: v3(*point) - 0.5 * (u + v),
                            u,
                            v,
                        },
                        lookup(material, format!("{field}.material"))?,
                        None,
                    )
                }
                ShapeDesc::Mesh {
                    file,
                    material,
                    scale,
                    rotate,
                    translate,
                    smooth,
                    center,
                    axis,
                } => {
                    let (mut mesh, read) =
                        Mesh::load_obj_reporting(&base.join(file), &format!("{field}.file"))?;
                    inputs.extend(read);
                    if mesh.normals.is_none() && smooth.unwrap_or(true) {
                        mesh.compute_vertex_normals();
                    }
                    let placement = Placement {
                        material: material.clone(),
                        scale: Some(*scale),
                        rotate: *rotate,
                        translate: *translate,
                        center: *center,
                        axis: *axis,
                    };
                    let (mesh, axis) = place(mesh, &placement, &field)?;
                    (
                        Primitive::Mesh(mesh),
                        lookup(material, format!("{field}.material"))?,
                        Some(axis),
                    )
                }
            };
            let built = format!("shapes[{}]", b.shape_count());
            b.shape(shape, material, axis)
                .map_err(|e| rename_field(e, &built, &field))?;
            names.push((built, field));
        }
        for e in &self.extension_shapes {
            let field = format!("shapes[{}]", e.index);
            let (mesh, axis) = place(e.mesh.clone(), &e.placement, &field)?;
            let material = lookup(&e.placement.material, format!("{field}.material"))?;
            let built = format!("shapes[{}]", b.shape_count());
            b.shape(Primitive::Mesh(mesh), material, Some(axis))
                .map_err(|e| rename_field(e, &built, &field))?;
            names.push((built, field));
        }
        for (i, l) in self.lights.iter().enumerate() {
            let field = format!("lights[{i}]");
            let LightDesc::Point {
                position,
                intensity,
                polarization,
            } = l;
            let mut light =
                PointLight::new(v3(*position), v3(*intensity)).map_err(|e| prefix(e, &field))?;
            if let Some(p) = polarization {
                let pol = LinearPolarization::new(v3(p.axis.unwrap_or([1.0, 0.0, 0.0])), p.angle)
                    .map_err(|e| {
                    rename_field(e, "polarization", &format!("{field}.polarization"))
                })?;
                light = light.polarized(pol);
            }
            b.point_light(light);
        }
        b.build().map_err(|e| rename_fields(e, &names))
    }
}

impl RenderDesc {
    /// The settings, with defaults for missing values.
    pub fn settings(&self) -> Result<RenderSettings> {
        let mut s = RenderSettings::default();
        if let Some(i) = &self.integrator {
            s.integrator = match i.as_str() {
                "local" => IntegratorKind::Local,
                "whitted" => IntegratorKind::Whitted,
                other => {
                    return Err(TraceError::invalid(
                        "render.integrator",
                        other,
                        "must be \"local\" or \"whitted\"",
                    ));
                }
            };
        }
        if let Some(p) = &self.polarization {
            s.polarization = match p.as_str() {
                "auto" => PolarizationMode::Auto,
                "on" => PolarizationMode::On,
                "off" => PolarizationMode::Off,
                other => {
                    return Err(TraceError::invalid(
                        "render.polarization",
                        other,
                        "must be \"auto\", \"on\" or \"off\"",
                    ));
                }
            };
        }
        if let Some(d) = self.max_depth {
            s.max_depth = d;
        }
        if let Some(n) = self.spp {
            if n == 0 {
                return Err(TraceError::invalid("render.spp", n, "must be >= 1"));
            }
            s.spp = n;
        }
        if let Some(n) = self.area_samples {
            if n == 0 {
                return Err(TraceError::invalid(
                    "render.area_samples",
                    n,
                    "must be >= 1",
                ));
            }
            s.area_samples = n;
        }
        if let Some(b) = self.shadows {
            s.shadows = b;
        }
        if let Some(seed) = self.seed {
            s.seed = seed;
        }
        if let Some(bg) = self.background {
            s.background = crate::error::colour("render.background", v3(bg))?;
        }
        s.validate("render")?;
        Ok(s)
    }
}

fn prefix(e: TraceError, field: &str) -> TraceError {
    match e {
        TraceError::Invalid {
            field: f,
            value,
            rule,
        } => TraceError::Invalid {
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
fn rename_field(e: TraceError, from: &str, to: &str) -> TraceError {
    rename_fields(e, &[(from.to_string(), to.to_string())])
}

/// `e` with its field renamed by the first pair `(from, to)` of `names` that matches it.
fn rename_fields(e: TraceError, names: &[(String, String)]) -> TraceError {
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
        TraceError::Invalid { field, value, rule } => TraceError::Invalid {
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
fn within(field: &str, value: f32, lo: f32, hi: f32, why: &str) -> Result<()> {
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

/// The values of a diffraction material that are converted or divided before use,
/// checked with their keys so that none becomes 0, infinite or NaN on the way.
fn check_diffraction(m: &MaterialDesc, field: &str) -> Result<()> {
    let MaterialDesc::Diffraction {
        scale,
        strength,
        channel_scales,
        pitch_um,
        wavelengths_nm,
        fresnel_radius_um,
        ..
    } = m
    else {
        return Ok(());
    };
    let f = |key: &str| format!("{field}.{key}");
    within(&f("scale"), *scale, 1e-6, 1e6, "a pattern scale")?;
    within(&f("strength"), *strength, 0.0, 1e6, "a pattern strength")?;
    for (i, c) in channel_scales.iter().enumerate() {
        within(
            &format!("{}[{i}]", f("channel_scales")),
            *c,
            1e-6,
            1e6,
            "a scale",
        )?;
    }
    if let Some(p) = pitch_um {
        within(&f("pitch_um"), *p, 1e-3, 1e4, "a pixel pitch in µm")?;
    }
    if let Some(w) = wavelengths_nm {
        for (i, l) in w.iter().enumerate() {
            within(
                &format!("{}[{i}]", f("wavelengths_nm")),
                *l,
                100.0,
                1e4,
                "a wavelength in nm",
            )?;
        }
    }
    if let Some(a) = fresnel_radius_um {
        within(&f("fresnel_radius_um"), *a, 1e-3, 1e6, "a radius in µm")?;
    }
    Ok(())
}

fn simple_material(m: &MaterialDesc, field: &str) -> Result<Material> {
    Ok(match m {
        MaterialDesc::Matte { albedo } => Material::Matte {
            albedo: v3(*albedo),
        },
        MaterialDesc::Plastic {
            diffuse,
            specular,
            exponent,
        } => Material::Plastic {
            diffuse: v3(*diffuse),
            specular: v3(*specular),
            exponent: *exponent,
        },
        MaterialDesc::Conductor { eta, k } => Material::Conductor {
            eta: v3(*eta),
            k: v3(*k),
        },
        MaterialDesc::Mirror { reflectance } => Material::Mirror {
            reflectance: v3(*reflectance),
        },
        MaterialDesc::Glass { ior, color } => Material::Glass {
            ior: *ior,
            color: v3(*color),
        },
        MaterialDesc::Polarizer {
            angle,
            channels,
            transmittance,
        } => {
            let mask = match channels {
                None => [true; 3],
                Some(c) => {
                    if c.is_empty() || !c.chars().all(|ch| "rgb".contains(ch)) {
                        return Err(TraceError::invalid(
                            format!("{field}.channels"),
                            c,
                            "must be a non-empty subset of \"rgb\"",
                        ));
                    }
                    [c.contains('r'), c.contains('g'), c.contains('b')]
                }
            };
            Material::Polarizer {
                angle_deg: *angle,
                mask,
                transmittance: *transmittance,
            }
        }
        MaterialDesc::Emissive {
            radiance,
            polarization: None,
        } => Material::Emissive {
            radiance: v3(*radiance),
        },
        MaterialDesc::Emissive {
            radiance,
            polarization: Some(p),
        } => Material::PolarizedEmissive {
            radiance: v3(*radiance),
            angle_deg: p.angle,
        },
        MaterialDesc::Retarder { angle, retardance } => Material::Retarder {
            angle_deg: *angle,
            retardance_deg: *retardance,
        },
        MaterialDesc::Diattenuator { angle, t_x, t_y } => Material::Diattenuator {
            angle_deg: *angle,
            t_x: *t_x,
            t_y: *t_y,
        },
        MaterialDesc::WireGrid { angle } => Material::WireGrid { angle_deg: *angle },
        MaterialDesc::Diffraction { .. } => {
            return Err(TraceError::invalid(
                field,
                "diffraction",
                "cannot be used here",
            ));
        }
    })
}

/// Makes the pattern texture of a [`PatternDesc`].
pub fn load_pattern(p: &PatternDesc, base: &Path, field: &str) -> Result<PatternTexture> {
    match p {
        PatternDesc::File(f) => Ok(PatternTexture::load(&base.join(f), field)?.normalized()),
        PatternDesc::Airy { airy, size } => {
            let n = check_size(size.unwrap_or(256), field)?;
            within_texels(&format!("{field}.airy"), *airy, n)?;
            airy_pattern(n, *airy, field)
        }
        PatternDesc::Grating {
            grating,
            size,
            duty,
            width,
        } => {
            within(
                &format!("{field}.grating"),
                *grating,
                0.016,
                1e5,
                "a period in µm",
            )?;
            grating_pattern(
                size.unwrap_or(1024),
                duty.unwrap_or(0.3),
                width.unwrap_or(1.5),
                field,
            )
        }
        PatternDesc::Disc { disc, size } => {
            within(
                &format!("{field}.disc"),
                *disc,
                0.01,
                1e5,
                "a diameter in µm",
            )?;
            airy_pattern(size.unwrap_or(1024), DISC_RING, field)
        }
        PatternDesc::Gaussian { gaussian, size } => {
            let n = check_size(size.unwrap_or(256), field)?;
            within_texels(&format!("{field}.gaussian"), *gaussian, n)?;
            let s = gaussian * n as f32;
            PatternTexture::from_fn(n, n, |x, y| {
                Vec3::splat((-(x * x + y * y) / (2.0 * s * s)).exp())
            })
        }
    }
}

/// A length in texture widths that is at least half a texel of an `n`-texel texture (so
/// that the pattern is sampled, and nothing divides by zero) and at most 10⁶ widths.
fn within_texels(field: &str, value: f32, n: usize) -> Result<()> {
    within(
        field,
        value,
        0.5 / n as f32,
        1e6,
        &format!("in texture widths: at least half a texel of the {n}-texel texture"),
    )
}

fn check_size(n: usize, field: &str) -> Result<usize> {
    if (2..=8192).contains(&n) {
        Ok(n)
    } else {
        Err(TraceError::invalid(
            format!("{field}.size"),
            n,
            "must be between 2 and 8192",
        ))
    }
}

/// The far-field intensity of a line grating sampled with 16 aperture pixels per period
/// (so with pitch p = d/16 its order m sits at m·size/16 texels, sin θ = m λ/d), its lines
/// along the texture's v axis: orders m = ±1, ±2, … up to the texture's edge with the
/// weights of a rectangular profile of open fraction `duty`,
/// (sinc(π m duty)/sinc(π duty))² (1 for the first order), each a Gaussian of `width`
/// texels in both directions (a finite coherent patch). The zero order, the specular
/// reflection, is left to the base material. White, corner-centred, `size × size`.
pub fn grating_pattern(size: usize, duty: f32, width: f32, field: &str) -> Result<PatternTexture> {
    let n = check_size(size, field)?;
    if !(duty > 0.0 && duty < 1.0) {
        return Err(TraceError::invalid(
            format!("{field}.duty"),
            duty,
            "must lie in (0, 1)",
        ));
    }
    within(
        &format!("{field}.width"),
        width,
        0.1,
        n as f32,
        "a width in texels",
    )?;
    let spacing = n as f32 / GRATING_PIXELS;
    let sinc = |x: f32| if x.abs() < 1e-6 { 1.0 } else { x.sin() / x };
    let first = sinc(PI * duty);
    let orders = ((n as f32 / 2.0) / spacing).floor() as i32;
    let weights: Vec<(f32, f32)> = (1..=orders)
        .map(|m| {
            let w = sinc(PI * m as f32 * duty) / first;
            (m as f32 * spacing, w * w)
        })
        .collect();
    let s2 = 2.0 * width * width;
    PatternTexture::from_fn(n, n, |x, y| {
        let across = (-(y * y) / s2).exp();
        if across < 1e-6 {
            return Vec3::ZERO;
        }
        let along: f32 = weights
            .iter()
            .map(|&(k, w)| w * ((-(x - k) * (x - k) / s2).exp() + (-(x + k) * (x + k) / s2).exp()))
            .sum();
        Vec3::splat(along * across)
    })
}

/// An Airy pattern `(2J₁(x)/x)²`, white, with the first dark ring (x = 3.8317, theory §6)
/// at `ring` texture widths from the centre, corner-centred, `size × size` texels.
pub fn airy_pattern(size: usize, ring: f32, field: &str) -> Result<PatternTexture> {
    let n = check_size(size, field)?;
    let k = 3.831_706 / (ring * n as f32);
    PatternTexture::from_fn(n, n, |x, y| {
        let r = (x * x + y * y).sqrt() * k;
        let a = if r < 1e-6 {
            1.0
        } else {
            2.0 * bessel_j1(r) / r
        };
        Vec3::splat(a * a)
    })
}

/// J₁(x) by the trapezoidal rule on Bessel's integral (1/π)∫₀^π cos(τ − x sin τ) dτ,
/// which converges geometrically for this periodic integrand (64 nodes: ~1e-7 for x < 40).
pub fn bessel_j1(x: f32) -> f32 {
    let n = 64;
    let h = std::f64::consts::PI / n as f64;
    let x = x as f64;
    let mut s = 0.0;
    for i in 0..=n {
        let tau = i as f64 * h;
        let w = if i == 0 || i == n { 0.5 } else { 1.0 };
        s += w * (tau - x * tau.sin()).cos();
    }
    (s * h / std::f64::consts::PI) as f32
}
