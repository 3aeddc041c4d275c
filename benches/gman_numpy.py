#!/usr/bin/env python3
"""GMAN normals in luz against a numpy reference of the same computation, in one run.

The reference is what a numpy user would write from docs/theory.md §4.3: the gradient of
the blob expansion v(x) = Σ_j c_j b(|x − p_j|) of the binary voxels at every vertex of the
tracked surface, with the thesis's blob (m = 2, α = 30.2523, a = 4.9416). Every vertex sits
on a voxel corner, so the sum runs over the voxel offsets o = d + ½ with |o| < a, one
vectorised gather over all vertices per offset, in float64; a second reference correlates
the whole volume with the three gradient kernels by FFT (numpy.fft) and reads the result
at the corners, which is faster on large volumes. The vertices come from luz's
own PLY output (`luz normals --phantom ball --size D --method gman --out …`), so both
compute the same normals at the same points; the script checks that they agree and prints
the ratio of the reference's time to luz's GMAN time (`seconds` of `--json`: the normals
step alone, as the reference is timed), best of --repeats each, with the CPU and its
vector extensions.

Usage, from the repository root (numpy and scipy only):
    cargo build --release -p luz-cli
    python3 benches/gman_numpy.py                      # ball D = 231
    python3 benches/gman_numpy.py --size 151 --shape torus --repeats 5
The luz binary is --luz, else $LUZ_BIN, else target/release/luz.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

from host import cpu_info

try:
    import numpy as np
    from scipy.special import iv
except ImportError as missing:
    sys.exit(f"{missing}: this script needs numpy and scipy")

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
M, ALPHA, A = 2, 30.2523, 4.9416  # the thesis's GMAN blob (docs/theory.md §2)
MARGIN = 3  # luz phantoms' background voxels per side


def read_ply(path):
    """Vertices and normals (V × 3 each) of luz's binary little-endian PLY."""
    with open(path, "rb") as f:
        header = []
        while True:
            line = f.readline()
            if not line:
                sys.exit(f"{path}: no end_header")
            header.append(line.decode("ascii").strip())
            if header[-1] == "end_header":
                break
        if "format binary_little_endian 1.0" not in header:
            sys.exit(f"{path}: expected a binary little-endian PLY")
        count, props, in_vertex = 0, [], False
        for h in header:
            parts = h.split()
            if parts[:2] == ["element", "vertex"]:
                count, in_vertex = int(parts[2]), True
            elif parts[:1] == ["element"]:
                in_vertex = False
            elif parts[:1] == ["property"] and in_vertex:
                props.append((parts[2], {"float": "<f4", "double": "<f8"}[parts[1]]))
        data = np.frombuffer(f.read(count * sum(np.dtype(t).itemsize for _, t in props)),
                             dtype=np.dtype(props), count=count)
    pos = np.stack([data["x"], data["y"], data["z"]], axis=1).astype(np.float64)
    nrm = np.stack([data["nx"], data["ny"], data["nz"]], axis=1).astype(np.float64)
    return pos, nrm


def binary_phantom(shape, size):
    """luz's phantom of size D as a bool volume (z, y, x), and its grid origin: a voxel is
    object iff its centre lies in the ball of radius D/2 or the torus R = D/3, r = D/6."""
    n = size + 2 * MARGIN
    origin = -(n - 1) / 2.0
    c = origin + np.arange(n, dtype=float)
    z, y, x = c[:, None, None], c[None, :, None], c[None, None, :]
    if shape == "ball":
        return x * x + y * y + z * z <= (size / 2.0) ** 2, origin
    big, small = size / 3.0, size / 6.0
    return (np.sqrt(x * x + y * y) - big) ** 2 + z * z <= small * small, origin


def blob_slope_over_r(r):
    """(∂b/∂r)/r of the Kaiser–Bessel blob: −(α/a²) w^(m−1) I_(m−1)(α w)/I_m(α)."""
    w = np.sqrt(np.clip(1.0 - (r / A) ** 2, 0.0, 1.0))
    return -(ALPHA / A ** 2) * w ** (M - 1) * iv(M - 1, ALPHA * w) / iv(M, ALPHA)


def gman_numpy(volume, corners):
    """Outward unit normals −∇v/|∇v| at voxel corners k (V × 3, x y z): for every voxel
    offset d with |d + ½| < a, the voxel k + d adds c · g(|o|) · (−o)·(−1), o = d + ½."""
    reach = int(np.floor(A + 0.5))
    padded = np.pad(volume.astype(np.float64), reach)
    kx, ky, kz = (corners[:, i] + reach for i in range(3))
    grad = np.zeros((len(corners), 3))
    for dz in range(-reach, reach):
        for dy in range(-reach, reach):
            for dx in range(-reach, reach):
                o = np.array([dx, dy, dz]) + 0.5
                r = np.linalg.norm(o)
                if r >= A:
                    continue
                c = padded[kz + dz, ky + dy, kx + dx]
                # ∇_x b(|x − p|) = g(r) (x − p), and x − p = −o from voxel centre to corner.
                grad -= blob_slope_over_r(r) * c[:, None] * o[None, :]
    n = -grad
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return n / np.where(length > 0, length, 1.0)


def gman_numpy_fft(volume, corners):
    """The same normals through FFT correlation of the whole volume with the three gradient
    kernels (numpy.fft.rfftn), read at the corners: G_c[k] = Σ_d W_c(d) V[k + d]."""
    reach = int(np.floor(A + 0.5))
    n = np.array(volume.shape)
    size = tuple(int(s) for s in n + 2 * reach)
    padded = np.zeros(size)
    padded[reach:reach + n[0], reach:reach + n[1], reach:reach + n[2]] = volume
    spectrum = np.fft.rfftn(padded)
    d = np.arange(-reach, reach)
    dz, dy, dx = np.meshgrid(d, d, d, indexing="ij")
    o = np.stack([dx, dy, dz], axis=-1) + 0.5
    r = np.linalg.norm(o, axis=-1)
    g = np.where(r < A, blob_slope_over_r(np.minimum(r, A)), 0.0)
    kx, ky, kz = (corners[:, i] + reach for i in range(3))
    grad = np.zeros((len(corners), 3))
    for c in range(3):
        kernel = np.zeros(size)
        # W(d) at index −d (mod size): the product with the volume's spectrum correlates.
        kernel[(-dz) % size[0], (-dy) % size[1], (-dx) % size[2]] = -g * o[..., c]
        field = np.fft.irfftn(spectrum * np.fft.rfftn(kernel), s=size, axes=(0, 1, 2))
        grad[:, c] = field[kz, ky, kx]
    n_out = -grad
    length = np.linalg.norm(n_out, axis=1, keepdims=True)
    return n_out / np.where(length > 0, length, 1.0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--size", type=int, default=231, help="phantom size D (default 231)")
    ap.add_argument("--shape", choices=("ball", "torus"), default="ball")
    ap.add_argument("--repeats", type=int, default=3, help="timed runs of each (best kept)")
    ap.add_argument("--luz", help="luz binary (default $LUZ_BIN, else target/release/luz)")
    a = ap.parse_args()
    luz = a.luz or os.environ.get("LUZ_BIN") or os.path.join(REPO, "target", "release", "luz")
    if not os.path.isfile(luz):
        sys.exit(f"{luz}: no luz binary; build it with cargo build --release -p luz-cli")
    if not 5 <= a.size <= 1001 or a.repeats < 1:
        sys.exit("--size must be in 5..=1001 and --repeats at least 1")
    with tempfile.TemporaryDirectory() as tmp:
        ply = os.path.join(tmp, "gman.ply")
        best_luz = float("inf")
        for _ in range(a.repeats):
            out = subprocess.run(
                [luz, "normals", "--phantom", a.shape, "--size", str(a.size), "--method",
                 "gman", "--json", "--out", ply], check=True, capture_output=True, text=True)
            best_luz = min(best_luz, json.loads(out.stdout)["seconds"])
        pos, luz_normals = read_ply(ply)
    volume, origin = binary_phantom(a.shape, a.size)
    # Vertex at voxel coordinates k − ½, world = origin + voxel coordinates.
    corners = np.rint(pos - origin + 0.5).astype(np.int64)
    if np.abs(pos - origin + 0.5 - corners).max() > 1e-3:
        sys.exit("the PLY's vertices are not voxel corners of the phantom's grid")
    host = cpu_info()
    model, ext = host["cpu"], " ".join(host["vector_extensions"])
    print(f"{a.shape} D = {a.size}: {len(pos)} vertices, GMAN (alpha={ALPHA}, a={A})")
    print(f"  luz (normals step, best of {a.repeats}): {best_luz:.4f} s")
    fastest = float("inf")
    for name, reference in (("gather per offset", gman_numpy), ("FFT correlation", gman_numpy_fft)):
        best_np = float("inf")
        for _ in range(a.repeats):
            t = time.perf_counter()
            ref = reference(volume, corners)
            best_np = min(best_np, time.perf_counter() - t)
        fastest = min(fastest, best_np)
        angle = np.degrees(np.arccos(np.clip(np.sum(ref * luz_normals, axis=1), -1.0, 1.0)))
        print(f"  numpy {np.__version__} {name} (float64, best of {a.repeats}): {best_np:.4f} s,"
              f" max angle to luz {angle.max():.2e} deg")
        if angle.max() > 0.05:
            sys.exit(f"luz's normals and the numpy {name} disagree")
    print(f"  ratio fastest numpy / luz: {fastest / best_luz:.1f}x   [{model}; {ext}]")


if __name__ == "__main__":
    main()
