"""luz.dask on small chunked volumes: the stitched surface and normals equal the in-memory
ones (odd chunk sizes, objects crossing chunk edges and corners, gray and binary)."""

import numpy as np
import pytest

import luz

da = pytest.importorskip("dask.array")
import luz.dask  # noqa: E402


def scene(n=40, gray=False):
    """A torus, a ball and a thin bar placed across chunk corners, plus a ball touching the
    volume's faces; gray levels by a smooth ramp around each solid."""
    z, y, x = np.meshgrid(*(np.arange(n, dtype=np.float64),) * 3, indexing="ij")
    c = (n - 1) / 2
    rho = np.hypot(x - c, y - c) - n / 4
    torus = np.sqrt(rho**2 + (z - c) ** 2) - n / 10
    # The ball holds the chunk corner (34, 33, 13) of the (13, 11, 17) chunking.
    ball = np.sqrt((x - 33.5) ** 2 + (y - 32.5) ** 2 + (z - 12.5) ** 2) - 4.5
    face = np.sqrt((x - 0) ** 2 + (y - 0) ** 2 + (z - n + 1) ** 2) - 6.2
    bar = np.maximum(np.abs(y - 33.5) - 1.2, np.abs(z - 30.5) - 1.2)
    bar = np.maximum(bar, np.abs(x - 25) - 12)
    d = np.minimum.reduce([torus, ball, face, bar])
    if gray:
        return (100.0 / (1.0 + np.exp(2.0 * d))).astype(np.float32)
    return d <= 0


def key_order(surface, normals):
    k = surface.vertex_keys
    o = np.argsort(k, kind="stable")
    return k[o], normals[o]


def compare(volume, chunks, method="gman", **opts):
    s = luz.track(volume)
    n, _ = luz.normals(volume, s, method, **opts)
    # min_chunk=1: one task per chunk, so the seams between chunks are what is tested.
    ds, dn = luz.dask.track_and_normals(
        da.from_array(volume, chunks=chunks), method=method, scheduler="sync", min_chunk=1,
        **opts)
    assert len(ds.quads) == len(s.quads)
    assert ds.euler == s.euler and ds.components == s.components and len(ds) == len(s)
    assert sorted(ds.component_euler) == sorted(s.component_euler)
    k0, n0 = key_order(s, n)
    k1, n1 = key_order(ds, dn)
    np.testing.assert_array_equal(k0, k1)
    np.testing.assert_allclose(n1, n0, atol=1e-6, rtol=0)
    # The stitched quads are the same faces (as sets of vertex keys and surfels).
    q0 = {tuple(sorted(s.vertex_keys[q])) for q in s.quads}
    q1 = {tuple(sorted(ds.vertex_keys[q])) for q in ds.quads}
    assert q0 == q1
    return s, ds


@pytest.mark.parametrize("chunks", [(13, 11, 17), (9, 40, 7)])
def test_binary_volume_in_odd_chunks_equals_in_memory(chunks):
    s, _ = compare(scene(), chunks)
    assert s.components == 4


def test_gray_volume_and_other_methods_equal_in_memory():
    v = scene(gray=True)
    compare(v, (13, 11, 17))
    compare(v, (15, 14, 13), "ii", radius=3.0)
    compare(v, (15, 14, 13), "sobel-tricubic")
    compare(v, (20, 20, 20), "face-average")


def compare_smooth(volume, chunks, method="gman", **opts):
    """luz.dask on the smooth surface against luz.track(surface="smooth") + luz.normals:
    the same vertex keys and quads, vertices and normals within 1e-9."""
    s = luz.track(volume, surface="smooth")
    n, _ = luz.normals(volume, s, method, **opts)
    ds, dn = luz.dask.track_and_normals(
        da.from_array(volume, chunks=chunks), method=method, surface="smooth",
        scheduler="sync", min_chunk=1, **opts)
    assert ds.kind == "smooth" and ds.surface_seconds > 0.0
    assert ds.held_off_level is None and ds.held_folds is None
    assert len(ds.quads) == len(s.quads) and len(ds) == len(s)
    assert ds.euler == s.euler and ds.components == s.components
    assert sorted(ds.component_euler) == sorted(s.component_euler)
    o0, o1 = np.argsort(s.vertex_keys, kind="stable"), np.argsort(ds.vertex_keys, kind="stable")
    np.testing.assert_array_equal(s.vertex_keys[o0], ds.vertex_keys[o1])
    np.testing.assert_allclose(ds.vertices[o1], s.vertices[o0], atol=1e-9, rtol=0)
    np.testing.assert_allclose(dn[o1], n[o0], atol=1e-9, rtol=0)
    q0 = {tuple(sorted(s.vertex_keys[q])) for q in s.quads}
    q1 = {tuple(sorted(ds.vertex_keys[q])) for q in ds.quads}
    assert q0 == q1
    assert ds.max_offset > 0.25  # the vertices did move
    return s, ds


@pytest.mark.parametrize("gray", [False, True])
@pytest.mark.parametrize("chunks", [(13, 11, 17), (9, 40, 7)])
def test_smooth_surface_in_odd_chunks_equals_in_memory(gray, chunks):
    s, _ = compare_smooth(scene(gray=gray), chunks)
    assert s.components == 4


def test_smooth_surface_with_other_methods_equals_in_memory():
    v = scene(gray=True)
    compare_smooth(v, (15, 14, 13), "ii", radius=3.0)
    compare_smooth(v, (15, 14, 13), "gman", alpha=20.0)
    compare_smooth(scene(), (20, 20, 20), "face-average")


def test_smooth_halo_covers_the_placement():
    # The gray placement blob reaches 10 voxels (the binary one 6); its fold guard links
    # vertices up to 6 quad rings apart: 16 voxels, or the method's own halo if larger.
    assert luz.dask.halo_for("gman") == 7
    assert luz.dask.halo_for("gman", surface="smooth") == 16
    assert luz.dask.halo_for("face-average", "smooth") == 16
    assert luz.dask.halo_for("ii", "smooth", radius=16.0) == luz.dask.halo_for("ii", radius=16.0)
    v = da.from_array(scene(), chunks=20)
    with pytest.raises(ValueError, match="halo = 8: .* smooth surface reads 16"):
        luz.dask.track_and_normals(v, surface="smooth", halo=8)
    with pytest.raises(ValueError, match=r"surface = smoth: expected voxel .* or smooth"):
        luz.dask.track_and_normals(v, surface="smoth")
    with pytest.raises(ValueError, match=r"surface = mesh: expected voxel .* or smooth"):
        luz.dask.halo_for("gman", surface="mesh")


def test_surfaces_touching_at_a_corner_keep_their_own_vertices():
    v = np.zeros((12, 12, 12), bool)
    v[2:6, 2:6, 2:6] = True
    v[6:10, 6:10, 6:10] = True  # shares only the corner (6, 6, 6) with the first cube
    s, ds = compare(v, (5, 7, 6), "face-average")
    assert s.components == 2 and len(s) == 2 * 98


def test_refusals():
    v = da.from_array(scene(), chunks=20)
    with pytest.raises(ValueError, match="not local"):
        luz.dask.track_and_normals(v, method="sman")
    with pytest.raises(ValueError, match="halo"):
        luz.dask.track_and_normals(v, halo=1)
    with pytest.raises(ValueError, match="3-D dask array"):
        luz.dask.track_and_normals(np.zeros((4, 4, 4)))
    with pytest.raises(ValueError, match="constant"):
        luz.dask.track_and_normals(da.ones((8, 8, 8), chunks=4))
    with pytest.raises(ValueError, match="no surface"):
        luz.dask.track_and_normals(da.arange(512.0, chunks=100).reshape(8, 8, 8), threshold=1e9)


def test_zarr_backed_array_on_a_local_cluster(tmp_path):
    zarr = pytest.importorskip("zarr")
    distributed = pytest.importorskip("distributed")
    v = scene()
    z = zarr.open_array(str(tmp_path / "v.zarr"), mode="w", shape=v.shape, chunks=(16, 16, 16),
                        dtype=bool)
    z[:] = v
    s = luz.track(v)
    n, _ = luz.normals(v, s)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster):
        ds, dn = luz.dask.track_and_normals(da.from_zarr(str(tmp_path / "v.zarr")))
    assert len(ds.quads) == len(s.quads) and ds.euler == s.euler
    np.testing.assert_allclose(key_order(ds, dn)[1], key_order(s, n)[1], atol=1e-6)


class CountingArray:
    """A NumPy-like volume that counts the reads of its regions (a store's chunk reads)."""

    def __init__(self, values):
        self.values, self.reads = values, []
        self.shape, self.dtype, self.ndim = values.shape, values.dtype, values.ndim

    def __getitem__(self, index):
        out = self.values[index]
        if out.size:  # dask reads an empty region once for the array's type
            self.reads.append(index)
        return out


@pytest.mark.parametrize("surface", ["voxel", "smooth"])
def test_each_chunk_is_read_once(surface):
    v = scene(gray=True)
    source = CountingArray(v)
    array = da.from_array(source, chunks=(20, 20, 20), inline_array=False)
    ds, dn = luz.dask.track_and_normals(array, threshold=50.0, gray_range=(0.0, 100.0),
                                        surface=surface, min_chunk=1, scheduler="sync")
    assert len(source.reads) == 8, len(source.reads)
    s = luz.track(v, threshold=50.0, surface=surface)
    assert len(ds.quads) == len(s.quads) and ds.euler == s.euler
    # Without a gray range, one more read of each chunk finds it (the range pass).
    source.reads.clear()
    luz.dask.track_and_normals(array, threshold=50.0, surface=surface, min_chunk=1,
                               scheduler="sync")
    assert len(source.reads) == 16, len(source.reads)


def store_equals(path, ds, dn):
    """The store at `path` reads back as the surface `ds` with normals `dn`."""
    rs, rn = luz.read_surface(path)
    np.testing.assert_array_equal(rs.vertex_keys, ds.vertex_keys)
    np.testing.assert_array_equal(rs.quads, ds.quads)
    np.testing.assert_array_equal(rs.vertices, ds.vertices)
    np.testing.assert_allclose(rn, dn, atol=1e-6, rtol=0)
    assert (rs.euler, rs.components, len(rs)) == (ds.euler, ds.components, len(ds))
    return rs, rn


@pytest.mark.parametrize("surface", ["voxel", "smooth"])
def test_a_store_written_from_the_tasks_reads_back_as_the_in_memory_surface(tmp_path, surface):
    pytest.importorskip("zarr")
    v = scene(n=96, gray=True)
    array = da.from_array(v, chunks=(29, 37, 23))
    ds, dn = luz.dask.track_and_normals(array, surface=surface, min_chunk=1, scheduler="sync")
    out = tmp_path / "surface.zarr"
    written = luz.dask.track_and_normals(array, surface=surface, min_chunk=1, scheduler="sync",
                                         out=out)
    assert written == {"path": str(out), "vertices": len(ds), "quads": len(ds.quads)}
    rs, _ = store_equals(out, ds, dn)
    # And both are the whole volume's surface.
    s = luz.track(v, surface=surface)
    assert len(rs.quads) == len(s.quads) and rs.euler == s.euler
    np.testing.assert_array_equal(np.sort(rs.vertex_keys), np.sort(s.vertex_keys))
    # The store itself: each vertex once, quads naming rows, the run's parameters.
    import zarr

    g = zarr.open_group(str(out), mode="r")
    keys = g["vertex_keys"][:]
    assert len(np.unique(keys)) == len(keys)
    q = g["quads"][:]
    assert q.min() >= 0 and q.max() < len(keys)
    assert g["normals"].dtype == np.float32
    assert g.attrs["luz"] == "surface" and g.attrs["surface"] == surface
    assert g.attrs["shape"] == [96, 96, 96] and g.attrs["method"] == "gman"
    assert not [p for p in tmp_path.iterdir() if p.name != "surface.zarr"]


def test_a_store_from_a_local_cluster(tmp_path):
    zarr = pytest.importorskip("zarr")
    distributed = pytest.importorskip("distributed")
    v = scene(n=60)
    z = zarr.open_array(str(tmp_path / "v.zarr"), mode="w", shape=v.shape,
                        chunks=(16, 16, 16), dtype=bool)
    z[:] = v
    ds, dn = luz.dask.track_and_normals(da.from_zarr(str(tmp_path / "v.zarr")),
                                        min_chunk=16, scheduler="sync")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster):
        luz.dask.track_and_normals(da.from_zarr(str(tmp_path / "v.zarr")),
                                   out=tmp_path / "s.zarr", min_chunk=16)
    store_equals(tmp_path / "s.zarr", ds, dn)


def test_store_destinations_and_bad_stores(tmp_path):
    zarr = pytest.importorskip("zarr")
    v = scene()
    array = da.from_array(v, chunks=20)
    # A volume (or anything not a luz surface store) is never replaced.
    volume = tmp_path / "v.zarr"
    zarr.open_array(str(volume), mode="w", shape=(4, 4, 4), dtype=np.uint8)[:] = 7
    with pytest.raises(luz.InvalidArgument, match="not a surface store luz wrote"):
        luz.dask.track_and_normals(array, out=volume, scheduler="sync")
    assert zarr.open_array(str(volume), mode="r")[0, 0, 0] == 7
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(luz.InvalidArgument, match="notes.txt"):
        luz.dask.track_and_normals(array, out=tmp_path / "notes.txt", scheduler="sync")
    with pytest.raises(luz.FileError, match="does not exist"):
        luz.dask.track_and_normals(array, out=tmp_path / "no" / "s.zarr", scheduler="sync")
    with pytest.raises(luz.ArgumentTypeError, match="out = 3"):
        luz.dask.track_and_normals(array, out=3, scheduler="sync")
    with pytest.raises(luz.InvalidArgument, match="did you mean out"):
        luz.dask.track_and_normals(array, outt=tmp_path / "s.zarr")
    # A store luz wrote is replaced by the next run.
    out = tmp_path / "s.zarr"
    luz.dask.track_and_normals(da.from_array(v[:20], chunks=20), out=out, scheduler="sync")
    ds, dn = luz.dask.track_and_normals(array, scheduler="sync")
    luz.dask.track_and_normals(array, out=out, scheduler="sync")
    store_equals(out, ds, dn)
    # No surface: nothing written, no temporary left.
    with pytest.raises(luz.NoSurface):
        luz.dask.track_and_normals(da.zeros((30, 30, 30), chunks=15) > 1, out=tmp_path / "e.zarr",
                                   scheduler="sync")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt", "s.zarr", "v.zarr"]
    # Reading what is not a store.
    with pytest.raises(luz.FileError, match="no such"):
        luz.read_surface(tmp_path / "missing.zarr")
    with pytest.raises(luz.FormatError, match="not a surface store"):
        luz.read_surface(volume)
    g = zarr.open_group(str(out), mode="r+")
    g.attrs["vertices"] = int(g.attrs["vertices"]) + 1
    with pytest.raises(luz.FormatError, match="'vertices' has shape"):
        luz.read_surface(out)
    g.attrs["vertices"] = int(g.attrs["vertices"]) - 1
    for key, bad in [("connectivity", 7), ("threshold", "high"), ("surface", "rough")]:
        good = g.attrs[key]
        g.attrs[key] = bad
        with pytest.raises(luz.FormatError, match="attribute"):
            luz.read_surface(out)
        g.attrs[key] = good
    store_equals(out, ds, dn)


def test_a_store_reads_each_chunk_once(tmp_path):
    pytest.importorskip("zarr")
    v = scene(gray=True)
    source = CountingArray(v)
    array = da.from_array(source, chunks=(20, 20, 20), inline_array=False)
    luz.dask.track_and_normals(array, threshold=50.0, gray_range=(0.0, 100.0), min_chunk=1,
                               scheduler="sync", out=tmp_path / "s.zarr")
    assert len(source.reads) == 8, len(source.reads)


def test_task_results_report_their_size_to_the_scheduler():
    # The distributed scheduler places a task where its inputs are by their dask.sizeof:
    # a piece must count as what it holds, not as one pointer of an object array.
    from dask.sizeof import sizeof

    piece = (np.zeros((1000, 4), np.int32), np.zeros(1000, np.int64), 1.0)
    assert sizeof(luz.dask._cell(piece)) >= 16000 + 8000
