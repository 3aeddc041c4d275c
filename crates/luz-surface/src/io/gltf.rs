//! glTF 2.0 binary (`.glb`) mesh writer: one mesh with one triangle primitive (positions,
//! unit normals, `u32` indices), one node, one scene.
//!
//! Each quad `[a, b, c, d]` (counter-clockwise seen from outside) becomes the triangles
//! `(a, b, c)` and `(a, c, d)`, which keep its winding, so glTF's front faces
//! (counter-clockwise) face the background. Positions are the mesh's world coordinates, as
//! in the OBJ and PLY writers, untransformed (glTF readers take them as metres, +y up).

use super::mesh::normals_or_default;
use crate::error::{Result, SurfaceError};
use crate::mesh::QuadMesh;
use glam::DVec3;
use gltf_json as json;
use json::validation::{Checked, USize64};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

/// GLB header magic, `"glTF"` little-endian.
const GLB_MAGIC: u32 = 0x4654_6C67;
/// GLB container version.
const GLB_VERSION: u32 = 2;
/// Chunk type of the JSON chunk, `"JSON"`.
const CHUNK_JSON: u32 = 0x4E4F_534A;
/// Chunk type of the binary chunk, `"BIN\0"`.
const CHUNK_BIN: u32 = 0x004E_4942;
/// Bytes of the GLB header (magic, version, length).
const HEADER_BYTES: u64 = 12;
/// Bytes of a chunk header (length, type).
const CHUNK_HEADER_BYTES: u64 = 8;
/// Bytes per vertex in the binary chunk: f32 position and f32 normal.
const VERTEX_BYTES: u64 = 24;
/// Bytes per quad in the binary chunk: two triangles of three u32 indices.
const QUAD_BYTES: u64 = 24;

/// The generator string written into `asset.generator`.
fn generator() -> String {
    format!("luz-surface {}", env!("CARGO_PKG_VERSION"))
}

/// `n` rounded up to a multiple of 4 (GLB chunks start and end 4-byte aligned).
fn pad4(n: u64) -> u64 {
    n.div_ceil(4) * 4
}

/// Unit normals in f32, normalised from the given ones. Fails, naming the vertex, on a
/// normal that is zero or not finite: glTF requires unit normals.
fn unit_normals(normals: &[DVec3]) -> Result<Vec<[f32; 3]>> {
    let mut out = luz_io::try_with_capacity("glTF normals", normals.len())?;
    for (i, n) in normals.iter().enumerate() {
        let Some(u) = n.try_normalize() else {
            return Err(SurfaceError::BadParameter {
                name: "vertex normal",
                value: format!("{n} at vertex {i}"),
                rule: "glTF normals must be unit vectors: finite and non-zero",
            });
        };
        out.push([u.x as f32, u.y as f32, u.z as f32]);
    }
    Ok(out)
}

/// Component-wise minimum and maximum of f32 vectors (glTF requires them on positions and
/// checks them against the stored values exactly, so they are taken after rounding).
fn bounds(points: &[[f32; 3]]) -> ([f32; 3], [f32; 3]) {
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}

/// A buffer view of `length` bytes at `offset` into buffer 0.
fn view(
    root: &mut json::Root,
    buffer: json::Index<json::Buffer>,
    offset: u64,
    length: u64,
    target: json::buffer::Target,
    name: &str,
) -> json::Index<json::buffer::View> {
    root.push(json::buffer::View {
        buffer,
        byte_length: USize64(length),
        byte_offset: Some(USize64(offset)),
        byte_stride: None,
        name: Some(name.into()),
        target: Some(Checked::Valid(target)),
        extensions: None,
        extras: Default::default(),
    })
}

/// A tightly packed accessor of `count` elements over `view`.
fn accessor(
    root: &mut json::Root,
    view: json::Index<json::buffer::View>,
    count: u64,
    component: json::accessor::ComponentType,
    type_: json::accessor::Type,
    min_max: Option<([f32; 3], [f32; 3])>,
    name: &str,
) -> json::Index<json::Accessor> {
    let (min, max) = match min_max {
        Some((lo, hi)) => (
            Some(json::Value::from(&lo[..])),
            Some(json::Value::from(&hi[..])),
        ),
        None => (None, None),
    };
    root.push(json::Accessor {
        buffer_view: Some(view),
        byte_offset: None,
        count: USize64(count),
        component_type: Checked::Valid(json::accessor::GenericComponentType(component)),
        extensions: None,
        extras: Default::default(),
        type_: Checked::Valid(type_),
        min,
        max,
        name: Some(name.into()),
        normalized: false,
        sparse: None,
    })
}

/// The glTF document for `vertices` vertices (positions with `bounds`) and `quads` quads laid
/// out in one binary buffer as positions, then normals, then indices.
fn document(vertices: u64, quads: u64, bounds: ([f32; 3], [f32; 3])) -> json::Root {
    use json::accessor::{ComponentType, Type};
    use json::buffer::Target;
    let vertex_bytes = 12 * vertices;
    let index_bytes = QUAD_BYTES * quads;
    let mut root = json::Root {
        asset: json::Asset {
            generator: Some(generator()),
            version: "2.0".into(),
            ..Default::default()
        },
        ..Default::default()
    };
    let buffer = root.push(json::Buffer {
        byte_length: USize64(2 * vertex_bytes + index_bytes),
        name: None,
        uri: None,
        extensions: None,
        extras: Default::default(),
    });
    let positions = view(
        &mut root,
        buffer,
        0,
        vertex_bytes,
        Target::ArrayBuffer,
        "positions",
    );
    let normals = view(
        &mut root,
        buffer,
        vertex_bytes,
        vertex_bytes,
        Target::ArrayBuffer,
        "normals",
    );
    let indices = view(
        &mut root,
        buffer,
        2 * vertex_bytes,
        index_bytes,
        Target::ElementArrayBuffer,
        "indices",
    );
    let positions = accessor(
        &mut root,
        positions,
        vertices,
        ComponentType::F32,
        Type::Vec3,
        Some(bounds),
        "positions",
    );
    let normals = accessor(
        &mut root,
        normals,
        vertices,
        ComponentType::F32,
        Type::Vec3,
        None,
        "normals",
    );
    let indices = accessor(
        &mut root,
        indices,
        6 * quads,
        ComponentType::U32,
        Type::Scalar,
        None,
        "indices",
    );
    let attributes = BTreeMap::from([
        (Checked::Valid(json::mesh::Semantic::Positions), positions),
        (Checked::Valid(json::mesh::Semantic::Normals), normals),
    ]);
    let mesh = root.push(json::Mesh {
        extensions: None,
        extras: Default::default(),
        name: Some("luz surface".into()),
        primitives: vec![json::mesh::Primitive {
            attributes,
            extensions: None,
            extras: Default::default(),
            indices: Some(indices),
            material: None,
            mode: Checked::Valid(json::mesh::Mode::Triangles),
            targets: None,
        }],
        weights: None,
    });
    let node = root.push(json::Node {
        mesh: Some(mesh),
        name: Some("luz surface".into()),
        ..Default::default()
    });
    let scene = root.push(json::Scene {
        extensions: None,
        extras: Default::default(),
        name: None,
        nodes: vec![node],
    });
    root.scene = Some(scene);
    root
}

/// Writes `mesh` as binary glTF 2.0 (`.glb`): one triangle mesh with f32 positions (with
/// their min/max), f32 unit normals and u32 indices, each quad split into two triangles
/// with the quad's counter-clockwise-from-outside winding. `normals` are one per vertex
/// (normalised on writing; a zero or non-finite one is an error); `None` writes the
/// face-average normals. The file is written atomically (complete or not at all).
///
/// Fails on a mesh without quads (glTF accessors hold at least one element) and on one whose
/// file would exceed the 4 GiB that the GLB length field can express.
pub fn write_glb(path: impl AsRef<Path>, mesh: &QuadMesh, normals: Option<&[DVec3]>) -> Result<()> {
    let path = path.as_ref();
    let mut own = Vec::new();
    let normals = normals_or_default(mesh, normals, &mut own)?;
    if mesh.quads.is_empty() || mesh.vertices.is_empty() {
        return Err(SurfaceError::BadParameter {
            name: "mesh quads",
            value: mesh.quads.len().to_string(),
            rule: "a glTF mesh needs at least one face",
        });
    }
    let (n_vertices, n_quads) = (mesh.vertices.len() as u64, mesh.quads.len() as u64);
    let bin_bytes = VERTEX_BYTES
        .saturating_mul(n_vertices)
        .saturating_add(QUAD_BYTES.saturating_mul(n_quads));
    // The JSON is a few kilobytes; 64 KiB of margin keeps the total check conservative.
    if HEADER_BYTES + 2 * CHUNK_HEADER_BYTES + 65_536 + bin_bytes > u32::MAX as u64 {
        return Err(SurfaceError::BadParameter {
            name: "mesh size",
            value: format!("{n_vertices} vertices, {n_quads} quads ({bin_bytes} bytes)"),
            rule: "a .glb file holds at most 4 GiB (32-bit length): write OBJ or PLY instead",
        });
    }
    let positions: Vec<[f32; 3]> = {
        let mut p = luz_io::try_with_capacity("glTF positions", mesh.vertices.len())?;
        p.extend(
            mesh.vertices
                .iter()
                .map(|v| [v.x as f32, v.y as f32, v.z as f32]),
        );
        p
    };
    let normals = unit_normals(normals)?;
    let root = document(n_vertices, n_quads, bounds(&positions));
    let json_bytes = root.to_vec().map_err(|e| SurfaceError::BadParameter {
        name: "glTF document",
        value: e.to_string(),
        rule: "the glTF JSON must serialise",
    })?;
    let json_chunk = pad4(json_bytes.len() as u64);
    let total = HEADER_BYTES + 2 * CHUNK_HEADER_BYTES + json_chunk + bin_bytes;

    let mut w = luz_io::AtomicFile::create(path)?;
    let io = |e| SurfaceError::io(path, e);
    let put = |w: &mut luz_io::AtomicFile, x: u32| w.write_all(&x.to_le_bytes()).map_err(io);
    put(&mut w, GLB_MAGIC)?;
    put(&mut w, GLB_VERSION)?;
    put(&mut w, total as u32)?;
    put(&mut w, json_chunk as u32)?;
    put(&mut w, CHUNK_JSON)?;
    w.write_all(&json_bytes).map_err(io)?;
    // The JSON chunk is padded with spaces, the binary one needs none (all multiples of 4).
    let spaces = (json_chunk - json_bytes.len() as u64) as usize;
    w.write_all(&b"   "[..spaces]).map_err(io)?;
    put(&mut w, bin_bytes as u32)?;
    put(&mut w, CHUNK_BIN)?;
    for p in positions.iter().chain(&normals) {
        for x in p {
            w.write_all(&x.to_le_bytes()).map_err(io)?;
        }
    }
    for &[a, b, c, d] in &mesh.fan_quads() {
        for i in [a, b, c, a, c, d] {
            w.write_all(&i.to_le_bytes()).map_err(io)?;
        }
    }
    Ok(w.commit()?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn padding_is_to_four_bytes() {
        assert_eq!([0, 1, 2, 3, 4, 5, 8].map(pad4), [0, 4, 4, 4, 4, 8, 8]);
    }

    #[test]
    fn zero_normal_is_refused_with_its_vertex() {
        let e = unit_normals(&[DVec3::X, DVec3::ZERO])
            .unwrap_err()
            .to_string();
        assert!(e.contains("vertex 1"), "{e}");
    }

    #[test]
    fn bounds_are_componentwise() {
        let (lo, hi) = bounds(&[[1.0, -2.0, 3.0], [-1.0, 5.0, 0.0]]);
        assert_eq!((lo, hi), ([-1.0, -2.0, 0.0], [1.0, 5.0, 3.0]));
    }
}
