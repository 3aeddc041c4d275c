//! `[[shapes]]`: spheres, quads, planes, meshes, and shapes other crates read
//! ([`ShapeExtension`]), with their placement.

use super::*;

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
    pub centre: Option<bool>,
    /// Reference axis in object space (default x), rotated with the object.
    pub axis: Option<[f32; 3]>,
}

impl Placement {
    /// The fields of a `[[shapes]]` entry that [`Placement`] holds.
    pub const FIELDS: [&'static str; 6] =
        ["material", "scale", "rotate", "translate", "centre", "axis"];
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

/// `[[shapes]]`.
#[derive(Debug, Clone)]
pub enum ShapeDesc {
    /// Sphere.
    Sphere {
        /// Centre.
        centre: [f32; 3],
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
        centre: Option<bool>,
        /// Reference axis in object space (default x), rotated with the object.
        axis: Option<[f32; 3]>,
    },
}

impl Placement {
    pub(super) fn read(mut k: Keys) -> Result<Self> {
        let d = Placement {
            material: k.require("material")?,
            scale: k.get("scale")?,
            rotate: k.get("rotate")?,
            translate: k.get("translate")?,
            centre: k.get("centre")?,
            axis: k.get("axis")?,
        };
        k.finish()?;
        Ok(d)
    }
}

/// The shape types luz-trace knows, as `type` names them.
pub(super) const SHAPES: [&str; 4] = ["sphere", "quad", "plane", "mesh"];

impl ShapeDesc {
    pub(super) fn read(
        kind: &str,
        mut k: Keys,
        extensions: &[&dyn ShapeExtension],
    ) -> Result<Self> {
        let d = match kind {
            "sphere" => ShapeDesc::Sphere {
                centre: k.require("centre")?,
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
                centre: k.get("centre")?,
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

/// Places `mesh` as `p` says (scale, rotation, translation, centring) and returns it with
/// its world reference axis.
pub(super) fn place(mut mesh: Mesh, p: &Placement, field: &str) -> Result<(Mesh, Vec3)> {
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
    if p.centre.unwrap_or(false) {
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
