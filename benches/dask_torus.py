#!/usr/bin/env python3
"""luz.dask on a torus phantom larger than a worker's memory: the in-memory path
(luz.track + luz.normals) against luz.dask.track_and_normals over a zarr store read by a
local distributed cluster whose workers are limited to --memory-limit each.

The phantom (D = size - 6, margin 3: a size³ volume) is written to a zarr store in
--chunk³ chunks; the Dask run reads it with dask.array.from_zarr. Both runs give GMAN
normals (or --method); the script checks that quads, Euler characteristic and components
agree and reports the largest normal difference by vertex key, then prints one JSON line.

Usage: python3 benches/dask_torus.py --size 768 --chunk 128 --memory-limit 1GiB
Requires the luz package with dask[array], distributed and zarr (scripts/test-python's venv).
"""

import argparse
import json
import os
import shutil
import tempfile
import time

import numpy as np


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=768, help="volume side in voxels")
    ap.add_argument("--chunk", type=int, default=128, help="zarr and dask chunk side")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--memory-limit", default="1GiB", help="per worker")
    ap.add_argument("--method", default="gman")
    ap.add_argument("--store", default=None, help="zarr directory (default: a temporary one)")
    a = ap.parse_args()

    import dask.array as da
    import distributed
    import zarr

    import luz
    import luz.dask

    out = {"size": a.size, "chunk": a.chunk, "workers": a.workers,
           "memory_limit": a.memory_limit, "method": a.method}
    d = a.size - 6
    t0 = time.perf_counter()
    volume, _ = luz.phantom("torus", d)
    out["phantom_seconds"] = time.perf_counter() - t0
    out["volume_mib"] = volume.nbytes / 2**20

    t0 = time.perf_counter()
    surface = luz.track(volume)
    out["memory_track_seconds"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    normals, stats = luz.normals(volume, surface, a.method, error_against=("torus", d))
    out["memory_normals_seconds"] = time.perf_counter() - t0
    out["memory_seconds"] = out["memory_track_seconds"] + out["memory_normals_seconds"]
    out["vertices"], out["quads"], out["euler"] = len(surface), len(surface.quads), surface.euler
    out["mean_deg"] = stats["mean_deg"]

    tmp = a.store or tempfile.mkdtemp(prefix="luz-dask-")
    path = os.path.join(tmp, "torus.zarr")
    t0 = time.perf_counter()
    z = zarr.open_array(path, mode="w", shape=volume.shape, chunks=(a.chunk,) * 3, dtype=bool)
    z[:] = volume
    out["zarr_write_seconds"] = time.perf_counter() - t0
    keys = surface.vertex_keys
    order = np.argsort(keys)
    ref_keys, ref_normals = keys[order], normals[order]
    ref = (len(surface.quads), surface.euler, surface.components)
    del volume, surface, normals, keys

    with distributed.LocalCluster(n_workers=a.workers, threads_per_worker=1,
                                  memory_limit=a.memory_limit, dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        array = da.from_zarr(path)
        t0 = time.perf_counter()
        ds, dn = luz.dask.track_and_normals(array, method=a.method)
        out["dask_seconds"] = time.perf_counter() - t0
        out["chunks"] = int(np.prod(array.numblocks))
        out["halo"] = luz.dask.halo_for(a.method)
        logs = client.run(lambda dask_worker: dask_worker.memory_manager.memory_limit)
        out["worker_memory_limits"] = sorted(set(logs.values()))
    k = ds.vertex_keys
    o = np.argsort(k)
    out["same_quads_euler_components"] = (len(ds.quads), ds.euler, ds.components) == ref
    out["same_vertex_keys"] = bool(np.array_equal(k[o], ref_keys))
    out["max_normal_difference"] = float(np.abs(dn[o] - ref_normals).max())
    if a.store is None:
        shutil.rmtree(tmp)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
