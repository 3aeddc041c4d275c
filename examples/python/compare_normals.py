#!/usr/bin/env python3
"""Normals of one torus phantom, side by side: luz's GMAN, integral-invariant and SMAN
normals, scikit-image's marching_cubes normals and DGtal's integral-invariant normals.

Each method's error is theory eq 3.5 against the torus's analytic normals at its own
points (luz and DGtal: the surfel-tracked surface's vertices or surfel centres;
scikit-image: its marching-cubes vertices): ms = mean (1 - <a, n>)², and the mean angle.
Times are of the normal computation alone (luz: as luz.normals reports it, SMAN's ART fit
to the voxels included; scikit-image: marching_cubes, which computes its gradient normals
with the mesh, and for the mesh's own area-weighted face normals marching_cubes plus the
averaging; DGtal: getIINormalVectors).
Prints a table and saves a speed/accuracy chart (matplotlib) to --out.

Usage: python3 examples/python/compare_normals.py [--size 81] [--out compare_normals.png]
Requires luz (pip install ./crates/luz-py), scikit-image, matplotlib and dgtal; a
missing peer is skipped with a note.
"""

import argparse
import importlib.util
import os
import pathlib
import tempfile
import time

import numpy as np

import luz

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parents[1]


def dgtal_helpers():
    """benches/dgtal_ii.py's .vol writer and analytic torus normals."""
    spec = importlib.util.spec_from_file_location("dgtal_ii", REPO / "benches" / "dgtal_ii.py")
    m = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(m)
    return m


def eq35(n, ref):
    """theory eq 3.5 and the mean angle (degrees) of unit normals n against ref."""
    c = np.clip(np.sum(n * ref, axis=1), -1.0, 1.0)
    return float(np.mean((1.0 - c) ** 2)), float(np.degrees(np.arccos(c)).mean())


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=81, help="torus diameter D in voxels")
    ap.add_argument("--radius", type=float, default=5.0, help="ii ball radius (luz and DGtal)")
    ap.add_argument("--out", default="compare_normals.png")
    a = ap.parse_args()
    d = a.size
    helpers = dgtal_helpers()
    binary, _ = luz.phantom("torus", d)
    gray, _ = luz.phantom("torus", d, gray=True)
    n = binary.shape[0]
    origin = -(n - 1) / 2.0  # world coordinate of voxel 0 (luz's phantom grid)
    surface = luz.track(binary)
    rows = []

    for label, vol, method, kw in [
        ("luz GMAN (binary)", binary, "gman", {}),
        ("luz GMAN (gray)", gray, "gman", {}),
        (f"luz II R={a.radius:g}", binary, "ii", {"radius": a.radius}),
        ("luz SMAN (gray, fit included)", gray, "sman", {}),
    ]:
        _, st = luz.normals(vol, surface, method, error_against=("torus", d), **kw)
        rows.append((label, st["ms"], st["mean_deg"], st["seconds"], st["vertices"]))

    try:
        from skimage.measure import marching_cubes

        t0 = time.perf_counter()
        verts, _, normals, _ = marching_cubes(gray, level=0.5)
        t = time.perf_counter() - t0
        world = verts[:, ::-1] + origin  # (z, y, x) -> (x, y, z)
        nx = normals[:, ::-1]
        nx /= np.linalg.norm(nx, axis=1, keepdims=True)
        ref = helpers.analytic_normals("torus", d, world)
        if np.mean(np.sum(nx * ref, axis=1)) < 0:  # scikit-image's normals point inwards
            nx = -nx
        ms, deg = eq35(nx, ref)
        rows.append(("scikit-image marching_cubes", ms, deg, t, len(verts)))
        # The same mesh's own normals: face normals summed (area-weighted) at each vertex.
        t0 = time.perf_counter()
        verts, faces, _, _ = marching_cubes(gray, level=0.5)
        p = verts[:, ::-1]
        fn = np.cross(p[faces[:, 1]] - p[faces[:, 0]], p[faces[:, 2]] - p[faces[:, 0]])
        vn = np.zeros_like(p)
        for k in range(3):
            np.add.at(vn, faces[:, k], fn)
        vn /= np.linalg.norm(vn, axis=1, keepdims=True)
        t = time.perf_counter() - t0
        if np.mean(np.sum(vn * ref, axis=1)) < 0:
            vn = -vn
        ms, deg = eq35(vn, ref)
        rows.append(("scikit-image mesh normals", ms, deg, t, len(verts)))
    except ImportError as e:
        print(f"scikit-image skipped: {e}")

    try:
        from dgtal import SH3

        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "torus.vol")
            helpers.write_vol(path, binary)
            params = SH3.defaultParameters()
            params.set("thresholdMin", 0)
            params.set("thresholdMax", 255)
            image = SH3.makeBinaryImage(path, params)
        params = SH3.defaultParameters() | SH3.parametersGeometryEstimation()
        params.set("r-radius", a.radius)
        params.set("gridstep", 1.0)
        params.set("verbose", 0)
        params.set("closed", 1)
        kspace = SH3.getKSpace(image, params)
        surf = SH3.makeLightDigitalSurface(image, kspace, params)
        surfels = SH3.getSurfelRange(surf, params)
        t0 = time.perf_counter()
        normals = SH3.getIINormalVectors(image, surfels, params)
        t = time.perf_counter() - t0
        nd = np.array([[v[0], v[1], v[2]] for v in normals], dtype=np.float64)
        pos = np.asarray(SH3.getEmbeddedPositions(kspace, surfels), dtype=np.float64) + origin
        ms, deg = eq35(nd, helpers.analytic_normals("torus", d, pos))
        rows.append((f"DGtal II R={a.radius:g}", ms, deg, t, len(surfels)))
    except ImportError as e:
        print(f"DGtal skipped: {e}")

    print(f"torus D = {d} ({n}³ voxels), error theory eq 3.5")
    print(f"{'method':30} {'points':>8} {'ms':>11} {'mean °':>8} {'seconds':>9}")
    for label, ms, deg, t, count in rows:
        print(f"{label:30} {count:8d} {ms:11.3e} {deg:8.3f} {t:9.4f}")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 5))
    slowest = max(r[3] for r in rows)
    for label, ms, deg, t, _ in rows:
        ax.scatter(t, ms, s=60, label=label, marker="o" if label.startswith("luz") else "s")
        right = t == slowest  # keep the slowest label inside the axes
        ax.annotate(label, (t, ms), textcoords="offset points", xytext=(-6 if right else 6, 4),
                    ha="right" if right else "left", fontsize=8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("seconds (normal computation)")
    ax.set_ylabel("ms error, theory eq 3.5 (lower is better)")
    ax.set_title(f"Normals of a torus phantom, D = {d}: speed and accuracy")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    fig.savefig(a.out, dpi=120)
    print(f"chart: {a.out}")


if __name__ == "__main__":
    main()
