"""The binding's bad-input classes: every public function's arguments of the wrong type
(cases generated from one table), values out of range, non-regular files given as volume,
mesh, texture and scene paths, lazy huge Dask arrays, blocks that lie about their shape,
and chunks too small to be worth a task. Each raises an exception of luz's hierarchy that
names the function and the argument (or the path), within a second."""

import json
import os
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import luz

da = pytest.importorskip("dask.array")
import dask  # noqa: E402
import luz.dask  # noqa: E402

DEADLINE = 1.0  # seconds a refusal may take


def timed(call):
    """Runs `call`, returning the exception it raised (None if none) and the seconds."""
    t = time.monotonic()
    try:
        call()
    except Exception as e:  # noqa: BLE001 - the tests look at what was raised
        return e, time.monotonic() - t
    return None, time.monotonic() - t


# --- the hierarchy ----------------------------------------------------------------------


def test_hierarchy_keeps_the_builtin_classes():
    assert issubclass(luz.InvalidArgument, (luz.LuzError, ValueError))
    assert issubclass(luz.ArgumentTypeError, luz.InvalidArgument)
    assert issubclass(luz.ArgumentTypeError, TypeError)
    for c in (luz.FormatError, luz.NoSurface, luz.LimitExceeded):
        assert issubclass(c, luz.LuzError) and issubclass(c, ValueError)
    assert issubclass(luz.MemoryLimit, luz.LimitExceeded)
    assert issubclass(luz.MemoryLimit, MemoryError)
    assert issubclass(luz.FileError, luz.LuzError) and issubclass(luz.FileError, OSError)
    e = luz.FileError("x.nrrd: gone", "x.nrrd", 2)
    assert str(e) == "x.nrrd: gone" and e.filename == "x.nrrd" and e.errno == 2
    import pickle

    back = pickle.loads(pickle.dumps(e))
    assert type(back) is luz.FileError and back.filename == "x.nrrd" and back.errno == 2
    # Errors raised on a Dask worker reach the client pickled: each class survives it.
    for c in (luz.LuzError, luz.InvalidArgument, luz.ArgumentTypeError, luz.FormatError,
              luz.NoSurface, luz.LimitExceeded, luz.MemoryLimit):
        back = pickle.loads(pickle.dumps(c("message")))
        assert type(back) is c and str(back) == "message"
    try:
        luz.track(BALL, threshold="0.5")
    except luz.ArgumentTypeError as raised:
        back = pickle.loads(pickle.dumps(raised))
        assert type(back) is luz.ArgumentTypeError and str(back) == str(raised)


def test_rust_error_kinds_map_to_their_classes(tmp_path):
    with pytest.raises(luz.FileError) as e:
        luz.read_volume(tmp_path / "missing.nrrd")
    assert e.value.filename == str(tmp_path / "missing.nrrd") and e.value.errno == 2
    (tmp_path / "bad.nrrd").write_text("NRRD0004\ntype: float\ndimension: 2\n\n")
    with pytest.raises(luz.FormatError):
        luz.read_volume(tmp_path / "bad.nrrd")
    with pytest.raises(luz.NoSurface, match="constant"):
        luz.track(np.ones((4, 4, 4)))
    with pytest.raises(luz.NoSurface, match="selects no voxel"):
        luz.track(np.arange(8.0).reshape(2, 2, 2), threshold=100.0)
    with pytest.raises(luz.InvalidArgument, match="connectivity"):
        luz.track(np.ones((4, 4, 4), bool), connectivity=26)
    with pytest.raises(luz.InvalidArgument, match="unknown method"):
        luz.normals(np.ones((4, 4, 4), bool), method="gmann")
    with pytest.raises(luz.MemoryLimit):
        luz.phantom("ball", 2**20 - 10)
    with pytest.raises(luz.FormatError):
        luz.render("[camera\n")
    with pytest.raises(luz.FileError):
        luz.render(tmp_path / "missing.toml")


# --- wrong types, from one table --------------------------------------------------------

BALL, _ = luz.phantom("ball", 9)
GRAY = BALL.astype(np.float32)
SURFACE = luz.track(BALL)
BLOB = luz.blob(2, 10.4, 2.0)
SCENE = """
[camera]
position = [0.0, 0.0, 5.0]
look_at = [0.0, 0.0, 0.0]
fov = 40.0
width = 8
height = 6

[render]
spp = 1

[materials.white]
type = "matte"
albedo = [0.8, 0.8, 0.8]
"""

# Wrong values per kind of argument: each is refused with luz.ArgumentTypeError.
BAD = {
    "real": ["0.5", b"0.5", True, np.bool_(True), 1 + 2j, np.complex64(1), [0.5],
             np.array([0.5, 1.0]), object()],
    "int": ["6", 6.0, np.float64(6.0), 6.5, True, np.bool_(False), [6], np.array([6, 6]),
            1j],
    "str": [1, 2.5, b"voxel", ["voxel"], True],
    "bool": [1, 0, "True", 1.0],
    "path": [1, 2.5, True, ["a.nrrd"]],
    "volume": [[[[1]]], np.zeros((4, 4)), np.zeros((4, 4, 4, 1)),
               np.zeros((4, 4, 4), np.complex64), np.zeros((4, 4, 4), object),
               np.zeros((4, 4, 4), ">u2"), np.zeros((4, 4, 4), "U1"), "volume.raw", 3],
    "reals": ["0.5", np.array(["a"]), np.array([1 + 1j]), np.array([True]),
              np.array([object()])],
}
# Values of the right type that must still work (NumPy scalars, 0-d arrays).
GOOD = {
    "real": [np.float32(0.5), np.float64(0.5), np.int16(1), np.array(0.5), 1],
    "int": [np.int64(6), np.uint8(6), np.array(6)],
}


def unaligned(shape, dtype):
    """An array whose data does not start at a multiple of its item size."""
    n = int(np.prod(shape)) * np.dtype(dtype).itemsize
    return np.frombuffer(bytes(n + 1), dtype=dtype, count=int(np.prod(shape)),
                         offset=1).reshape(shape)


BAD["volume"].append(unaligned((4, 4, 4), np.float64))


def dask_volume():
    return da.from_array(BALL, chunks=8)


# function name -> (call taking keyword arguments, valid keyword arguments, {argument:
# kind}); a kind ending in "?" also takes None, one without refuses None too.
TABLE = {
    "luz.track": (luz.track, dict(volume=BALL), {
        "volume": "volume", "threshold": "real?", "connectivity": "int", "surface": "str",
        "values": "volume?"}),
    "luz.normals": (luz.normals, dict(volume=BALL, surface=SURFACE), {
        "volume": "volume", "method": "str", "alpha": "real?", "radius": "real?",
        "support": "real?", "coefficients": "path?", "iterations": "int?", "band": "int?",
        "smooth": "real?", "repeat": "int"}),
    "luz.phantom": (luz.phantom, dict(kind="ball", size=9), {
        "kind": "str", "size": "int", "gray": "bool", "margin": "int?", "tube": "real?"}),
    "luz.read_volume": (luz.read_volume, dict(path="x.nrrd"), {"path": "path"}),
    "luz.blob": (luz.blob, dict(m=2, alpha=10.4, a=2.0), {
        "m": "int", "alpha": "real", "a": "real"}),
    "luz.Blob": (luz.Blob, dict(m=2, alpha=10.4, a=2.0), {
        "m": "int", "alpha": "real", "a": "real"}),
    "luz.Blob.value": (BLOB.value, dict(r=[0.5]), {"r": "reals"}),
    "luz.Blob.derivative": (BLOB.derivative, dict(r=[0.5]), {"r": "reals"}),
    "luz.Blob.fourier": (BLOB.fourier, dict(freq=[0.5]), {"freq": "reals"}),
    "luz.Blob.xray": (BLOB.xray, dict(s=[0.5]), {"s": "reals"}),
    "luz.pattern": (luz.pattern, dict(size=16), {
        "aperture": "str", "size": "int", "pad": "int", "form": "str", "log_weight": "real",
        "normalise": "str", "layout": "str", "supersample": "int", "pitch_um": "real?"}),
    "luz.render": (luz.render, dict(scene=SCENE), {
        "scene": "path", "spp": "int?", "seed": "int?"}),
    "luz.dask.track_and_normals": (
        lambda **k: luz.dask.track_and_normals(scheduler="sync", **k),
        dict(array=dask_volume()), {
            "threshold": "real?", "method": "str", "connectivity": "int", "alpha": "real?",
            "radius": "real?", "support": "real?", "halo": "int?", "surface": "str",
            "min_chunk": "int?"}),
    "luz.dask.halo_for": (luz.dask.halo_for, dict(method="gman"), {
        "method": "str", "surface": "str", "alpha": "real?", "radius": "real?",
        "support": "real?"}),
}


def type_cases():
    for func, (_, _, args) in TABLE.items():
        for arg, kind in args.items():
            values = list(BAD[kind.rstrip("?")])
            if not kind.endswith("?"):
                values.append(None)
            for i, v in enumerate(values):
                yield pytest.param(func, arg, v, id=f"{func}-{arg}-{i}")


@pytest.mark.parametrize("func,arg,value", list(type_cases()))
def test_wrong_types_name_the_function_the_argument_and_the_accepted(func, arg, value):
    call, base, _ = TABLE[func]
    kwargs = {**base, arg: value}
    error, seconds = timed(lambda: call(**kwargs))
    assert isinstance(error, luz.ArgumentTypeError), (func, arg, value, repr(error))
    assert isinstance(error, TypeError) and isinstance(error, ValueError)
    message = str(error)
    assert message.startswith(f"{func}: {arg} = "), message
    assert "expected" in message, message
    assert seconds < DEADLINE


def good_cases():
    for func, (_, _, args) in TABLE.items():
        for arg, kind in args.items():
            for i, v in enumerate(GOOD.get(kind.rstrip("?"), [])):
                yield pytest.param(func, arg, v, id=f"{func}-{arg}-{i}")


@pytest.mark.parametrize("func,arg,value", list(good_cases()))
def test_numpy_scalars_are_numbers(func, arg, value):
    """A NumPy scalar of the right kind passes the type check (it may still be refused
    for its value: an option the method does not take, a connectivity of 1)."""
    call, base, _ = TABLE[func]
    error, _ = timed(lambda: call(**{**base, arg: value}))
    assert not isinstance(error, TypeError), (func, arg, value, repr(error))


def test_numpy_scalars_give_the_same_results():
    s = luz.track(GRAY, threshold=np.float32(0.5), connectivity=np.int64(6))
    assert len(s) == len(SURFACE)
    v, _ = luz.phantom("ball", np.int32(9), gray=np.bool_(False), margin=np.uint8(3))
    assert (v == BALL).all()
    np.testing.assert_array_equal(BLOB.value(np.arange(3)), BLOB.value([0.0, 1.0, 2.0]))
    np.testing.assert_array_equal(BLOB.value(np.float32(0.5)), BLOB.value(0.5))


@pytest.mark.parametrize("call,arg", [
    (lambda: luz.phantom("ball", -9), "size"),
    (lambda: luz.phantom("ball", 2**70), "size"),
    (lambda: luz.track(BALL, connectivity=-6), "connectivity"),
    (lambda: luz.track(BALL, connectivity=2**40), "connectivity"),
    (lambda: luz.blob(-2, 10.4, 2.0), "m"),
    (lambda: luz.track(GRAY, threshold=10**400), "threshold"),
    (lambda: luz.pattern(size=16, log_weight=1e300), "log_weight"),
    (lambda: luz.pattern(size=-16), "size"),
    (lambda: luz.render(SCENE, spp=-1), "spp"),
    (lambda: luz.render(SCENE, spp=0), "spp"),
    (lambda: luz.render(SCENE, spp=10**6), "spp"),
    (lambda: luz.render(SCENE, spp=2**32 - 1), "spp"),
    (lambda: luz.render(SCENE, seed=2**64), "seed"),
    (lambda: luz.normals(BALL, SURFACE, repeat=0), "repeat"),
    (lambda: luz.normals(BALL, SURFACE, repeat=10**9), "repeat"),
    (lambda: luz.normals(BALL, SURFACE, error_against=("ball", -9)), "error_against[1]"),
    (lambda: luz.normals(BALL, SURFACE, error_against={"kind": "ball", "size": 9.0}),
     "error_against[\"size\"]"),
    (lambda: luz.normals(BALL, SURFACE, error_against={"kind": "ball", "sise": 9}),
     "error_against"),
    (lambda: luz.dask.halo_for("ii", radius=1e300), "radius"),
    (lambda: luz.dask.halo_for("covariance-blob", support=1e12), "support"),
    (lambda: luz.dask.track_and_normals(dask_volume(), halo=-1), "halo"),
    (lambda: luz.dask.track_and_normals(dask_volume(), connectivity=7), "connectivity"),
    (lambda: luz.dask.track_and_normals(dask_volume(), radius=3.0), "radius"),
    (lambda: luz.dask.track_and_normals(dask_volume(), gray_range=(1.0, 0.0)), "gray_range"),
    (lambda: luz.dask.track_and_normals(dask_volume(), gray_range="01"), "gray_range"),
    (lambda: luz.dask.track_and_normals(dask_volume(), treshold=0.5), "treshold"),
    (lambda: luz.dask.track_and_normals(dask_volume(), min_chunks=8), "min_chunks"),
])
def test_values_out_of_range_name_the_argument(call, arg):
    error, seconds = timed(call)
    assert isinstance(error, luz.InvalidArgument) or isinstance(error, luz.LimitExceeded), \
        repr(error)
    assert isinstance(error, ValueError)
    assert arg in str(error), str(error)
    assert seconds < DEADLINE


def test_halo_for_huge_reach_does_not_wrap():
    for r in [1e300, 2.0**64, 1e6]:
        with pytest.raises(luz.LimitExceeded, match="radius = "):
            luz.dask.halo_for("ii", radius=r)
    assert luz.dask.halo_for("ii", radius=1000.0) == 1002


# --- non-regular files ------------------------------------------------------------------


def run_isolated(code, cwd, timeout=10.0):
    """Runs `code` in a fresh interpreter (so a hang or an abort cannot take the tests
    with it) with its address space bounded to 4 GiB: the class names and message of what
    it raised and the seconds the call took. A hang fails the test at `timeout`."""
    script = textwrap.dedent("""
        import resource
        resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))
        import json, time
        import numpy as np
        import luz
        t = time.monotonic()
        try:
            CODE
            out = {"error": None}
        except BaseException as e:
            out = {"error": type(e).__name__, "mro": [c.__name__ for c in type(e).__mro__],
                   "message": str(e)}
        out["seconds"] = time.monotonic() - t
        print(json.dumps(out))
    """).replace("CODE", code)
    try:
        done = subprocess.run([sys.executable, "-c", script], cwd=cwd, capture_output=True,
                              text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        pytest.fail(f"{code!r} was still running after {timeout} s")
    assert done.returncode == 0, (code, done.returncode, done.stderr[-2000:])
    return json.loads(done.stdout.strip().splitlines()[-1])


def refuse_file(out, path, os_error=True):
    """The call raised a LuzError naming `path` within the deadline; with `os_error` a
    FileError (an OSError). The scene cases ask only for a LuzError naming the path: the
    scene reader reports a file of a shape through its own error kinds (a mesh that could
    not be loaded, a volume shape's message), and so do the SMAN estimator and the
    pattern's aperture parser."""
    assert out["error"] is not None, out
    assert "LuzError" in out["mro"], out
    if os_error:
        assert "FileError" in out["mro"] and "OSError" in out["mro"], out
    assert str(path) in out["message"], out
    assert out["seconds"] < DEADLINE, out


@pytest.fixture
def fifo(tmp_path):
    def make(name):
        p = tmp_path / name
        os.mkfifo(p)
        return p

    return make


needs_fifo = pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")


def scene_with(shape):
    return SCENE + "\n[[shapes]]\n" + shape + '\nmaterial = "white"\n'


@needs_fifo
@pytest.mark.parametrize("name", ["v", "v.nrrd", "v.nii", "v.vti", "v.mha"])
def test_read_volume_refuses_a_fifo(fifo, tmp_path, name):
    p = fifo(name)
    refuse_file(run_isolated(f"luz.read_volume({str(p)!r})", tmp_path), p)


@needs_fifo
def test_read_volume_refuses_fifo_raw_data(fifo, tmp_path):
    p = fifo("v.raw")
    (tmp_path / "v.json").write_text(json.dumps({"dims": [2, 2, 2], "dtype": "u8"}))
    refuse_file(run_isolated(f"luz.read_volume({str(p)!r})", tmp_path), p)


@needs_fifo
def test_read_volume_refuses_a_fifo_sidecar(fifo, tmp_path):
    (tmp_path / "v.raw").write_bytes(bytes(8))
    p = fifo("v.json")
    refuse_file(run_isolated(f"luz.read_volume({str(tmp_path / 'v.raw')!r})", tmp_path), p)


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="no /dev/zero")
def test_read_volume_refuses_dev_zero(tmp_path):
    refuse_file(run_isolated("luz.read_volume('/dev/zero')", tmp_path), "/dev/zero")


# The render cases below need luz-trace's scene, mesh and material readers to refuse
# non-regular files and to bound what they read as they read it (as luz-io's readers do).


@needs_fifo
def test_render_refuses_a_fifo_scene(fifo, tmp_path):
    p = fifo("s.toml")
    refuse_file(run_isolated(f"luz.render({str(p)!r})", tmp_path), p, os_error=False)


@needs_fifo
@pytest.mark.parametrize("shape", [
    'type = "mesh"\nfile = "{p}"',
    'type = "volume"\nfile = "{p}"',
])
def test_render_refuses_a_fifo_named_by_a_shape(fifo, tmp_path, shape):
    p = fifo("m.obj" if "mesh" in shape else "v.nrrd")
    text = scene_with(shape.format(p=p))
    refuse_file(run_isolated(f"luz.render({text!r})", tmp_path), p, os_error=False)


@needs_fifo
def test_render_refuses_a_fifo_mtllib(fifo, tmp_path):
    p = fifo("m.mtl")
    (tmp_path / "m.obj").write_text(f"mtllib {p.name}\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    text = scene_with(f'type = "mesh"\nfile = "{tmp_path / "m.obj"}"')
    refuse_file(run_isolated(f"luz.render({text!r})", tmp_path), p, os_error=False)


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="no /dev/zero")
@pytest.mark.parametrize("shape", [
    'type = "mesh"\nfile = "/dev/zero"',
    'type = "volume"\nfile = "/dev/zero"',
])
def test_render_refuses_dev_zero_named_by_a_shape(tmp_path, shape):
    refuse_file(run_isolated(f"luz.render({scene_with(shape)!r})", tmp_path), "/dev/zero",
                os_error=False)


@needs_fifo
def test_normals_refuse_a_fifo_coefficient_file(fifo, tmp_path):
    p = fifo("c.coef")
    code = (f"v, _ = luz.phantom('ball', 9); "
            f"luz.normals(v, luz.track(v), 'sman', coefficients={str(p)!r})")
    refuse_file(run_isolated(code, tmp_path), p, os_error=False)


@needs_fifo
def test_pattern_refuses_a_fifo_aperture_image(fifo, tmp_path):
    p = fifo("a.png")
    refuse_file(run_isolated(f"luz.pattern({str(p)!r}, size=16)", tmp_path), p,
                os_error=False)


# --- luz.dask: limits before any compute, lying blocks, tiny chunks ---------------------


class Computes(dask.callbacks.Callback):
    """Counts the calls of dask.compute (and the tasks run) while it is active."""

    def __init__(self):
        super().__init__()
        self.computes = 0
        self.tasks = 0

    def _start(self, dsk):
        self.computes += 1

    def _pretask(self, key, dsk, state):
        self.tasks += 1


@pytest.mark.parametrize("shape,chunks", [
    ((2**20,) * 3, "auto"),
    ((2**20, 4, 4), 4),
    ((4, 4, 2**19), (4, 4, 2**18)),
])
def test_a_side_over_the_limit_is_refused_before_any_compute(shape, chunks):
    v = da.zeros(shape, dtype=np.float32, chunks=chunks)
    for threshold in [None, 0.5]:
        with Computes() as c:
            error, seconds = timed(
                lambda: luz.dask.track_and_normals(v, threshold=threshold, scheduler="sync"))
        assert isinstance(error, luz.LimitExceeded), repr(error)
        assert "array" in str(error) and "524287" in str(error), str(error)
        assert c.computes == 0 and seconds < DEADLINE


def test_too_many_chunks_are_refused_before_any_compute():
    v = da.zeros((2048,) * 3, dtype=np.uint8, chunks=16)  # 2**21 chunks
    with Computes() as c:
        error, seconds = timed(lambda: luz.dask.track_and_normals(v, scheduler="sync"))
    assert isinstance(error, luz.LimitExceeded) and "chunks" in str(error), repr(error)
    assert c.computes == 0 and seconds < DEADLINE


def test_a_task_over_memory_is_refused_before_any_compute():
    side = 2**19 - 1
    v = da.zeros((side, side, 64), dtype=np.float64, chunks=(side, side, 64))
    with Computes() as c:
        error, seconds = timed(lambda: luz.dask.track_and_normals(v, threshold=0.5))
    assert isinstance(error, luz.MemoryLimit) and isinstance(error, ValueError), repr(error)
    assert "array" in str(error), str(error)
    assert c.computes == 0 and seconds < DEADLINE


def test_unknown_chunk_sizes_are_refused():
    v = da.from_array(np.arange(64.0), chunks=8)
    v = v[v > 3]  # unknown (NaN) chunk sizes
    v = da.stack([v, v, v])[None]
    error, seconds = timed(lambda: luz.dask.track_and_normals(v))
    assert isinstance(error, luz.InvalidArgument) and "array" in str(error), repr(error)
    assert seconds < DEADLINE


def test_given_threshold_and_range_compute_only_the_chunks():
    g = GRAY * 100
    ref_s = luz.track(g, threshold=50.0)
    ref_n, _ = luz.normals(g, ref_s)
    v = da.from_array(g, chunks=8)
    with Computes() as c:
        s, n = luz.dask.track_and_normals(v, threshold=50.0, gray_range=(0.0, 100.0),
                                          min_chunk=8, scheduler="sync")
    assert c.computes == 1
    assert len(s) == len(ref_s) and len(s.quads) == len(ref_s.quads)
    o0, o1 = np.argsort(ref_s.vertex_keys), np.argsort(s.vertex_keys)
    np.testing.assert_allclose(n[o1], ref_n[o0], atol=1e-6)
    with Computes() as c:
        luz.dask.track_and_normals(v, threshold=50.0, method="face-average", scheduler="sync")
    assert c.computes == 1
    with Computes() as c:
        luz.dask.track_and_normals(v, scheduler="sync")  # the range pass, then the chunks
    assert c.computes == 2


CUBOID = np.zeros((16, 16, 16), bool)
CUBOID[4:12, 3:13, 5:11] = True


@pytest.mark.parametrize("gray", [False, True])
def test_blocks_that_lie_about_their_shape_are_named(gray):
    v = da.from_array(CUBOID.astype(np.float32) if gray else CUBOID, chunks=(8, 8, 8))
    lying = v.map_blocks(lambda x: x[:-1])
    error, seconds = timed(lambda: luz.dask.track_and_normals(lying, scheduler="sync"))
    assert isinstance(error, luz.InvalidArgument), repr(error)
    message = str(error)
    assert "array: block (" in message and "computed to shape" in message, message
    assert "(7, 8, 8)" in message and "(8, 8, 8)" in message, message
    assert seconds < DEADLINE


def test_blocks_that_lie_about_their_dtype_are_named():
    v = da.from_array(CUBOID, chunks=8)
    lying = v.map_blocks(lambda x: x.astype(np.float64), dtype=bool)
    error, seconds = timed(lambda: luz.dask.track_and_normals(lying, scheduler="sync"))
    assert isinstance(error, luz.InvalidArgument) and "dtype" in str(error), repr(error)
    assert seconds < DEADLINE


@pytest.mark.parametrize("chunks", [4, 2, 1])
def test_tiny_chunks_are_merged_into_tasks(chunks):
    """A 12³ volume took 1.2 s in 4³ chunks, 21.7 s in 2³ and over 120 s in 1³ when every
    chunk was a task: merged to tasks of at least MIN_CHUNK voxels per axis, each takes
    one task, and gives the in-memory surface."""
    v = np.zeros((12, 12, 12), bool)
    v[3:9, 2:10, 4:8] = True
    s = luz.track(v)
    n, _ = luz.normals(v, s)
    with Computes() as c:
        t = time.monotonic()
        ds, dn = luz.dask.track_and_normals(da.from_array(v, chunks=chunks),
                                            scheduler="sync")
        seconds = time.monotonic() - t
    assert seconds < 5.0, seconds
    assert len(ds) == len(s) and len(ds.quads) == len(s.quads) and ds.euler == s.euler
    o0, o1 = np.argsort(s.vertex_keys), np.argsort(ds.vertex_keys)
    np.testing.assert_allclose(dn[o1], n[o0], atol=1e-6)


def test_min_chunk_sets_the_task_size():
    v = np.zeros((24, 24, 24), bool)
    v[3:20, 2:21, 4:18] = True
    s = luz.track(v)
    calls = []
    real = luz._luz._track_chunk

    def counted(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    luz._luz._track_chunk = counted
    try:
        for min_chunk, tasks in [(8, 27), (12, 8), (None, 1)]:
            calls.clear()
            ds, _ = luz.dask.track_and_normals(da.from_array(v, chunks=4),
                                               method="face-average", min_chunk=min_chunk,
                                               scheduler="sync")
            assert len(calls) == tasks, (min_chunk, len(calls))
            assert len(ds.quads) == len(s.quads) and ds.euler == s.euler
    finally:
        luz._luz._track_chunk = real
    with pytest.raises(luz.InvalidArgument, match="min_chunk = 0"):
        luz.dask.track_and_normals(da.from_array(v, chunks=4), min_chunk=0)
