//! [`SceneFile::build`]: the read file into a [`Scene`], section by section (camera and
//! settings, materials, shapes, lights), each section's values validated as they are
//! added.

use super::*;

/// The material names of the file, for errors that name an unknown one.
fn known(file: &SceneFile) -> String {
    file.materials
        .keys()
        .cloned()
        .collect::<Vec<_>>()
        .join(", ")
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
        let ids = self.add_materials(&mut b, base, inputs)?;
        let lookup = |name: &str, field: String| -> Result<MaterialId> {
            ids.get(name).copied().ok_or_else(|| TraceError::Unknown {
                field,
                kind: "material",
                name: name.into(),
                known: known(self),
            })
        };
        // The builder's name of each shape and its key in the file.
        let mut names: Vec<(String, String)> = Vec::new();
        for (i, s) in self.shapes.iter().enumerate() {
            let field = format!("shapes[{}]", self.shape_index.get(i).copied().unwrap_or(i));
            let (shape, material, axis) = shape_of(s, &field, &lookup, base, inputs)?;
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
            b.point_light(point_light(l, &format!("lights[{i}]"))?);
        }
        b.build().map_err(|e| rename_fields(e, &names))
    }

    /// Adds the materials to `b`, bases first so that diffraction can refer to them, and
    /// returns their handles by name.
    fn add_materials(
        &self,
        b: &mut SceneBuilder,
        base: &Path,
        inputs: &mut Vec<PathBuf>,
    ) -> Result<BTreeMap<&str, MaterialId>> {
        let mut ids: BTreeMap<&str, MaterialId> = BTreeMap::new();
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
            if !matches!(m, MaterialDesc::Diffraction { .. }) {
                continue;
            }
            let field = format!("materials.{name}");
            let mat = Material::Diffraction(self.diffraction(name, m, base, inputs)?);
            mat.validate(&field)?;
            ids.insert(name, b.material(mat)?);
        }
        Ok(ids)
    }

    /// The diffraction material `[materials.NAME]` `m` over its base, its pattern read
    /// (a pattern file joins `inputs`).
    fn diffraction(
        &self,
        name: &str,
        m: &MaterialDesc,
        base: &Path,
        inputs: &mut Vec<PathBuf>,
    ) -> Result<Diffraction> {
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
            tracks_centre,
            fresnel_radius_um,
            spectral_samples,
        } = m
        else {
            unreachable!("called for diffraction materials only")
        };
        let field = format!("materials.{name}");
        let base_desc = self
            .materials
            .get(base_name)
            .ok_or_else(|| TraceError::Unknown {
                field: format!("{field}.base"),
                kind: "material",
                name: base_name.clone(),
                known: known(self),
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
                tracks_centre: tracks_centre.map(v3),
                fresnel_radius: fresnel_radius_um.map(|a| a * 1e-6),
                spectral: spectral_samples
                    .map(SpectralSamples::visible)
                    .transpose()
                    .map_err(|e| prefix(e, &field))?,
            }));
        } else if wavelengths_nm.is_some()
            || spectral_samples.is_some()
            || tracks_centre.is_some()
            || fresnel_radius_um.is_some()
        {
            return Err(TraceError::invalid(
                format!("{field}.pitch_um"),
                "missing",
                "wavelengths_nm, tracks_centre and fresnel_radius_um need the physical \
                 mapping: give pitch_um or a grating/disc pattern",
            ));
        }
        Ok(d)
    }
}

/// The primitive, material and axis of `[[shapes]]` entry `s` at `field`; a mesh's files
/// join `inputs`.
fn shape_of(
    s: &ShapeDesc,
    field: &str,
    lookup: &impl Fn(&str, String) -> Result<MaterialId>,
    base: &Path,
    inputs: &mut Vec<PathBuf>,
) -> Result<(Primitive, MaterialId, Option<Vec3>)> {
    let shape = match s {
        ShapeDesc::Sphere {
            centre,
            radius,
            material,
            axis,
        } => (
            Primitive::Sphere {
                centre: v3(*centre),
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
            centre,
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
                centre: *centre,
                axis: *axis,
            };
            let (mesh, axis) = place(mesh, &placement, field)?;
            (
                Primitive::Mesh(mesh),
                lookup(material, format!("{field}.material"))?,
                Some(axis),
            )
        }
    };
    Ok(shape)
}

/// The point light of `[[lights]]` entry `l` at `field`.
fn point_light(l: &LightDesc, field: &str) -> Result<PointLight> {
    let LightDesc::Point {
        position,
        intensity,
        polarization,
    } = l;
    let mut light = PointLight::new(v3(*position), v3(*intensity)).map_err(|e| prefix(e, field))?;
    if let Some(p) = polarization {
        let pol = LinearPolarization::new(v3(p.axis.unwrap_or([1.0, 0.0, 0.0])), p.angle)
            .map_err(|e| rename_field(e, "polarization", &format!("{field}.polarization")))?;
        light = light.polarized(pol);
    }
    Ok(light)
}
