"""Type stubs of the extension module luz._luz (see luz/__init__.py for the conventions).

Errors: every function raises the classes of ``luz.errors`` (re-exported by ``luz``)::

    LuzError(Exception)
    ├── InvalidArgument(LuzError, ValueError)            bad value, option, name or array
    │   └── ArgumentTypeError(InvalidArgument, TypeError)   wrong type, dtype or ndim
    ├── FormatError(LuzError, ValueError)                malformed file or scene
    ├── NoSurface(LuzError, ValueError)                  constant volume, empty threshold
    ├── LimitExceeded(LuzError, ValueError)              over a documented limit
    │   └── MemoryLimit(LimitExceeded, MemoryError)      more memory than available
    └── FileError(LuzError, OSError)                     unreadable or non-regular file

Type rules: a ``float`` argument takes a Python or NumPy real scalar (or a 0-d array),
never a str, bytes, bool, complex or array; an ``int`` argument takes a Python or NumPy
integer, never a float (``6.0``) or a bool; a ``bool`` argument takes ``True``/``False``
(or NumPy's); ``None`` only where the signature says ``Optional``. A wrong type raises
``ArgumentTypeError`` with "FUNCTION: ARGUMENT = VALUE (TYPE): expected ...".
"""

import os
from typing import Any, Literal, Mapping, Optional, Sequence, Tuple, TypedDict, Union

import numpy as np
import numpy.typing as npt

__version__: str
METHODS: str

Spacing = Tuple[float, float, float]
PhantomSpec = Union[Tuple[str, int], Tuple[str, int, int], Mapping[str, Any]]
SurfaceKind = Literal["voxel", "smooth"]

class Surface:
    """A tracked surface in x, y, z voxel coordinates: vertices at voxel corners (voxel
    surface) or placed inside their cells (smooth surface), the same quads either way."""

    @property
    def vertices(self) -> npt.NDArray[np.float64]:
        """V×3 vertex positions (x, y, z voxel coordinates): corners (half-integers) on the
        voxel surface, the placed positions on the smooth one."""
    @property
    def quads(self) -> npt.NDArray[np.uint32]:
        """F×4 vertex indices, counter-clockwise seen from outside."""
    @property
    def surfels(self) -> npt.NDArray[np.int32]:
        """F×4: inside voxel x, y, z and outward direction 0..6 (+x, -x, +y, -y, +z, -z)."""
    @property
    def face_normals(self) -> npt.NDArray[np.float64]:
        """F×3 outward axis direction of each quad."""
    @property
    def vertex_keys(self) -> npt.NDArray[np.int64]:
        """V keys naming each vertex in the whole volume (corner and umbrella)."""
    @property
    def euler(self) -> int:
        """V - E + F summed over components."""
    @property
    def components(self) -> int:
        """Number of connected surfaces."""
    @property
    def component_euler(self) -> list[int]:
        """Euler characteristic of each component."""
    @property
    def edges(self) -> int:
        """Number of edges E."""
    @property
    def connectivity(self) -> int:
        """Object connectivity, 6 or 18."""
    @property
    def threshold(self) -> float:
        """Threshold of the segmentation (object iff value >= threshold)."""
    @property
    def kind(self) -> SurfaceKind:
        """"voxel" or "smooth"."""
    @property
    def surface_seconds(self) -> float:
        """Seconds the smooth surface's placement took (0.0 for the voxel surface)."""
    @property
    def held_off_level(self) -> Optional[int]:
        """Vertices whose cell the field's level set misses (None: voxel or stitched)."""
    @property
    def held_folds(self) -> Optional[int]:
        """Vertices pulled back against folds (None: voxel or stitched surface)."""
    @property
    def max_offset(self) -> float:
        """Largest per-axis distance (voxels) of a vertex from its corner: 0 or <= 0.5."""
    def __len__(self) -> int: ...

Points = Union[Surface, npt.ArrayLike]

class Geometry:
    """Where a volume's voxels are in the world: the origin (world x, y, z of the centre of
    voxel (0, 0, 0)) and the spacing, the grid's axes along the world's. Voxel coordinates
    v (x, y, z) are at origin + spacing * v per axis, where the tool's .glb/.obj/.ply
    files put them."""

    def __init__(
        self,
        spacing: Sequence[float] = (1.0, 1.0, 1.0),
        origin: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> None:
        """`spacing` per array axis (z, y, x), each > 0; `origin` (x, y, z), finite."""
    @property
    def origin(self) -> Tuple[float, float, float]:
        """World position (x, y, z) of the centre of voxel (0, 0, 0)."""
    @property
    def spacing(self) -> Spacing:
        """Voxel size per array axis (z, y, x)."""
    @property
    def affine(self) -> npt.NDArray[np.float64]:
        """4×4: voxel coordinates (x, y, z, 1) to world (x, y, z, 1)."""
    def to_world(self, points: Points) -> npt.NDArray[np.float64]:
        """World coordinates of a Surface's vertices (V×3, in order) or of points (..., 3)
        in voxel coordinates (x, y, z)."""
    def to_voxel(self, points: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Voxel coordinates (x, y, z) of world points (..., 3)."""

class Blob:
    """Kaiser-Bessel blob b(r) of order m, taper alpha and radius a (docs/theory.md §2)."""

    def __init__(self, m: int, alpha: float, a: float) -> None: ...
    @property
    def m(self) -> int: ...
    @property
    def alpha(self) -> float: ...
    @property
    def a(self) -> float: ...
    def value(self, r: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """b(r) at radii r."""
    def derivative(self, r: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """db/dr at radii |r|."""
    def fourier(self, freq: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """3-D Fourier transform at spatial frequencies (cycles per unit)."""
    def xray(self, s: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Line integral at distance s from the centre."""

class NormalStats(TypedDict, total=False):
    method: str
    vertices: int
    fallbacks: int
    reasons: dict[str, int]
    seconds: float
    cpu_seconds: Optional[float]
    source: Literal["binary", "gray"]
    surface: SurfaceKind
    surface_seconds: float
    held_off_level: Optional[int]
    held_folds: Optional[int]
    count: int
    ms: float
    rms: float
    mean_deg: float
    p50_deg: float
    p95_deg: float
    p99_deg: float
    max_deg: float

def read_volume(path: Union[str, os.PathLike[str]]) -> Tuple[npt.NDArray[Any], Geometry]:
    """A volume file as an array (z, y, x) and its Geometry (spacing per array axis
    (z, y, x), origin); ``luz.read_volume`` wraps the pair as a ``luz.Volume``.

    Raises FileError (unreadable, missing, not a regular file), FormatError (malformed),
    LimitExceeded / MemoryLimit (over a limit or the memory available)."""

def phantom(
    kind: Literal["ball", "torus"],
    size: int,
    gray: bool = False,
    margin: Optional[int] = None,
    tube: Optional[float] = None,
) -> Tuple[npt.NDArray[Any], Geometry]:
    """luz's ball or torus phantom: bool (binary) or float32 (gray) array (z, y, x) and
    its Geometry (unit spacing, the solid centred on the world origin); ``luz.phantom``
    wraps the pair as a ``luz.Volume``."""

def track(
    volume: npt.NDArray[Any],
    threshold: Optional[float] = None,
    connectivity: int = 6,
    surface: SurfaceKind = "voxel",
    *,
    values: Optional[npt.NDArray[Any]] = None,
) -> Surface:
    """Every connected boundary surface of the segmented volume (docs/theory.md §1); with
    surface="smooth" its vertices placed on the smooth surface of `values` (default
    `volume`)."""

def normals(
    volume: npt.NDArray[Any],
    surface: Union[Surface, SurfaceKind] = "voxel",
    method: str = "gman",
    *,
    alpha: Optional[float] = None,
    radius: Optional[float] = None,
    support: Optional[float] = None,
    coefficients: Optional[Union[str, os.PathLike[str]]] = None,
    iterations: Optional[int] = None,
    band: Optional[int] = None,
    smooth: Optional[float] = None,
    error_against: Optional[PhantomSpec] = None,
    repeat: int = 1,
) -> Tuple[npt.NDArray[np.float64], NormalStats]:
    """V×3 unit normals of the surface's vertices by any method, and their statistics.

    ``repeat`` is 1..=1000 (LimitExceeded above)."""

def blob(m: int, alpha: float, a: float) -> Blob:
    """A Kaiser-Bessel blob whose transforms take arrays."""

def pattern(
    aperture: str = "circle",
    size: int = 512,
    pad: int = 2,
    form: Literal["modulus", "squared", "log-squared"] = "log-squared",
    log_weight: float = 1000.0,
    normalise: Literal["peak", "excluding-peak", "energy", "none"] = "peak",
    layout: Literal["corner", "centered", "centred"] = "corner",
    supersample: int = 4,
    pitch_um: Optional[float] = None,
) -> dict[str, Any]:
    """The Fraunhofer pattern of an aperture: intensity, image, aperture and figures."""

def render(
    scene: Union[str, os.PathLike[str]], spp: Optional[int] = None, seed: Optional[int] = None
) -> dict[str, Any]:
    """A TOML scene (path or text) rendered: rgb (h, w, 3) and stokes (h, w, 3, 4) or None."""

def _arg(func: str, name: str, value: Any, kind: str) -> Any:
    """``value`` converted as ``kind`` ("real", "int", "count", "str", "bool", a trailing
    "?" allowing None) with the messages of argument ``name`` of ``func``."""

def _plan(
    shape: Sequence[int],
    chunks: Sequence[Sequence[int]],
    halo: int,
    itemsize: int,
    gray: bool,
    min_chunk: int = 32,
) -> list[list[int]]:
    """The task bounds per axis (z, y, x) of luz.dask, every limit checked."""

def _halo(
    method: str,
    alpha: Optional[float] = None,
    radius: Optional[float] = None,
    support: Optional[float] = None,
    surface: SurfaceKind = "voxel",
) -> int: ...
def _track_chunk(
    block: npt.NDArray[Any],
    offset: Sequence[int],
    core_lo: Sequence[int],
    core_hi: Sequence[int],
    threshold: float,
    gray_range: Optional[Tuple[float, float]],
    connectivity: int = 6,
    method: str = "gman",
    alpha: Optional[float] = None,
    radius: Optional[float] = None,
    support: Optional[float] = None,
    surface: SurfaceKind = "voxel",
    expected: Optional[Sequence[int]] = None,
    index: Optional[Sequence[int]] = None,
) -> Tuple[
    npt.NDArray[np.int32],
    npt.NDArray[np.int64],
    npt.NDArray[np.int64],
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    float,
]: ...
def _stitch(
    surfels: npt.NDArray[np.int32],
    quad_keys: npt.NDArray[np.int64],
    vertex_keys: npt.NDArray[np.int64],
    normals: npt.NDArray[np.float64],
    threshold: float,
    connectivity: int = 6,
    positions: Optional[npt.NDArray[np.float64]] = None,
    surface: SurfaceKind = "voxel",
    surface_seconds: float = 0.0,
) -> Tuple[Surface, npt.NDArray[np.float64]]: ...
def _threshold_for(lo: float, hi: float, given: Optional[float] = None) -> float: ...
def _check_memory(what: str, bytes: int) -> None: ...
