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
read_volume(path) -> Volume: (array, spacing), with .geometry, .origin, .affine
read_surface(path) -> (Surface, normals): a surface store luz.dask wrote (zarr)
phantom(kind, size, gray=False, margin=3, tube=None) -> Volume
track(volume, threshold=None, connectivity=6, surface="voxel", values=None) -> Surface
normals(volume, surface="voxel", method="gman", **options) -> (normals, stats)
blob(m, alpha, a) -> Blob  (value / derivative / fourier / xray over arrays)
pattern(aperture="circle", size=512, ...) -> dict of NumPy images
render(scene, spp=None, seed=None) -> dict with "rgb" and "stokes" arrays
luz.dask.track_and_normals(dask_array, threshold=None, method="gman", surface="voxel",
                           out=None, **options)

``surface="smooth"`` (``track``, ``normals``, ``luz.dask``) moves every vertex inside its
cell onto the level set of the voxels' blob expansion (same quads and topology); its
``vertices`` are then the placed positions, still in voxel coordinates.

World coordinates: ``volume.to_world(surface)`` (or ``volume.geometry.to_world``) maps a
surface's vertices, or any (..., 3) points in voxel coordinates, to the file's world
coordinates, ``origin + spacing * v`` per axis (x, y, z): where ``luz surface --out``
writes them in ``.glb``, ``.obj`` and ``.ply`` files.

See ``METHODS`` for every normal method name.
"""

from __future__ import annotations

import os
from typing import Any, Literal, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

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
from . import _luz
from ._luz import (
    METHODS,
    Blob,
    Geometry,
    Surface,
    __version__,
    blob,
    normals,
    pattern,
    render,
    track,
)


class Volume(tuple):
    """A volume and where it is: the tuple ``(array, spacing)`` that ``read_volume`` and
    ``phantom`` return, so ``array, spacing = luz.read_volume(path)`` unpacks as always,
    with the file's world geometry as attributes.

    Attributes
    ----------
    array : ndarray
        The voxels, indexed (z, y, x); also ``volume[0]``.
    spacing : tuple of 3 floats
        Voxel size per array axis (z, y, x); also ``volume[1]``.
    geometry : Geometry
        Origin and spacing; ``geometry.to_world`` maps voxel coordinates to world ones.
    origin : tuple of 3 floats
        World position (x, y, z) of the centre of voxel (0, 0, 0), i.e. of ``array[0, 0, 0]``.
    affine : ndarray, 4×4 float64
        Voxel coordinates (x, y, z, 1) to world (x, y, z, 1). For an array indexed
        (i, j, k) = (x, y, z) as nibabel's are, ``array.T`` goes with this affine.

    The grid's axes are the world's, not flipped: luz keeps spacing (the absolute voxel
    sizes) and origin, and reads a file whose direction matrix flips an axis in the
    file's voxel order (docs/python.md).
    """

    geometry: Geometry

    def __new__(cls, array: npt.NDArray[Any], geometry: Geometry) -> Volume:
        if not isinstance(geometry, Geometry):
            raise ArgumentTypeError(
                f"luz.Volume: geometry = {geometry!r} ({type(geometry).__name__}): "
                "expected a luz.Geometry"
            )
        self = super().__new__(cls, (array, geometry.spacing))
        self.geometry = geometry
        return self

    def __getnewargs__(self) -> Tuple[npt.NDArray[Any], Geometry]:  # type: ignore[override]
        return (self[0], self.geometry)

    @property
    def array(self) -> npt.NDArray[Any]:
        """The voxels, indexed (z, y, x)."""
        return self[0]

    @property
    def spacing(self) -> Tuple[float, float, float]:
        """Voxel size per array axis (z, y, x)."""
        return self[1]

    @property
    def origin(self) -> Tuple[float, float, float]:
        """World position (x, y, z) of the centre of voxel (0, 0, 0)."""
        return self.geometry.origin

    @property
    def affine(self) -> npt.NDArray[np.float64]:
        """4×4 float64: voxel coordinates (x, y, z, 1) to world (x, y, z, 1)."""
        return self.geometry.affine

    def to_world(self, points: Union[Surface, npt.ArrayLike]) -> npt.NDArray[np.float64]:
        """World coordinates of a ``Surface``'s vertices (in their order) or of points
        (..., 3) in voxel coordinates (x, y, z): ``origin + spacing * v`` per axis."""
        return self.geometry.to_world(points)

    def to_voxel(self, points: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Voxel coordinates (x, y, z) of world points (..., 3): the inverse of ``to_world``."""
        return self.geometry.to_voxel(points)

    def __repr__(self) -> str:
        a = self[0]
        return (
            f"luz.Volume(array of dtype {a.dtype} and shape {a.shape}, "
            f"spacing={self[1]}, origin={self.origin})"
        )


def read_volume(path: Union[str, os.PathLike[str]]) -> Volume:
    """Reads a volume file in any format luz reads: raw with a JSON sidecar (NAME.json),
    NRRD (.nrrd/.nhdr), MetaImage (.mha/.mhd), VTK ImageData (.vti), NIfTI-1/2 (.nii,
    .nii.gz), DICOM (a file or a series directory).

    Returns
    -------
    Volume
        The tuple ``(array, spacing)``: array, C-ordered, indexed (z, y, x), x fastest as in
        raw files, of the file's dtype (uint8, uint16, int16, float32 or float64); spacing,
        the voxel size per array axis (z, y, x) in the file's units. Its ``geometry``,
        ``origin`` and ``affine`` place it in the world as the tool does (NRRD ``space
        origin``, MetaImage ``Offset``, VTI ``Origin``, NIfTI sform or qform translation,
        DICOM ``ImagePositionPatient``; 0 where the file gives none).

    Raises
    ------
    luz.FileError (OSError)
        The file cannot be read, or is not a regular file (a FIFO, a device).
    luz.FormatError (ValueError)
        The file is malformed.
    luz.LimitExceeded, luz.MemoryLimit (ValueError)
        Its sizes exceed luz's limits or the available memory.
    luz.ArgumentTypeError (TypeError)
        `path` is not a str or os.PathLike.
    """
    return Volume(*_luz.read_volume(path))


def phantom(
    kind: Literal["ball", "torus"],
    size: int,
    gray: bool = False,
    margin: Optional[int] = None,
    tube: Optional[float] = None,
) -> Volume:
    """luz's analytic phantoms (docs/theory.md §1): a ball of diameter D, or a torus (axis
    z, R = D/3, r = D/6 unless `tube` gives r) in a grid of D + 2·margin unit voxels
    centred on the world origin.

    Parameters
    ----------
    kind : {"ball", "torus"}
    size : int
        D, lattice points along the outer diameter.
    gray : bool
        False: the binary phantom (a voxel is object iff its centre is in the solid) as a
        bool array. True: the partial-volume fraction of each voxel (8³ samples) as float32.
    margin : int, optional
        Background voxels on each side (None: 3).
    tube : float, optional
        Torus tube radius r in voxels (then R = D/2 − r).

    Returns
    -------
    Volume
        ``(array, spacing)``: array indexed (z, y, x), spacing (1.0, 1.0, 1.0); its
        ``origin`` puts the solid's centre at the world origin, where
        ``luz surface --phantom`` writes it.
    """
    return Volume(*_luz.phantom(kind, size, gray=gray, margin=margin, tube=tube))


def read_surface(path: Union[str, os.PathLike[str]]) -> Tuple[Surface, np.ndarray]:
    """Reads a surface store that ``luz.dask.track_and_normals(..., out=path)`` wrote
    (a zarr group, ``luz.surface_store``) into memory: ``(Surface, normals)``, as
    ``track_and_normals`` returns them without ``out``. Needs the ``zarr`` package."""
    from .surface_store import read_surface as read

    return read(path)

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
    "Geometry",
    "Surface",
    "Volume",
    "__version__",
    "blob",
    "normals",
    "pattern",
    "phantom",
    "read_surface",
    "read_volume",
    "render",
    "track",
]
