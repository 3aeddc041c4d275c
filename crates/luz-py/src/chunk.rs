//! The Rust half of `luz.dask`: one chunk with its halo tracked and given normals
//! ([`_track_chunk`]), and the chunks' quads stitched by vertex key into one surface
//! ([`_stitch`]). The halo makes each chunk see what the whole volume would show near its
//! own voxels, so its quads, vertex positions (on the smooth surface) and normals are those
//! of the in-memory run.

use crate::args::Func;
use crate::arrays::{VolumeArray, gray_view, segment_view};
use crate::errors::{OrPy, invalid, limit};
use crate::normals::{Options, method_with, normals_on, positions};
use crate::surface::{
    KEY_AXIS_BITS, Surface, connectivity, normalised_level, place, surface_kind, vertex_keys,
};
use crate::with_view;
use glam::DVec3;
use luz_normals::{JetKernel, Source, SubVoxel};
use luz_pipeline::{Method, PipelineError, SurfaceKind};
use luz_surface::{BinaryVolume, Component, Direction, QuadMesh, Surfel, Volume, track};
use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, ndarray::Array2};
use pyo3::prelude::*;

/// Rings of quads around a vertex whose placement can move it (luz-normals' fold guard:
/// a vertex of a quad that turned over is pulled back, in at most
/// [`luz_normals::FOLD_ROUNDS`] rounds, each of which can reach one ring further).
const FOLD_RINGS: usize = luz_normals::FOLD_ROUNDS;

/// The halo (voxels) the smooth surface's placement needs: the reach R of its jet kernel
/// (voxels `k − R ..= k + R − 1` around corner k) for the vertices up to [`FOLD_RINGS`]
/// rings (one voxel each) from a chunk's own vertices, whose quads the tracker must also
/// see: R + FOLD_ROUNDS, with R the larger of the gray and the binary placement blob's
/// (both 6).
fn placement_halo() -> PyResult<usize> {
    let one = BinaryVolume::new(ndarray::Array3::from_elem((1, 1, 1), true)).or_py()?;
    let gray = Volume::new(ndarray::Array3::from_elem((1, 1, 1), 1f32)).or_py()?;
    let mut reach = 0;
    for source in [
        Source::binary(&one),
        Source::with_gray(&one, &gray).or_py()?,
    ] {
        let sub = SubVoxel::for_source(&source).or_py()?;
        reach = reach.max(JetKernel::new(sub.blob()).or_py()?.reach());
    }
    Ok(reach as usize + FOLD_RINGS)
}

/// The largest volume side (voxels) luz.dask handles: the vertex keys pack a corner index
/// 0 ..= 2^19 − 1 per axis ([`KEY_AXIS_BITS`]), and a volume of side n has corners 0 ..= n.
pub const MAX_SIDE: usize = (1 << KEY_AXIS_BITS) - 1;

/// The most chunks a Dask array may have: each chunk is a task of Dask's graph, and a
/// graph of more (a big volume in chunks of a few voxels) spends its time in scheduling.
pub const MAX_CHUNKS: usize = 1 << 20;

/// The smallest side (voxels) of the region a task owns, unless the volume is smaller:
/// neighbouring chunks smaller than this are merged into one task, whose block with its
/// halo is then at least (32 + 2·halo)³ voxels, so that the halo and the task's overhead
/// do not dominate.
pub const MIN_CHUNK: usize = 32;

/// `, alpha = …` for the options of `o` that are set.
fn describe_options(o: &Options) -> String {
    [
        ("alpha", o.alpha),
        ("radius", o.radius),
        ("support", o.support),
    ]
    .iter()
    .filter_map(|(k, v)| v.map(|v| format!(", {k} = {v}")))
    .collect()
}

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

/// The halo (voxels) a chunk needs for `method` on a `surface` surface: the method's reach
/// from a vertex, rounded up, plus one voxel for tracking and one for the vertex's
/// half-voxel offset; on the smooth surface at least the placement's halo (R + 6 = 16
/// with the gray blob's R = 10, `placement_halo`). `luz.InvalidArgument` for methods that
/// are not local (SMAN) and for a bad `surface`.
#[pyfunction]
#[pyo3(signature = (method, alpha=None, radius=None, support=None, surface="voxel"))]
pub fn _halo(
    method: &str,
    alpha: Option<f64>,
    radius: Option<f64>,
    support: Option<f64>,
    surface: &str,
) -> PyResult<usize> {
    let kind = surface_kind(surface)?;
    let o = Options {
        alpha,
        radius,
        support,
        ..Options::default()
    };
    let m = method_with(method, &o)?;
    let halo = match reach(&m)? {
        // Checked before the conversion: a reach of 1e300 must not wrap to a small halo.
        Some(r) if !(r.is_finite() && r >= 0.0 && r <= (MAX_SIDE - 2) as f64) => {
            return Err(limit(format!(
                "method {method:?}{}: reads {r:?} voxels around a vertex, more than the limit \
                 of {} (the largest volume side luz.dask handles, 2^19 - 1, less 2)",
                describe_options(&o),
                MAX_SIDE - 2
            )));
        }
        Some(r) => r.ceil() as usize + 2,
        None => {
            return Err(invalid(format!(
                "method {method:?} is not local (SMAN fits the whole volume): luz.dask \
                 supports face-average, sobel-*, gman, ii and covariance-blob"
            )));
        }
    };
    Ok(match kind {
        SurfaceKind::Voxel => halo,
        SurfaceKind::Smooth => halo.max(placement_halo()?),
    })
}

/// Groups consecutive chunk sizes `chunks` into tasks of at least `min_side` voxels (the
/// last group too, merged into the one before when short): the bounds `0, b1, …, n`
/// between tasks, each a chunk boundary.
fn group(chunks: &[usize], min_side: usize) -> Vec<usize> {
    let mut bounds = vec![0];
    let mut run = 0;
    let mut at = 0;
    for &c in chunks {
        at += c;
        run += c;
        if run >= min_side {
            bounds.push(at);
            run = 0;
        }
    }
    if run > 0 {
        if bounds.len() > 1 {
            bounds.pop();
        }
        bounds.push(at);
    }
    bounds
}

/// The tasks of `luz.dask.track_and_normals` on an array of `shape` (z, y, x) in `chunks`
/// (sizes per axis, z, y, x), each read with `halo` voxels around it: every documented
/// limit is checked here, from the shape and chunks alone, before anything is computed.
///
/// * each side is 1 ..= [`MAX_SIDE`] voxels (so the voxel count is at most MAX_SIDE³);
/// * the chunk sizes are positive and sum to the side, and there are at most
///   [`MAX_CHUNKS`] chunks;
/// * chunks are merged with their neighbours into tasks of at least `min_chunk` voxels
///   per axis (the whole axis when it is shorter), never split;
/// * the largest task's block with its halo, as `itemsize`-byte voxels plus the binary
///   volume (1 byte) and, for `gray`, the f32 gray levels (4 bytes), fits in the memory
///   available.
///
/// Returns the task bounds per axis (z, y, x): `0, b1, …, n`.
#[pyfunction]
#[pyo3(signature = (shape, chunks, halo, itemsize, gray, min_chunk=MIN_CHUNK))]
pub fn _plan(
    shape: [usize; 3],
    chunks: [Vec<usize>; 3],
    halo: usize,
    itemsize: usize,
    gray: bool,
    min_chunk: usize,
) -> PyResult<[Vec<usize>; 3]> {
    const F: &str = "luz.dask.track_and_normals";
    let (z, y, x) = (shape[0], shape[1], shape[2]);
    if shape.contains(&0) {
        return Err(invalid(format!(
            "{F}: array has shape ({z}, {y}, {x}): every side must be >= 1 voxel"
        )));
    }
    if let Some(a) = shape.iter().position(|&n| n > MAX_SIDE) {
        return Err(limit(format!(
            "{F}: array has shape ({z}, {y}, {x}): its {} side of {} voxels is over the \
             limit of {MAX_SIDE} (2^19 - 1: the vertex keys that stitch the chunks pack a \
             corner index of 19 bits per axis)",
            ["z", "y", "x"][a],
            shape[a]
        )));
    }
    for (a, c) in chunks.iter().enumerate() {
        if c.contains(&0) || c.iter().sum::<usize>() != shape[a] {
            return Err(invalid(format!(
                "{F}: array: the chunks of axis {} ({} sizes summing to {}) do not cover its \
                 side of {} voxels with positive sizes",
                ["z", "y", "x"][a],
                c.len(),
                c.iter().sum::<usize>(),
                shape[a]
            )));
        }
    }
    let count = chunks.iter().map(|c| c.len() as u128).product::<u128>();
    if count > MAX_CHUNKS as u128 {
        return Err(limit(format!(
            "{F}: array has {count} chunks ({} × {} × {}), more than the limit of \
             {MAX_CHUNKS}: every chunk is a task, and Dask would spend its time scheduling \
             them; rechunk it first (array.rechunk({MIN_CHUNK}) or larger)",
            chunks[0].len(),
            chunks[1].len(),
            chunks[2].len()
        )));
    }
    if min_chunk == 0 {
        return Err(invalid(format!(
            "{F}: min_chunk = 0: must be >= 1 (voxels per axis of a task)"
        )));
    }
    let bounds = [0, 1, 2].map(|a| group(&chunks[a], min_chunk));
    let block: [usize; 3] = [0, 1, 2].map(|a| {
        let core = bounds[a].windows(2).map(|w| w[1] - w[0]).max().unwrap_or(0);
        (core + 2 * halo).min(shape[a])
    });
    let bytes = itemsize + 1 + if gray { 4 } else { 0 };
    let what = format!(
        "{F}: array: a task (its block of {} × {} × {} voxels with the halo of {halo})",
        block[0], block[1], block[2]
    );
    let needed = luz_io::bytes_for(&what, &[block[2], block[1], block[0]], bytes).or_py()?;
    luz_io::check_memory(&what, needed).or_py()?;
    Ok(bounds)
}

/// luz's threshold rule (docs/theory.md §1, `luz_surface::threshold_for`) on a volume's finite range
/// `(lo, hi)`: `given`, or the midpoint; a constant volume is a `luz.NoSurface`.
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
    Bound<'py, PyArray2<f64>>,
    f64,
);

/// Tracks `block` (a chunk with its halo, whose voxel (0, 0, 0) is voxel `offset` (x, y, z)
/// of the volume), for `surface="smooth"` places its vertices (level: `threshold` on
/// `gray_range`, ½ for bool blocks), keeps the quads whose inside voxel lies in the core
/// `[core_lo, core_hi)` (x, y, z, volume voxels) and returns them with their vertices:
/// `(surfels F×4 int32 in volume voxels, quad vertex keys F×4 int64, vertex keys V int64,
/// normals V×3, vertex positions V×3 in volume voxel coordinates, placement seconds)`.
/// `threshold` is the volume's; `gray_range` its (min, max) for gray blocks (None: the
/// block is segmented at `threshold` and its estimators read the binary volume, for
/// methods that do not read gray levels). The block must have the shape `expected`
/// (z, y, x), the chunk grid's; `index` names the task in messages.
#[pyfunction]
#[pyo3(signature = (block, offset, core_lo, core_hi, threshold, gray_range, connectivity=6,
    method="gman", alpha=None, radius=None, support=None, surface="voxel", expected=None,
    index=None))]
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
    surface: &str,
    expected: Option<[usize; 3]>,
    index: Option<[usize; 3]>,
) -> PyResult<ChunkOut<'py>> {
    let kind = surface_kind(surface)?;
    let conn = self::connectivity(connectivity)?;
    let o = Options {
        alpha,
        radius,
        support,
        ..Options::default()
    };
    let method = method_with(method, &o)?;
    let estimator = method.estimator().or_py()?;
    let array = VolumeArray::extract(Func("luz.dask.track_and_normals"), "array", block)?;
    let [nx, ny, nz] = array.dims();
    if let Some(e) = expected
        && e != [nz, ny, nx]
    {
        return Err(invalid(format!(
            "luz.dask.track_and_normals: array: the block of task {} computed to shape \
             {:?}, but the array's chunks give it {:?}: a block function changed its \
             block's shape (declare the shape, or pass chunks= to map_blocks)",
            index.map_or("?".into(), |i| format!("{i:?}")),
            (nz, ny, nx),
            (e[0], e[1], e[2]),
        )));
    }
    let is_bool = array.is_bool();
    let result = with_view!(&array, v => py.detach(|| -> Result<_, PipelineError> {
        let (binary, _) = segment_view(v, (!is_bool).then_some(threshold), gray_range, true)?;
        let mut mesh = track(&binary, conn)?;
        if mesh.quads.is_empty() {
            return Ok(None);
        }
        let gray;
        let (source, level) = match gray_range {
            Some(range) if !is_bool => {
                gray = gray_view(v)?;
                let source = Source::with_gray_range(&binary, &gray, range)?;
                (source, normalised_level(threshold, range))
            }
            _ => (Source::binary(&binary), 0.5),
        };
        let placed = match kind {
            SurfaceKind::Smooth => Some(place(&source, &mut mesh, level)?),
            SurfaceKind::Voxel => None,
        };
        let (_, normals) = normals_on(
            &method,
            estimator.as_ref(),
            kind,
            &source,
            &mesh,
            (placed.as_ref().map(|p| &p.0.normals), level),
        )?;
        let keys = vertex_keys(&mesh, offset).map_err(|e| PipelineError::invalid("block", "offset", e))?;
        Ok(Some((mesh, keys, normals.normals, placed.map_or(0.0, |p| p.1))))
    }))
    .or_py()?;
    let Some((mesh, keys, normals, seconds)) = result else {
        return Ok((
            PyArray2::zeros(py, [0, 4], false),
            PyArray2::zeros(py, [0, 4], false),
            PyArray1::zeros(py, [0], false),
            PyArray2::zeros(py, [0, 3], false),
            PyArray2::zeros(py, [0, 3], false),
            0.0,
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
    let at = positions(&mesh);
    let vp = Array2::from_shape_fn((verts.len(), 3), |(i, k)| {
        at[verts[i]][k] + offset[k] as f64
    });
    Ok((
        PyArray2::from_owned_array(py, surfels),
        PyArray2::from_owned_array(py, quad_keys),
        PyArray1::from_vec(py, vkeys),
        PyArray2::from_owned_array(py, vn),
        PyArray2::from_owned_array(py, vp),
        seconds,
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
/// are the distinct keys (a vertex computed by two chunks keeps the first normal and
/// position), quads are grouped into components by shared vertices (the tracker's
/// surfaces, docs/theory.md §1), and within a component vertices are in key order (z, y, x) as the
/// tracker orders them. `positions` (V×3 voxel coordinates) places the vertices of a
/// smooth surface; without them they sit at their corners. `surface_seconds` is the
/// chunks' placement time. Returns `(Surface, normals V×3)`.
#[pyfunction]
#[pyo3(signature = (surfels, quad_keys, vertex_keys, normals, threshold, connectivity=6,
    positions=None, surface="voxel", surface_seconds=0.0))]
#[allow(clippy::too_many_arguments)]
pub fn _stitch<'py>(
    py: Python<'py>,
    surfels: PyReadonlyArray2<'py, i32>,
    quad_keys: PyReadonlyArray2<'py, i64>,
    vertex_keys: PyReadonlyArray1<'py, i64>,
    normals: PyReadonlyArray2<'py, f64>,
    threshold: f64,
    connectivity: u32,
    positions: Option<PyReadonlyArray2<'py, f64>>,
    surface: &str,
    surface_seconds: f64,
) -> PyResult<(Surface, Bound<'py, PyArray2<f64>>)> {
    let kind = surface_kind(surface)?;
    let conn = self::connectivity(connectivity)?;
    let (s, qk, vk, n) = (
        surfels.as_array(),
        quad_keys.as_array(),
        vertex_keys.as_array(),
        normals.as_array(),
    );
    let p = positions.as_ref().map(|p| p.as_array());
    let f = s.nrows();
    if s.ncols() != 4
        || qk.dim() != (f, 4)
        || n.dim() != (vk.len(), 3)
        || p.is_some_and(|p| p.dim() != (vk.len(), 3))
    {
        return Err(invalid(
            "_stitch: expected surfels F×4, quad_keys F×4, vertex_keys V, normals V×3, \
             positions V×3",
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
            let vertices = match p {
                Some(p) => vorder
                    .iter()
                    .map(|&v| {
                        let i = order[v];
                        DVec3::new(p[[i, 0]], p[[i, 1]], p[[i, 2]])
                    })
                    .collect(),
                None => corners
                    .iter()
                    .map(|c| DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64) - DVec3::splat(0.5))
                    .collect(),
            };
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
        .map_err(invalid)?;
    let (mesh, nrm) = out;
    let mut surface = Surface::voxel(mesh, None, threshold);
    if kind == SurfaceKind::Smooth {
        surface.kind = kind;
        surface.surface_seconds = surface_seconds;
    }
    Ok((surface, crate::normals::normals_array(py, &nrm)))
}
