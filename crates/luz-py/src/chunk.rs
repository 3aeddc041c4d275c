//! The Rust half of `luz.dask`: one chunk with its halo tracked and given normals
//! ([`_track_chunk`]), and the chunks' quads stitched by vertex key into one surface
//! ([`_stitch`]). The halo makes each chunk see what the whole volume would show near its
//! own voxels, so its quads and normals are those of the in-memory run.

use crate::arrays::{VolumeArray, gray_view, segment_view};
use crate::errors::{OrPy, value_error};
use crate::normals::{Options, method_with};
use crate::surface::{KEY_AXIS_BITS, Surface, connectivity, vertex_keys};
use crate::with_view;
use glam::DVec3;
use luz_normals::Source;
use luz_pipeline::{Method, PipelineError};
use luz_surface::{Component, Direction, QuadMesh, Surfel, track};
use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, ndarray::Array2};
use pyo3::prelude::*;
use std::sync::Arc;

/// How far (voxels) a method reads the volume from a vertex; `None` for methods that are
/// not local (SMAN fits the whole volume).
fn reach(method: &Method) -> PyResult<Option<f64>> {
    Ok(match method {
        Method::FaceAverage => Some(0.0),
        Method::Sobel(_) => Some(3.0),
        Method::Gman(None) => Some(luz_normals::Gman::thesis().or_py()?.blob().a()),
        Method::Gman(Some(alpha)) => {
            Some(luz_normals::Gman::with_alpha(*alpha).or_py()?.blob().a())
        }
        Method::IntegralInvariant(r) => Some(*r),
        Method::CovarianceBlob(a) => Some(*a),
        Method::Sman(_) | Method::SmanFile(_) => None,
    })
}

/// The halo (voxels) a chunk needs for `method`: its reach from a vertex, rounded up, plus
/// one voxel for tracking and one for the vertex's half-voxel offset. ValueError for
/// methods that are not local (SMAN).
#[pyfunction]
#[pyo3(signature = (method, alpha=None, radius=None, support=None))]
pub fn _halo(
    method: &str,
    alpha: Option<f64>,
    radius: Option<f64>,
    support: Option<f64>,
) -> PyResult<usize> {
    let o = Options {
        alpha,
        radius,
        support,
        ..Options::default()
    };
    let m = method_with(method, &o)?;
    match reach(&m)? {
        Some(r) => Ok(r.ceil() as usize + 2),
        None => Err(value_error(format!(
            "method {method:?} is not local (SMAN fits the whole volume): luz.dask supports \
             face-average, sobel-*, gman, ii and covariance-blob"
        ))),
    }
}

/// luz's threshold rule (SPEC §1, `luz_surface::threshold_for`) on a volume's finite range
/// `(lo, hi)`: `given`, or the midpoint; a constant volume is a ValueError.
#[pyfunction]
#[pyo3(signature = (lo, hi, given=None))]
pub fn _threshold_for(lo: f64, hi: f64, given: Option<f64>) -> PyResult<f64> {
    luz_surface::threshold_for((lo, hi), given).or_py()
}

type ChunkOut<'py> = (
    Bound<'py, PyArray2<i32>>,
    Bound<'py, PyArray2<i64>>,
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray2<f64>>,
);

/// Tracks `block` (a chunk with its halo, whose voxel (0, 0, 0) is voxel `offset` (x, y, z)
/// of the volume), keeps the quads whose inside voxel lies in the core `[core_lo,
/// core_hi)` (x, y, z, volume voxels) and returns them with the normals of their vertices:
/// `(surfels F×4 int32 in volume voxels, quad vertex keys F×4 int64, vertex keys V int64,
/// normals V×3)`. `threshold` is the volume's; `gray_range` its (min, max) for gray blocks.
#[pyfunction]
#[pyo3(signature = (block, offset, core_lo, core_hi, threshold, gray_range, connectivity=6,
    method="gman", alpha=None, radius=None, support=None))]
#[allow(clippy::too_many_arguments)]
pub fn _track_chunk<'py>(
    py: Python<'py>,
    block: &Bound<'py, PyAny>,
    offset: [i64; 3],
    core_lo: [i64; 3],
    core_hi: [i64; 3],
    threshold: f64,
    gray_range: Option<(f64, f64)>,
    connectivity: u32,
    method: &str,
    alpha: Option<f64>,
    radius: Option<f64>,
    support: Option<f64>,
) -> PyResult<ChunkOut<'py>> {
    let conn = self::connectivity(connectivity)?;
    let o = Options {
        alpha,
        radius,
        support,
        ..Options::default()
    };
    let estimator = method_with(method, &o)?.estimator().or_py()?;
    let array = VolumeArray::extract(block, "block")?;
    let is_bool = array.is_bool();
    if !is_bool && gray_range.is_none() {
        return Err(value_error("gray_range: required for a gray-level block"));
    }
    let result = with_view!(&array, v => py.detach(|| -> Result<_, PipelineError> {
        let (binary, _) = segment_view(v, (!is_bool).then_some(threshold), gray_range, true)?;
        let mesh = track(&binary, conn)?;
        if mesh.quads.is_empty() {
            return Ok(None);
        }
        let gray;
        let source = if is_bool {
            Source::binary(&binary)
        } else {
            gray = gray_view(v)?;
            Source::with_gray_range(&binary, &gray, gray_range.expect("checked"))?
        };
        let normals = estimator.estimate(&source, &mesh)?.normals;
        let keys = vertex_keys(&mesh, offset).map_err(|e| PipelineError::invalid("block", "offset", e))?;
        Ok(Some((mesh, keys, normals)))
    }))
    .or_py()?;
    let Some((mesh, keys, normals)) = result else {
        return Ok((
            PyArray2::zeros(py, [0, 4], false),
            PyArray2::zeros(py, [0, 4], false),
            PyArray1::zeros(py, [0], false),
            PyArray2::zeros(py, [0, 3], false),
        ));
    };
    let owned: Vec<usize> = (0..mesh.quads.len())
        .filter(|&q| {
            let s = mesh.surfels[q].inside;
            (0..3).all(|a| {
                let g = i64::from(s[a]) + offset[a];
                core_lo[a] <= g && g < core_hi[a]
            })
        })
        .collect();
    let mut used = vec![false; mesh.vertices.len()];
    for &q in &owned {
        for &v in &mesh.quads[q] {
            used[v as usize] = true;
        }
    }
    let verts: Vec<usize> = (0..used.len()).filter(|&v| used[v]).collect();
    let surfels = Array2::from_shape_fn((owned.len(), 4), |(i, k)| {
        let s = &mesh.surfels[owned[i]];
        match k {
            3 => s.direction as i32,
            _ => (i64::from(s.inside[k]) + offset[k]) as i32,
        }
    });
    let quad_keys = Array2::from_shape_fn((owned.len(), 4), |(i, k)| {
        keys[mesh.quads[owned[i]][k] as usize]
    });
    let vkeys: Vec<i64> = verts.iter().map(|&v| keys[v]).collect();
    let vn = Array2::from_shape_fn((verts.len(), 3), |(i, k)| normals[verts[i]][k]);
    Ok((
        PyArray2::from_owned_array(py, surfels),
        PyArray2::from_owned_array(py, quad_keys),
        PyArray1::from_vec(py, vkeys),
        PyArray2::from_owned_array(py, vn),
    ))
}

/// Union–find root of `i`, with path halving.
fn root(parent: &mut [u32], mut i: u32) -> u32 {
    while parent[i as usize] != i {
        let p = parent[parent[i as usize] as usize];
        parent[i as usize] = p;
        i = p;
    }
    i
}

/// One surface from the chunks' quads (concatenated outputs of `_track_chunk`): vertices
/// are the distinct keys (a vertex computed by two chunks keeps the first normal), quads
/// are grouped into components by shared vertices (the tracker's surfaces, SPEC §1), and
/// within a component vertices are in key order (z, y, x) as the tracker orders them.
/// Returns `(Surface, normals V×3)`.
#[pyfunction]
#[pyo3(signature = (surfels, quad_keys, vertex_keys, normals, threshold, connectivity=6))]
pub fn _stitch<'py>(
    py: Python<'py>,
    surfels: PyReadonlyArray2<'py, i32>,
    quad_keys: PyReadonlyArray2<'py, i64>,
    vertex_keys: PyReadonlyArray1<'py, i64>,
    normals: PyReadonlyArray2<'py, f64>,
    threshold: f64,
    connectivity: u32,
) -> PyResult<(Surface, Bound<'py, PyArray2<f64>>)> {
    let conn = self::connectivity(connectivity)?;
    let (s, qk, vk, n) = (
        surfels.as_array(),
        quad_keys.as_array(),
        vertex_keys.as_array(),
        normals.as_array(),
    );
    let f = s.nrows();
    if s.ncols() != 4 || qk.dim() != (f, 4) || n.dim() != (vk.len(), 3) {
        return Err(value_error(
            "_stitch: expected surfels F×4, quad_keys F×4, vertex_keys V, normals V×3",
        ));
    }
    let out = py
        .detach(|| -> Result<(QuadMesh, Vec<DVec3>), String> {
            let mut order: Vec<usize> = (0..vk.len()).collect();
            order.sort_by_key(|&i| (vk[i], i));
            order.dedup_by_key(|i| vk[*i]);
            let keys: Vec<i64> = order.iter().map(|&i| vk[i]).collect();
            let index = |k: i64| {
                keys.binary_search(&k)
                    .map_err(|_| format!("quad vertex key {k} has no normal"))
            };
            let mut quads = Vec::with_capacity(f);
            for q in 0..f {
                quads.push([
                    index(qk[[q, 0]])?,
                    index(qk[[q, 1]])?,
                    index(qk[[q, 2]])?,
                    index(qk[[q, 3]])?,
                ]);
            }
            let mut parent: Vec<u32> = (0..keys.len() as u32).collect();
            for q in &quads {
                for k in 1..4 {
                    let (a, b) = (
                        root(&mut parent, q[0] as u32),
                        root(&mut parent, q[k] as u32),
                    );
                    if a != b {
                        parent[a.max(b) as usize] = a.min(b);
                    }
                }
            }
            let comp_of: Vec<u32> = (0..keys.len() as u32)
                .map(|v| root(&mut parent, v))
                .collect();
            // Components in the order of their smallest vertex key; vertices by key within one.
            let mut vorder: Vec<usize> = (0..keys.len()).collect();
            vorder.sort_by_key(|&v| (comp_of[v], v));
            let mut new_index = vec![0u32; keys.len()];
            for (i, &v) in vorder.iter().enumerate() {
                new_index[v] = i as u32;
            }
            let mut qorder: Vec<usize> = (0..f).collect();
            qorder.sort_by_key(|&q| (comp_of[quads[q][0]], q));
            let mut components = Vec::new();
            let (mut q0, mut v0) = (0usize, 0usize);
            while q0 < f {
                let c = comp_of[quads[qorder[q0]][0]];
                let q1 = q0
                    + qorder[q0..]
                        .iter()
                        .take_while(|&&q| comp_of[quads[q][0]] == c)
                        .count();
                let v1 = v0
                    + vorder[v0..]
                        .iter()
                        .take_while(|&&v| comp_of[v] == c)
                        .count();
                components.push(Component {
                    quads: q0..q1,
                    vertices: v0..v1,
                });
                (q0, v0) = (q1, v1);
            }
            let mask = (1i64 << KEY_AXIS_BITS) - 1;
            let corners: Vec<[i32; 3]> = vorder
                .iter()
                .map(|&v| {
                    let c = keys[v] >> 6;
                    [
                        (c & mask) as i32,
                        ((c >> KEY_AXIS_BITS) & mask) as i32,
                        (c >> (2 * KEY_AXIS_BITS)) as i32,
                    ]
                })
                .collect();
            let vertices = corners
                .iter()
                .map(|c| DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64) - DVec3::splat(0.5))
                .collect();
            let mut mesh_quads = Vec::with_capacity(f);
            let mut mesh_surfels = Vec::with_capacity(f);
            for &q in &qorder {
                mesh_quads.push(quads[q].map(|v| new_index[v]));
                let dir =
                    Direction::from_index(s[[q, 3]] as usize).ok_or("bad surfel direction")?;
                mesh_surfels.push(Surfel {
                    inside: [s[[q, 0]], s[[q, 1]], s[[q, 2]]],
                    direction: dir,
                });
            }
            let out_normals = vorder
                .iter()
                .map(|&v| {
                    let i = order[v];
                    DVec3::new(n[[i, 0]], n[[i, 1]], n[[i, 2]])
                })
                .collect();
            let mesh = QuadMesh {
                vertices,
                corners,
                quads: mesh_quads,
                surfels: mesh_surfels,
                components,
                spacing: DVec3::ONE,
                origin: DVec3::ZERO,
                connectivity: conn,
            };
            Ok((mesh, out_normals))
        })
        .map_err(value_error)?;
    let (mesh, nrm) = out;
    Ok((
        Surface {
            mesh: Arc::new(mesh),
            binary: None,
            threshold,
        },
        crate::normals::normals_array(py, &nrm),
    ))
}
