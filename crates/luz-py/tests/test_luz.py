"""luz's Python functions against the `luz` tool's --json numbers, and their errors."""

import json
import pathlib
import threading

import numpy as np
import pytest

import luz

ERROR_FIELDS = ["ms", "rms", "mean_deg", "p50_deg", "p95_deg", "p99_deg", "max_deg"]


def close(a, b, rel=1e-9):
    return abs(a - b) <= rel * max(abs(a), abs(b), 1e-300)


# --- volumes and phantoms ---------------------------------------------------------------


def test_phantom_arrays_and_surface_match_luz_surface(luz_tool):
    for kind, d in [("torus", 21), ("ball", 17)]:
        v, spacing = luz.phantom(kind, d)
        assert v.dtype == np.bool_ and v.shape == (d + 6,) * 3 and spacing == (1.0, 1.0, 1.0)
        s = luz.track(v)
        j = luz_tool("surface", "--phantom", kind, "--size", d)
        assert (len(s), len(s.quads), s.edges, s.components, s.euler) == (
            j["vertices"], j["faces"], j["edges"], j["components"], j["euler"])
        assert s.kind == j["surface"] == "voxel" and s.surface_seconds == 0.0
    g, _ = luz.phantom("torus", 21, gray=True)
    assert g.dtype == np.float32 and 0.0 <= g.min() and g.max() <= 1.0


def test_surface_arrays_are_voxel_coordinates():
    v = np.zeros((3, 4, 5), dtype=np.uint8)
    v[1, 2, 3] = 7  # voxel x=3, y=2, z=1
    s = luz.track(v)
    assert (len(s), len(s.quads), s.euler, s.components) == (8, 6, 2, 1)
    assert s.vertices.dtype == np.float64 and s.quads.dtype == np.uint32
    np.testing.assert_array_equal(s.vertices.min(axis=0), [2.5, 1.5, 0.5])
    np.testing.assert_array_equal(s.vertices.max(axis=0), [3.5, 2.5, 1.5])
    # Face normals point out of the voxel: surfel inside voxel + normal = background voxel.
    assert set(map(tuple, s.surfels[:, :3])) == {(3, 2, 1)}
    assert s.threshold == 3.5


def test_read_volume_every_format_with_spacing(tmp_path, luz_tool):
    raw = np.arange(4 * 5 * 6, dtype=np.uint16).reshape(4, 5, 6)
    (tmp_path / "v.raw").write_bytes(raw.tobytes())
    (tmp_path / "v.json").write_text(json.dumps(
        {"dims": [6, 5, 4], "dtype": "u16", "spacing": [0.5, 1.0, 2.0]}))
    a, spacing = luz.read_volume(tmp_path / "v.raw")
    np.testing.assert_array_equal(a, raw)
    assert a.dtype == np.uint16 and a.flags.c_contiguous and spacing == (2.0, 1.0, 0.5)
    data = pathlib.Path(__file__).resolve().parents[3] / "data"
    for f in sorted(data.rglob("*")):
        if f.suffix in {".nrrd", ".mha", ".vti", ".nii"} and f.stat().st_size < 5_000_000:
            a, spacing = luz.read_volume(f)
            assert a.ndim == 3 and all(s > 0 for s in spacing), f


def test_surface_of_a_volume_file_matches_luz(tmp_path, luz_tool):
    g, _ = luz.phantom("ball", 15, gray=True)
    v = (g * 1000).astype(np.int16)
    (tmp_path / "b.raw").write_bytes(v.tobytes())
    n = v.shape[0]
    (tmp_path / "b.json").write_text(json.dumps({"dims": [n, n, n], "dtype": "i16"}))
    a, _ = luz.read_volume(tmp_path / "b.raw")
    s = luz.track(a)
    j = luz_tool("surface", "--volume", tmp_path / "b.raw")
    assert (len(s), len(s.quads), s.euler) == (j["vertices"], j["faces"], j["euler"])
    for method in ["gman", "sobel-tricubic"]:
        _, st = luz.normals(a, s, method)
        jn = luz_tool("normals", "--volume", tmp_path / "b.raw", "--method", method)
        assert st["method"] == jn["method"] and st["source"] == jn["source"] == "gray"
        assert st["fallbacks"] == jn["fallbacks"]


# --- normals ----------------------------------------------------------------------------


@pytest.mark.parametrize("method,kw,cli", [
    ("face-average", {}, []),
    ("sobel-trilinear", {}, []),
    ("sobel-tricubic", {}, []),
    ("sobel-bspline", {}, []),
    ("gman", {}, []),
    ("gman", {"alpha": 20.0}, ["--alpha", "20"]),
    ("ii", {"radius": 3.0}, ["--method", "ii:3"]),
    ("covariance-blob", {}, []),
    ("sman", {}, []),
])
def test_normals_match_luz_normals(method, kw, cli, luz_tool):
    d = 25
    v, _ = luz.phantom("torus", d)
    s = luz.track(v)
    n, st = luz.normals(v, s, method, error_against=("torus", d), **kw)
    args = ["normals", "--phantom", "torus", "--size", d]
    args += cli if "--method" in cli else ["--method", method, *cli]
    j = luz_tool(*args)
    assert n.shape == (len(s), 3) and np.allclose(np.linalg.norm(n, axis=1), 1.0)
    assert st["method"] == j["method"] and st["vertices"] == j["vertices"]
    assert st["fallbacks"] == j["fallbacks"] and st["source"] == j["source"] == "binary"
    assert st["reasons"] == j["reasons"] and st["surface"] == j["surface"] == "voxel"
    assert st["surface_seconds"] == 0.0 and "held_off_level" not in st
    for k in ERROR_FIELDS:
        assert close(st[k], j[k]), (k, st[k], j[k])


@pytest.mark.parametrize("method", ["gman", "ii", "sman"])
def test_gray_phantom_normals_match_luz_normals_gray(method, luz_tool):
    d = 21
    binary, _ = luz.phantom("torus", d)
    gray, _ = luz.phantom("torus", d, gray=True)
    s = luz.track(binary)
    _, st = luz.normals(gray, s, method, error_against={"kind": "torus", "size": d})
    j = luz_tool("normals", "--phantom", "torus", "--size", d, "--gray", "--method", method)
    assert st["source"] == j["source"] == "gray"
    for k in ERROR_FIELDS:
        assert close(st[k], j[k]), (k, st[k], j[k])


def test_any_dtype_and_order_give_the_same_normals():
    g, _ = luz.phantom("ball", 13, gray=True)
    ref = (g * 200).astype(np.uint8)
    s = luz.track(ref)
    n0, _ = luz.normals(ref, s)
    for a in [np.asfortranarray(ref), ref.astype(np.int32), ref.astype(np.float64),
              ref.astype(np.uint16)[::1, ::1, ::1]]:
        s1 = luz.track(a, threshold=s.threshold)
        np.testing.assert_array_equal(s1.quads, s.quads)
        n1, _ = luz.normals(a, s1)
        np.testing.assert_allclose(n1, n0, atol=1e-12)
    # A strided view (every voxel of a larger array's even planes) is read in place too.
    big = np.repeat(ref, 2, axis=0)[::2]
    np.testing.assert_array_equal(luz.track(big, threshold=s.threshold).quads, s.quads)


def test_computation_releases_the_gil():
    v, _ = luz.phantom("torus", 61)
    s = luz.track(v)
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(1)

    t = threading.Thread(target=count)
    t.start()
    try:
        luz.normals(v, s, "ii", radius=6, repeat=3)
    finally:
        stop.set()
        t.join()
    assert len(ticks) > 100


# --- blobs, patterns, renders ----------------------------------------------------------


def test_blob_matches_luz_blob_eval(luz_tool):
    b = luz.blob(2, 10.4, 2.0)
    r = np.array([0.0, 0.5, 1.0, 1.5, 2.5])
    f = np.array([0.0, 0.25, 0.7])
    j = luz_tool("blob", "eval", "--m", 2, "--alpha", 10.4, "--a", 2.0,
                 "--r", ",".join(map(str, r)), "--freq", ",".join(map(str, f)),
                 "--s", ",".join(map(str, r)))
    np.testing.assert_allclose(b.value(r), j["value"], rtol=1e-14)
    np.testing.assert_allclose(b.derivative(r), j["derivative"], rtol=1e-14)
    np.testing.assert_allclose(b.fourier(f), j["fourier"], rtol=1e-14)
    np.testing.assert_allclose(b.xray(r), j["xray"], rtol=1e-14)
    assert b.value(r.reshape(5, 1)).shape == (5, 1) and b.value(r)[-1] == 0.0


def test_pattern_matches_luz_pattern(tmp_path, luz_tool):
    p = luz.pattern("circle", size=64, pad=2)
    j = luz_tool("pattern", "--aperture", "circle", "--size", 64, "--pad", 2,
                 "--out", tmp_path / "p.png")
    assert p["fft_size"] == j["fft_size"] and p["image"].shape == (128, 128)
    assert close(p["first_zero_bins"], j["first_zero_bins"])
    assert close(p["energy_ratio"], j["energy_ratio"])
    assert p["image"].max() == pytest.approx(1.0) and np.isfinite(p["intensity"]).all()


SCENE = """
[camera]
position = [0.0, 0.0, 5.0]
look_at = [0.0, 0.0, 0.0]
fov = 40.0
width = 48
height = 32

[render]
spp = 2
background = [0.02, 0.02, 0.02]

[materials.lamp]
type = "emissive"
radiance = [2.0, 2.0, 2.0]

[materials.polarizer]
type = "polarizer"
angle = 0.0

[[shapes]]
type = "quad"
corner = [-3.0, -1.2, -2.0]
u = [6.0, 0.0, 0.0]
v = [0.0, 2.4, 0.0]
material = "lamp"

[[shapes]]
type = "quad"
corner = [-2.0, -1.0, -1.0]
u = [4.0, 0.0, 0.0]
v = [0.0, 2.0, 0.0]
material = "polarizer"
"""


def test_render_text_and_file_match_luz_render(tmp_path, luz_tool):
    f = tmp_path / "s.toml"
    f.write_text(SCENE)
    try:
        a = luz.render(SCENE)
    except ValueError as e:  # the scene schema is luz-trace's; report it plainly
        pytest.fail(f"scene rejected: {e}")
    b = luz.render(f)
    j = luz_tool("render", f, "--out", tmp_path / "s.exr")
    assert a["rgb"].shape == (32, 48, 3) and a["rgb"].dtype == np.float32
    np.testing.assert_array_equal(a["rgb"], b["rgb"])
    assert a["rays"] == j["rays"] and a["polarized"] == j["polarized"]
    if a["polarized"]:
        np.testing.assert_allclose(a["stokes"][..., 0], a["rgb"], rtol=1e-6)


# --- errors -----------------------------------------------------------------------------


def test_bad_inputs_raise_clear_exceptions(tmp_path):
    v, _ = luz.phantom("ball", 9)
    s = luz.track(v)
    with pytest.raises(ValueError, match="unknown method"):
        luz.normals(v, s, "gmann")
    with pytest.raises(ValueError, match="gman only"):
        luz.normals(v, s, "ii", alpha=3.0)
    with pytest.raises(ValueError, match="radius"):
        luz.normals(v, s, "gman", radius=3.0)
    with pytest.raises(ValueError, match="sman"):
        luz.normals(v, s, "gman", iterations=3)
    with pytest.raises(ValueError, match="dimensions"):
        luz.normals(np.zeros((5, 5, 5), bool), s)
    with pytest.raises(ValueError, match="error_against"):
        luz.normals(v, s, error_against="ball")
    with pytest.raises(ValueError, match="phantom"):
        luz.normals(v, s, error_against=("ball", 11))
    with pytest.raises(ValueError, match="3-D NumPy array"):
        luz.track(np.zeros((4, 4)))
    with pytest.raises(ValueError, match="3-D NumPy array"):
        luz.track(np.zeros((4, 4, 4), dtype=np.complex64))
    with pytest.raises(ValueError, match="constant"):
        luz.track(np.ones((4, 4, 4)))
    with pytest.raises(ValueError, match="no voxel|selects no"):
        luz.track(np.arange(8.0).reshape(2, 2, 2), threshold=100.0)
    with pytest.raises(ValueError, match="threshold"):
        luz.track(np.arange(8.0).reshape(2, 2, 2), threshold=float("nan"))
    with pytest.raises(ValueError, match="connectivity|18"):
        luz.track(v, connectivity=26)
    with pytest.raises(ValueError):
        luz.phantom("cube", 9)
    with pytest.raises(ValueError):
        luz.blob(2, -1.0, 2.0)
    with pytest.raises(ValueError, match="form"):
        luz.pattern(size=16, form="cubed")
    with pytest.raises(ValueError, match="aperture|circle|unknown"):
        luz.pattern("blob", size=16)
    with pytest.raises(OSError):
        luz.read_volume(tmp_path / "missing.nrrd")
    with pytest.raises(OSError):
        luz.render(tmp_path / "missing.toml")
    g = np.full((6, 6, 6), np.nan, dtype=np.float32)
    g[2:4, 2:4, 2:4] = 1.0
    g[0, 0, 0] = 0.0
    s = luz.track(g)
    # The tool's non-finite rule: NaN voxels read as the smallest finite value, so the
    # normals are finite instead of an error (luz_surface::finite_gray).
    n, _ = luz.normals(g, s)
    assert np.isfinite(n).all()
