#!/usr/bin/env python3
"""numpy peer of `luz pattern`: the whole diffraction-pattern job, stage by stage.

Job (the same as `luz pattern --aperture circle --size N --pad 2 --supersample 4
--color rgb3 --form log-squared:1000 --layout corner --out FILE.png`):

1. aperture: disc of radius N/8 in an N x N image, edge pixels anti-aliased with 4 x 4
   sub-samples (the same signed-distance test as luz);
2. far field: real-to-complex FFT zero-padded to M = 2N (np.fft.rfft2 with s=(M, M)),
   intensity |F|^2 / M^2, full M x M pattern from the half spectrum by I(-k) = I(k);
3. display form (as the thesis, on the single pattern): ln(1 + 1000 I / peak), normalised
   by its maximum;
4. thesis colour composite: red = pattern, green/blue = pattern sampled bilinearly at
   k * 645/526 and k * 645/444 about zero frequency, wrapped; sRGB-encoded to 8 bits;
5. file: PNG (zlib level 6, filter 0), corner layout.

Usage: python3 benches/fraunhofer_numpy.py [--sizes 1024 2048] [--dtype float32|float64]
       [--repeat 3] [--out DIR] [--luz target/release/luz | --luz none]
Prints one JSON line per size with the best-of-repeat stage times in seconds and, in the
same run, the `luz pattern` job's best-of-repeat time (wall clock of the process, and the
`seconds` of its --json) with the ratio numpy / luz, next to the CPU model and its vector
extensions (a ratio holds for the machine it was measured on).
"""

import argparse
import json
import os
import struct
import subprocess
import time
import zlib

import numpy as np

from host import cpu_info


def circle(n, r, s):
    c = n / 2.0
    coords = np.arange(n) + 0.5
    x, y = np.meshgrid(coords, coords)
    d = r - np.hypot(x - c, y - c)
    h = np.sqrt(0.5)
    t = (d >= h).astype(np.float32)
    edge = np.abs(d) < h
    ey, ex = np.nonzero(edge)
    off = (np.arange(s) + 0.5) / s
    sx = ex[:, None, None] + off[None, None, :]
    sy = ey[:, None, None] + off[None, :, None]
    inside = (r - np.hypot(sx - c, sy - c)) > 0.0
    t[ey, ex] = inside.reshape(len(ex), -1).mean(axis=1)
    return t


def intensity(t, m, dtype):
    half = np.fft.rfft2(t.astype(dtype), s=(m, m))
    i_half = (half.real**2 + half.imag**2) / (m * m)
    full = np.empty((m, m), dtype=i_half.dtype)
    hcols = m // 2 + 1
    full[:, :hcols] = i_half
    rows = (-np.arange(m)) % m
    full[:, hcols:] = i_half[rows][:, 1 : m - hcols + 1][:, ::-1]
    return full


def sample_scaled(p, f):
    m = p.shape[0]
    k = np.fft.fftfreq(m, 1.0 / m) * f
    u = np.mod(k, m)
    i0 = np.floor(u).astype(np.int64) % m
    t = (u - np.floor(u)).astype(p.dtype)
    i1 = (i0 + 1) % m
    rows0 = p[i0]
    rows1 = p[i1]
    top = rows0[:, i0] * (1 - t)[None, :] + rows0[:, i1] * t[None, :]
    bot = rows1[:, i0] * (1 - t)[None, :] + rows1[:, i1] * t[None, :]
    return top * (1 - t)[:, None] + bot * t[:, None]


def composite(p):
    rgb = np.empty(p.shape + (3,), dtype=p.dtype)
    rgb[..., 0] = p
    rgb[..., 1] = sample_scaled(p, 645.0 / 526.0)
    rgb[..., 2] = sample_scaled(p, 645.0 / 444.0)
    return rgb


def display(p, weight=1000.0):
    peak = p.max()
    v = np.log1p(p * (weight / peak)) if peak > 0 else p
    vmax = v.max()
    return v / vmax if vmax > 0 else v


def encode(rgb):
    v = np.clip(rgb, 0.0, 1.0)
    enc = np.where(v <= 0.0031308, 12.92 * v, 1.055 * np.power(v, 1.0 / 2.4) - 0.055)
    return (enc * 255.0 + 0.5).astype(np.uint8)


def write_png(path, img):
    h, w, _ = img.shape
    raw = np.empty((h, w * 3 + 1), dtype=np.uint8)
    raw[:, 0] = 0
    raw[:, 1:] = img.reshape(h, w * 3)

    def chunk(tag, data):
        c = struct.pack(">I", len(data)) + tag + data
        return c + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n")
        f.write(chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)))
        f.write(chunk(b"IDAT", zlib.compress(raw.tobytes(), 6)))
        f.write(chunk(b"IEND", b""))


def job(n, dtype, out):
    times = {}
    t0 = time.perf_counter()
    a = circle(n, n / 8.0, 4)
    t1 = time.perf_counter()
    p = intensity(a, 2 * n, dtype)
    t2 = time.perf_counter()
    d = display(p)
    t3 = time.perf_counter()
    img = encode(composite(d))
    t4 = time.perf_counter()
    write_png(out, img)
    t5 = time.perf_counter()
    times.update(
        aperture=t1 - t0, fft_intensity=t2 - t1, display=t3 - t2, composite_srgb=t4 - t3,
        png=t5 - t4, total=t5 - t0,
    )
    ratio = float(p.sum() / np.square(a.astype(np.float64)).sum())
    return times, ratio


def luz_job(exe, n, out, repeat):
    """Best-of-repeat wall time of `luz pattern` on the same job, and its --json seconds."""
    cmd = [exe, "pattern", "--aperture", "circle", "--size", str(n), "--pad", "2",
           "--supersample", "4", "--color", "rgb3", "--form", "log-squared:1000",
           "--layout", "corner", "--out", out, "--json"]
    best_wall, best_json = None, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = subprocess.run(cmd, check=True, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        seconds = json.loads(res.stdout)["seconds"]
        best_wall = wall if best_wall is None else min(best_wall, wall)
        best_json = seconds if best_json is None else min(best_json, seconds)
    return best_wall, best_json


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1024, 2048])
    ap.add_argument("--dtype", choices=["float32", "float64"], default="float64")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", default=".")
    here = os.path.dirname(os.path.abspath(__file__))
    ap.add_argument("--luz", default=os.path.join(here, "..", "target", "release", "luz"),
                    help="the luz binary to time on the same job ('none': numpy only)")
    args = ap.parse_args()
    dtype = np.float32 if args.dtype == "float32" else np.float64
    machine = cpu_info()
    for n in args.sizes:
        best = None
        for _ in range(args.repeat):
            times, ratio = job(n, dtype, os.path.join(args.out, f"numpy-pattern-{n}.png"))
            if best is None or times["total"] < best["total"]:
                best = times
        line = {
            "size": n, "fft_size": 2 * n, "dtype": args.dtype, "numpy": np.__version__,
            "energy_ratio": ratio, "best_of": args.repeat,
            **{k: round(v, 4) for k, v in best.items()},
        }
        if args.luz != "none":
            wall, seconds = luz_job(args.luz, n, os.path.join(args.out, f"luz-pattern-{n}.png"),
                                    args.repeat)
            line.update(luz_wall=round(wall, 4), luz_seconds=round(seconds, 4),
                        ratio_wall=round(best["total"] / wall, 2),
                        ratio_seconds=round(best["total"] / seconds, 2))
        line.update(machine)
        print(json.dumps(line))


if __name__ == "__main__":
    main()
