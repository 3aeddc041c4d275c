//! The Rust half of `luz.dask`, a thin layer over luz-pipeline's chunked tracking
//! ([`luz_pipeline::chunks`]): the plan of tasks ([`_plan`]), each method's halo
//! ([`_halo`]), one task's block tracked into a piece ([`_track_chunk`]) and the pieces
//! stitched by global vertex keys into one surface ([`_stitch`]).

use crate::args::Func;
use crate::arrays::{VolumeArray, Voxel};
use crate::errors::{OrPy, invalid};
use crate::normals::{Options, method_with};
use crate::surface::{Surface, connectivity, surface_kind};
use crate::with_view;
use glam::DVec3;
use luz_pipeline::chunks::{
    self, Block, ChunkPlan, ChunkSettings, Piece, Region, Task, track_piece,
};
use luz_pipeline::{PipelineError, SurfaceKind};
use luz_surface::{Direction, Surfel, Volume};
use ndarray::{ArrayView3, Zip};
use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, ndarray::Array2};
use pyo3::prelude::*;

const F: &str = "luz.dask.track_and_normals";

/// The halo (voxels) a chunk needs for `method` on a `surface` surface
/// ([`chunks::halo_for`]): `luz.InvalidArgument` for methods that are not local (SMAN) and
/// a bad `surface`, `luz.LimitExceeded` for a reach over the largest side.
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
    chunks::halo_for(&m, kind).or_py_in(&format!("method {method:?}"))
}

/// The tasks of `luz.dask.track_and_normals` on an array of `shape` (z, y, x) in `chunks`
/// (sizes per axis, z, y, x), each read with `halo` voxels around it, chunks merged into
/// tasks of at least `min_chunk` voxels ([`ChunkPlan::new`]): every documented limit is
/// checked here, from the shape and chunks alone, and the largest task's block, as
/// `itemsize`-byte voxels plus the segmentation and, for `gray`, the f32 gray levels, must
/// fit in the memory available. Returns the task bounds per axis (z, y, x): `0, b1, …, n`.
#[pyfunction]
#[pyo3(signature = (shape, chunks, halo, itemsize, gray, min_chunk=chunks::MIN_CHUNK))]
pub fn _plan(
    shape: [usize; 3],
    chunks: [Vec<usize>; 3],
    halo: usize,
    itemsize: usize,
    gray: bool,
    min_chunk: usize,
) -> PyResult<[Vec<usize>; 3]> {
    let plan = ChunkPlan::new(shape, &chunks, halo, min_chunk).or_py_in(F)?;
    let bytes = itemsize + 1 + if gray { 4 } else { 0 };
    plan.check_memory(&format!("{F}: array"), bytes).or_py()?;
    Ok(plan.bounds().clone())
}

/// luz's threshold rule (docs/theory.md §1, `luz_surface::threshold_for`) on a volume's
/// finite range `(lo, hi)`: `given`, or the midpoint; a constant volume is a
/// `luz.NoSurface`.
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

/// A block of any dtype as the estimators read it ([`Block`]): segmented at `threshold`
/// (a bool block is its own segmentation) and, with a `gray_range`, its gray levels on it.
fn block_of<T: Voxel>(
    v: ArrayView3<'_, T>,
    is_bool: bool,
    settings: &ChunkSettings,
) -> Result<Block, PipelineError> {
    let t = if is_bool { 0.5 } else { settings.threshold };
    let mut data = ndarray::Array3::from_elem(v.dim(), false);
    Zip::from(&mut data)
        .and(&v)
        .par_for_each(|b, &x| *b = x.to_f64() >= t);
    let binary = Volume::new(data)?;
    let gray = match settings.gray_range {
        Some(_) if is_bool => None,
        Some(range) => {
            // Non-finite voxels are held at the ends of the whole array's finite range, as
            // `luz.normals` holds them (luz_surface::finite_gray).
            let mut g = ndarray::Array3::from_elem(v.dim(), 0f32);
            Zip::from(&mut g)
                .and(&v)
                .par_for_each(|g, &x| *g = luz_surface::finite_f32(x.to_f64(), range));
            Some(Volume::new(g)?)
        }
        None => None,
    };
    Ok(Block { binary, gray })
}

/// Tracks `block` (a chunk with its halo, whose voxel (0, 0, 0) is voxel `offset` (x, y, z)
/// of the volume) into its piece ([`track_piece`]): the quads whose inside voxel lies in
/// the core `[core_lo, core_hi)` (x, y, z) with their vertices, as `(surfels F×4 int32 in
/// volume voxels, quad vertex keys F×4 int64, vertex keys V int64, normals V×3, vertex
/// positions V×3 in volume voxel coordinates, placement seconds)`. `threshold` is the
/// volume's; `gray_range` its (min, max) for gray blocks (None: the estimators read the
/// segmentation). The block must have the shape `expected` (z, y, x), the chunk grid's;
/// `index` names the task in messages.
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
    let o = Options {
        alpha,
        radius,
        support,
        ..Options::default()
    };
    let settings = ChunkSettings {
        connectivity: self::connectivity(connectivity)?,
        method: method_with(method, &o)?,
        surface: surface_kind(surface)?,
        threshold,
        gray_range,
    };
    let estimator = settings.method.estimator().or_py()?;
    let array = VolumeArray::extract(Func(F), "array", block)?;
    let [nx, ny, nz] = array.dims();
    if let Some(e) = expected
        && e != [nz, ny, nx]
    {
        return Err(invalid(format!(
            "{F}: array: the block of task {} computed to shape {:?}, but the array's \
             chunks give it {:?}: a block function changed its block's shape (declare the \
             shape, or pass chunks= to map_blocks)",
            index.map_or("?".into(), |i| format!("{i:?}")),
            (nz, ny, nx),
            (e[0], e[1], e[2]),
        )));
    }
    let zyx = |p: [i64; 3]| [p[2], p[1], p[0]].map(|c| c.max(0) as usize);
    let lo = zyx(offset);
    let task = Task {
        index: index.unwrap_or_default(),
        core: Region {
            lo: zyx(core_lo),
            hi: zyx(core_hi),
        },
        block: Region {
            lo,
            hi: [lo[0] + nz, lo[1] + ny, lo[2] + nx],
        },
    };
    let is_bool = array.is_bool();
    let piece = with_view!(&array, v => py.detach(|| -> Result<Piece, PipelineError> {
        let block = block_of(v, is_bool, &settings)?;
        track_piece(&block, &task, &settings, estimator.as_ref())
    }))
    .or_py()?;
    let f = piece.surfels.len();
    let surfels = Array2::from_shape_fn((f, 4), |(i, k)| {
        let s = &piece.surfels[i];
        if k == 3 {
            s.direction as i32
        } else {
            s.inside[k]
        }
    });
    let quad_keys = Array2::from_shape_fn((f, 4), |(i, k)| piece.quad_keys[i][k]);
    let rows = |a: &[DVec3]| Array2::from_shape_fn((a.len(), 3), |(i, k)| a[i][k]);
    Ok((
        PyArray2::from_owned_array(py, surfels),
        PyArray2::from_owned_array(py, quad_keys),
        PyArray1::from_vec(py, piece.vertex_keys),
        PyArray2::from_owned_array(py, rows(&piece.normals)),
        PyArray2::from_owned_array(py, rows(&piece.positions)),
        piece.placement_seconds,
    ))
}

/// One surface from the chunks' pieces (concatenated outputs of `_track_chunk`, in task
/// order), stitched by [`chunks::stitch`]: vertices are the distinct keys, components in
/// the order of their smallest key, vertices in key order within one. `positions` (V×3
/// voxel coordinates) places the vertices; without them they sit at their corners.
/// `surface_seconds` is the chunks' placement time. Returns `(Surface, normals V×3)`.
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
    let mut piece_surfels = Vec::with_capacity(f);
    for q in 0..f {
        let direction = Direction::from_index(s[[q, 3]] as usize)
            .ok_or_else(|| invalid(format!("_stitch: surfel {q}: bad direction {}", s[[q, 3]])))?;
        piece_surfels.push(Surfel {
            inside: [s[[q, 0]], s[[q, 1]], s[[q, 2]]],
            direction,
        });
    }
    let row =
        |a: ndarray::ArrayView2<'_, f64>, i: usize| DVec3::new(a[[i, 0]], a[[i, 1]], a[[i, 2]]);
    let piece = Piece {
        surfels: piece_surfels,
        quad_keys: (0..f).map(|q| [0, 1, 2, 3].map(|k| qk[[q, k]])).collect(),
        vertex_keys: vk.to_vec(),
        normals: (0..vk.len()).map(|i| row(n, i)).collect(),
        positions: (0..vk.len())
            .map(|i| match p {
                Some(p) => row(p, i),
                None => {
                    let c = chunks::key_corner(vk[i]);
                    DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64) - DVec3::splat(0.5)
                }
            })
            .collect(),
        placement_seconds: surface_seconds,
    };
    let (mesh, nrm) = py
        .detach(|| chunks::stitch(piece, conn, DVec3::ONE, DVec3::ZERO))
        .or_py()?;
    let mut surface = Surface::voxel(mesh, None, threshold);
    if kind == SurfaceKind::Smooth {
        surface.kind = kind;
        surface.surface_seconds = surface_seconds;
    }
    Ok((surface, crate::normals::normals_array(py, &nrm)))
}

/// Checks that `bytes` more fit in the memory available to this process
/// ([`luz_io::check_memory`], `LUZ_MAX_MEMORY` included): `luz.MemoryLimit` naming `what`
/// and both sizes when they do not.
#[pyfunction]
pub fn _check_memory(what: &str, bytes: u64) -> PyResult<()> {
    luz_io::check_memory(what, bytes).or_py()
}
