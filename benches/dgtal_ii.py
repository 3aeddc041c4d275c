#!/usr/bin/env python3
"""DGtal's integral-invariant normals on luz's ball and torus phantoms: the peer of
`luz normals --method ii:R` (issue: covariance normals).

The phantoms are regenerated here with luz's voxel-centre rule (theory §1): a grid of
n = D + 2*margin unit voxels whose centre is the world origin (voxel i has world coordinate
i - (n-1)/2 on each axis); a voxel is object iff its centre lies in the closed solid
(ball of radius D/2; torus with axis z, R = D/3, r = D/6). The volume goes to DGtal as a
.vol file, the surface is tracked by DGtal (timed separately), and only
SH3.getIINormalVectors (parameter r-radius, gridstep 1) is timed as the normal estimation.

DGtal returns one normal per surfel; the error is measured at the surfel centres against
the analytic normals, with theory eq 3.5: ms = mean (1 - <a, n>)^2, rms = sqrt(ms), and the
angular error in degrees.

Usage: python3 benches/dgtal_ii.py --shape ball --size 421 --radius 5 [--threads 1] [--json]
Requires `pip install dgtal numpy`.
"""

import argparse
import json
import os
import sys
import tempfile
import time

import numpy as np


def phantom(shape, d, margin):
    """Boolean array indexed [z, y, x] and the world coordinate of voxel index 0."""
    n = d + 2 * margin
    o = -(n - 1) / 2.0
    c = o + np.arange(n, dtype=np.float64)
    z, y, x = np.meshgrid(c, c, c, indexing="ij")
    if shape == "ball":
        r = d / 2.0
        inside = x * x + y * y + z * z <= r * r
    else:
        big, small = d / 3.0, d / 6.0
        rho = np.sqrt(x * x + y * y) - big
        inside = rho * rho + z * z <= small * small
    return inside, o


def analytic_normals(shape, d, p):
    """Outward unit normals at world points p (N x 3), theory §4."""
    if shape == "ball":
        q = p
    else:
        big = d / 3.0
        rho = np.sqrt(p[:, 0] ** 2 + p[:, 1] ** 2)
        rho = np.where(rho > 0, rho, 1.0)
        ring = np.stack([p[:, 0] / rho * big, p[:, 1] / rho * big, np.zeros(len(p))], axis=1)
        q = p - ring
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def write_vol(path, inside):
    """DGtal's .vol format: a text header, then one byte per voxel, x fastest."""
    nz, ny, nx = inside.shape
    header = (
        f"X: {nx}\nY: {ny}\nZ: {nz}\nVoxel-Size: 1\nAlpha-Color: 0\n"
        "Voxel-Endian: 0\nInt-Endian: 0123\nVersion: 2\n.\n"
    )
    with open(path, "wb") as f:
        f.write(header.encode("ascii"))
        f.write((inside.astype(np.uint8) * 255).tobytes(order="C"))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shape", choices=["ball", "torus"], default="ball")
    ap.add_argument("--size", type=int, default=101, help="D, points along the diameter")
    ap.add_argument("--margin", type=int, default=2, help="background voxels on each side")
    ap.add_argument("--radius", type=float, default=5.0, help="II kernel radius (voxels)")
    ap.add_argument("--threads", type=int, default=1, help="DGtal's ii-thread-number")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    a = ap.parse_args()

    from dgtal import SH3

    inside, origin = phantom(a.shape, a.size, a.margin)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "phantom.vol")
        write_vol(path, inside)
        params = SH3.defaultParameters()
        params.set("thresholdMin", 0)
        params.set("thresholdMax", 255)
        t0 = time.perf_counter()
        image = SH3.makeBinaryImage(path, params)
    t_read = time.perf_counter() - t0

    params = SH3.defaultParameters() | SH3.parametersGeometryEstimation()
    params.set("r-radius", a.radius)
    params.set("gridstep", 1.0)
    params.set("ii-thread-number", a.threads)
    params.set("verbose", 0)
    params.set("closed", 1)
    t0 = time.perf_counter()
    kspace = SH3.getKSpace(image, params)
    # makeDigitalSurface's return type is not registered in the Python binding; the
    # light (tracked) surface holds the one component a ball or torus has.
    surface = SH3.makeLightDigitalSurface(image, kspace, params)
    surfels = SH3.getSurfelRange(surface, params)
    t_track = time.perf_counter() - t0

    t0 = time.perf_counter()
    normals = SH3.getIINormalVectors(image, surfels, params)
    t_normals = time.perf_counter() - t0

    n = np.array([[v[0], v[1], v[2]] for v in normals], dtype=np.float64)
    pos = np.asarray(SH3.getEmbeddedPositions(kspace, surfels), dtype=np.float64)
    world = pos + origin
    ref = analytic_normals(a.shape, a.size, world)
    dots = np.clip(np.sum(n * ref, axis=1), -1.0, 1.0)
    ms = float(np.mean((1.0 - dots) ** 2))
    deg = np.degrees(np.arccos(dots))
    out = {
        "estimator": "dgtal-ii",
        "shape": a.shape,
        "size": a.size,
        "radius": a.radius,
        "threads": a.threads,
        "surfels": len(surfels),
        "ms": ms,
        "rms": ms ** 0.5,
        "mean_deg": float(deg.mean()),
        "p95_deg": float(np.percentile(deg, 95)),
        "max_deg": float(deg.max()),
        "inward": int(np.sum(dots < 0)),
        "seconds": t_normals,
        "track_seconds": t_track,
        "read_seconds": t_read,
        "surface_radius_check": float(np.mean(np.linalg.norm(world, axis=1))),
    }
    if a.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f"{k:>22}: {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
