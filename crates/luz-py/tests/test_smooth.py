"""The smooth surface (surface="smooth"): the voxel surface's quads with every vertex moved
inside its cell onto the level set of the voxels' blob expansion, against the voxel surface,
the analytic torus and the `luz` tool's --json; and the normals' reasons."""

import json

import numpy as np
import pytest

import luz

ERROR_FIELDS = ["ms", "rms", "mean_deg", "p50_deg", "p95_deg", "p99_deg", "max_deg"]
D = 41  # torus phantom: R = D/3, r = D/6, margin 3, centred in the grid


def torus_distance(vertices, d=D, margin=3):
    """Distance of each vertex (x, y, z voxel coordinates) from the analytic torus."""
    c = (d + 2 * margin - 1) / 2
    x, y, z = (vertices - c).T
    return np.abs(np.hypot(np.hypot(x, y) - d / 3, z) - d / 6)


def close(a, b, rel=1e-9):
    return abs(a - b) <= rel * max(abs(a), abs(b), 1e-300)


def same_mesh(a, b):
    """The two surfaces have the same quads, surfels, vertex keys and topology."""
    np.testing.assert_array_equal(a.quads, b.quads)
    np.testing.assert_array_equal(a.surfels, b.surfels)
    np.testing.assert_array_equal(a.vertex_keys, b.vertex_keys)
    np.testing.assert_array_equal(a.face_normals, b.face_normals)
    assert (len(a), a.edges, a.euler, a.components, a.component_euler) == (
        len(b), b.edges, b.euler, b.components, b.component_euler)


@pytest.mark.parametrize("gray", [False, True])
def test_smooth_torus_keeps_the_quads_and_comes_closer_to_the_torus(gray):
    binary, _ = luz.phantom("torus", D)
    values = luz.phantom("torus", D, gray=True)[0] if gray else None
    voxel = luz.track(binary)
    smooth = luz.track(binary, surface="smooth", values=values)
    assert (voxel.kind, smooth.kind) == ("voxel", "smooth")
    same_mesh(smooth, voxel)
    assert smooth.euler == 0 and smooth.components == 1
    # Every vertex stays in its cell: within half a voxel of its corner on every axis.
    offset = np.abs(smooth.vertices - voxel.vertices)
    assert offset.max() <= 0.5 + 1e-12 and smooth.max_offset == pytest.approx(offset.max())
    assert (offset.max(axis=1) > 1e-6).mean() > 0.9  # and most of them moved
    assert voxel.max_offset == 0.0
    np.testing.assert_array_equal(voxel.vertices * 2, np.round(voxel.vertices * 2))
    d_voxel = torus_distance(voxel.vertices).mean()
    d_smooth = torus_distance(smooth.vertices).mean()
    assert d_voxel > 0.3 and d_smooth < 0.3 * d_voxel, (d_voxel, d_smooth)
    # The placement's report: time and what it held back.
    assert smooth.surface_seconds > 0.0 and voxel.surface_seconds == 0.0
    assert voxel.held_off_level is None and voxel.held_folds is None
    assert 0 <= smooth.held_off_level + smooth.held_folds < 0.05 * len(smooth)
    for method in ["gman", "sobel-tricubic", "ii"]:
        n, st = luz.normals(binary if values is None else values, smooth, method,
                            error_against=("torus", D))
        assert n.shape == (len(smooth), 3) and np.isfinite(n).all()
        np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-12)
        assert st["surface"] == "smooth" and st["surface_seconds"] == smooth.surface_seconds
        assert (st["held_off_level"], st["held_folds"]) == (smooth.held_off_level,
                                                            smooth.held_folds)
    # gman on the smooth surface is the placement field's own normal: better than on corners.
    _, sv = luz.normals(binary if values is None else values, voxel, error_against=("torus", D))
    assert st["vertices"] == sv["vertices"]
    _, sg = luz.normals(binary if values is None else values, smooth, error_against=("torus", D))
    assert sg["method"].startswith("gman at placed vertices, subvoxel(")
    assert sg["mean_deg"] < sv["mean_deg"] and sv["surface"] == "voxel"
    assert "held_off_level" not in sv


def test_smooth_surface_of_a_gray_volume_is_placed_on_its_own_levels():
    g, _ = luz.phantom("ball", 15, gray=True)
    v = (g * 1000).astype(np.int16)
    s = luz.track(v, surface="smooth")
    # The gray volume itself is the default `values`, at its own threshold.
    same_mesh(s, luz.track(v))
    np.testing.assert_array_equal(s.vertices, luz.track(v, surface="smooth", values=v).vertices)
    # Another threshold is another level set (and another segmentation).
    s2 = luz.track(v, threshold=300.0, surface="smooth")
    assert s2.threshold == 300.0 and len(s2) >= len(s)


@pytest.mark.parametrize("gray", [False, True])
def test_smooth_surface_matches_luz_surface_smooth(gray, luz_tool):
    d = 25
    if gray:  # `luz surface --gray` tracks the partial-volume levels >= 0.5, placed on them
        v, _ = luz.phantom("torus", d, gray=True)
        s = luz.track(v, threshold=0.5, surface="smooth")
    else:
        v, _ = luz.phantom("torus", d)
        s = luz.track(v, surface="smooth")
    j = luz_tool("surface", "--phantom", "torus", "--size", d, "--surface", "smooth",
                 *(["--gray"] if gray else []))
    assert j["surface"] == s.kind == "smooth"
    assert (len(s), len(s.quads), s.edges, s.components, s.euler) == (
        j["vertices"], j["faces"], j["edges"], j["components"], j["euler"])
    assert (s.held_off_level, s.held_folds) == (j["held_off_level"], j["held_folds"])
    assert j["surface_seconds"] > 0.0
    jv = luz_tool("surface", "--phantom", "torus", "--size", d)
    assert jv["surface"] == luz.track(v, threshold=0.5).kind == "voxel"
    assert "held_off_level" not in jv


@pytest.mark.parametrize("gray,method,kw,cli", [
    (False, "gman", {}, []),
    (True, "gman", {}, []),
    (True, "gman", {"alpha": 20.0}, ["--alpha", "20"]),
    (False, "ii", {"radius": 3.0}, ["--method", "ii:3"]),
    (True, "sobel-tricubic", {}, []),
    (False, "face-average", {}, []),
])
def test_smooth_normals_match_luz_normals_smooth(gray, method, kw, cli, luz_tool):
    d = 25
    binary, _ = luz.phantom("torus", d)
    gray_levels = luz.phantom("torus", d, gray=True)[0] if gray else None
    # `luz normals --phantom --gray` tracks the binary phantom and places it on the gray levels.
    s = luz.track(binary, surface="smooth", values=gray_levels)
    volume = binary if gray_levels is None else gray_levels
    n, st = luz.normals(volume, s, method, error_against=("torus", d), **kw)
    args = ["normals", "--phantom", "torus", "--size", d, "--surface", "smooth"]
    args += ["--gray"] if gray else []
    args += cli if "--method" in cli else ["--method", method, *cli]
    j = luz_tool(*args)
    assert np.isfinite(n).all() and np.allclose(np.linalg.norm(n, axis=1), 1.0)
    for k in ["method", "vertices", "fallbacks", "source", "surface", "held_off_level",
              "held_folds", "reasons"]:
        assert st[k] == j[k], (k, st[k], j[k])
    for k in ERROR_FIELDS:
        assert close(st[k], j[k]), (k, st[k], j[k])


def test_normals_given_a_kind_track_the_volume_themselves(tmp_path, luz_tool):
    g, _ = luz.phantom("ball", 15, gray=True)
    v = (g * 1000).astype(np.int16)
    for kind in ["voxel", "smooth"]:
        s = luz.track(v, surface=kind)
        n0, s0 = luz.normals(v, s)
        n1, s1 = luz.normals(v, kind)
        np.testing.assert_array_equal(n1, n0)
        assert s1["surface"] == s0["surface"] == kind and s1["method"] == s0["method"]
    n2, s2 = luz.normals(v)  # the default is the voxel surface of the volume
    np.testing.assert_array_equal(n2, luz.normals(v, luz.track(v))[0])
    assert s2["surface"] == "voxel"
    # The tool's `luz normals --volume FILE --surface smooth` is the same run.
    (tmp_path / "b.raw").write_bytes(v.tobytes())
    m = v.shape[0]
    (tmp_path / "b.json").write_text(json.dumps({"dims": [m, m, m], "dtype": "i16"}))
    _, st = luz.normals(v, "smooth")
    j = luz_tool("normals", "--volume", tmp_path / "b.raw", "--surface", "smooth")
    for k in ["method", "vertices", "fallbacks", "source", "surface", "held_off_level",
              "held_folds"]:
        assert st[k] == j[k], (k, st[k], j[k])


def test_reasons_are_a_dict_of_names_and_counts(tmp_path, luz_tool):
    v = np.zeros((12, 12, 12), np.uint8)
    v[5, 2:10, 2:10] = 1  # a plate one voxel thick: thinner than the ii ball
    (tmp_path / "p.raw").write_bytes(v.tobytes())
    (tmp_path / "p.json").write_text(json.dumps({"dims": [12, 12, 12], "dtype": "u8"}))
    s = luz.track(v)
    names = {"zero_gradient", "degenerate_covariance", "thin_part"}
    for method in ["ii", "covariance-blob", "gman"]:
        _, st = luz.normals(v, s, method)
        j = luz_tool("normals", "--volume", tmp_path / "p.raw", "--method", method)
        assert isinstance(st["reasons"], dict) and set(st["reasons"]) <= names
        assert all(isinstance(c, int) and c > 0 for c in st["reasons"].values())
        assert sum(st["reasons"].values()) >= st["fallbacks"]
        assert st["reasons"] == j["reasons"] and st["fallbacks"] == j["fallbacks"]
    assert luz.normals(v, s, "face-average")[1]["reasons"] == {}


def test_bad_surface_values_raise_clear_errors():
    v, _ = luz.phantom("ball", 9)
    s = luz.track(v)
    for call in [lambda: luz.track(v, surface="smoth"),
                 lambda: luz.normals(v, "Smooth"),
                 lambda: luz.track(v, 0.5, 6, "mesh")]:
        with pytest.raises(ValueError, match=r"surface = \w+: expected voxel .* or smooth"):
            call()
    with pytest.raises(ValueError, match=r"surface = 3 \(int\): expected a luz.Surface"):
        luz.normals(v, 3)
    with pytest.raises(ValueError, match="values: only the smooth surface"):
        luz.track(v, values=v)
    with pytest.raises(ValueError, match="values has dimensions"):
        luz.track(v, surface="smooth", values=np.zeros((4, 4, 4), np.float32))
    with pytest.raises(ValueError, match="values = .*: expected a 3-D NumPy array"):
        luz.track(v, surface="smooth", values=np.zeros((4, 4)))
    g = np.full(v.shape, np.nan, np.float32)
    with pytest.raises(ValueError, match="finite"):
        luz.track(v, surface="smooth", values=g)
    assert repr(s).endswith('kind="voxel")')
