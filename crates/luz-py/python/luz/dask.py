"""luz over chunked volumes: surface tracking and normals on a Dask array.

Each chunk is read with a halo of neighbouring voxels (as ``dask.array.map_overlap`` reads
them, with ``boundary="none"``: no padding past the volume's faces), tracked on its own,
and keeps the quads whose inside voxel lies in the chunk itself; the halo is one voxel
for the tracker plus the method's reach (the blob radius of GMAN, the ball of ii, ...),
and for the smooth surface at least what its placement reads (12 voxels: the placement
blob's reach of 6 around the vertices up to six quad rings away, which its fold guard
links), so every kept quad, every vertex position and every normal at its vertices is
what the whole volume gives. The chunks' quads are then stitched into one surface by
global vertex keys (the voxel corner and which of the surfaces meeting there the vertex
belongs to).

Only the chunk with its halo is in a worker's memory at a time, so a volume larger than a
worker's memory limit works; the surface and normals are gathered on the client.
"""

from __future__ import annotations

import math
from typing import Any, Optional, Tuple

import numpy as np

from . import _luz

__all__ = ["track_and_normals", "halo_for"]


def halo_for(method: str = "gman", surface: str = "voxel", **options: Any) -> int:
    """The halo (voxels) each chunk is read with for ``method`` and its options on the
    ``surface`` ("voxel" or "smooth") surface.

    Raises ValueError for methods that are not local (SMAN fits the whole volume) and for
    a bad ``surface``.
    """
    return _luz._halo(method, surface=surface, **options)


def _finite_range(array: Any) -> Tuple[float, float]:
    """Smallest and largest finite value of a Dask array (NaN, NaN if there is none)."""
    import dask
    import dask.array as da

    if np.issubdtype(array.dtype, np.floating):
        finite = da.where(da.isfinite(array), array, np.nan)
        lo, hi = dask.compute(da.nanmin(finite), da.nanmax(finite))
    else:
        lo, hi = dask.compute(array.min(), array.max())
    return float(lo), float(hi)


def _chunk(block, offset, core_lo, core_hi, threshold, gray_range, connectivity, method, opts,
           surface):
    """One chunk with its halo: its own quads, their vertices' normals and positions (see
    _luz)."""
    return _luz._track_chunk(
        np.asarray(block),
        offset,
        core_lo,
        core_hi,
        threshold,
        gray_range,
        connectivity,
        method,
        surface=surface,
        **opts,
    )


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
    **compute_kwargs: Any,
) -> Tuple[_luz.Surface, np.ndarray]:
    """Tracks the surface of a chunked volume and estimates its vertex normals.

    Parameters
    ----------
    array : dask.array.Array, shape (z, y, x)
        The volume, e.g. ``dask.array.from_zarr(path)``: bool (segmented) or any integer
        or float dtype. Chunks may have any (also uneven) sizes.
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
    """
    import dask

    if getattr(array, "ndim", None) != 3 or not hasattr(array, "chunks"):
        raise ValueError(
            f"array: expected a 3-D dask array (z, y, x), got {type(array).__name__} "
            f"with shape {getattr(array, 'shape', '?')}"
        )
    opts = {k: v for k, v in dict(alpha=alpha, radius=radius, support=support).items() if v is not None}
    need = _luz._halo(method, surface=surface, **opts)
    if halo is None:
        halo = need
    elif halo < need:
        raise ValueError(
            f"halo = {halo}: method {method!r} on the {surface} surface reads {need} voxels "
            "around a chunk"
        )
    is_bool = array.dtype == np.bool_
    if is_bool:
        t, gray_range = 0.5, None
    else:
        lo, hi = _finite_range(array)
        if threshold is None and not (math.isfinite(lo) and math.isfinite(hi)):
            raise ValueError("the volume has no finite value")
        t = _luz._threshold_for(lo, hi, threshold)
        # The estimators normalise the f32 gray levels by their own range (luz.normals).
        gray_range = (float(np.float32(lo)), float(np.float32(hi)))
    nz, ny, nx = array.shape
    bounds = [np.cumsum((0,) + tuple(c)) for c in array.chunks]
    tasks = []
    for iz in range(len(array.chunks[0])):
        for iy in range(len(array.chunks[1])):
            for ix in range(len(array.chunks[2])):
                lo_zyx = [int(bounds[a][i]) for a, i in enumerate((iz, iy, ix))]
                hi_zyx = [int(bounds[a][i + 1]) for a, i in enumerate((iz, iy, ix))]
                a0 = [max(l - halo, 0) for l in lo_zyx]
                a1 = [min(h + halo, n) for h, n in zip(hi_zyx, (nz, ny, nx))]
                block = array[a0[0] : a1[0], a0[1] : a1[1], a0[2] : a1[2]]
                tasks.append(
                    dask.delayed(_chunk, pure=True)(
                        block,
                        a0[::-1],
                        lo_zyx[::-1],
                        hi_zyx[::-1],
                        t,
                        gray_range,
                        connectivity,
                        method,
                        opts,
                        surface,
                    )
                )
    parts = dask.compute(*tasks, **compute_kwargs)
    surfels, quad_keys, vertex_keys, normals, positions = (
        np.concatenate([p[i] for p in parts]) for i in range(5)
    )
    if len(surfels) == 0:
        raise ValueError(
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
