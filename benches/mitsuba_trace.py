#!/usr/bin/env python3
"""luz-trace against Mitsuba 3 on the same scenes: render times and image agreement.

    python3 benches/mitsuba_trace.py [--hires data/bunny_hires.obj] [--threads 1 2]
                                     [--variant llvm_ad_rgb] [--repeats 5] [--venv DIR]

Scenes (benches/tracer/): the 3,674-triangle bunny on a matte floor under a point light
(`bunny`), the same with a 0.5 x 0.5 area light sampled 16 times per shading point
instead (`bunny_area`), and with `--hires` the 69,451-triangle Stanford scan (scale 6.2,
re-wound to face outwards for Mitsuba, whose diffuse BSDF is one-sided; luz renders the
same file; `bunny_hires`). 640 x 420, 16 spp of direct light.

The script creates a virtual environment (default ~/.cache/luz-mitsuba-venv), pip-installs
`mitsuba` and `numpy` there, and runs Mitsuba from it. The LLVM variants need the system's
LLVM 19 (Debian: `apt-get install libllvm19`); the script looks for libLLVM-19.so and sets
DRJIT_LIBLLVM_PATH. luz renders with `cargo run --release -p luz-trace --example
trace_scene`. Each renderer renders once to warm up and then `--repeats` times; the
minimum is reported. It prints one line per scene and thread count: both times, the ratio
luz / Mitsuba, both image means and the relative RMS difference of the two images after a
4 x 4 box filter (the Monte Carlo noise of 16 spp mostly averages out).
"""
import argparse
import glob
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TRACER = os.path.join(ROOT, "benches", "tracer")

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


def rewind_obj(src, dst):
    """Copies an OBJ file with every face's vertex order reversed."""
    with open(src) as f, open(dst, "w") as g:
        for line in f:
            if line.startswith("f "):
                parts = line.split()
                g.write("f " + " ".join(reversed(parts[1:])) + "\n")
            else:
                g.write(line)


def scenes(tmp, hires):
    """(name, luz scene file, Mitsuba scene file, emitter samples)."""
    luz = open(os.path.join(TRACER, "bunny_luz.toml")).read()
    mit = open(os.path.join(TRACER, "bunny_mitsuba.xml")).read()
    bunny = os.path.join(ROOT, "data", "bunny.obj")
    luz = luz.replace('file = "../../data/bunny.obj"', f'file = "{bunny}"')
    mit = mit.replace('value="../../data/bunny.obj"', f'value="{bunny}"')
    out = []

    def write(name, l, m, samples):
        lp, mp = os.path.join(tmp, name + ".toml"), os.path.join(tmp, name + ".xml")
        open(lp, "w").write(l)
        open(mp, "w").write(m)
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
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--hires", help="the 69,451-triangle bunny_hires.obj")
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--venv", default=os.path.join(os.path.expanduser("~"), ".cache", "luz-mitsuba-venv"))
    args = ap.parse_args()

    import numpy as np  # noqa: F401  (the comparison needs numpy here too)

    py = venv_python(args.venv)
    env = dict(os.environ)
    if args.variant.startswith("llvm"):
        llvm = find_llvm()
        if llvm is None:
            sys.exit("no libLLVM-19.so found: install Debian's libllvm19 or set DRJIT_LIBLLVM_PATH")
        env["DRJIT_LIBLLVM_PATH"] = llvm
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "luz-trace", "--example", "trace_scene"],
                   cwd=ROOT, check=True)
    luz_bin = os.path.join(ROOT, "target", "release", "examples", "trace_scene")
    with tempfile.TemporaryDirectory() as tmp:
        timer = os.path.join(tmp, "mitsuba_timer.py")
        open(timer, "w").write(MITSUBA_TIMER)
        for name, lp, mp, samples in scenes(tmp, args.hires):
            for threads in args.threads:
                lpfm = os.path.join(tmp, f"{name}_{threads}.pfm")
                e = dict(env, RAYON_NUM_THREADS=str(threads))
                l = json.loads(subprocess.run([luz_bin, lp, str(args.repeats), lpfm], env=e, check=True,
                                              capture_output=True, text=True).stdout)
                a = read_pfm(lpfm)
                if samples == 0:
                    ref = read_pfm(os.path.join(tmp, f"bunny_hires_{threads}.pfm"))
                    rms = float(np.sqrt(((box(a) - box(ref)) ** 2).mean()) / box(ref).mean())
                    print(f"{name:20s} {threads} thread(s): luz {l['min_s']:.3f} s, mean {l['mean']:.5f}; "
                          f"vs the re-wound mesh: relative rms {rms:.4f}")
                    continue
                mnpy = os.path.join(tmp, f"{name}_{threads}.npy")
                m = json.loads(subprocess.run(
                    [py, timer, args.variant, str(threads), "16", mp, mnpy, str(args.repeats), str(samples)],
                    env=e, check=True, capture_output=True, text=True).stdout.strip().splitlines()[-1])
                b = np.load(mnpy)
                rms = float(np.sqrt(((box(a) - box(b)) ** 2).mean()) / box(b).mean())
                print(json.dumps({
                    "scene": name, "threads": threads, "luz_s": round(l["min_s"], 4),
                    "mitsuba_s": round(m["min_s"], 4), "ratio": round(l["min_s"] / m["min_s"], 3),
                    "luz_mean": round(l["mean"], 5), "mitsuba_mean": round(m["mean"], 5),
                    "rel_rms_4x4": round(rms, 4), "variant": args.variant}))


if __name__ == "__main__":
    main()
