//! [`SceneBuilder`]: materials, shapes and lights validated as they are added, then the
//! BVH built over them.

use super::*;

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
            Primitive::Sphere { center, radius } => {
                finite(&format!("{field}.center"), *center)?;
                positive(&format!("{field}.radius"), *radius)?;
                within_extent(&format!("{field}.center"), center.abs().max_element())?;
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
        let mut objects = Vec::new();
        let mut meshes = Vec::new();
        let mut prims = Vec::new();
        let mut quads = Vec::new();
        let mut area_lights = Vec::new();
        for (i, (shape, material, axis)) in self.shapes.into_iter().enumerate() {
            let object = i as u32;
            let (emissive, polarization) = match &self.materials[material as usize] {
                Material::Emissive { radiance } => (Some(*radiance), None),
                Material::PolarizedEmissive {
                    radiance,
                    angle_deg,
                } => (Some(*radiance), Some(*angle_deg)),
                _ => (None, None),
            };
            match shape {
                Primitive::Sphere { center, radius } => {
                    prims.push(Prim::Sphere {
                        center: center.into(),
                        radius,
                        object,
                    });
                    objects.push(Object {
                        material,
                        axis: axis.unwrap_or(Vec3::X),
                        mesh: None,
                    });
                    if let Some(radiance) = emissive {
                        area_lights.push(AreaLight {
                            emitter: Emitter::Sphere { center, radius },
                            radiance,
                            object,
                            polarization: polarization.map(|angle_deg| LinearPolarization {
                                axis: axis.unwrap_or(Vec3::X),
                                angle_deg,
                            }),
                        });
                    }
                }
                Primitive::Quad { corner, u, v } => {
                    prims.push(Prim::Quad {
                        quad: quads.len() as u32,
                        object,
                    });
                    let geometry = QuadGeometry::new(corner, u, v);
                    quads.push(Quad {
                        u: u.into(),
                        v: v.into(),
                        geometry,
                        normal: Vec3::from(geometry.n).normalize(),
                    });
                    objects.push(Object {
                        material,
                        axis: axis.unwrap_or(u.normalize()),
                        mesh: None,
                    });
                    if let Some(radiance) = emissive {
                        area_lights.push(AreaLight {
                            emitter: Emitter::Quad { corner, u, v },
                            radiance,
                            object,
                            polarization: polarization.map(|angle_deg| LinearPolarization {
                                axis: axis.unwrap_or(u.normalize()),
                                angle_deg,
                            }),
                        });
                    }
                }
                Primitive::Mesh(mesh) => {
                    if emissive.is_some() {
                        return Err(TraceError::invalid(
                            format!("shapes[{i}].material"),
                            "emissive",
                            "meshes cannot be emitters (use quads or spheres)",
                        ));
                    }
                    let mesh_id = meshes.len() as u32;
                    let p = &mesh.positions;
                    let mut faces = Vec::with_capacity(mesh.triangles.len() + 2 * mesh.quads.len());
                    let mut push_tri =
                        |a: u32, b: u32, c: u32, idx: [u32; 4], kind: u8, prims: &mut Vec<Prim>| {
                            let v0 = p[a as usize];
                            let e1 = p[b as usize] - v0;
                            let e2 = p[c as usize] - v0;
                            if e1.cross(e2).length_squared() == 0.0 {
                                return;
                            }
                            prims.push(Prim::Tri {
                                v0: v0.into(),
                                e1: e1.into(),
                                e2: e2.into(),
                                object,
                                face: faces.len() as u32,
                            });
                            faces.push((idx, kind));
                        };
                    for t in &mesh.triangles {
                        push_tri(t[0], t[1], t[2], [t[0], t[1], t[2], 0], 0, &mut prims);
                    }
                    for q in &mesh.quads {
                        push_tri(q[0], q[1], q[2], *q, 1, &mut prims);
                        push_tri(q[0], q[2], q[3], *q, 2, &mut prims);
                    }
                    let (heights, skip) = match &mesh.normals {
                        Some(n) => {
                            envelope_heights(&mesh.positions, n, &mesh.triangles, &mesh.quads)
                        }
                        None => (Vec::new(), 0.0),
                    };
                    let orientation = mesh.normals.as_ref().map_or(1.0, |n| {
                        normal_orientation(&mesh.positions, n, &mesh.triangles, &mesh.quads)
                    });
                    // Heights are per side of the file's normals; the shading turns the normals by
                    // `orientation`, so the sides swap with it.
                    let heights = if orientation < 0.0 {
                        heights.into_iter().map(|[a, b]| [b, a]).collect()
                    } else {
                        heights
                    };
                    meshes.push(MeshData {
                        heights,
                        skip,
                        orientation,
                        positions: if mesh.normals.is_some() && !mesh.quads.is_empty() {
                            mesh.positions.clone()
                        } else {
                            Vec::new()
                        },
                        normals: mesh.normals,
                        faces,
                    });
                    objects.push(Object {
                        material,
                        axis: axis.unwrap_or(Vec3::X),
                        mesh: Some(mesh_id),
                    });
                }
            }
        }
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
            Prim::Tri { v0, e1, e2, .. } => Some((v0, e1, e2)),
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
