"""luz over chunked volumes: surface tracking and normals on a Dask array.

The array is rechunked to the tasks (chunks smaller than ``min_chunk`` merged), and each
task's block gets a halo of neighbouring voxels from the blocks next to it by
``dask.array.overlap.overlap`` (``boundary="none"``: no padding past the volume's faces),
so each chunk of the source is read and decompressed once. Each block is tracked on its
own (luz-pipeline's chunked tracking, in Rust) and keeps the quads whose inside voxel lies
in the task's own region; the halo is one voxel for the tracker plus the method's reach
(the blob radius of GMAN, the ball of ii, ...), and for the smooth surface at least what
its placement reads (16 voxels: the gray placement blob's reach of 10 around the vertices
up to six quad rings away, which its fold guard links), so every kept quad, every vertex
position and every normal at its vertices is what the whole volume gives. The tasks'
quads are then stitched into one surface by global vertex keys (the voxel corner and
which of the surfaces meeting there the vertex belongs to).

Only the chunk with its halo is in a worker's memory at a time, so a volume larger than a
worker's memory limit works; the surface and normals are gathered on the client.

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
from typing import Any, Optional, Sequence, Tuple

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
                    "support", "halo", "surface", "gray_range", "min_chunk"]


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


def _pieces(array, bounds, halo, threshold, gray_range, connectivity, method, opts, surface):
    """The tasks' pieces as a Dask array of objects, one per task (z, y, x), built with
    array operations: the array rechunked to the task bounds, its halos exchanged between
    neighbouring blocks by ``dask.array.overlap.overlap`` (each chunk of the source is read
    once; ``boundary="none"``: nothing past the volume's faces), and ``_luz._track_chunk``
    mapped over the blocks."""
    import dask.array as da

    sizes = tuple(tuple(int(b) for b in np.diff(axis)) for axis in bounds)
    if sizes != tuple(tuple(int(c) for c in axis) for axis in array.chunks):
        array = array.rechunk(sizes)
    # Tasks are at least the halo wide, so only next neighbours are read; an axis with one
    # task has none.
    depth = {a: (halo if len(sizes[a]) > 1 else 0) for a in range(3)}
    blocks = da.overlap.overlap(array, depth=depth, boundary="none")
    expected = blocks.chunks

    def one(block, block_info=None):
        where = tuple(block_info[0]["chunk-location"])
        lo = [int(bounds[a][where[a]]) for a in range(3)]
        hi = [int(bounds[a][where[a] + 1]) for a in range(3)]
        start = [max(l - depth[a], 0) for a, l in enumerate(lo)]
        piece = _luz._track_chunk(
            np.asarray(block), start[::-1], lo[::-1], hi[::-1], threshold, gray_range,
            connectivity, method, surface=surface,
            expected=[expected[a][where[a]] for a in range(3)], index=list(where), **opts)
        out = np.empty((1, 1, 1), dtype=object)
        out[0, 0, 0] = piece
        return out

    return blocks.map_blocks(one, dtype=object, chunks=((1,) * len(sizes[0]),
                             (1,) * len(sizes[1]), (1,) * len(sizes[2])),
                             meta=np.empty((0, 0, 0), dtype=object))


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
    **compute_kwargs: Any,
) -> Tuple[_luz.Surface, np.ndarray]:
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
    **compute_kwargs
        Passed to ``dask.compute`` (e.g. ``scheduler=``).

    Returns
    -------
    (Surface, normals)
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
    min_chunk = _luz._arg(_TRACK, "min_chunk", min_chunk, "count?")
    if min_chunk is None:
        min_chunk = max(MIN_CHUNK, halo)
    elif min_chunk > 0:
        # Halos come from next neighbours only (dask.array.overlap).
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
    pieces = _pieces(array, bounds, halo, t, gray_range, connectivity, method, opts, surface)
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
