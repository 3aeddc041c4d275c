#!/usr/bin/env python3
"""luz.dask against the in-memory path on zarr volumes: wall and CPU time, client and
worker peak memory, and whether the results agree, for each size in one run.

A gray-level (uint8) torus of side N is written to a zarr store in --chunk³ chunks. Then:

* in-memory: the store read into one NumPy array, luz.track + luz.normals;
* threaded:  luz.dask.track_and_normals(da.from_zarr(store)) with Dask's threaded scheduler;
* cluster:   the same on a distributed.LocalCluster of --workers single-threaded workers;
* cluster-out: the same cluster writing the surface to a zarr store from the workers
  (out=), with nothing gathered on the client; the store is read back and compared when
  the in-memory run is there.
--modes picks the runs (2048³ in memory needs ~52 GiB: run --modes cluster-out alone).

Threshold and gray range are given, so each zarr chunk is read once (no range pass). The
script prints one JSON line per size with the times, the ratios to the in-memory wall
time, the peaks (client: the sampled peak resident size of this process during the run;
workers: each worker process's peak resident size), the CPU model and its vector
extensions, and the agreement (vertex keys, quads, Euler characteristic, largest normal
difference by key).

Usage: python3 benches/dask_scale.py --sizes 512 1024 --chunk 128
       python3 benches/dask_scale.py --sizes 2048 --chunk 256 --modes cluster-out
Requires the luz package with dask[array], distributed and zarr (scripts/test-python's venv).
It is a benchmark, not a test: it takes minutes and gigabytes.
"""

import argparse
import json
import os
import resource
import shutil
import tempfile
import threading
import time

import numpy as np

from host import cpu_info


def rss_bytes(pid="self"):
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 0


class PeakSampler:
    """The peak resident size of this process and of the processes `pids` (a cluster's
    workers) while the block runs, sampled every 20 ms."""

    def __init__(self, pids=()):
        self.pids = list(pids)

    def __enter__(self):
        self.peak, self.done = rss_bytes(), False
        self.others = [rss_bytes(p) for p in self.pids]
        self.thread = threading.Thread(target=self.run, daemon=True)
        self.thread.start()
        return self

    def sample(self):
        self.peak = max(self.peak, rss_bytes())
        self.others = [max(o, rss_bytes(p)) for o, p in zip(self.others, self.pids)]

    def run(self):
        while not self.done:
            self.sample()
            time.sleep(0.02)

    def __exit__(self, *exc):
        self.done = True
        self.thread.join()
        self.sample()


def torus_zarr(n, chunk, path):
    """A gray uint8 torus of side n (tube n/8, ring n/3.2) in a zarr store, slab by slab."""
    import zarr

    z = zarr.open_array(path, mode="w", shape=(n, n, n), chunks=(chunk,) * 3, dtype=np.uint8)
    y, x = np.ogrid[:n, :n]
    c = (n - 1) / 2
    rho = np.hypot(x - c, y - c) - n / 3.2
    for z0 in range(0, n, chunk):
        slab = np.empty((min(chunk, n - z0), n, n), dtype=np.uint8)
        for k in range(len(slab)):  # a slice at a time: float temporaries of n² only
            d = np.sqrt(rho**2 + (z0 + k - c) ** 2) - n / 8
            slab[k] = np.clip(128 - 40 * d, 0, 255).astype(np.uint8)
        z[z0 : z0 + len(slab)] = slab


def timed(run):
    """(result, wall seconds, CPU seconds of this process, peak resident bytes)."""
    c0 = resource.getrusage(resource.RUSAGE_SELF)
    t0 = time.perf_counter()
    with PeakSampler() as p:
        out = run()
    wall = time.perf_counter() - t0
    c1 = resource.getrusage(resource.RUSAGE_SELF)
    cpu = (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)
    return out, wall, cpu, p.peak


def by_key(surface, normals):
    k = surface.vertex_keys
    o = np.argsort(k)
    return k[o], normals[o]


def one_size(n, a):
    import dask.array as da
    import distributed
    import zarr

    import luz
    import luz.dask

    tmp = a.store or tempfile.mkdtemp(prefix="luz-dask-scale-")
    path = os.path.join(tmp, f"torus{n}.zarr")
    out = {"size": n, "chunk": a.chunk, "workers": a.workers, "method": a.method, **cpu_info()}
    t0 = time.perf_counter()
    torus_zarr(n, a.chunk, path)
    out["zarr_write_seconds"] = time.perf_counter() - t0
    kw = dict(threshold=127.5, gray_range=(0.0, 255.0), method=a.method)
    ref = None

    def agree(label, ds, dn):
        if ref is None:
            return
        k, n_ = by_key(ds, dn)
        out[f"{label}_same_keys_quads_euler"] = bool(
            np.array_equal(k, ref[0]) and (len(ds.quads), ds.euler, ds.components) == ref[2])
        out[f"{label}_max_normal_difference"] = float(np.abs(n_ - ref[1]).max())

    if "memory" in a.modes:
        def in_memory():
            v = zarr.open_array(path, mode="r")[:]
            s = luz.track(v, threshold=127.5)
            nrm, _ = luz.normals(v, s, a.method)
            return s, nrm
        (s, nrm), out["memory_wall"], out["memory_cpu"], out["memory_peak"] = timed(in_memory)
        ref = (*by_key(s, nrm), (len(s.quads), s.euler, s.components))
        out["vertices"] = len(s)
        del s, nrm
    if "threaded" in a.modes:
        (ds, dn), out["threaded_wall"], out["threaded_cpu"], out["threaded_peak"] = timed(
            lambda: luz.dask.track_and_normals(da.from_zarr(path), scheduler="threads", **kw))
        agree("threaded", ds, dn)
        del ds, dn
    for mode in [m for m in ("cluster", "cluster-out") if m in a.modes]:
        label = mode.replace("-", "_")
        target = os.path.join(tmp, f"surface{n}.zarr")
        with distributed.LocalCluster(n_workers=a.workers, threads_per_worker=1,
                                      memory_limit=a.memory_limit,
                                      dashboard_address=None) as cluster, \
                distributed.Client(cluster) as client:
            pids = list(client.run(os.getpid).values())
            t0 = time.perf_counter()
            with PeakSampler(pids) as p:
                if mode == "cluster":
                    ds, dn = luz.dask.track_and_normals(da.from_zarr(path), **kw)
                else:
                    written = luz.dask.track_and_normals(da.from_zarr(path), out=target, **kw)
            out[f"{label}_wall"] = time.perf_counter() - t0
            out[f"{label}_client_peak"] = p.peak
            out[f"{label}_worker_peaks"] = sorted(p.others)
        if mode == "cluster-out":
            out["vertices"] = written["vertices"]
            out["quads"] = written["quads"]
            out["store_bytes"] = sum(os.path.getsize(os.path.join(d, f))
                                     for d, _, fs in os.walk(target) for f in fs)
            if ref is not None:
                ds, dn = luz.read_surface(target)
            shutil.rmtree(target)
        if ref is not None:
            agree(label, ds, dn)
            del ds, dn
    if "memory" in a.modes:
        for mode in ("threaded", "cluster", "cluster_out"):
            if f"{mode}_wall" in out:
                out[f"{mode}_ratio"] = out[f"{mode}_wall"] / out["memory_wall"]
    if a.store is None:
        shutil.rmtree(tmp)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[512, 1024])
    ap.add_argument("--chunk", type=int, default=128)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--memory-limit", default="3GiB", help="per worker")
    ap.add_argument("--method", default="gman")
    ap.add_argument("--store", default=None, help="directory for the zarr stores")
    ap.add_argument("--modes", nargs="+", default=["memory", "threaded", "cluster",
                                                   "cluster-out"],
                    choices=["memory", "threaded", "cluster", "cluster-out"])
    a = ap.parse_args()
    for n in a.sizes:
        print(json.dumps(one_size(n, a)), flush=True)


if __name__ == "__main__":
    main()
