"""luz for Python: smooth blob normals for voxel surfaces on NumPy arrays.

Arrays are indexed ``(z, y, x)`` (C order, x fastest, as raw files store them); vertex
positions and normals are ``(x, y, z)`` in voxel coordinates (voxel ``(i, j, k)`` is
centred at ``(i, j, k)``). Every function releases the GIL while it computes and raises
the exceptions of ``luz.errors`` with luz's own messages: ``LuzError`` at the root, and
``InvalidArgument`` (also a ``ValueError``; ``ArgumentTypeError`` for wrong types is also
a ``TypeError``), ``FormatError``, ``NoSurface``, ``LimitExceeded`` (``ValueError``;
``MemoryLimit`` is also a ``MemoryError``) and ``FileError`` (an ``OSError``). A message
names the function and argument, the value and what is accepted.

Functions
---------
read_volume(path) -> (array, spacing)
phantom(kind, size, gray=False, margin=3, tube=None) -> (array, spacing)
track(volume, threshold=None, connectivity=6, surface="voxel", values=None) -> Surface
normals(volume, surface="voxel", method="gman", **options) -> (normals, stats)
blob(m, alpha, a) -> Blob  (value / derivative / fourier / xray over arrays)
pattern(aperture="circle", size=512, ...) -> dict of NumPy images
render(scene, spp=None, seed=None) -> dict with "rgb" and "stokes" arrays
luz.dask.track_and_normals(dask_array, threshold=None, method="gman", surface="voxel",
                           **options)

``surface="smooth"`` (``track``, ``normals``, ``luz.dask``) moves every vertex inside its
cell onto the level set of the voxels' blob expansion (same quads and topology); its
``vertices`` are then the placed positions, still in voxel coordinates.

See ``METHODS`` for every normal method name.
"""

from .errors import (
    ArgumentTypeError,
    FileError,
    FormatError,
    InvalidArgument,
    LimitExceeded,
    LuzError,
    MemoryLimit,
    NoSurface,
)
from ._luz import (
    METHODS,
    Blob,
    Surface,
    __version__,
    blob,
    normals,
    pattern,
    phantom,
    read_volume,
    render,
    track,
)

__all__ = [
    "ArgumentTypeError",
    "FileError",
    "FormatError",
    "InvalidArgument",
    "LimitExceeded",
    "LuzError",
    "MemoryLimit",
    "NoSurface",
    "METHODS",
    "Blob",
    "Surface",
    "__version__",
    "blob",
    "normals",
    "pattern",
    "phantom",
    "read_volume",
    "render",
    "track",
]
