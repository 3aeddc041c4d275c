"""Compare luz's polarized path with Mitsuba 3 on one scene (Stokes images s0-s3).

The scene (polarized_retarder.toml): a lamp polarized at 0 deg, a quarter-wave plate with
its fast axis at 30 deg, and a polarizer at 60 deg over the right half of the view.
Mitsuba 3 has no polarized emitter, so its lamp (twice as bright) shines through a
polarizer at 0 deg. Mitsuba renders with the `stokes` integrator in a polarized variant,
luz with `luz render ... --out x.exr` (layers s0..s3). Region means (left half: after the
plate; right half: after the polarizer) must agree to 1 % of s0 in s0..s3.

Three things found when setting this up (Mitsuba 3.9.1):
* Both report Stokes vectors in the same sensor frame, and Mitsuba's `retarder` theta
  turns the same way as luz's angle, but its `polarizer` theta turns the other way: a
  luz polarizer at +60 deg is Mitsuba's `theta = -60`.
* The two model a thin element seen by an oblique ray differently (luz projects the
  element's axis across the ray, Mitsuba applies the matrix in the surface's own frame),
  so they agree only near normal incidence: the camera's field of view is 4 deg (at 30 deg
  the quarter-wave plate at 0 deg already costs Mitsuba 4 % of s1).
* Mitsuba's spectral-to-RGB conversion turns a flat radiance of 1 into s0 = 1.026; its
  images are divided by a lamp-only render of the same scene.

    pip install mitsuba numpy
    cargo build --release -p luz-cli
    python benches/mitsuba/compare_stokes.py [path/to/luz]

Not part of the test suite (which never depends on Mitsuba).
"""

import os
import subprocess
import sys
import tempfile

import mitsuba as mi
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
W, H = 160, 120


def plate(z, bsdf, x0=-4.0, x1=4.0):
    """A rectangle from x0 to x1, y in [-4, 4], at depth z, facing +z."""
    return {
        "type": "rectangle",
        "to_world": mi.ScalarTransform4f().translate([(x0 + x1) / 2, 0.0, z])
        @ mi.ScalarTransform4f().scale([(x1 - x0) / 2, 4.0, 1.0]),
        "bsdf": bsdf,
    }


def mitsuba_stokes(spp, elements=True):
    mi.set_variant("scalar_spectral_polarized")
    parts = {
        "lamp_polarizer": plate(-1.5, {"type": "polarizer", "theta": 0.0}),
        "qwp": plate(-1.0, {"type": "retarder", "theta": 30.0, "delta": 90.0}),
        # luz's polarizer at +60 deg (see above).
        "analyzer": plate(0.0, {"type": "polarizer", "theta": -60.0}, 0.0, 4.0),
    }
    scene = mi.load_dict(
        {
            "type": "scene",
            "integrator": {"type": "stokes", "nested": {"type": "path", "max_depth": 8}},
            "sensor": {
                "type": "perspective",
                "fov": 4.0,
                "fov_axis": "y",
                "to_world": mi.ScalarTransform4f().look_at(
                    origin=[0, 0, 5], target=[0, 0, 0], up=[0, 1, 0]
                ),
                "film": {
                    "type": "hdrfilm",
                    "width": W,
                    "height": H,
                    "rfilter": {"type": "box"},
                    "pixel_format": "rgb",
                },
                "sampler": {"type": "independent", "sample_count": spp},
            },
            "lamp": {
                "type": "rectangle",
                "to_world": mi.ScalarTransform4f().translate([0, 0, -2.0])
                @ mi.ScalarTransform4f().scale([4.0, 4.0, 1.0]),
                "emitter": {"type": "area", "radiance": {"type": "uniform", "value": 2.0}},
            },
            **(parts if elements else {}),
        }
    )
    img = mi.render(scene)
    data = np.array(img)
    # The film holds the nested integrator's colour, then the stokes integrator's AOVs
    # (S0..S3, each a colour triple).
    aovs = [str(n) for n in scene.integrator().aov_names()]
    names = ["R", "G", "B", "A"][: data.shape[2] - len(aovs)] + aovs
    return data, names


def luz_stokes(luz):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "luz.exr")
        subprocess.run(
            [luz, "render", os.path.join(HERE, "polarized_retarder.toml"), "--out", out],
            check=True,
            stdout=subprocess.DEVNULL,
        )
        mi.set_variant("scalar_rgb")
        bmp = mi.Bitmap(out)
        data = np.array(bmp, copy=False).copy()
        names = [f.name for f in bmp.struct_()]
    pick = lambda n: data[:, :, names.index(n)]
    return [np.mean([pick(f"s{k}.{c}") for c in "RGB"], axis=0) for k in range(4)]


def region_means(images):
    left = [float(np.mean(s[H // 4 : 3 * H // 4, W // 8 : 3 * W // 8])) for s in images]
    right = [float(np.mean(s[H // 4 : 3 * H // 4, 5 * W // 8 : 7 * W // 8])) for s in images]
    return left, right


def main():
    luz = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "target", "release", "luz")
    ours = region_means(luz_stokes(luz))
    def stokes_of(data, names):
        out = []
        for k in range(4):
            idx = [i for i, n in enumerate(names) if n.upper().startswith(f"S{k}")]
            out.append(np.mean(data[:, :, idx], axis=2))
        return out

    lamp = stokes_of(*mitsuba_stokes(spp=4, elements=False))
    white = float(np.mean(lamp[0])) / 2.0  # the lamp's radiance is 2
    data, names = mitsuba_stokes(spp=16)
    print("mitsuba channels:", names, f"white point factor {white:.4f}")
    theirs = region_means([s / white for s in stokes_of(data, names)])
    worst = 0.0
    for label, a, b in [("left (after the plate)", ours[0], theirs[0]),
                        ("right (after the polarizer)", ours[1], theirs[1])]:
        print(label)
        for k in range(4):
            d = abs(a[k] - b[k]) / max(a[0], 1e-9)
            worst = max(worst, d)
            print(f"  s{k}: luz {a[k]:+.5f}  mitsuba {b[k]:+.5f}  |diff|/s0 {d:.4f}")
    print(f"worst |diff|/s0 = {worst:.4f} ({'within' if worst < 0.01 else 'NOT within'} 1 %)")
    return 0 if worst < 0.01 else 1


if __name__ == "__main__":
    sys.exit(main())
