#!/usr/bin/env python3
"""`luz surface` on a large uint8 volume, tracked in blocks and whole: wall time and peak
resident memory of each run, with the CPU model and its vector extensions.

A gray uint8 torus of side N (the volume of benches/dask_scale.py) is written as an NRRD
file with raw encoding or, with --format raw, as raw voxels with a JSON sidecar (both read
in place, a block at a time, so the volume is never in memory), or with --format nrrd-gzip
as a gzip NRRD (read whole in its type, then tracked in blocks), then `luz surface --volume FILE --json --out OUT.ply` runs with
`--chunk auto` (blocks of 128 above 256³ voxels) and, with --whole, `--chunk 0`. The peak
is the child's maximum resident size (`resource.getrusage(RUSAGE_CHILDREN)` after each
run, one run per process). Prints one JSON line.

Usage: python3 benches/tool_blocks.py --size 1024 [--format nrrd|raw|nrrd-gzip] [--whole]
       [--address-limits 1.0 1.8] [--luz target/release/luz]
Needs only numpy. It is a benchmark, not a test: it writes N³ bytes to --dir.
"""

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from host import cpu_info  # noqa: E402


def torus_slices(n):
    """The gray uint8 torus of side n (tube n/8, ring n/3.2), one z slice at a time."""
    y, x = np.ogrid[:n, :n]
    c = (n - 1) / 2
    rho = np.hypot(x - c, y - c) - n / 3.2
    for k in range(n):
        d = np.sqrt(rho**2 + (k - c) ** 2) - n / 8
        yield np.clip(128 - 40 * d, 0, 255).astype(np.uint8).tobytes()


def write_torus_nrrd(n, path, gzip=False):
    """The torus as an attached NRRD, raw or gzip-encoded."""
    import zlib

    header = (f"NRRD0004\ntype: uint8\ndimension: 3\nsizes: {n} {n} {n}\n"
              f"encoding: {'gzip' if gzip else 'raw'}\nendian: little\n\n")
    with open(path, "wb") as f:
        f.write(header.encode())
        pack = zlib.compressobj(1, zlib.DEFLATED, 31) if gzip else None  # 31: gzip framing
        for s in torus_slices(n):
            f.write(pack.compress(s) if pack else s)
        if pack:
            f.write(pack.flush())


def write_torus_raw(n, path):
    """The same torus as raw voxels with a JSON sidecar."""
    with open(path, "wb") as f:
        for s in torus_slices(n):
            f.write(s)
    with open(os.path.splitext(path)[0] + ".json", "w") as f:
        json.dump({"dims": [n, n, n], "dtype": "uint8"}, f)


def run(luz, volume, chunk, out):
    """One `luz surface` run in its own process: (JSON, wall seconds, peak bytes)."""
    t0 = time.perf_counter()
    p = subprocess.run([luz, "surface", "--volume", volume, "--chunk", chunk, "--json",
                        "--out", out], capture_output=True, text=True, check=True)
    wall = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024
    return json.loads(p.stdout), wall, peak


def under_limit(luz, volume, gib, out):
    """`luz surface --chunk auto` under `ulimit -v` of `gib` GiB: whether it finished, was
    refused with a message (exit status 1 and text on stderr) or died (a signal)."""
    kib = int(gib * (1 << 20))
    p = subprocess.run(["sh", "-c", f'ulimit -v {kib} && exec "$0" surface --volume "$1" '
                        f'--chunk auto --json --out "$2"', luz, volume, out],
                       capture_output=True, text=True)
    if p.returncode == 0:
        return {"limit_gib": gib, "result": "finished"}
    message = p.stderr.strip().splitlines()[-1] if p.stderr.strip() else ""
    kind = "refused" if p.returncode == 1 and message else f"died ({p.returncode})"
    return {"limit_gib": gib, "result": kind, "message": message[:300]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--whole", action="store_true", help="also run --chunk 0 (6 B/voxel)")
    ap.add_argument("--format", choices=["nrrd", "raw", "nrrd-gzip"], default="nrrd",
                    help="nrrd (raw encoding) and raw (with a JSON sidecar): read in place, "
                    "a block at a time; nrrd-gzip: read whole, then tracked in blocks")
    ap.add_argument("--luz", default="target/release/luz")
    ap.add_argument("--address-limits", type=float, nargs="*", default=[], metavar="GIB",
                    help="also run under each `ulimit -v` (GiB) and say whether the run "
                    "finished, was refused with a message or died")
    ap.add_argument("--dir", default=None, help="directory for the volume (default: temporary)")
    a = ap.parse_args()
    tmp = a.dir or tempfile.mkdtemp(prefix="luz-tool-blocks-")
    volume = os.path.join(tmp, f"torus{a.size}.{'raw' if a.format == 'raw' else 'nrrd'}")
    if a.format == "raw":
        write_torus_raw(a.size, volume)
    else:
        write_torus_nrrd(a.size, volume, gzip=a.format == "nrrd-gzip")
    out = {"size": a.size, "format": a.format, "volume_bytes": a.size**3, **cpu_info()}
    # RUSAGE_CHILDREN's maximum covers every child so far: the blocks run comes first, so
    # its peak is its own; the whole run's is reported only when it is higher.
    j, out["blocks_wall"], out["blocks_peak"] = run(a.luz, volume, "auto",
                                                    os.path.join(tmp, "blocks.ply"))
    out["quads"], out["blocks"] = j["faces"], j.get("blocks")
    if a.whole:
        j, out["whole_wall"], peak = run(a.luz, volume, "0", os.path.join(tmp, "whole.ply"))
        out["whole_peak"] = peak if peak > out["blocks_peak"] else None
        out["same_quads"] = j["faces"] == out["quads"]
    out["address_limits"] = [under_limit(a.luz, volume, g, os.path.join(tmp, "limit.ply"))
                             for g in a.address_limits]
    if a.dir is None:
        shutil.rmtree(tmp)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
