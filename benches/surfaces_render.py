#!/usr/bin/env python3
"""The images of luz's voxel and smooth surfaces in docs/images/surfaces/, rendered by luz.

Writes, into --out (default docs/images/surfaces):
  torus_voxel_vs_smooth.png  `luz render --phantom torus --size D --gray --surface voxel|smooth
                             --normals gman` (D = 101): the voxel surface with GMAN normals
                             beside the smooth surface with its own normals;
  tooth_voxel_vs_smooth.png  the same for `--volume data/tooth_103x94x161_uint8.raw` (threshold
                             mid-range, as `luz render` picks it);
  torus_luz_vs_vtk.png       luz's voxel and smooth surfaces of the gray torus beside VTK's
                             vtkFlyingEdges3D mesh of the same gray volume at iso 0.5 with its
                             own gradient normals, written as an OBJ file and rendered by luz
                             through a scene file (`type = "mesh"`), all three with one camera.

Every panel uses the thesis's comparison lighting of `luz render --volume/--phantom`: Phong
without ambient term (kd 0.8, ks 0.5, gamma 20), one white point light near the camera,
the local model without shadows, background 0.02, and the camera that frames the object from
the oblique view of luz-pipeline's comparison module (View::oblique). For the VTK comparison the
scene files repeat that framing, computed here from the VTK mesh's vertices, so the three panels
share one camera and light.

The gray torus is luz's phantom rebuilt in numpy by benches/surfaces_peers.py (same grid, same
8^3-sample partial-volume levels; the script warns if its faces differ from `luz surface`).

Usage, from the repository root (a venv with numpy, vtk, pillow, and what surfaces_peers.py
imports: scikit-image, itk, itk-cuberille):
    cargo build --release -p luz-cli
    /tmp/venv/bin/python benches/surfaces_render.py
    /tmp/venv/bin/python benches/surfaces_render.py --out /tmp/surfaces --keep /tmp/surfaces/work
The luz binary is --luz, else $LUZ_BIN, else target/release/luz.
"""

import argparse
import os
import subprocess
import sys
import tempfile

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(REPO, "benches"))

try:
    import numpy as np
    import vtk
    from PIL import Image, ImageDraw, ImageFont
    from vtk.util.numpy_support import vtk_to_numpy
    import surfaces_peers as peers
except ImportError as missing:
    sys.exit(f"{missing}: run this script with a venv made as its docstring says")

TOOTH = os.path.join(REPO, "data", "tooth_103x94x161_uint8.raw")
FONT = os.path.join(REPO, "assets", "fonts", "DejaVuSans.ttf")
LABEL, GAP = 26, 4  # label strip and gaps of luz's panels (crates/luz-cli/src/panel.rs)
# View::oblique of crates/luz-pipeline/src/comparison.rs.
FORWARD, UP, FOV = np.array([0.6, 1.0, -0.25]), np.array([0.0, 0.0, 1.0]), 30.0
LIGHT = np.array([-0.35, 0.45, 0.85])


def unit(v):
    """v / |v|."""
    return v / np.linalg.norm(v)


def framing(points, size):
    """luz-pipeline's framing_camera for View::oblique and a size x size image: the eye, the
    centre it looks at and the light position (three camera distances, direction LIGHT in the
    camera axes right, up, towards the camera)."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre = 0.5 * (lo + hi)
    f = unit(FORWARD)
    right = unit(np.cross(f, UP))
    up = np.cross(right, f)
    t = np.tan(0.5 * np.radians(FOV)) / 1.08
    q = points - centre
    dist = max(float(np.max(np.maximum(np.abs(q @ right), np.abs(q @ up)) / t - q @ f)), 1e-3)
    l = unit(LIGHT)
    light = centre + 3.0 * dist * (l[0] * right + l[1] * up - l[2] * f)
    return centre - dist * f, centre, light


def scene_text(eye, centre, light, size, shape):
    """A scene file with the comparison lighting and one shape (TOML text of its [[shapes]])."""
    def v(a):
        return "[" + ", ".join(f"{x:.6f}" for x in a) + "]"
    return f"""# Written by benches/surfaces_render.py: luz-pipeline's comparison lighting.
[camera]
position = {v(eye)}
look_at = {v(centre)}
up = [0.0, 0.0, 1.0]
fov = {FOV}
width = {size}
height = {size}

[render]
integrator = "local"
shadows = false
background = [0.02, 0.02, 0.02]

[materials.phong]
type = "plastic"
diffuse = [0.8, 0.8, 0.8]
specular = [0.5, 0.5, 0.5]
exponent = 20.0

[[shapes]]
{shape}
material = "phong"

[[lights]]
type = "point"
position = {v(light)}
intensity = [1.0, 1.0, 1.0]
"""


def flying_edges_obj(size, path):
    """VTK FlyingEdges3D of luz's gray torus at 0.5 with its normals, oriented outwards (normals
    and winding), written as OBJ; returns the vertices, the triangle count and the normals'
    mean and p95 angle to the analytic ones (degrees)."""
    binary, gray, origin, solid = peers.phantoms("torus", size)
    f = vtk.vtkFlyingEdges3D()
    f.SetInputData(peers.vtk_image(gray, origin))
    f.SetValue(0, 0.5)
    f.ComputeNormalsOn()
    f.ComputeScalarsOff()
    f.Update()
    pd = f.GetOutput()
    pts = vtk_to_numpy(pd.GetPoints().GetData()).astype(float)
    nrm = vtk_to_numpy(pd.GetPointData().GetNormals()).astype(float)
    nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-300)
    tri = vtk_to_numpy(pd.GetPolys().GetConnectivityArray()).reshape(-1, 3)
    if (nrm * solid.normal(pts)).sum(axis=1).mean() < 0:
        nrm = -nrm
    face = np.cross(pts[tri[:, 1]] - pts[tri[:, 0]], pts[tri[:, 2]] - pts[tri[:, 0]])
    if (face * nrm[tri].sum(axis=1)).sum(axis=1).mean() < 0:
        tri = tri[:, ::-1]
    ang = np.degrees(np.arccos(np.clip((nrm * solid.normal(pts)).sum(axis=1), -1.0, 1.0)))
    with open(path, "w") as fh:
        fh.write(f"# VTK {vtk.vtkVersion.GetVTKVersion()} vtkFlyingEdges3D, luz torus D = {size} "
                 "gray, iso 0.5, its normals (outward)\n")
        fh.writelines(f"v {x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in pts)
        fh.writelines(f"vn {x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in nrm)
        fh.writelines(f"f {a}//{a} {b}//{b} {c}//{c}\n" for a, b, c in tri + 1)
    return pts, len(tri), ang.mean(), np.percentile(ang, 95)


def luz(binary, *args):
    """Run luz; fail with its message."""
    r = subprocess.run([binary, *args], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"luz {' '.join(args)} failed: {r.stderr.strip()}")
    return r


def write_row(path, panels, labels):
    """Panels side by side with GAP-pixel white gaps and margins, each label above its panel in
    18 px DejaVu Sans (the layout of crates/luz-cli/src/panel.rs)."""
    ims = [Image.open(p).convert("RGB") for p in panels]
    w, h = ims[0].size
    row = Image.new("RGB", (len(ims) * w + (len(ims) + 1) * GAP, h + LABEL + GAP), "white")
    draw = ImageDraw.Draw(row)
    font = ImageFont.truetype(FONT, 18)
    for i, (im, label) in enumerate(zip(ims, labels)):
        x0 = GAP + i * (w + GAP)
        row.paste(im, (x0, LABEL))
        draw.text((x0 + w / 2, LABEL / 2), label, fill="black", font=font, anchor="mm")
    # Atomically: a temporary file beside the target, then a rename over it.
    tmp = os.path.join(os.path.dirname(os.path.abspath(path)), f".{os.path.basename(path)}.{os.getpid()}.tmp")
    try:
        row.save(tmp, format="PNG", optimize=True)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    print(f"wrote {os.path.relpath(path)}", flush=True)


def parse_args():
    """Command-line options, validated."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join(REPO, "docs", "images", "surfaces"),
                    help="directory of the images (default docs/images/surfaces)")
    ap.add_argument("--size", type=int, default=101, help="torus size D (default 101)")
    ap.add_argument("--resolution", type=int, default=480, help="panel side in pixels")
    ap.add_argument("--luz", help="luz binary (default $LUZ_BIN, else target/release/luz)")
    ap.add_argument("--keep", help="keep the single renders, scene files and the OBJ here")
    a = ap.parse_args()
    if not 9 <= a.size <= 401:
        ap.error(f"--size must lie in 9..=401, got {a.size}")
    if not 16 <= a.resolution <= 4096:
        ap.error(f"--resolution must lie in 16..=4096, got {a.resolution}")
    a.luz = a.luz or os.environ.get("LUZ_BIN") or os.path.join(REPO, "target", "release", "luz")
    if not (os.path.isfile(a.luz) and os.access(a.luz, os.X_OK)):
        ap.error(f"no executable luz binary at {a.luz} (build it: cargo build --release -p luz-cli)")
    return a


def main():
    a = parse_args()
    os.makedirs(a.out, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="luz-surfaces-") as tmp:
        work = a.keep or tmp
        os.makedirs(work, exist_ok=True)
        res = ["--resolution", str(a.resolution)]
        d = str(a.size)

        # Voxel against smooth through `luz render`, as a user runs it.
        for name, source in (("torus", ["--phantom", "torus", "--size", d, "--gray"]),
                             ("tooth", ["--volume", TOOTH])):
            panels = []
            for surface in ("voxel", "smooth"):
                png = os.path.join(work, f"{name}_{surface}.png")
                luz(a.luz, "render", *source, "--surface", surface, "--normals", "gman", *res,
                    "--out", png)
                panels.append(png)
            write_row(os.path.join(a.out, f"{name}_voxel_vs_smooth.png"), panels,
                      ["voxel surface, GMAN", "smooth surface, its normals"])

        # luz against VTK, one camera through scene files.
        peers.check_phantoms(a.luz, "torus", a.size, *peers.phantoms("torus", a.size)[:2])
        obj = os.path.join(work, f"torus{d}_flying_edges.obj")
        pts, ntri, mean, p95 = flying_edges_obj(a.size, obj)
        print(f"VTK FlyingEdges3D: {len(pts)} vertices, {ntri} triangles; its normals against the "
              f"analytic ones: mean {mean:.3f} deg, p95 {p95:.3f} deg", flush=True)
        eye, centre, light = framing(pts, a.resolution)
        volume = (f'type = "volume"\nphantom = {{ kind = "torus", size = {d}, gray = true }}\n'
                  'normals = "gman"\nsurface = ')
        shapes = [("luz_voxel", volume + '"voxel"'), ("luz_smooth", volume + '"smooth"'),
                  ("vtk", f'type = "mesh"\nfile = "{os.path.basename(obj)}"\nsmooth = false')]
        panels = []
        for name, shape in shapes:
            toml = os.path.join(work, f"torus{d}_{name}.toml")
            with open(toml, "w") as fh:
                fh.write(scene_text(eye, centre, light, a.resolution, shape))
            png = os.path.join(work, f"torus{d}_{name}.png")
            luz(a.luz, "render", toml, "--out", png)
            panels.append(png)
        write_row(os.path.join(a.out, "torus_luz_vs_vtk.png"), panels,
                  ["luz voxel surface, GMAN", "luz smooth surface", "VTK FlyingEdges3D"])


if __name__ == "__main__":
    main()
