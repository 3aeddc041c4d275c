"""luz over chunked volumes: surface tracking and normals on a Dask array.

The array is rechunked to the tasks (chunks smaller than ``min_chunk`` merged), and each
task's block gets a halo of neighbouring voxels from the blocks next to it, as
``dask.array.overlap.overlap`` with ``boundary="none"`` would give it (no padding past the
volume's faces) but from copies of the neighbours' faces, edges and corners, so that each
chunk of the source is read and decompressed once and freed once its own task has run. Each block is tracked on its
own (luz-pipeline's chunked tracking, in Rust) and keeps the quads whose inside voxel lies
in the task's own region; the halo is one voxel for the tracker plus the method's reach
(the blob radius of GMAN, the ball of ii, ...), and for the smooth surface at least what
its placement reads (16 voxels: the gray placement blob's reach of 10 around the vertices
up to six quad rings away, which its fold guard links), so every kept quad, every vertex
position and every normal at its vertices is what the whole volume gives. The tasks'
quads are then stitched into one surface by global vertex keys (the voxel corner and
which of the surfaces meeting there the vertex belongs to).

Only the chunk with its halo is in a worker's memory at a time, so a volume larger than a
worker's memory limit works. Without ``out`` the surface and normals are gathered on the
client; with ``out=PATH`` they are written from the workers to a zarr surface store
(``luz.surface_store``) and the client holds three numbers per task: each task keeps its
piece, sends its neighbours the vertex keys on its core's faces, writes the vertices no
earlier task (z, y, x order) has, and names its quads' vertices by their global rows.

Limits, checked from the array's shape and chunks before anything is computed: a side of
at most ``MAX_SIDE`` = 2**19 - 1 voxels (the key packing), at most ``MAX_CHUNKS`` = 2**20
chunks, and the largest task's block with its halo within the memory available. Chunks
smaller than ``min_chunk`` (default ``max(MIN_CHUNK, halo)``, ``MIN_CHUNK`` = 32, and
never less than the halo) voxels per axis are merged with their neighbours into one task:
a task's block is its own
region plus the halo on each side, so a 2-voxel chunk with the halo of 7 reads 16**3
voxels to keep 2**3, and Dask's overhead per task dominates.
"""

from __future__ import annotations

import math
import os
from typing import Any, Optional, Sequence, Tuple, Union

import numpy as np

from . import _luz
from .errors import ArgumentTypeError, InvalidArgument

__all__ = ["track_and_normals", "halo_for", "MAX_SIDE", "MAX_CHUNKS", "MIN_CHUNK"]

#: The largest side (voxels) of an array: the vertex keys pack 19 bits per axis.
MAX_SIDE = 2**19 - 1
#: The most chunks an array may have (each chunk is at least one task of Dask's graph).
MAX_CHUNKS = 2**20
#: Chunks smaller than this (voxels per axis) are merged with their neighbours into one
#: task (default of ``min_chunk``; at least the halo).
MIN_CHUNK = 32

_TRACK = "luz.dask.track_and_normals"
_HALO = "luz.dask.halo_for"
_OPTIONS = {"alpha": "real?", "radius": "real?", "support": "real?"}
_TRACK_ARGUMENTS = ["array", "threshold", "method", "connectivity", "alpha", "radius",
                    "support", "halo", "surface", "gray_range", "min_chunk", "out"]


def _options(func: str, options: dict) -> dict:
    """The method options given (not None), each checked as luz.normals checks it."""
    out = {}
    for k, v in options.items():
        if k not in _OPTIONS:
            raise InvalidArgument(
                f"{func}: {k} = {v!r}: unknown option: expected alpha, radius or support"
            )
        v = _luz._arg(func, k, v, _OPTIONS[k])
        if v is not None:
            out[k] = v
    return out


def halo_for(method: str = "gman", surface: str = "voxel", **options: Any) -> int:
    """The halo (voxels) each chunk is read with for ``method`` and its options on the
    ``surface`` ("voxel" or "smooth") surface.

    Raises luz.InvalidArgument (a ValueError) for methods that are not local (SMAN fits
    the whole volume) and for a bad ``surface``, luz.ArgumentTypeError for arguments of
    the wrong type, luz.LimitExceeded when the method reads farther than the largest
    volume side (``MAX_SIDE``).
    """
    method = _luz._arg(_HALO, "method", method, "str")
    surface = _luz._arg(_HALO, "surface", surface, "str")
    return _luz._halo(method, surface=surface, **_options(_HALO, options))



class _Cell(np.ndarray):
    """A 1×1×1 object array holding one task's result (a piece, its ownership, its rows),
    so the tasks' results form a Dask array of one block per task. Its size for Dask
    (``dask.sizeof``) is what it holds, not one pointer: the distributed scheduler then
    runs each task where its piece is, and moves only the seams."""


def _cell(value: Any) -> _Cell:
    """``value`` in a ``_Cell``."""
    cell = np.empty((1, 1, 1), dtype=object).view(_Cell)
    cell[0, 0, 0] = value
    return cell


def _register_cell_size() -> None:
    """Tells ``dask.sizeof`` the size of a ``_Cell`` (run on import, so on every worker
    that unpickles a task of this module)."""
    try:
        from dask.sizeof import sizeof
    except ImportError:  # dask is optional for the rest of the package
        return

    @sizeof.register(_Cell)
    def _(cell):
        return 64 + sum(sizeof(v) for v in cell.ravel())


_register_cell_size()


def _describe(value: Any) -> str:
    """``value`` as messages show it: an array's type, dtype and shape, else its repr."""
    if hasattr(value, "dtype") and hasattr(value, "shape") and getattr(value, "ndim", 0):
        return f"{type(value).__name__} of dtype {value.dtype} and shape {value.shape}"
    r = repr(value)
    return f"{r[:57] + '...' if len(r) > 60 else r} ({type(value).__name__})"


def _finite_range(array: Any, compute_kwargs: dict) -> Tuple[float, float]:
    """Smallest and largest finite value of a Dask array (NaN, NaN if there is none)."""
    import dask
    import dask.array as da

    if np.issubdtype(array.dtype, np.floating):
        finite = da.where(da.isfinite(array), array, np.nan)
        lo, hi = dask.compute(da.nanmin(finite), da.nanmax(finite), **compute_kwargs)
    else:
        lo, hi = dask.compute(array.min(), array.max(), **compute_kwargs)
    return float(lo), float(hi)


def _checked(array: Any) -> Any:
    """``array`` with every block checked, as it is computed, against the chunk grid: a
    block whose shape, dimensions or dtype differ from what ``array.chunks`` and
    ``array.dtype`` declare (a ``map_blocks`` function that changed it) raises
    luz.InvalidArgument naming the block, instead of giving another surface."""
    chunks, dtype = array.chunks, array.dtype

    def check(block, block_info=None):
        where = block_info[0]["chunk-location"] if block_info else None
        expected = tuple(chunks[a][where[a]] for a in range(3)) if where else None
        shape = getattr(block, "shape", None)
        if expected is not None and shape != expected:
            raise InvalidArgument(
                f"{_TRACK}: array: block {where} computed to shape {shape}, but the "
                f"array's chunks give it {expected}: a block function changed the shape "
                "of its block (declare it with map_blocks(..., chunks=...))"
            )
        if getattr(block, "dtype", None) != dtype:
            raise InvalidArgument(
                f"{_TRACK}: array: block {where} computed to dtype "
                f"{getattr(block, 'dtype', type(block).__name__)}, but the array declares "
                f"{dtype} (declare it with map_blocks(..., dtype=...))"
            )
        return block

    return array.map_blocks(check, dtype=dtype)


def _compact(piece, voxel: bool):
    """A piece as a task of a surface store keeps it until its rows are written: quads as
    indices (uint32) into its own vertices instead of keys, normals as float32 (what the
    store holds), and on the voxel surface no positions (a vertex sits at its key's corner
    minus ½): 52 (smooth: 76) instead of 104 bytes per vertex and quad."""
    surfels, quad_keys, keys, normals, positions, seconds = piece
    sorter = np.argsort(keys, kind="stable")
    local = sorter[np.searchsorted(keys, quad_keys, sorter=sorter)].astype(np.uint32)
    return (surfels, local, keys, normals.astype(np.float32), None if voxel else positions,
            seconds)


def _corner_positions(keys: np.ndarray) -> np.ndarray:
    """The voxel-surface positions (x, y, z) of vertex keys: their corners minus ½."""
    return np.stack(_key_corners(keys), axis=1).astype(np.float64) - 0.5


def _face(block: np.ndarray, index: tuple) -> np.ndarray:
    """A copy of the part ``index`` of a block that a neighbour reads as its halo: a copy,
    not a view, so that the block is freed once its own task has read it."""
    return np.array(block[index], copy=True)


def _track_block(parts, where, start, lo, hi, expected, args, opts, compact):
    """One task: its block assembled from ``parts`` (the 3×3×3 nested lists of its own
    chunk and its neighbours' faces, ``np.block`` order) and tracked into its piece."""
    block = np.block(parts) if isinstance(parts, list) else parts
    threshold, gray_range, connectivity, method, surface = args
    piece = _luz._track_chunk(block, start[::-1], lo[::-1], hi[::-1], threshold, gray_range,
                              connectivity, method, surface=surface, expected=expected,
                              index=list(where), **opts)
    return _cell(_compact(piece, surface == "voxel") if compact else piece)


def _pieces(array, bounds, halo, threshold, gray_range, connectivity, method, opts, surface,
            compact=False):
    """The tasks' pieces as a Dask array of objects, one per task (z, y, x): the array
    rechunked to the task bounds; each chunk cut into copies of the faces, edges and
    corners its neighbours read as their halos (as ``dask.array.overlap`` would with
    ``boundary="none"``, nothing past the volume's faces, but copies instead of views,
    which would keep every chunk alive until its last neighbour ran); each task's block
    assembled from its chunk and its neighbours' parts and given to ``_luz._track_chunk``.
    Each chunk of the source is read once. Pieces are ``_compact``-ed for a surface store."""
    import dask.array as da
    from dask.base import tokenize
    from dask.highlevelgraph import HighLevelGraph

    sizes = tuple(tuple(int(b) for b in np.diff(axis)) for axis in bounds)
    if sizes != tuple(tuple(int(c) for c in axis) for axis in array.chunks):
        array = array.rechunk(sizes)
    # Tasks are at least the halo wide, so only next neighbours are read; an axis with one
    # task has none.
    depth = [halo if len(sizes[a]) > 1 else 0 for a in range(3)]
    grid = tuple(len(s) for s in sizes)
    token = tokenize(array.name, bounds, halo, threshold, gray_range, connectivity, method,
                     opts, surface, compact)
    faces, name = f"luz-halo-{token}", f"luz-piece-{token}"
    side = {-1: lambda a: slice(-depth[a], None), 0: lambda a: slice(None),
            1: lambda a: slice(0, depth[a])}
    layer = {}
    args = (threshold, gray_range, connectivity, method, surface)
    for w in np.ndindex(*grid):
        parts = []
        for dz in (-1, 0, 1):
            plane = []
            for dy in (-1, 0, 1):
                row = []
                for dx in (-1, 0, 1):
                    d = (dz, dy, dx)
                    n = tuple(w[a] + d[a] for a in range(3))
                    if any(not 0 <= n[a] < grid[a] or (d[a] and not depth[a])
                           for a in range(3)):
                        continue
                    if d == (0, 0, 0):
                        row.append((array.name, *n))
                        continue
                    # The part of neighbour n next to w: its side facing w on each axis.
                    key = (faces, *n, *[-x for x in d])
                    layer[key] = (_face, (array.name, *n),
                                  tuple(side[d[a]](a) for a in range(3)))
                    row.append(key)
                if row:
                    plane.append(row)
            if plane:
                parts.append(plane)
        lo = [int(bounds[a][w[a]]) for a in range(3)]
        hi = [int(bounds[a][w[a] + 1]) for a in range(3)]
        start = [max(lo[a] - depth[a], 0) for a in range(3)]
        stop = [min(hi[a] + depth[a], int(bounds[a][-1])) for a in range(3)]
        expected = [stop[a] - start[a] for a in range(3)]
        if len(parts) == 1 and len(parts[0]) == 1 and len(parts[0][0]) == 1:
            parts = parts[0][0][0]  # no neighbour: the chunk itself
        layer[(name, *w)] = (_track_block, parts, w, start, lo, hi, expected, args, opts,
                             compact)
    graph = HighLevelGraph.from_collections(name, layer, dependencies=[array])
    return da.Array(graph, name, tuple((1,) * g for g in grid), dtype=object,
                    meta=np.empty((0, 0, 0), dtype=object))


_KEY_MASK = (1 << 19) - 1  # KEY_AXIS_BITS of the vertex keys (Surface.vertex_keys)


def _key_corners(keys: np.ndarray):
    """The volume corners (x, y, z) that vertex keys name (the key layout of
    ``Surface.vertex_keys``: ``((z·2¹⁹ + y)·2¹⁹ + x)·64 + u``)."""
    c = keys >> 6
    return c & _KEY_MASK, (c >> 19) & _KEY_MASK, c >> 38


def _on_core_faces(keys: np.ndarray, lo, hi) -> np.ndarray:
    """Whether the corner of each vertex key lies on a face of the core ``[lo, hi)``
    (z, y, x): the only vertices a neighbouring task's quads can share."""
    x, y, z = _key_corners(keys)
    return ((z == lo[0]) | (z == hi[0]) | (y == lo[1]) | (y == hi[1])
            | (x == lo[2]) | (x == hi[2]))


def _seam(block, lo, hi) -> np.ndarray:
    """The vertex keys of a task's piece on its core's faces (what it sends neighbours)."""
    keys = block[0, 0, 0][2]
    return keys[_on_core_faces(keys, lo, hi)]


def _ownership(block, lo, hi, *lower_seams) -> np.ndarray:
    """Which vertices of a task's piece it writes: those no task earlier in (z, y, x)
    order has (a shared vertex is written once, by the first task that has it, as the
    in-memory stitch keeps the first). ``lower_seams`` are the seams of the neighbouring
    tasks before it. Returns, in a 1×1×1 object array, the rows owned, their seam (keys on
    the core's faces, sorted, with their rows among the owned) and the counts."""
    piece = block[0, 0, 0]
    keys = piece[2]
    if lower_seams:
        own = np.flatnonzero(~np.isin(keys, np.concatenate(lower_seams)))
    else:
        own = np.arange(len(keys))
    rows = np.flatnonzero(_on_core_faces(keys[own], lo, hi))
    order = np.argsort(keys[own][rows], kind="stable")
    return _cell({"own": own, "seam_keys": keys[own][rows][order], "seam_rows": rows[order],
                  "counts": (len(own), len(piece[0]), piece[5])})


def _table(ownership) -> dict:
    """What a task's later neighbours read of its ownership: its seam keys (sorted) and
    their rows among the vertices it owns."""
    mine = ownership[0, 0, 0]
    return {"seam_keys": mine["seam_keys"], "seam_rows": mine["seam_rows"]}


def _counts(block) -> np.ndarray:
    """(owned vertices, quads, placement seconds) of an ownership cell, as a 1×1×1×3 array."""
    return np.asarray(block[0, 0, 0]["counts"], dtype=np.float64).reshape(1, 1, 1, 3)


def _rows(block, ownership, first, lower, lower_first) -> _Cell:
    """A task's rows of the surface store: its owned vertices (whose first row is
    ``first``) and its quads, their vertices as global rows: its own, or those of the
    earlier neighbour that owns them (``lower``: their ``_table``s, whose first rows are
    ``lower_first``), found in that neighbour's seam."""
    surfels, local, keys, normals, positions = block[0, 0, 0][:5]  # a _compact piece
    mine = ownership[0, 0, 0]
    own = mine["own"]
    row = np.full(len(keys), -1, dtype=np.int64)
    row[own] = first + np.arange(len(own))
    for table, base in zip(lower, lower_first):
        miss = np.flatnonzero(row < 0)
        seam = table["seam_keys"]
        if len(miss) == 0:
            break
        if len(seam) == 0:
            continue
        at = np.minimum(np.searchsorted(seam, keys[miss]), len(seam) - 1)
        hit = seam[at] == keys[miss]
        row[miss[hit]] = base + table["seam_rows"][at[hit]]
    if (row < 0).any():
        from .errors import LuzError

        raise LuzError(f"{_TRACK}: vertex key {int(keys[row < 0][0])} of a task is owned by "
                       "no neighbouring task (a bug: please report it)")
    vertices = _corner_positions(keys[own]) if positions is None else positions[own]
    return _cell({"vertices": vertices, "normals": normals[own],
                  "vertex_keys": keys[own], "quads": row[local], "surfels": surfels})


def _column(cell, array: str) -> np.ndarray:
    """One array of a task's rows (``_rows``)."""
    return cell[0, 0, 0][array]


def _write_store(pieces, bounds, out, attributes, compute_kwargs):
    """Writes the tasks' pieces to the surface store ``out`` from where they were computed
    (the workers): the pieces are kept there; each task sends its neighbours only its seam
    (the vertex keys on its core's faces) and its owned rows' numbering; the client gathers
    three numbers per task (owned vertices, quads, seconds) to place every task's rows, and
    the rows go to zarr through Dask's rechunk to the store's chunks. Returns the counts."""
    import dask.array as da
    from dask.base import tokenize
    from dask.highlevelgraph import HighLevelGraph

    from .errors import NoSurface
    from .surface_store import ARRAYS, ROWS_PER_CHUNK, StoreWriter

    pieces = pieces.persist(**compute_kwargs)
    grid = pieces.numblocks
    tasks = list(np.ndindex(*grid))
    place = {w: i for i, w in enumerate(tasks)}
    core = {w: ([int(bounds[a][w[a]]) for a in range(3)],
                [int(bounds[a][w[a] + 1]) for a in range(3)]) for w in tasks}

    # The neighbouring tasks before each task in (z, y, x) order (the order of `tasks`).
    earlier = {w: [n for d in np.ndindex(3, 3, 3)
                   if (n := tuple(w[a] + d[a] - 1 for a in range(3))) in place and n < w]
               for w in tasks}

    token = tokenize(pieces.name, out, "luz-surface-store")
    cells = tuple((1,) * g for g in grid)
    seam, owner = f"luz-seam-{token}", f"luz-owner-{token}"
    layer = {(seam, *w): (_seam, (pieces.name, *w), *core[w]) for w in tasks}
    layer.update({(owner, *w): (_ownership, (pieces.name, *w), *core[w],
                                *[(seam, *n) for n in earlier[w]]) for w in tasks})
    graph = HighLevelGraph.from_collections(owner, layer, dependencies=[pieces])
    ownership = da.Array(graph, owner, cells, dtype=object,
                         meta=np.empty((0, 0, 0), dtype=object)).persist(**compute_kwargs)
    counts = ownership.map_blocks(_counts, dtype=np.float64, new_axis=3,
                                  chunks=cells + ((3,),)).compute(**compute_kwargs)
    n_vertices = counts[..., 0].astype(np.int64).ravel()
    n_quads = counts[..., 1].astype(np.int64).ravel()
    if n_quads.sum() == 0:
        raise NoSurface(f"{_TRACK}: the volume has no surface at the threshold "
                        f"{attributes['threshold']}")
    first = np.concatenate([[0], np.cumsum(n_vertices)[:-1]])
    name, table = f"luz-rows-{token}", f"luz-table-{token}"
    layer = {(table, *w): (_table, (owner, *w)) for w in tasks}
    layer.update({(name, *w): (_rows, (pieces.name, *w), (owner, *w), int(first[place[w]]),
                               [(table, *n) for n in earlier[w]],
                               [int(first[place[n]]) for n in earlier[w]]) for w in tasks})
    graph = HighLevelGraph.from_collections(name, layer, dependencies=[pieces, ownership])
    rows = da.Array(graph, name, cells, dtype=object, meta=np.empty((0, 0, 0), dtype=object))
    sources = {}
    for array, (cols, dtype) in ARRAYS.items():
        sizes = tuple(int(c) for c in (n_quads if array in ("quads", "surfels")
                                       else n_vertices))
        part = f"luz-{array}-{token}"
        tail = () if cols is None else (0,)
        layer = {(part, i, *tail): (_column, (name, *w), array) for i, w in enumerate(tasks)}
        g = HighLevelGraph.from_collections(part, layer, dependencies=[rows])
        chunks = (sizes,) if cols is None else (sizes, (cols,))
        meta = np.empty((0,) * len(chunks), dtype=dtype)
        sources[array] = da.Array(g, part, chunks, dtype=dtype, meta=meta).rechunk(
            {0: ROWS_PER_CHUNK})
    totals = {"vertices": int(n_vertices.sum()), "quads": int(n_quads.sum())}
    attributes = {**attributes, "surface_seconds": float(counts[..., 2].sum()),
                  "tasks": list(grid)}
    with StoreWriter(out, totals["vertices"], totals["quads"], attributes) as store:
        names = list(ARRAYS)
        da.store([sources[a] for a in names], [store.arrays[a] for a in names],
                 lock=False, optimize_graph=False, **compute_kwargs)
        store.commit()
    del pieces, ownership
    return {"path": out, **totals}


def track_and_normals(
    array: Any,
    threshold: Optional[float] = None,
    method: str = "gman",
    *,
    connectivity: int = 6,
    alpha: Optional[float] = None,
    radius: Optional[float] = None,
    support: Optional[float] = None,
    halo: Optional[int] = None,
    surface: str = "voxel",
    gray_range: Optional[Sequence[float]] = None,
    min_chunk: Optional[int] = None,
    out: Optional[Union[str, "os.PathLike[str]"]] = None,
    **compute_kwargs: Any,
) -> Union[Tuple[_luz.Surface, np.ndarray], dict]:
    """Tracks the surface of a chunked volume and estimates its vertex normals.

    Every argument and every limit (``MAX_SIDE``, ``MAX_CHUNKS``, the memory of the
    largest task) is checked from the array's shape, dtype and chunks before anything is
    computed.

    Parameters
    ----------
    array : dask.array.Array, shape (z, y, x)
        The volume, e.g. ``dask.array.from_zarr(path)``: bool (segmented) or any integer
        or float dtype. Chunks may have any (also uneven) sizes; chunks smaller than
        ``min_chunk`` are merged with their neighbours into one task. Each block, as it
        is computed, must have the shape and dtype its chunk declares.
    threshold : float, optional
        Object iff value >= threshold; default midway between the smallest and largest
        finite value of the whole array (luz's rule). Ignored for bool arrays.
    method : str
        A local normal method: face-average, sobel-trilinear, sobel-tricubic,
        sobel-bspline, gman[:ALPHA], ii[:R], covariance-blob[:A]. SMAN is not local
        (its fit spans the volume) and is refused.
    connectivity : {6, 18}
        Object connectivity of the tracker.
    alpha, radius, support : float, optional
        The method's options, as for ``luz.normals``.
    halo : int, optional
        Voxels read around each chunk; default ``halo_for(method, surface, ...)``. A
        smaller halo is refused (the result would differ from the in-memory one).
    surface : {"voxel", "smooth"}
        The voxel surface, or the smooth one (vertices placed inside their cells on the
        level set of the voxels' blob expansion, as ``luz.track(..., surface="smooth")``);
        on the smooth surface the normals are those ``luz.normals`` gives on it.
    gray_range : (float, float), optional
        The smallest and largest finite value of a gray-level array, by which its gray
        levels are normalised (and whose midpoint is the default threshold); default:
        computed in one pass over the array (a reduction that reads each chunk once more:
        the normalisation, and the value that the outside of the volume reads as, must be
        the whole array's before any task starts). With ``threshold`` and ``gray_range``
        given (or ``threshold`` with face-average on the voxel surface, which reads no
        gray level), nothing is computed before the chunks, and each chunk is read once.
    min_chunk : int, optional
        The smallest side (voxels) of a task: neighbouring chunks are merged until each
        task is at least this wide (or the whole axis); default ``max(MIN_CHUNK, halo)``,
        and never less than the halo (a halo comes from the next blocks only).
    out : str or os.PathLike, optional
        A directory to write the surface to as a zarr store (``luz.surface_store``:
        ``vertices``, ``normals`` (float32), ``vertex_keys``, ``quads`` as global rows,
        ``surfels``, and the run's parameters as attributes), from where the pieces were
        computed: the surface never passes through the client, which gathers three
        numbers per task, and each task sends its neighbours only the vertices on its
        faces. The store is written beside ``out`` and renamed into place when complete;
        an existing ``out`` is replaced only if it is a surface store luz wrote. On a
        cluster, ``out`` must be on a file system every worker sees. ``luz.read_surface``
        reads it back.
    **compute_kwargs
        Passed to ``dask.compute`` (e.g. ``scheduler=``).

    Returns
    -------
    dict, with ``out``
        ``{"path": out, "vertices": V, "quads": F}``.
    (Surface, normals), without ``out``
        The stitched surface (vertices in x, y, z voxel coordinates of the whole array;
        within each component vertices are ordered by ``vertex_keys``) and its V×3 unit
        normals. Quad count, Euler characteristic and components equal those of
        ``luz.track`` on the whole array, the vertices of a smooth surface and the normals
        those of ``luz.track`` and ``luz.normals`` (the gray levels normalised by the whole
        array's range) to rounding. A stitched smooth surface has ``surface_seconds`` summed
        over the chunks and no held-back counts (``held_off_level`` is None: each chunk
        counts the vertices of its halo too).

    Raises
    ------
    luz.ArgumentTypeError (TypeError, ValueError)
        An argument of the wrong type (``array`` not a 3-D Dask array of bool, integer or
        float voxels, ``threshold`` a str, ``connectivity`` a float, ...).
    luz.InvalidArgument (ValueError)
        A bad value, unknown chunk sizes, or a block that computes to another shape or
        dtype than its chunk declares.
    luz.LimitExceeded, luz.MemoryLimit (ValueError)
        A side over ``MAX_SIDE``, more than ``MAX_CHUNKS`` chunks, a task larger than the
        memory available.
    luz.NoSurface (ValueError)
        A constant array without a threshold, or a threshold selecting no voxel.
    """
    import difflib

    import dask

    from .errors import LimitExceeded, NoSurface

    # Keywords go on to dask.compute, which ignores those it does not know: one that is a
    # misspelt argument of this function would be dropped silently.
    for key in compute_kwargs:
        close = difflib.get_close_matches(key, _TRACK_ARGUMENTS, n=1, cutoff=0.75)
        if close:
            raise InvalidArgument(
                f"{_TRACK}: {key} = {compute_kwargs[key]!r}: unknown argument (did you mean "
                f"{close[0]}?); other keywords go to dask.compute"
            )

    if (
        getattr(array, "ndim", None) != 3
        or not hasattr(array, "chunks")
        or not hasattr(array, "map_blocks")
    ):
        raise ArgumentTypeError(
            f"{_TRACK}: array = {_describe(array)}: expected a 3-D dask array (z, y, x) "
            "of bool, integer or float voxels"
        )
    if array.dtype.kind not in "biuf":
        raise ArgumentTypeError(
            f"{_TRACK}: array = {_describe(array)}: expected a 3-D dask array (z, y, x) "
            "of bool, integer or float voxels"
        )
    if any(isinstance(c, float) and math.isnan(c) for axis in array.chunks for c in axis):
        raise InvalidArgument(
            f"{_TRACK}: array = {_describe(array)}: its chunk sizes are unknown (NaN); "
            "call array.compute_chunk_sizes() first"
        )
    threshold = _luz._arg(_TRACK, "threshold", threshold, "real?")
    method = _luz._arg(_TRACK, "method", method, "str")
    connectivity = _luz._arg(_TRACK, "connectivity", connectivity, "int")
    if connectivity not in (6, 18):
        raise InvalidArgument(f"{_TRACK}: connectivity = {connectivity!r}: must be 6 or 18")
    surface = _luz._arg(_TRACK, "surface", surface, "str")
    opts = _options(_TRACK, dict(alpha=alpha, radius=radius, support=support))
    need = _luz._halo(method, surface=surface, **opts)
    halo = _luz._arg(_TRACK, "halo", halo, "count?")
    if halo is None:
        halo = need
    elif halo < need:
        raise InvalidArgument(
            f"{_TRACK}: halo = {halo}: method {method!r} on the {surface} surface reads "
            f"{need} voxels around a chunk (a smaller halo would change the result)"
        )
    elif halo > MAX_SIDE:
        raise LimitExceeded(
            f"{_TRACK}: halo = {halo}: over the limit of {MAX_SIDE} (the largest side)"
        )
    if out is not None:
        from .surface_store import check_destination

        out = check_destination(_TRACK, out)
    min_chunk = _luz._arg(_TRACK, "min_chunk", min_chunk, "count?")
    if min_chunk is None:
        min_chunk = max(MIN_CHUNK, halo)
    elif min_chunk > 0:
        # Halos come from next neighbours only.
        min_chunk = max(min_chunk, halo)
    if gray_range is not None:
        if isinstance(gray_range, (str, bytes)) or not hasattr(gray_range, "__len__") \
                or len(gray_range) != 2:
            raise ArgumentTypeError(
                f"{_TRACK}: gray_range = {_describe(gray_range)}: expected a pair "
                "(min, max) of real numbers, or None"
            )
        lo, hi = (_luz._arg(_TRACK, "gray_range", g, "real") for g in gray_range)
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
            raise InvalidArgument(
                f"{_TRACK}: gray_range = {tuple(gray_range)!r}: must be finite with "
                "min <= max"
            )
        gray_range = (lo, hi)
    is_bool = array.dtype == np.bool_
    reads_gray = not is_bool and not (method == "face-average" and surface == "voxel")
    nz, ny, nx = array.shape
    bounds = _luz._plan(
        (nz, ny, nx),
        tuple(tuple(int(c) for c in axis) for axis in array.chunks),
        halo,
        array.dtype.itemsize,
        reads_gray,
        min_chunk,
    )
    # Nothing has been computed so far; from here on every block is checked as it comes.
    array = _checked(array)
    if is_bool:
        t, gray_range = 0.5, None
    else:
        if gray_range is None and (threshold is None or reads_gray):
            lo, hi = _finite_range(array, compute_kwargs)
        elif gray_range is not None:
            lo, hi = gray_range
        else:
            lo, hi = math.nan, math.nan
        if threshold is None and not (math.isfinite(lo) and math.isfinite(hi)):
            raise NoSurface(f"{_TRACK}: the volume has no finite value")
        t = _luz._threshold_for(lo, hi, threshold)
        # The estimators normalise the f32 gray levels by their own range (luz.normals).
        gray_range = (float(np.float32(lo)), float(np.float32(hi))) if reads_gray else None
    pieces = _pieces(array, bounds, halo, t, gray_range, connectivity, method, opts, surface,
                     compact=out is not None)
    if out is not None:
        attributes = {"shape": [nz, ny, nx], "threshold": t, "method": method,
                      "options": opts, "surface": surface, "connectivity": connectivity,
                      "halo": halo, "gray_range": None if gray_range is None
                      else list(gray_range), "coordinates": "voxel (x, y, z)",
                      "luz_version": _luz.__version__}
        return _write_store(pieces, bounds, out, attributes, compute_kwargs)
    parts = list(pieces.compute(**compute_kwargs).ravel())
    surfels, quad_keys, vertex_keys, normals, positions = (
        np.concatenate([p[i] for p in parts]) for i in range(5)
    )
    if len(surfels) == 0:
        raise NoSurface(
            f"the volume has no surface: no voxel is >= the threshold {t}"
            if not is_bool
            else "the volume has no surface: no object voxel"
        )
    return _luz._stitch(
        surfels,
        quad_keys,
        vertex_keys,
        normals,
        t,
        connectivity,
        positions=positions,
        surface=surface,
        surface_seconds=float(sum(p[5] for p in parts)),
    )
