//! Polygon meshes: triangles and quads with optional per-vertex normals, from OBJ files
//! (`tobj`) or handed over in memory (e.g. a tracked voxel surface with GMAN normals).
//!
//! Quads are rendered as two triangles `(0,1,2)` and `(0,2,3)`, but shaded with the
//! **bilinear** interpolation of the four vertex normals: the hit point's barycentrics in
//! either half are mapped to the quad's `(s, t)` coordinates (exact for parallelograms such
//! as voxel surfels), so the split diagonal leaves no shading seam.

use crate::error::{Result, TraceError};
use glam::{Mat4, Vec3};
use std::path::{Path, PathBuf};

/// The longest material library (`mtllib`) an OBJ file may name, in bytes (16 MiB).
pub const MAX_MTL_BYTES: u64 = 16 << 20;

/// A mesh of triangles and quads over shared vertices.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Optional unit vertex normals, one per position (Phong shading); faceted if `None`.
    pub normals: Option<Vec<Vec3>>,
    /// Triangles as vertex indices, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
    /// Quads as vertex indices, counter-clockwise seen from outside.
    pub quads: Vec<[u32; 4]>,
}

impl Mesh {
    /// A mesh of triangles and quads; checks indices and normals.
    pub fn new(
        positions: Vec<Vec3>,
        normals: Option<Vec<Vec3>>,
        triangles: Vec<[u32; 3]>,
        quads: Vec<[u32; 4]>,
    ) -> Result<Self> {
        let m = Mesh {
            positions,
            normals,
            triangles,
            quads,
        };
        m.validate("mesh")?;
        Ok(m)
    }

    /// Checks indices, finiteness and the normal count; `field` names the mesh in errors.
    pub fn validate(&self, field: &str) -> Result<()> {
        let n = self.positions.len();
        if let Some(p) = self.positions.iter().position(|p| !p.is_finite()) {
            return Err(TraceError::invalid(
                format!("{field}.positions[{p}]"),
                format!("{:?}", self.positions[p]),
                "must be finite",
            ));
        }
        if let Some(normals) = &self.normals {
            if normals.len() != n {
                return Err(TraceError::invalid(
                    format!("{field}.normals"),
                    format!("{} normals", normals.len()),
                    &format!("needs one per vertex ({n})"),
                ));
            }
            if let Some(i) = normals.iter().position(|v| !v.is_finite()) {
                return Err(TraceError::invalid(
                    format!("{field}.normals[{i}]"),
                    format!("{:?}", normals[i]),
                    "must be finite",
                ));
            }
        }
        let bad = |i: &u32| *i as usize >= n;
        if let Some(f) = self.triangles.iter().position(|t| t.iter().any(bad)) {
            return Err(TraceError::invalid(
                format!("{field}.triangles[{f}]"),
                format!("{:?}", self.triangles[f]),
                &format!("vertex indices must be < {n}"),
            ));
        }
        if let Some(f) = self.quads.iter().position(|q| q.iter().any(bad)) {
            return Err(TraceError::invalid(
                format!("{field}.quads[{f}]"),
                format!("{:?}", self.quads[f]),
                &format!("vertex indices must be < {n}"),
            ));
        }
        Ok(())
    }

    /// Loads every object of an OBJ file into one mesh (triangulated, single index);
    /// vertex normals are kept when the file has them. `field` names the file in errors.
    pub fn load_obj(path: &Path, field: &str) -> Result<Self> {
        Ok(Mesh::load_obj_reporting(path, field)?.0)
    }

    /// [`Mesh::load_obj`], and the files it read: the OBJ file and the material libraries
    /// (`mtllib`) it names that exist. Every file is read through luz-io's readers: a
    /// FIFO, a device or a directory is refused at once, the OBJ text is bounded by the
    /// memory as it is read, and each material library by [`MAX_MTL_BYTES`].
    pub fn load_obj_reporting(path: &Path, field: &str) -> Result<(Self, Vec<PathBuf>)> {
        let mesh_error = |message: String| TraceError::Mesh {
            field: field.into(),
            path: path.into(),
            message,
        };
        let bytes = luz_io::read(path).map_err(|e| TraceError::read(field, path, e))?;
        // The parsed mesh takes about as many bytes again as the text (f32 per number,
        // u32 per index, plus the normals it may compute): refuse a file the memory
        // cannot hold.
        luz_io::check_memory(
            &format!("{field}: mesh {}", path.display()),
            (bytes.len() as u64).saturating_mul(3),
        )
        .map_err(|e| mesh_error(e.to_string()))?;
        let opts = tobj::LoadOptions {
            single_index: true,
            triangulate: true,
            ignore_points: true,
            ignore_lines: true,
        };
        let dir = path.parent().unwrap_or(Path::new("."));
        let read = std::cell::RefCell::new(vec![path.to_path_buf()]);
        let failed = std::cell::RefCell::new(None);
        let loaded = tobj::load_obj_buf(&mut &bytes[..], &opts, |name| {
            let lib = dir.join(name);
            match luz_io::read_limited(&lib, MAX_MTL_BYTES) {
                Ok(text) => {
                    read.borrow_mut().push(lib);
                    tobj::load_mtl_buf(&mut &text[..])
                }
                // Materials are not used: a library that is not there is no error.
                Err(e) if e.kind() == Some(std::io::ErrorKind::NotFound) => {
                    Err(tobj::LoadError::OpenFileFailed)
                }
                Err(e) => {
                    let named = format!("{field} (mtllib {})", name.display());
                    failed
                        .borrow_mut()
                        .get_or_insert(TraceError::read(named, &lib, e));
                    Err(tobj::LoadError::OpenFileFailed)
                }
            }
        });
        if let Some(e) = failed.into_inner() {
            return Err(e);
        }
        let (models, _materials) = loaded.map_err(|e| mesh_error(e.to_string()))?;
        let mut mesh = Mesh::default();
        let mut all_normals = true;
        let mut normals = Vec::new();
        for m in &models {
            let base = mesh.positions.len() as u32;
            let m = &m.mesh;
            mesh.positions.extend(
                m.positions
                    .chunks_exact(3)
                    .map(|p| Vec3::new(p[0], p[1], p[2])),
            );
            if m.normals.len() == m.positions.len() {
                normals.extend(
                    m.normals
                        .chunks_exact(3)
                        .map(|p| Vec3::new(p[0], p[1], p[2]).normalize_or_zero()),
                );
            } else {
                all_normals = false;
            }
            mesh.triangles.extend(
                m.indices
                    .chunks_exact(3)
                    .map(|t| [t[0] + base, t[1] + base, t[2] + base]),
            );
        }
        if mesh.triangles.is_empty() {
            return Err(mesh_error("the file holds no faces".into()));
        }
        if all_normals && !normals.is_empty() {
            mesh.normals = Some(normals);
        }
        mesh.validate(field)?;
        Ok((mesh, read.into_inner()))
    }

    /// Replaces the normals by area-weighted averages of the adjacent face normals
    /// (smooth shading for meshes that come without normals).
    pub fn compute_vertex_normals(&mut self) {
        let mut acc = vec![Vec3::ZERO; self.positions.len()];
        let p = &self.positions;
        for t in &self.triangles {
            let n =
                (p[t[1] as usize] - p[t[0] as usize]).cross(p[t[2] as usize] - p[t[0] as usize]);
            for &i in t {
                acc[i as usize] += n;
            }
        }
        for q in &self.quads {
            let n =
                (p[q[2] as usize] - p[q[0] as usize]).cross(p[q[3] as usize] - p[q[1] as usize]);
            for &i in q {
                acc[i as usize] += n;
            }
        }
        self.normals = Some(acc.into_iter().map(|n| n.normalize_or_zero()).collect());
    }

    /// Applies an affine transform to positions (and its inverse transpose to normals).
    pub fn transform(&mut self, m: Mat4) {
        for p in &mut self.positions {
            *p = m.transform_point3(*p);
        }
        if let Some(ns) = &mut self.normals {
            let nm = m.inverse().transpose();
            for n in ns {
                *n = nm.transform_vector3(*n).normalize_or_zero();
            }
        }
    }

    /// Axis-aligned bounds `(min, max)` of the vertices.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.positions.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(*p), hi.max(*p)),
        )
    }
}

/// Bilinear weights `(w0, w1, w2, w3)` of the quad corners for a hit with barycentrics
/// `(b1, b2)` in the first half `(0,1,2)` or the second half `(0,2,3)` of the quad.
pub fn quad_weights(b1: f32, b2: f32, second_half: bool) -> [f32; 4] {
    // Parallelogram p = v0 + s(v1 − v0) + t(v3 − v0), with v2 = v1 + v3 − v0.
    let (s, t) = if second_half {
        (b1, b1 + b2)
    } else {
        (b1 + b2, b2)
    };
    [(1.0 - s) * (1.0 - t), s * (1.0 - t), s * t, (1.0 - s) * t]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quad_weights_reproduce_points_in_both_halves() {
        let v = [
            Vec3::ZERO,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(2.5, 1.0, 0.0),
            Vec3::new(0.5, 1.0, 0.0),
        ];
        for (b1, b2, second) in [
            (0.2, 0.3, false),
            (0.6, 0.1, false),
            (0.3, 0.4, true),
            (0.1, 0.8, true),
        ] {
            let p = if second {
                v[0] + b1 * (v[2] - v[0]) + b2 * (v[3] - v[0])
            } else {
                v[0] + b1 * (v[1] - v[0]) + b2 * (v[2] - v[0])
            };
            let w = quad_weights(b1, b2, second);
            let q: Vec3 = (0..4).map(|i| w[i] * v[i]).sum();
            assert!((p - q).length() < 1e-6, "{p:?} vs {q:?}");
            assert!((w.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn bunny_loads_with_its_stated_counts() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/bunny.obj");
        let m = Mesh::load_obj(&path, "shapes[0].file").unwrap();
        assert_eq!(m.triangles.len(), 3674);
        assert_eq!(m.positions.len(), 1839);
    }

    #[test]
    fn missing_obj_names_field_and_path() {
        let e = Mesh::load_obj(Path::new("nope/missing.obj"), "shapes[3].file").unwrap_err();
        let s = e.to_string();
        assert!(
            s.contains("shapes[3].file") && s.contains("missing.obj"),
            "{s}"
        );
    }

    #[test]
    fn bad_indices_are_rejected() {
        let e = Mesh::new(vec![Vec3::ZERO; 3], None, vec![[0, 1, 3]], vec![]).unwrap_err();
        assert!(e.to_string().contains("mesh.triangles[0]"));
        let e = Mesh::new(
            vec![Vec3::ZERO; 3],
            Some(vec![Vec3::Z; 2]),
            vec![[0, 1, 2]],
            vec![],
        )
        .unwrap_err();
        assert!(e.to_string().contains("mesh.normals"));
    }

    #[test]
    fn vertex_normals_of_a_flat_quad_point_up() {
        let mut m = Mesh::new(
            vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y],
            None,
            vec![],
            vec![[0, 1, 2, 3]],
        )
        .unwrap();
        m.compute_vertex_normals();
        for n in m.normals.unwrap() {
            assert!((n - Vec3::Z).length() < 1e-6);
        }
    }
}
