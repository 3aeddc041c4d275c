#!/usr/bin/env python3
"""luz-trace against Mitsuba 3 on the same scenes: render times and image agreement.

    python3 benches/mitsuba_trace.py [--hires data/bunny_hires.obj] [--threads 1 2]
                                     [--variant llvm_ad_rgb] [--repeats 5] [--rounds 1]
                                     [--only NAME...] [--images DIR] [--venv DIR]
                                     [--size WIDTH HEIGHT] [--scenes DIR]

Scenes (benches/tracer/): the 3,674-triangle bunny on a matte floor under a point light
(`bunny`), the same with a 0.5 x 0.5 area light sampled 16 times per shading point
instead (`bunny_area`), with `--hires` the 69,451-triangle Stanford scan (scale 6.2,
re-wound to face outwards for Mitsuba, whose diffuse BSDF is one-sided; luz renders the
same file; `bunny_hires`, and `bunny_hires_inward`: luz alone on the file as distributed,
compared with the re-wound image), and `torus201`: the tracked D = 201 torus phantom
(6-connectivity, 128,296 quads, split into 256,592 triangles) with GMAN vertex normals,
in the bunny's place under the same camera, floor and light. 640 x 420, 16 spp of direct
light. `--only NAME...` runs only the named scenes.

The torus mesh is made at run time in the temporary directory: `luz normals --phantom
torus --size 201 --method gman --out FILE.ply` (the `luz` binary of luz-cli), then
centred, scaled to an outer diameter of 1.1, tilted back 30 degrees about x, turned 25
degrees about y and set on the floor, and written as one triangle OBJ with vertex
normals that both renderers load (luz's `mesh` shape; Mitsuba's `obj` shape with
`face_normals` false, which shades with the vertex normals and gives the same image as
its `ply` shape on the same vertices). The torus's relative RMS (0.25) is not noise:
Mitsuba starts shadow rays on the voxel staircase, and wherever a step hides the light
from the next step, its pixels go dark; luz's shadow-terminator handling for voxel
surfaces (docs/trace.md) removes those dots. `mitsuba_dark_px` counts them: the share of
the pixels lit in luz's image where Mitsuba's is below half of luz's (0.3-0.4 % on the
bunny scenes, at silhouettes and shadow edges; 8.5 % on torus201, a quarter of the
torus's own pixels). Away from those dots the torus images agree: where Mitsuba's pixel
is at least half of luz's, the median ratio Mitsuba / luz is 0.999, and the floor alone
differs by 0.3 % RMS.

The script creates a virtual environment (default ~/.cache/luz-mitsuba-venv),
pip-installs `mitsuba` and `numpy` there, and runs Mitsuba from it. The LLVM variants
need the system's LLVM 19 (Debian: `apt-get install libllvm19`); the script looks for
libLLVM-19.so and sets DRJIT_LIBLLVM_PATH. luz renders with `cargo run --release -p
luz-trace --example trace_scene` (under CARGO_TARGET_DIR if set; torus201 also builds
luz-cli for `luz`). Each renderer renders once to warm up and then `--repeats` times; the
minimum is reported. With `--rounds N` both are timed N times in turn, the order
alternating, and each one's fastest round counts, so that slow minutes of a shared
machine weigh on both. It prints one line per scene and thread count: both times, the ratio
luz / Mitsuba, both image means and the relative RMS difference of the two images after a
4 x 4 box filter (the Monte Carlo noise of 16 spp mostly averages out). `--images DIR`
writes both images of each scene (at the last thread count) as clamped sRGB PNGs,
NAME_luz.png and NAME_mitsuba.png.

`--size WIDTH HEIGHT` renders every scene at that size (1..16384 each) instead of
640 x 420. `--scenes DIR` writes the selected scenes' files into DIR and stops, without
timing or Mitsuba: NAME.toml for luz and NAME.xml for Mitsuba, with the meshes they load
that the script makes (the re-wound scan, the torus). The instruction counts of
docs/BENCHMARKS.md are measured on `--scenes DIR --only bunny bunny_area --size 160 105`.
Every file is written through a temporary file and a rename, and never over an input.
"""
import argparse
import glob
import json
import os
import struct
import subprocess
import sys
import io
import tempfile
import zlib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TRACER = os.path.join(ROOT, "benches", "tracer")
BUNNY = os.path.join(ROOT, "data", "bunny.obj")
# The files the script reads (the scene templates, the meshes): never written over.
INPUTS = {os.path.realpath(p) for p in
          [os.path.join(TRACER, "bunny_luz.toml"), os.path.join(TRACER, "bunny_mitsuba.xml"), BUNNY]}
MAX_SIZE = 16384


def write_atomic(path, data):
    """Writes `data` (str or bytes) to `path` through a temporary file in the same
    directory and a rename, so that a reader never sees a partial file; refuses to write
    over one of the script's inputs (`INPUTS`)."""
    if os.path.realpath(path) in INPUTS:
        sys.exit(f"{path}: is an input of this script; choose another directory")
    d = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=d, prefix="." + os.path.basename(path) + ".", suffix=".tmp")
    umask = os.umask(0)
    os.umask(umask)
    try:
        os.chmod(tmp, 0o666 & ~umask)  # as open() would create it, not mkstemp's 0600
        with os.fdopen(fd, "wb") as f:
            f.write(data.encode() if isinstance(data, str) else data)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise

# The Mitsuba half: runs inside the virtual environment.
MITSUBA_TIMER = r"""
import json, statistics, sys, time
import drjit as dr, mitsuba as mi
variant, threads, spp, scene, out, repeats, emitter_samples = sys.argv[1:8]
threads, spp, repeats, emitter_samples = int(threads), int(spp), int(repeats), int(emitter_samples)
dr.set_thread_count(threads)
mi.set_variant(variant)
sc = mi.load_file(scene, spp=spp)
it = mi.load_dict({"type": "direct", "emitter_samples": emitter_samples, "bsdf_samples": 0})
def r(seed):
    img = mi.render(sc, integrator=it, spp=spp, seed=seed)
    if variant.startswith("llvm"):
        dr.eval(img); dr.sync_thread()
    return img
r(0)
ts = []
for k in range(repeats):
    t = time.perf_counter(); img = r(k + 1); ts.append(time.perf_counter() - t)
import numpy as np
a = np.array(img)[..., :3]
np.save(out, a.astype(np.float32))
print(json.dumps({"min_s": min(ts), "median_s": statistics.median(ts), "mean": float(a.mean())}))
"""


def venv_python(venv):
    py = os.path.join(venv, "bin", "python")
    if not os.path.exists(py):
        subprocess.run([sys.executable, "-m", "venv", venv], check=True)
    probe = subprocess.run([py, "-c", "import mitsuba, numpy"], capture_output=True)
    if probe.returncode != 0:
        subprocess.run([py, "-m", "pip", "install", "-q", "mitsuba", "numpy"], check=True)
    return py


def find_llvm():
    if os.environ.get("DRJIT_LIBLLVM_PATH"):
        return os.environ["DRJIT_LIBLLVM_PATH"]
    for pattern in ["/usr/lib/x86_64-linux-gnu/libLLVM-19.so*", "/usr/lib/llvm-19/lib/libLLVM*.so*",
                    "/usr/lib/*/libLLVM.so.19*", "/usr/local/lib/libLLVM*.so*"]:
        hits = sorted(glob.glob(pattern))
        if hits:
            return hits[0]
    return None


def read_pfm(path):
    import numpy as np
    with open(path, "rb") as f:
        assert f.readline().strip() == b"PF"
        w, h = map(int, f.readline().split())
        f.readline()
        return np.frombuffer(f.read(), "<f4").reshape(h, w, 3)[::-1]


def box(a, k=4):
    h, w = (a.shape[0] // k) * k, (a.shape[1] // k) * k
    return a[:h, :w].reshape(h // k, k, w // k, k, 3).mean(axis=(1, 3))


def write_png(path, rgb):
    """Writes linear radiance as an 8-bit sRGB PNG, clamped to [0, 1] (rows top to bottom)."""
    import numpy as np
    v = np.clip(np.nan_to_num(rgb, nan=0.0, posinf=1.0, neginf=0.0), 0.0, 1.0)
    enc = np.where(v <= 0.0031308, 12.92 * v, 1.055 * np.power(v, 1.0 / 2.4) - 0.055)
    h, w, _ = v.shape
    raw = np.empty((h, w * 3 + 1), dtype=np.uint8)
    raw[:, 0] = 0
    raw[:, 1:] = (enc * 255.0 + 0.5).astype(np.uint8).reshape(h, w * 3)

    def chunk(tag, data):
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    write_atomic(path, b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
                 + chunk(b"IDAT", zlib.compress(raw.tobytes(), 6)) + chunk(b"IEND", b""))


def rewind_obj(src, dst):
    """Copies an OBJ file with every face's vertex order reversed."""
    out = []
    with open(src) as f:
        for line in f:
            if line.startswith("f "):
                parts = line.split()
                out.append("f " + " ".join(reversed(parts[1:])) + "\n")
            else:
                out.append(line)
    write_atomic(dst, "".join(out))


def read_luz_ply(path):
    """Vertices (n x 3), vertex normals (n x 3) and quads (m x 4) of the binary PLY that
    `luz normals --out FILE.ply` writes (float x y z nx ny nz; uchar-int face lists of 4)."""
    import numpy as np
    data = open(path, "rb").read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode("ascii").split("\n")
    counts = {l.split()[1]: int(l.split()[2]) for l in header if l.startswith("element ")}
    props = [l.split()[-1] for l in header if l.startswith("property float")]
    if props != ["x", "y", "z", "nx", "ny", "nz"] or "format binary_little_endian 1.0" not in header:
        sys.exit(f"{path}: not the PLY layout of `luz normals` (float x y z nx ny nz, little-endian)")
    nv, nf = counts["vertex"], counts["face"]
    v = np.frombuffer(data, "<f4", nv * 6, end).reshape(nv, 6)
    f = np.frombuffer(data, np.dtype([("n", "u1"), ("i", "<i4", (4,))]), nf, end + nv * 24)
    if nf and (f["n"] != 4).any():
        sys.exit(f"{path}: a face is not a quad")
    return v[:, :3].astype(np.float64), v[:, 3:].astype(np.float64), f["i"].astype(np.int64)


def torus_mesh(luz, tmp):
    """The tracked D = 201 torus with GMAN normals as a triangle OBJ with vertex normals,
    placed in world space; returns its path and the `luz normals` JSON line.

    `luz normals` writes the quad mesh in voxel units; here it is centred, scaled to an
    outer diameter of 1.1, tilted back 30 degrees about x (its axis, z in the file and
    so towards the camera, turns 30 degrees upwards), turned 25 degrees about y and set on
    the floor y = 0. The normals turn with it. Each quad becomes the triangles
    (0, 1, 2) and (0, 2, 3), as luz-trace and Mitsuba would split it; coordinates are
    written with 9 significant digits, so both renderers read the same float32 values from
    the same file and the placement lives in the file, not in two scene formats."""
    import numpy as np
    ply = os.path.join(tmp, "torus201_gman.ply")
    stats = json.loads(subprocess.run(
        [luz, "normals", "--phantom", "torus", "--size", "201", "--method", "gman", "--out", ply, "--json"],
        check=True, capture_output=True, text=True).stdout)
    p, n, q = read_luz_ply(ply)
    p = (p - 0.5 * (p.min(axis=0) + p.max(axis=0))) * (1.1 / (p.max(axis=0) - p.min(axis=0))[:2].max())
    a, b = np.radians(-30.0), np.radians(25.0)
    rx = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    m = ry @ rx
    p, n = p @ m.T, n @ m.T
    p[:, 1] -= p[:, 1].min()
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    tris = np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]]) + 1
    obj = os.path.join(tmp, "torus201_gman.obj")
    f = io.StringIO()
    f.write(f"# tracked D = 201 torus, GMAN normals: {len(p)} vertices, {len(tris)} triangles\n")
    np.savetxt(f, p.astype(np.float32), fmt="v %.9g %.9g %.9g")
    np.savetxt(f, n.astype(np.float32), fmt="vn %.9g %.9g %.9g")
    np.savetxt(f, np.repeat(tris, 2, axis=1), fmt="f %d//%d %d//%d %d//%d")
    write_atomic(obj, f.getvalue())
    return obj, stats, len(tris)


SCENES = ["bunny", "bunny_area", "bunny_hires", "bunny_hires_inward", "torus201"]


def edit(text, old, new, what):
    """`text` with its one `old` replaced by `new` (an error if the template lacks it)."""
    if text.count(old) != 1:
        sys.exit(f"the {what} template no longer holds {old!r} once; update this script")
    return text.replace(old, new)


def scenes(tmp, hires, only, luz_bin, size):
    """(name, luz scene file, Mitsuba scene file, emitter samples) of the scenes in `only`,
    written into `tmp` at `size` = (width, height)."""
    w, h = size
    luz = edit(open(os.path.join(TRACER, "bunny_luz.toml")).read(), "width = 640\nheight = 420",
               f"width = {w}\nheight = {h}", "luz")
    mit = edit(open(os.path.join(TRACER, "bunny_mitsuba.xml")).read(),
               '<integer name="width" value="640"/><integer name="height" value="420"/>',
               f'<integer name="width" value="{w}"/><integer name="height" value="{h}"/>', "Mitsuba")
    bunny = BUNNY
    luz = luz.replace('file = "../../data/bunny.obj"', f'file = "{bunny}"')
    mit = mit.replace('value="../../data/bunny.obj"', f'value="{bunny}"')
    out = []

    def write(name, l, m, samples):
        if name not in only:
            return
        lp, mp = os.path.join(tmp, name + ".toml"), os.path.join(tmp, name + ".xml")
        write_atomic(lp, l)
        write_atomic(mp, m)
        out.append((name, lp, mp, samples))

    write("bunny", luz, mit, 1)
    # The area light: a 0.5 x 0.5 square at (1.5, 3, 2) facing down, radiance 40.
    i = luz.index("[[lights]]")
    luz_area = luz[:i] + """[materials.lamp]
type = "emissive"
radiance = [40.0, 40.0, 40.0]

[[shapes]]
type = "quad"
corner = [1.25, 3.0, 1.75]
u = [0.5, 0.0, 0.0]
v = [0.0, 0.0, 0.5]
material = "lamp"
"""
    j, k = mit.index("<emitter"), mit.index("</emitter>") + len("</emitter>")
    mit_area = mit[:j] + """<shape type="rectangle">
        <transform name="to_world"><scale value="0.25"/><rotate x="1" angle="90"/><translate x="1.5" y="3.0" z="2.0"/></transform>
        <emitter type="area"><rgb name="radiance" value="40, 40, 40"/></emitter>
    </shape>""" + mit[k:]
    write("bunny_area", luz_area, mit_area, 16)
    if hires:
        rewound = os.path.join(tmp, "bunny_hires_outward.obj")
        rewind_obj(hires, rewound)
        l = luz.replace(f'file = "{bunny}"', f'file = "{rewound}"').replace(
            "scale = 0.1", "scale = 6.2\ntranslate = [0.1, -0.2045, 0.0]")
        m = mit.replace(f'value="{bunny}"', f'value="{rewound}"').replace(
            '<scale value="0.1"/>', '<scale value="6.2"/><translate x="0.1" y="-0.2045" z="0"/>')
        write("bunny_hires", l, m, 1)
        # As distributed (inward-wound): luz only, its image should match the re-wound one.
        write("bunny_hires_inward", l.replace(rewound, os.path.abspath(hires)), m, 0)
    if "torus201" in only:
        obj, stats, triangles = torus_mesh(luz_bin, tmp)
        print(json.dumps({"scene": "torus201", "mesh": "luz normals --phantom torus --size 201 --method gman",
                          "vertices": stats["vertices"], "triangles": triangles,
                          "gman_mean_deg": round(stats["mean_deg"], 3)}))
        l = luz.replace(f'file = "{bunny}"', f'file = "{obj}"').replace("scale = 0.1", "scale = 1.0")
        m = mit.replace(f'value="{bunny}"', f'value="{obj}"').replace(
            '<transform name="to_world"><scale value="0.1"/></transform>',
            '<boolean name="face_normals" value="false"/>')
        write("torus201", l, m, 1)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--hires", help="the 69,451-triangle bunny_hires.obj")
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--rounds", type=int, default=1,
                    help="time both renderers this many times in turn (the order alternating) and "
                         "keep each one's fastest: a shared machine's slow minutes then weigh on both")
    ap.add_argument("--only", nargs="+", metavar="NAME", choices=SCENES,
                    help="run only these scenes (default: all; the bunny_hires ones need --hires)")
    ap.add_argument("--images", metavar="DIR",
                    help="write both renderers' images of each scene (last thread count) as PNG into DIR")
    ap.add_argument("--venv", default=os.path.join(os.path.expanduser("~"), ".cache", "luz-mitsuba-venv"))
    ap.add_argument("--size", type=int, nargs=2, metavar=("WIDTH", "HEIGHT"), default=[640, 420],
                    help=f"image size of every scene, 1..{MAX_SIZE} each (default 640 420)")
    ap.add_argument("--scenes", metavar="DIR",
                    help="write the selected scenes' files (luz NAME.toml, Mitsuba NAME.xml, the meshes "
                         "the script makes) into DIR and stop, without timing")
    args = ap.parse_args()
    if args.repeats < 1 or args.rounds < 1:
        ap.error("--repeats and --rounds must be at least 1")
    if not all(1 <= v <= MAX_SIZE for v in args.size):
        ap.error(f"--size {args.size[0]} {args.size[1]}: each side must be in 1..{MAX_SIZE}")
    if args.hires:
        INPUTS.add(os.path.realpath(args.hires))
    only = set(args.only or SCENES)
    if args.only and not args.hires and only & {"bunny_hires", "bunny_hires_inward"}:
        ap.error("bunny_hires and bunny_hires_inward need --hires")
    if "bunny_hires_inward" in only:
        only.add("bunny_hires")  # the inward mesh is compared with the re-wound one
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
    luz_cli = os.path.join(target, "release", "luz")
    # The comparison needs numpy, and so does the torus mesh; without it here, the whole
    # script runs again with the environment's Python, which has it.
    if not args.scenes or "torus201" in only:
        py = venv_python(args.venv)
        try:
            import numpy as np
        except ImportError:
            os.execv(py, [py, os.path.abspath(__file__)] + sys.argv[1:])
    if args.scenes:
        os.makedirs(args.scenes, exist_ok=True)
        if "torus201" in only:
            subprocess.run(["cargo", "build", "--release", "-q", "-p", "luz-cli"], cwd=ROOT, check=True)
        for name, lp, mp, _ in scenes(args.scenes, args.hires, only, luz_cli, args.size):
            print(f"{name}: {lp} {mp}")
        return
    env = dict(os.environ)
    if args.variant.startswith("llvm"):
        llvm = find_llvm()
        if llvm is None:
            sys.exit("no libLLVM-19.so found: install Debian's libllvm19 or set DRJIT_LIBLLVM_PATH")
        env["DRJIT_LIBLLVM_PATH"] = llvm
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "luz-trace", "--example", "trace_scene"],
                   cwd=ROOT, check=True)
    luz_bin = os.path.join(target, "release", "examples", "trace_scene")
    if "torus201" in only:
        subprocess.run(["cargo", "build", "--release", "-q", "-p", "luz-cli"], cwd=ROOT, check=True)
    with tempfile.TemporaryDirectory() as tmp:
        timer = os.path.join(tmp, "mitsuba_timer.py")
        write_atomic(timer, MITSUBA_TIMER)
        for name, lp, mp, samples in scenes(tmp, args.hires, only, luz_cli, args.size):
            for threads in args.threads:
                lpfm = os.path.join(tmp, f"{name}_{threads}.pfm")
                e = dict(env, RAYON_NUM_THREADS=str(threads))

                def run_luz():
                    return json.loads(subprocess.run([luz_bin, lp, str(args.repeats), lpfm], env=e,
                                                     check=True, capture_output=True, text=True).stdout)

                l = run_luz()
                a = read_pfm(lpfm)
                if samples == 0:
                    ref = read_pfm(os.path.join(tmp, f"bunny_hires_{threads}.pfm"))
                    rms = float(np.sqrt(((box(a) - box(ref)) ** 2).mean()) / box(ref).mean())
                    print(f"{name:20s} {threads} thread(s): luz {l['min_s']:.3f} s, mean {l['mean']:.5f}; "
                          f"vs the re-wound mesh: relative rms {rms:.4f}")
                    continue
                mnpy = os.path.join(tmp, f"{name}_{threads}.npy")

                def run_mitsuba():
                    return json.loads(subprocess.run(
                        [py, timer, args.variant, str(threads), "16", mp, mnpy, str(args.repeats), str(samples)],
                        env=e, check=True, capture_output=True, text=True).stdout.strip().splitlines()[-1])

                m = run_mitsuba()
                for r in range(1, args.rounds):
                    runs = [("m", run_mitsuba), ("l", run_luz)]
                    for who, run in runs if r % 2 else runs[::-1]:
                        t = run()["min_s"]
                        if who == "l":
                            l["min_s"] = min(l["min_s"], t)
                        else:
                            m["min_s"] = min(m["min_s"], t)
                b = np.load(mnpy)
                if args.images:
                    os.makedirs(args.images, exist_ok=True)
                    write_png(os.path.join(args.images, f"{name}_luz.png"), a)
                    write_png(os.path.join(args.images, f"{name}_mitsuba.png"), b)
                rms = float(np.sqrt(((box(a) - box(b)) ** 2).mean()) / box(b).mean())
                ga, gb = a.mean(axis=-1), b.mean(axis=-1)
                lit = ga > 0.01
                dark = float((lit & (gb < 0.5 * ga)).sum() / max(int(lit.sum()), 1))
                print(json.dumps({
                    "scene": name, "threads": threads, "luz_s": round(l["min_s"], 4),
                    "mitsuba_s": round(m["min_s"], 4), "ratio": round(l["min_s"] / m["min_s"], 3),
                    "luz_mean": round(l["mean"], 5), "mitsuba_mean": round(m["mean"], 5),
                    "rel_rms_4x4": round(rms, 4), "mitsuba_dark_px": round(dark, 4), "variant": args.variant,
                    "rounds": args.rounds}))


if __name__ == "__main__":
    main()
