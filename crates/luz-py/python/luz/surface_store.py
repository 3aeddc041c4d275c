"""Surfaces in zarr stores: what ``luz.dask.track_and_normals(..., out=PATH)`` writes from
the workers, and ``read_surface``, which reads it back.

A surface store is a zarr group (format 3) of five arrays, each chunked along its rows:

* ``vertices``: V×3 float64, the vertex positions in voxel coordinates (x, y, z) of the
  whole volume (voxel ``(i, j, k)`` centred at ``(i, j, k)``), as ``Surface.vertices``;
* ``normals``: V×3 float32, the unit normals;
* ``vertex_keys``: V int64, the global vertex keys (``Surface.vertex_keys``: the corner
  ``((z·2¹⁹ + y)·2¹⁹ + x)`` times 64 plus which of the surfaces meeting at that corner);
* ``quads``: F×4 int64, each quad's vertices as rows of ``vertices``, counter-clockwise
  seen from outside;
* ``surfels``: F×4 int32, each quad's inside voxel (x, y, z) and its face direction
  (0..5: −x, +x, −y, +y, −z, +z).

The group's attributes say what made it: ``"luz"`` = ``"surface"``, the format version,
the volume's shape (z, y, x), the threshold, method, surface kind, connectivity, halo,
the counts, and the seconds the smooth surface's placement took. Rows are in the order of
the tasks (z, y, x) and, within a task, in the order it tracked them, so a store can be
read a task's rows at a time; ``read_surface`` puts them in ``luz.track``'s order.

A store is written into a temporary directory beside the destination and renamed into
place when it is complete, so a reader never sees half of one; an existing destination is
replaced only if it is itself a luz surface store (never a volume or another store).
"""

from __future__ import annotations

import math
import os
import shutil
import uuid
from typing import Any, Tuple, Union

import numpy as np

from . import _luz
from .errors import ArgumentTypeError, FileError, FormatError, InvalidArgument

__all__ = ["read_surface", "FORMAT_VERSION", "ROWS_PER_CHUNK"]

#: The version of the layout above, in the group's ``"format"`` attribute.
FORMAT_VERSION = 1
#: Rows per zarr chunk of every array of a store (16 MiB of float64 vertices).
ROWS_PER_CHUNK = 1 << 19

#: The arrays of a store: name -> (columns, dtype).
ARRAYS = {
    "vertices": (3, np.float64),
    "normals": (3, np.float32),
    "vertex_keys": (None, np.int64),
    "quads": (4, np.int64),
    "surfels": (4, np.int32),
}

_READ = "luz.read_surface"


def _path(func: str, name: str, path: Any) -> str:
    """``path`` as a str, or luz.ArgumentTypeError naming ``name``."""
    if not isinstance(path, (str, os.PathLike)):
        raise ArgumentTypeError(
            f"{func}: {name} = {path!r} ({type(path).__name__}): expected a path (str or "
            "os.PathLike) of a directory"
        )
    return os.fspath(path)


def is_surface_store(path: str) -> bool:
    """Whether ``path`` is a zarr group that luz wrote as a surface store."""
    import zarr

    try:
        group = zarr.open_group(path, mode="r")
    except Exception:  # not a zarr group at all
        return False
    return group.attrs.get("luz") == "surface"


def check_destination(func: str, out: Any) -> str:
    """The destination ``out`` as a str, refused (luz.InvalidArgument naming it) when it
    exists and is not a luz surface store, or when its parent directory does not exist."""
    out = _path(func, "out", out)
    parent = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(parent):
        raise FileError(f"{func}: out = {out!r}: its directory {parent!r} does not exist")
    if os.path.lexists(out) and not is_surface_store(out):
        raise InvalidArgument(
            f"{func}: out = {out!r}: exists and is not a surface store luz wrote (a "
            "volume, or another file); refusing to replace it"
        )
    return out


class StoreWriter:
    """A surface store being written: its arrays in a temporary group beside ``out``,
    renamed over ``out`` by ``commit`` and removed by ``abandon`` (or on an exception in a
    ``with`` block)."""

    def __init__(self, out: str, vertices: int, quads: int, attributes: dict):
        import zarr

        self.out = out
        head, tail = os.path.split(os.path.abspath(out))
        self.temporary = os.path.join(head, f".{tail}.partial-{os.getpid()}-{uuid.uuid4().hex}")
        group = zarr.open_group(self.temporary, mode="w", zarr_format=3)
        rows = {"vertices": vertices, "normals": vertices, "vertex_keys": vertices,
                "quads": quads, "surfels": quads}
        self.arrays = {}
        for name, (cols, dtype) in ARRAYS.items():
            n = rows[name]
            shape = (n,) if cols is None else (n, cols)
            chunks = (max(1, min(n, ROWS_PER_CHUNK)),) + shape[1:]
            self.arrays[name] = group.create_array(name, shape=shape, chunks=chunks,
                                                   dtype=dtype)
        group.attrs.update({"luz": "surface", "format": FORMAT_VERSION,
                            "vertices": vertices, "quads": quads, **attributes})

    def commit(self) -> None:
        """Moves the finished store to ``out``, replacing a surface store there."""
        old = None
        if os.path.lexists(self.out):
            old = f"{self.temporary}.old"
            os.rename(self.out, old)
        os.rename(self.temporary, self.out)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)

    def abandon(self) -> None:
        """Removes the temporary store."""
        shutil.rmtree(self.temporary, ignore_errors=True)

    def __enter__(self) -> "StoreWriter":
        return self

    def __exit__(self, kind, value, traceback) -> None:
        if kind is not None:
            self.abandon()


def read_surface(path: Union[str, os.PathLike]) -> Tuple["_luz.Surface", np.ndarray]:
    """Reads a surface store (``luz.dask.track_and_normals(..., out=path)``) into memory.

    Returns
    -------
    (Surface, normals)
        The surface and its V×3 normals, as ``luz.dask.track_and_normals`` returns them
        without ``out``: the same vertices, quads and components, in the same order (the
        normals were stored as float32).

    Raises
    ------
    luz.FileError (OSError)
        No store at ``path``.
    luz.FormatError (ValueError)
        ``path`` is not a luz surface store, has a newer format, or its arrays contradict
        its attributes or each other (names the array and both shapes).
    luz.MemoryLimit
        The surface does not fit in the memory available.
    """
    import zarr

    path = _path(_READ, "path", path)
    if not os.path.exists(path):
        raise FileError(f"{_READ}: path = {path!r}: no such file or directory")
    try:
        group = zarr.open_group(path, mode="r")
    except Exception as e:
        raise FormatError(f"{_READ}: {path!r}: not a surface store luz wrote (not a "
                          f"zarr group: {e})") from None
    attrs = dict(group.attrs)
    if attrs.get("luz") != "surface":
        raise FormatError(f"{_READ}: {path!r}: not a surface store luz wrote (no "
                          "attribute luz = 'surface')")
    if attrs.get("format", 0) > FORMAT_VERSION:
        raise FormatError(f"{_READ}: {path!r}: format {attrs.get('format')} is newer than "
                          f"this luz reads ({FORMAT_VERSION})")
    rows = {"vertices": attrs.get("vertices"), "quads": attrs.get("quads")}
    arrays = {}
    for name, (cols, dtype) in ARRAYS.items():
        if name not in group:
            raise FormatError(f"{_READ}: {path!r}: no array {name!r}")
        a = group[name]
        n = rows["quads" if name in ("quads", "surfels") else "vertices"]
        want = (n,) if cols is None else (n, cols)
        if tuple(a.shape) != want:
            raise FormatError(f"{_READ}: {path!r}: array {name!r} has shape "
                              f"{tuple(a.shape)}, the attributes give {want}")
        arrays[name] = a
    v, f = rows["vertices"], rows["quads"]
    # What the arrays and the stitch below hold, checked before anything is read.
    _luz._check_memory(f"{_READ}: {path!r}: {v} vertices and {f} quads",
                       v * (8 * 3 + 4 * 3 + 8 + 96 + 24) + f * (32 + 16 + 32 + 56))
    try:
        threshold = float(attrs.get("threshold", 0.5))
        connectivity = int(attrs.get("connectivity", 6))
        surface = str(attrs.get("surface", "voxel"))
        seconds = float(attrs.get("surface_seconds", 0.0))
    except (TypeError, ValueError) as e:
        raise FormatError(f"{_READ}: {path!r}: a bad attribute ({e})") from None
    if not (math.isfinite(threshold) and math.isfinite(seconds) and seconds >= 0
            and connectivity in (6, 18) and surface in ("voxel", "smooth")):
        raise FormatError(
            f"{_READ}: {path!r}: attributes threshold = {threshold!r}, connectivity = "
            f"{connectivity!r}, surface = {surface!r}, surface_seconds = {seconds!r}: "
            "expected a finite threshold, connectivity 6 or 18, surface voxel or smooth "
            "and finite seconds >= 0")
    keys = arrays["vertex_keys"][:]
    quads = arrays["quads"][:]
    if f and (quads.min() < 0 or quads.max() >= v):
        raise FormatError(f"{_READ}: {path!r}: array 'quads' names rows outside 0..{v}")
    quad_keys = keys[quads]
    del quads
    return _luz._stitch(
        arrays["surfels"][:],
        quad_keys,
        keys,
        arrays["normals"][:].astype(np.float64),
        threshold,
        connectivity,
        positions=arrays["vertices"][:],
        surface=surface,
        surface_seconds=seconds,
    )
