//! Mesh writers: Wavefront OBJ with `vn` normals, PLY (ASCII or binary little-endian) with
//! normals. Quads are written as quads (counter-clockwise seen from outside).

use crate::error::{Result, SurfaceError};
use crate::mesh::QuadMesh;
use glam::DVec3;
use std::io::Write;
use std::path::Path;

/// PLY flavour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PlyFormat {
    /// Human-readable text.
    Ascii,
    /// `binary_little_endian 1.0`: float32 positions and normals, uint8 count + int32 indices.
    #[default]
    BinaryLittleEndian,
}

pub(super) fn normals_or_default<'a>(
    mesh: &QuadMesh,
    normals: Option<&'a [DVec3]>,
    own: &'a mut Vec<DVec3>,
) -> Result<&'a [DVec3]> {
    match normals {
        Some(n) if n.len() != mesh.vertices.len() => Err(SurfaceError::NormalCount {
            expected: mesh.vertices.len(),
            found: n.len(),
        }),
        Some(n) => Ok(n),
        None => {
            *own = mesh.face_average_normals();
            Ok(own)
        }
    }
}

/// An atomic output file ([`luz_io::AtomicFile`]): the mesh appears whole or not at all.
fn create(path: &Path) -> Result<luz_io::AtomicFile> {
    Ok(luz_io::AtomicFile::create(path)?)
}

/// Writes `mesh` as OBJ (`v`, `vn`, quads `f a//a b//b c//c d//d`). `normals` are one per
/// vertex; `None` writes the face-average normals. Positions are world coordinates. The
/// file is written atomically (complete or not at all).
pub fn write_obj(path: impl AsRef<Path>, mesh: &QuadMesh, normals: Option<&[DVec3]>) -> Result<()> {
    let path = path.as_ref();
    let mut own = Vec::new();
    let normals = normals_or_default(mesh, normals, &mut own)?;
    let mut w = create(path)?;
    let io = |e| SurfaceError::io(path, e);
    writeln!(
        w,
        "# luz-surface: {} vertices, {} quads, {} components",
        mesh.vertices.len(),
        mesh.quads.len(),
        mesh.components.len()
    )
    .map_err(io)?;
    for v in &mesh.vertices {
        writeln!(w, "v {} {} {}", v.x, v.y, v.z).map_err(io)?;
    }
    for n in normals {
        writeln!(w, "vn {} {} {}", n.x, n.y, n.z).map_err(io)?;
    }
    let quads = mesh.fan_quads();
    for (c, comp) in mesh.components.iter().enumerate() {
        writeln!(w, "g component{c}").map_err(io)?;
        for q in &quads[comp.quads.clone()] {
            let [a, b, c, d] = q.map(|i| i + 1);
            writeln!(w, "f {a}//{a} {b}//{b} {c}//{c} {d}//{d}").map_err(io)?;
        }
    }
    Ok(w.commit()?)
}

/// Writes `mesh` as PLY with per-vertex normals (`nx ny nz`); `None` writes the
/// face-average normals. The file is written atomically (complete or not at all).
pub fn write_ply(
    path: impl AsRef<Path>,
    mesh: &QuadMesh,
    normals: Option<&[DVec3]>,
    format: PlyFormat,
) -> Result<()> {
    let path = path.as_ref();
    let mut own = Vec::new();
    let normals = normals_or_default(mesh, normals, &mut own)?;
    if mesh.vertices.len() > i32::MAX as usize {
        return Err(SurfaceError::BadParameter {
            name: "mesh vertices",
            value: mesh.vertices.len().to_string(),
            rule: "PLY indices are int32: at most 2^31 - 1 vertices",
        });
    }
    let mut w = create(path)?;
    let io = |e| SurfaceError::io(path, e);
    let (fmt, real, index) = match format {
        PlyFormat::Ascii => ("ascii", "float", "int"),
        PlyFormat::BinaryLittleEndian => ("binary_little_endian", "float", "int"),
    };
    write!(
        w,
        "ply\nformat {fmt} 1.0\ncomment luz-surface quad mesh\nelement vertex {}\n\
         property {real} x\nproperty {real} y\nproperty {real} z\n\
         property {real} nx\nproperty {real} ny\nproperty {real} nz\n\
         element face {}\nproperty list uchar {index} vertex_indices\nend_header\n",
        mesh.vertices.len(),
        mesh.quads.len()
    )
    .map_err(io)?;
    match format {
        PlyFormat::Ascii => {
            for (v, n) in mesh.vertices.iter().zip(normals) {
                writeln!(
                    w,
                    "{} {} {} {} {} {}",
                    v.x as f32, v.y as f32, v.z as f32, n.x as f32, n.y as f32, n.z as f32
                )
                .map_err(io)?;
            }
            for q in &mesh.fan_quads() {
                writeln!(w, "4 {} {} {} {}", q[0], q[1], q[2], q[3]).map_err(io)?;
            }
        }
        PlyFormat::BinaryLittleEndian => {
            for (v, n) in mesh.vertices.iter().zip(normals) {
                for x in [v.x, v.y, v.z, n.x, n.y, n.z] {
                    w.write_all(&(x as f32).to_le_bytes()).map_err(io)?;
                }
            }
            for q in &mesh.fan_quads() {
                w.write_all(&[4u8]).map_err(io)?;
                for &i in q {
                    w.write_all(&(i as i32).to_le_bytes()).map_err(io)?;
                }
            }
        }
    }
    Ok(w.commit()?)
}

/// Writes OBJ, PLY (binary) or binary glTF chosen by the extension of `path` (`.obj`,
/// `.ply`, `.glb`).
pub fn write_mesh(
    path: impl AsRef<Path>,
    mesh: &QuadMesh,
    normals: Option<&[DVec3]>,
) -> Result<()> {
    let path = path.as_ref();
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .as_deref()
    {
        Some("obj") => write_obj(path, mesh, normals),
        Some("ply") => write_ply(path, mesh, normals, PlyFormat::BinaryLittleEndian),
        Some("glb") => super::write_glb(path, mesh, normals),
        _ => Err(SurfaceError::BadParameter {
            name: "mesh path",
            value: path.display().to_string(),
            rule: "extension must be .obj, .ply or .glb",
        }),
    }
}
