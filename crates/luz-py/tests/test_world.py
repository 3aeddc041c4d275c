"""World coordinates: `luz.read_volume`'s geometry places a surface where the tool's mesh
files place it (`luz surface --out x.obj`), for files with an origin and anisotropic
spacing."""

import os
import pathlib
import pickle
import struct
import subprocess

import numpy as np
import pytest

import luz

REPO = pathlib.Path(__file__).resolve().parents[3]
SPACING_XYZ = (0.5, 0.75, 1.25)
ORIGIN = (10.5, -20.25, 3.125)
THRESHOLD = 500


def world_volume():
    """An int16 volume (z, y, x) = (15, 18, 21) holding a gray ball off its centre, so that
    a swapped axis or a lost origin moves the surface."""
    g, _ = luz.phantom("ball", 9, gray=True, margin=1)
    v = np.zeros((15, 18, 21), dtype=np.int16)
    v[2:13, 5:16, 8:19] = (g * 1000).astype(np.int16)
    return v


def write_nrrd(path, v, spacing_xyz, origin):
    """An attached little-endian NRRD with `space directions` and `space origin`."""
    nz, ny, nx = v.shape
    sx, sy, sz = spacing_xyz
    header = (
        "NRRD0004\ntype: int16\ndimension: 3\nspace: right-anterior-superior\n"
        f"sizes: {nx} {ny} {nz}\n"
        f"space directions: ({sx},0,0) (0,{sy},0) (0,0,{sz})\n"
        f"space origin: ({origin[0]},{origin[1]},{origin[2]})\n"
        "endian: little\nencoding: raw\n\n"
    )
    path.write_bytes(header.encode() + v.astype("<i2").tobytes())


def write_nifti(path, v, srow):
    """A NIfTI-1 file (int16) whose sform (sform_code 1, qform_code 0) is the 3×4 `srow`."""
    nz, ny, nx = v.shape
    h = bytearray(348)
    struct.pack_into("<i", h, 0, 348)
    struct.pack_into("<8h", h, 40, 3, nx, ny, nz, 1, 1, 1, 1)
    struct.pack_into("<hh", h, 70, 4, 16)  # datatype int16, bitpix
    pixdim = [abs(srow[i][i]) for i in range(3)]
    struct.pack_into("<8f", h, 76, 1.0, *pixdim, 1.0, 0.0, 0.0, 0.0)
    struct.pack_into("<fff", h, 108, 352.0, 1.0, 0.0)  # vox_offset, scl_slope, scl_inter
    struct.pack_into("<hh", h, 252, 0, 1)  # qform_code, sform_code
    for r, row in enumerate(srow):
        struct.pack_into("<4f", h, 280 + 16 * r, *row)
    h[344:348] = b"n+1\0"
    path.write_bytes(bytes(h) + b"\0" * 4 + v.astype("<i2").tobytes())


def tool_obj_vertices(tmp_path, *args):
    """The vertices of the OBJ file `luz surface ARGS --out x.obj` writes, in its order."""
    exe = pathlib.Path(os.environ.get("LUZ_BIN", REPO / "target" / "release" / "luz"))
    if not exe.exists():
        pytest.skip(f"the luz binary {exe} is not built (cargo build --release -p luz-cli)")
    out = tmp_path / "tool.obj"
    subprocess.run([str(exe), "surface", *map(str, args), "--out", str(out)], check=True,
                   capture_output=True)
    rows = [line.split()[1:] for line in out.read_text().splitlines() if line.startswith("v ")]
    return np.array(rows, dtype=np.float64)


def check_world(tmp_path, path, threshold=None, surface="voxel"):
    vol = luz.read_volume(path)
    s = luz.track(vol.array, threshold=threshold, surface=surface)
    args = ["--volume", path, "--surface", surface]
    if threshold is not None:
        args += ["--threshold", threshold]
    tool = tool_obj_vertices(tmp_path, *args)
    world = vol.to_world(s)
    assert world.shape == tool.shape == (len(s), 3)
    np.testing.assert_allclose(world, tool, rtol=0, atol=1e-5)
    return vol, s, world, tool


@pytest.mark.parametrize("surface", ["voxel", "smooth"])
def test_world_nrrd_with_origin_matches_the_tool(tmp_path, surface):
    v = world_volume()
    path = tmp_path / "v.nrrd"
    write_nrrd(path, v, SPACING_XYZ, ORIGIN)
    vol, s, world, tool = check_world(tmp_path, path, THRESHOLD, surface)
    array, spacing = vol  # still unpacks as (array, spacing)
    np.testing.assert_array_equal(array, v)
    assert spacing == vol.spacing == SPACING_XYZ[::-1] and vol.origin == ORIGIN
    if surface == "voxel":
        np.testing.assert_array_equal(world, tool)  # the same arithmetic, printed exactly
    # The docs' rule, by hand: origin + vertices · spacing (x, y, z).
    np.testing.assert_allclose(world, np.add(ORIGIN, s.vertices * spacing[::-1]), atol=1e-12)
    # The affine says the same.
    h = np.c_[s.vertices, np.ones(len(s))] @ vol.affine.T
    np.testing.assert_allclose(h[:, :3], world, atol=1e-12)
    np.testing.assert_allclose(vol.to_voxel(world), s.vertices, atol=1e-12)


@pytest.mark.parametrize("flip", [False, True], ids=["sform", "sform-flipped-x"])
def test_world_nifti_with_sform_matches_the_tool(tmp_path, flip):
    v = world_volume()
    sx, sy, sz = SPACING_XYZ
    srow = [[-sx if flip else sx, 0, 0, ORIGIN[0]], [0, sy, 0, ORIGIN[1]],
            [0, 0, sz, ORIGIN[2]]]
    path = tmp_path / "v.nii"
    write_nifti(path, v, srow)
    vol, s, world, tool = check_world(tmp_path, path, THRESHOLD)
    np.testing.assert_array_equal(vol.array, v)
    assert vol.spacing == SPACING_XYZ[::-1] and vol.origin == ORIGIN
    # The origin is the sform's translation and the voxel sizes are |pixdim|: luz keeps
    # the grid's axes along the world's, flipped or not (docs/python.md).
    expected = np.diag([sx, sy, sz, 1.0])
    expected[:3, 3] = ORIGIN
    np.testing.assert_array_equal(vol.affine, expected)
    np.testing.assert_array_equal(world, tool)


def test_world_fixtures_with_origins_match_the_tool(tmp_path):
    """Every volume fixture of the repository (MetaImage, VTI, NIfTI-1/2, DICOM) lands
    where the tool puts it."""
    formats = REPO / "tests" / "data" / "formats"
    files = [f for f in sorted(formats.iterdir())
             if f.suffix in {".mha", ".mhd", ".vti", ".nii", ".gz"}]
    files.append(REPO / "tests" / "data" / "dicom" / "series")
    moved = 0
    for f in files:
        vol, _, _, _ = check_world(tmp_path, f)
        moved += vol.origin != (0.0, 0.0, 0.0)
    assert moved > 0  # at least one fixture has an origin


def test_world_phantom_matches_the_tool(tmp_path):
    ball = luz.phantom("ball", 9)
    world = ball.to_world(luz.track(ball.array))
    tool = tool_obj_vertices(tmp_path, "--phantom", "ball", "--size", 9)
    np.testing.assert_array_equal(world, tool)
    assert ball.origin == (-7.0, -7.0, -7.0)  # 15 voxels centred on the world origin
    np.testing.assert_allclose(world.mean(axis=0), 0.0, atol=1e-12)


def test_world_geometry_object():
    g = luz.Geometry(spacing=(3.0, 2.0, 0.5), origin=(1.0, 2.0, 3.0))
    assert g.spacing == (3.0, 2.0, 0.5) and g.origin == (1.0, 2.0, 3.0)
    np.testing.assert_array_equal(
        g.affine, [[0.5, 0, 0, 1], [0, 2, 0, 2], [0, 0, 3, 3], [0, 0, 0, 1]])
    np.testing.assert_array_equal(g.to_world([2, 1, 1]), [2.0, 4.0, 6.0])
    pts = np.arange(24, dtype=np.int32).reshape(2, 4, 3)
    w = g.to_world(pts)
    assert w.shape == (2, 4, 3) and w.dtype == np.float64
    np.testing.assert_allclose(g.to_voxel(w), pts, atol=1e-12)
    assert pickle.loads(pickle.dumps(g)) == g and g != luz.Geometry()
    assert repr(luz.Geometry()) == "Geometry(spacing=(1, 1, 1), origin=(0, 0, 0))"
    vol = luz.Volume(np.zeros((2, 3, 4)), g)
    a, spacing = vol
    assert a.shape == (2, 3, 4) and spacing == (3.0, 2.0, 0.5) and len(vol) == 2
    back = pickle.loads(pickle.dumps(vol))
    assert isinstance(back, luz.Volume) and back.geometry == g and back.spacing == spacing


@pytest.mark.parametrize("call,cls,start", [
    (lambda: luz.Geometry(spacing=(1.0, 0.0, 1.0)), luz.InvalidArgument,
     "luz.Geometry: spacing = "),
    (lambda: luz.Geometry(origin=(1.0, float("nan"), 1.0)), luz.InvalidArgument,
     "luz.Geometry: origin = "),
    (lambda: luz.Geometry(spacing="abc"), luz.ArgumentTypeError, "luz.Geometry: spacing = "),
    (lambda: luz.Geometry(origin=(1.0, 2.0)), luz.ArgumentTypeError,
     "luz.Geometry: origin = "),
    (lambda: luz.Geometry().to_world([[1.0, 2.0]]), luz.InvalidArgument,
     "luz.Geometry.to_world: points = "),
    (lambda: luz.Geometry().to_world("xyz"), luz.ArgumentTypeError,
     "luz.Geometry.to_world: points = "),
    (lambda: luz.Geometry().to_voxel([["a", "b", "c"]]), luz.ArgumentTypeError,
     "luz.Geometry.to_voxel: points = "),
    (lambda: luz.Volume(np.zeros((1, 1, 1)), (1.0, 1.0, 1.0)), luz.ArgumentTypeError,
     "luz.Volume: geometry = "),
])
def test_world_bad_arguments_name_the_argument(call, cls, start):
    with pytest.raises(cls) as e:
        call()
    assert str(e.value).startswith(start), str(e.value)


@pytest.mark.parametrize("method", ["gman", "face-average"])
def test_world_normals_as_docs_python_says(tmp_path, method):
    """On an anisotropic grid the tool's gradient normals are luz.normals' divided by the
    spacing and normalised; face-average normals are the same (docs/python.md)."""
    exe = pathlib.Path(os.environ.get("LUZ_BIN", REPO / "target" / "release" / "luz"))
    if not exe.exists():
        pytest.skip(f"the luz binary {exe} is not built (cargo build --release -p luz-cli)")
    path = tmp_path / "v.nrrd"
    write_nrrd(path, world_volume(), SPACING_XYZ, ORIGIN)
    vol = luz.read_volume(path)
    n, _ = luz.normals(vol.array, luz.track(vol.array, threshold=THRESHOLD), method)
    out = tmp_path / "n.obj"
    subprocess.run([str(exe), "normals", "--volume", str(path), "--threshold", str(THRESHOLD),
                    "--method", method, "--out", str(out)], check=True, capture_output=True)
    tool = np.array([line.split()[1:] for line in out.read_text().splitlines()
                     if line.startswith("vn ")], dtype=np.float64)
    if method != "face-average":
        n = n / np.array(vol.spacing[::-1])
        n /= np.linalg.norm(n, axis=1, keepdims=True)
    np.testing.assert_allclose(n, tool, rtol=0, atol=1e-12)
