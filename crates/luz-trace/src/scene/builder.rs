//! [`SceneBuilder`]: materials, shapes and lights validated as they are added, then the
//! BVH built over them.

use super::*;
use crate::shape::{Parts, ShapeUse};

impl SceneBuilder {
    /// An empty scene seen by `camera`.
    pub fn new(camera: Camera) -> Self {
        SceneBuilder {
            camera,
            settings: RenderSettings::default(),
            materials: Vec::new(),
            shapes: Vec::new(),
            point_lights: Vec::new(),
        }
    }

    /// Replaces the settings.
    pub fn settings(mut self, settings: RenderSettings) -> Self {
        self.settings = settings;
        self
    }

    /// Mutable access to the settings.
    pub fn settings_mut(&mut self) -> &mut RenderSettings {
        &mut self.settings
    }

    /// Adds a material (validated) and returns its handle.
    pub fn material(&mut self, m: Material) -> Result<MaterialId> {
        m.validate(&format!("materials[{}]", self.materials.len()))?;
        self.materials.push(m);
        Ok(MaterialId(self.materials.len() as u32 - 1))
    }

    /// The number of shapes added so far (the next shape is `shapes[shape_count]` in
    /// errors).
    pub fn shape_count(&self) -> usize {
        self.shapes.len()
    }

    /// Adds a shape made of material `m`; `axis` overrides the object's reference axis
    /// (default: a quad's `u` edge, else world x).
    pub fn shape(&mut self, shape: Primitive, m: MaterialId, axis: Option<Vec3>) -> Result<()> {
        let field = format!("shapes[{}]", self.shapes.len());
        if m.0 as usize >= self.materials.len() {
            return Err(TraceError::invalid(
                format!("{field}.material"),
                m.0,
                "must be a material added to this builder",
            ));
        }
        match &shape {
            Primitive::Sphere { centre, radius } => {
                finite(&format!("{field}.centre"), *centre)?;
                positive(&format!("{field}.radius"), *radius)?;
                within_extent(&format!("{field}.centre"), centre.abs().max_element())?;
                within_extent(&format!("{field}.radius"), *radius)?;
            }
            Primitive::Quad { corner, u, v } => {
                finite(&format!("{field}.corner"), *corner)?;
                finite(&format!("{field}.u"), *u)?;
                finite(&format!("{field}.v"), *v)?;
                let reach = corner.abs() + u.abs() + v.abs();
                within_extent(&format!("{field}.corner/u/v"), reach.max_element())?;
                if u.cross(*v).length_squared() < 1e-20 {
                    return Err(TraceError::invalid(
                        format!("{field}.u/v"),
                        format!("{u:?}, {v:?}"),
                        "edges must span a parallelogram (not parallel, not zero)",
                    ));
                }
            }
            Primitive::Mesh(mesh) => {
                mesh.validate(&field)?;
                let reach = mesh
                    .positions
                    .iter()
                    .fold(0.0f32, |m, p| m.max(p.abs().max_element()));
                within_extent(&format!("{field}.positions"), reach)?;
            }
        }
        let axis = match axis {
            Some(a) => Some(direction(&format!("{field}.axis"), a)?),
            None => None,
        };
        self.shapes.push((shape, m.0, axis));
        Ok(())
    }

    /// Adds a point light.
    pub fn point_light(&mut self, l: PointLight) {
        self.point_lights.push(l);
    }

    /// Builds the BVH and the light list.
    pub fn build(self) -> Result<Scene> {
        self.settings.validate("render")?;
        check_camera_samples(
            self.camera.width,
            self.camera.height,
            self.settings.spp,
            "render.spp",
        )?;
        let mut parts = Parts::default();
        for (i, (shape, material, axis)) in self.shapes.into_iter().enumerate() {
            let (emissive, polarization) = match &self.materials[material as usize] {
                Material::Emissive { radiance } => (Some(*radiance), None),
                Material::PolarizedEmissive {
                    radiance,
                    angle_deg,
                } => (Some(*radiance), Some(*angle_deg)),
                _ => (None, None),
            };
            let usage = ShapeUse {
                object: i as u32,
                material,
                axis,
                emissive,
                polarization,
            };
            shape.add_to(&mut parts, &usage)?;
        }
        let Parts {
            objects,
            meshes,
            leaves: mut prims,
            quads,
            area_lights,
        } = parts;
        let bvh = if prims.is_empty() {
            CwBvh::default()
        } else {
            let aabbs: Vec<Aabb> = prims.iter().map(|p| p.aabb(&quads)).collect();
            let bvh = build_cwbvh(
                &aabbs,
                BvhBuildParams::medium_build(),
                &mut Duration::default(),
            );
            prims = bvh
                .primitive_indices
                .iter()
                .map(|&i| prims[i as usize])
                .collect();
            bvh
        };
        let has_filters = objects
            .iter()
            .any(|o| self.materials[o.material as usize].is_filter());
        let mut filters = Vec::new();
        let mut filter_of_object = vec![u32::MAX; objects.len()];
        for (i, o) in objects.iter().enumerate() {
            let m = &self.materials[o.material as usize];
            let (angle_deg, mask, transmittance) = match *m {
                Material::Polarizer {
                    angle_deg,
                    mask,
                    transmittance,
                } => (angle_deg, mask, transmittance),
                Material::Retarder { angle_deg, .. } | Material::Diattenuator { angle_deg, .. } => {
                    (angle_deg, [true; 3], 1.0)
                }
                _ => continue,
            };
            let (sin, cos) = angle_deg.to_radians().sin_cos();
            filter_of_object[i] = filters.len() as u32;
            filters.push(Filter {
                axis: o.axis,
                cos,
                sin,
                mask,
                transmittance,
                element: m.element_matrix(),
            });
        }
        let prim_filter = prims
            .iter()
            .map(|p| filter_of_object[p.object() as usize])
            .collect();
        let lanes = TriangleLanes::new(&bvh, prims.len(), |i| match prims[i] {
            Leaf::Tri { v0, e1, e2, .. } => Some((v0, e1, e2)),
            _ => None,
        });
        Ok(Scene {
            camera: self.camera,
            settings: self.settings,
            materials: self.materials,
            objects,
            meshes,
            prims,
            lanes,
            quads,
            bvh,
            point_lights: self.point_lights,
            area_lights,
            has_filters,
            prim_filter,
            filters,
            wide: wide_node_test(),
        })
    }
}
