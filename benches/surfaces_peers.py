#!/usr/bin/env python3
"""luz's surfaces and normals against the meshers users reach for instead: VTK, scikit-image, ITK.

The ball and torus phantoms of luz are rebuilt in numpy (same grid, same voxel-centre binary
rule, same 8^3-sample gray levels) and checked against `luz surface` face counts. The peers mesh
the gray volume at iso 0.5 (VTK vtkFlyingEdges3D, scikit-image marching_cubes, ITK cuberille
with vertex projection) or the 0/1 labels (VTK vtkSurfaceNets3D); luz runs
`luz normals --method gman --surface voxel|smooth` and its PLY is read back. Every method's
vertices and normals are scored against the analytic solid: normal angle (mean, p95, max,
degrees) and distance to the surface (mean, max, voxels). Times are the best of --repeats: the
peers around the filter update / function call only, luz by the times its JSON reports
(track_seconds + surface_seconds + seconds), with the process wall time beside them.

Usage, from the repository root:
    python3 -m venv target/peers-venv && target/peers-venv/bin/pip install numpy scipy scikit-image vtk itk itk-cuberille
    target/peers-venv/bin/python benches/surfaces_peers.py --quick
    target/peers-venv/bin/python benches/surfaces_peers.py --sizes 61 101 --shapes torus --csv peers.csv
The luz binary is --luz, else $LUZ_BIN, else target/release/luz (build it first).
"""

import argparse
import csv
import datetime
import json
import os
import subprocess
import sys
import tempfile
import time

from host import cpu_info

try:
    import itk
    import numpy as np
    import vtk
    from skimage import __version__ as skimage_version, measure
    from vtk.util.numpy_support import numpy_to_vtk, numpy_to_vtkIdTypeArray, vtk_to_numpy
except ImportError as missing:
    sys.exit(f"{missing}: run this script with a venv made as its docstring says")

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MARGIN, SUB = 3, 8  # background voxels per side; gray samples per axis and voxel
COLUMNS = ("date", "cpu", "vector_ext", "shape", "size", "input", "tool", "method", "vertices",
           "seconds", "normal_mean_deg", "normal_p95_deg", "normal_max_deg", "pos_mean", "pos_max",
           "versions")
PLY_TYPES = dict(char="i1", uchar="u1", short="<i2", ushort="<u2", int="<i4", uint="<u4",
                 float="<f4", double="<f8", int8="i1", uint8="u1", int16="<i2", uint16="<u2",
                 int32="<i4", uint32="<u4", float32="<f4", float64="<f8")


class Solid:
    """luz's analytic solid of size D: torus (axis z, R = D/3, r = D/6) or ball (radius D/2)."""

    def __init__(self, kind, size):
        self.kind = kind
        self.R, self.r = (size / 3.0, size / 6.0) if kind == "torus" else (0.0, size / 2.0)

    def signed_distance(self, x, y, z):
        """Signed distance to the surface (negative inside)."""
        if self.kind == "torus":
            return np.sqrt((np.sqrt(x * x + y * y) - self.R) ** 2 + z * z) - self.r
        return np.sqrt(x * x + y * y + z * z) - self.r

    def contains(self, x, y, z):
        """Membership of the closed solid, computed as luz computes it."""
        if self.kind == "torus":
            rho = np.sqrt(x * x + y * y) - self.R
            return rho * rho + z * z <= self.r * self.r
        return x * x + y * y + z * z <= self.r * self.r

    def normal(self, p):
        """Outward unit normal at the surface point nearest to each row of p (world xyz)."""
        v = np.array(p, dtype=float)
        if self.kind == "torus":
            rho = np.maximum(np.hypot(v[:, 0], v[:, 1]), 1e-300)
            v[:, :2] -= self.R * v[:, :2] / rho[:, None]
        return v / np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-300)


def phantoms(kind, size):
    """Binary (bool) and gray (float32) volumes indexed (z, y, x), the grid origin and the solid."""
    solid = Solid(kind, size)
    n = size + 2 * MARGIN
    origin = -(n - 1) / 2.0
    c = origin + np.arange(n, dtype=float)
    z, y, x = c[:, None, None], c[None, :, None], c[None, None, :]
    binary = solid.contains(x, y, z)
    sd = solid.signed_distance(x, y, z)
    reach = np.sqrt(3.0) / 2.0  # farther from the surface, all samples are on one side
    gray = (sd < -reach).astype(np.float32)
    band = np.nonzero(np.abs(sd) <= reach)
    off = (2.0 * np.arange(SUB) + 1.0) / (2.0 * SUB) - 0.5
    oz, oy, ox = (a.ravel() for a in np.meshgrid(off, off, off, indexing="ij"))
    centres = [c[i] for i in band]
    frac = np.empty(len(band[0]))
    for s in range(0, frac.size, 4096):
        cz, cy, cx = (a[s:s + 4096, None] for a in centres)
        frac[s:s + 4096] = solid.contains(cx + ox, cy + oy, cz + oz).sum(axis=1) / SUB ** 3
    gray[band] = frac.astype(np.float32)
    return binary, gray, origin, solid


def vtk_image(vol, origin):
    """vtkImageData of a (z, y, x) array on the phantom grid."""
    img = vtk.vtkImageData()
    img.SetDimensions(vol.shape[2], vol.shape[1], vol.shape[0])
    img.SetOrigin(origin, origin, origin)
    img.GetPointData().SetScalars(numpy_to_vtk(np.ascontiguousarray(vol).ravel(), deep=1))
    return img


def poly_arrays(pd):
    """Points and point normals of a vtkPolyData as float64 arrays."""
    return (vtk_to_numpy(pd.GetPoints().GetData()).astype(float),
            vtk_to_numpy(pd.GetPointData().GetNormals()).astype(float))


def point_normals(pd):
    """pd with vtkPolyDataNormals point normals (splitting off, consistency on)."""
    f = vtk.vtkPolyDataNormals()
    f.SetInputData(pd)
    f.SplittingOff()
    f.ConsistencyOn()
    f.ComputeCellNormalsOff()
    f.Update()
    return f.GetOutput()


def run_flying_edges(img):
    """vtkFlyingEdges3D at 0.5 with its own normals: (seconds of Update, (points, normals))."""
    f = vtk.vtkFlyingEdges3D()
    f.SetInputData(img)
    f.SetValue(0, 0.5)
    f.ComputeNormalsOn()
    f.ComputeScalarsOff()
    t = time.perf_counter()
    f.Update()
    return time.perf_counter() - t, poly_arrays(f.GetOutput())


def run_surface_nets(img, iterations=None):
    """vtkSurfaceNets3D of label 1 (its default smoothing unless iterations) + point normals,
    timed together."""
    f = vtk.vtkSurfaceNets3D()
    f.SetInputData(img)
    f.SetValue(0, 1)
    if iterations is not None:
        f.SetNumberOfIterations(iterations)
    t = time.perf_counter()
    f.Update()
    out = point_normals(f.GetOutput())
    return time.perf_counter() - t, poly_arrays(out)


def run_skimage(gray, origin):
    """skimage.measure.marching_cubes at 0.5, its (z, y, x) output turned into world xyz."""
    t = time.perf_counter()
    verts, _, normals, _ = measure.marching_cubes(gray, 0.5)
    t = time.perf_counter() - t
    return t, (verts[:, ::-1].astype(float) + origin, normals[:, ::-1].astype(float))


def run_cuberille(img):
    """ITK cuberille quads at 0.5 + point normals, timed together. The vertices are projected until
    the interpolated value is within 0.01 of the iso-value (ITK's default 0.5 stops at once)."""
    it = type(img)
    cls = itk.CuberilleImageToMeshFilter[it, itk.Mesh[itk.F, 3],
                                         itk.InterpolateImageFunction[it, itk.D]]
    f = cls.New(Input=img, IsoSurfaceValue=0.5, GenerateTriangleFaces=False,
                ProjectVerticesToIsoSurface=True, ProjectVertexSurfaceDistanceThreshold=0.01)
    t = time.perf_counter()
    f.Update()
    pts = itk.array_from_vector_container(f.GetOutput().GetPoints()).astype(float)
    cells = itk.array_from_vector_container(f.GetOutput().GetCellsArray()).reshape(-1, 6)
    if not (cells[:, 1] == 4).all():  # rows: cell type, 4, four point ids
        raise RuntimeError("ITK cuberille returned cells that are not quads")
    pd, points, polys = vtk.vtkPolyData(), vtk.vtkPoints(), vtk.vtkCellArray()
    points.SetData(numpy_to_vtk(pts, deep=1))
    polys.ImportLegacyFormat(numpy_to_vtkIdTypeArray(cells[:, 1:].astype(np.int64).ravel(), deep=1))
    pd.SetPoints(points)
    pd.SetPolys(polys)
    out = point_normals(pd)
    return time.perf_counter() - t, poly_arrays(out)


def read_ply(path):
    """Points, normals and faces of a binary little-endian PLY, laid out as its header says."""
    with open(path, "rb") as fh:
        data = fh.read()
    end = data.find(b"end_header")
    if not data.startswith(b"ply") or end < 0:
        raise ValueError(f"{path}: not a PLY file")
    elements = []
    for words in (line.split() for line in data[:end].decode("ascii").splitlines()):
        if words[:1] == ["format"] and words[1] != "binary_little_endian":
            raise ValueError(f"{path}: format {words[1]}, expected binary_little_endian")
        if words[:1] == ["element"]:
            elements.append((words[1], int(words[2]), []))
        elif words[:1] == ["property"]:
            elements[-1][2].append(words[1:])
    arrays, offset = {}, data.index(b"\n", end) + 1
    for name, count, props in elements:
        if props and props[0][0] == "list":  # one list of a fixed length k, as luz writes faces
            ctype, itype = np.dtype(PLY_TYPES[props[0][1]]), np.dtype(PLY_TYPES[props[0][2]])
            k = int(np.frombuffer(data, ctype, 1, offset)[0]) if count else 0
            rec = np.dtype([("n", ctype), ("i", itype, (k,))])
            arrays[name] = np.frombuffer(data, rec, count, offset)
            if len(props) != 1 or not (arrays[name]["n"] == k).all():
                raise ValueError(f"{path}: element {name} is not one list of a fixed length")
        else:
            rec = np.dtype([(p[1], PLY_TYPES[p[0]]) for p in props])
            arrays[name] = np.frombuffer(data, rec, count, offset)
        offset += rec.itemsize * count
    v = arrays["vertex"]
    return (np.stack([v[c] for c in ("x", "y", "z")], axis=1).astype(float),
            np.stack([v[c] for c in ("nx", "ny", "nz")], axis=1).astype(float),
            arrays["face"]["i"].astype(np.int64))


def luz_json(luz, args):
    """Run luz with --json: (parsed JSON, wall seconds of the process)."""
    t = time.perf_counter()
    r = subprocess.run([luz, *args, "--json"], capture_output=True, text=True)
    wall = time.perf_counter() - t
    if r.returncode != 0:
        raise RuntimeError(f"luz {' '.join(args)} failed: {r.stderr.strip()}")
    return json.loads(r.stdout), wall


def run_luz(luz, kind, size, gray, surface, has_surface, repeats, ply):
    """Best luz time (track + surface + normals), best wall time, (points, normals) of its PLY."""
    args = ["normals", "--phantom", kind, "--size", str(size), "--method", "gman", "--out", ply]
    args += (["--gray"] if gray else []) + (["--surface", surface] if has_surface else [])
    runs = [luz_json(luz, args) for _ in range(repeats)]
    times = [j.get("track_seconds", 0.0) + (j.get("surface_seconds") or 0.0) + j["seconds"]
             for j, _ in runs]
    return min(times), min(w for _, w in runs), read_ply(ply)[:2]


def errors(solid, pts, nrm):
    """Normal angle in degrees (mean, p95, max; all normals flipped if they point inward on the
    whole) and |signed distance| in voxels (mean, max)."""
    n = nrm / np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-300)
    dot = (n * solid.normal(pts)).sum(axis=1)
    ang = np.degrees(np.arccos(np.clip(dot if dot.mean() >= 0 else -dot, -1.0, 1.0)))
    dist = np.abs(solid.signed_distance(pts[:, 0], pts[:, 1], pts[:, 2]))
    return dict(normal_mean_deg=ang.mean(), normal_p95_deg=np.percentile(ang, 95),
                normal_max_deg=ang.max(), pos_mean=dist.mean(), pos_max=dist.max())


def versions(luz):
    """Versions of luz and of the peer libraries."""
    r = subprocess.run([luz, "--version"], capture_output=True, text=True)
    return "; ".join([r.stdout.strip() or "luz ?", f"vtk {vtk.vtkVersion.GetVTKVersion()}",
                      f"skimage {skimage_version}", f"itk {itk.Version.GetITKVersion()}",
                      f"numpy {np.__version__}"])


def write_csv(path, rows):
    """Write rows (dicts over COLUMNS) atomically; non-finite numbers become empty fields."""
    def cell(v):
        return (f"{v:.6g}" if np.isfinite(v) else "") if isinstance(v, float) else v
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(os.path.abspath(path)), suffix=".csv.tmp")
    try:
        with os.fdopen(fd, "w", newline="") as fh:
            w = csv.DictWriter(fh, COLUMNS)
            w.writeheader()
            w.writerows({k: cell(v) for k, v in r.items()} for r in rows)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def parse_args():
    """Command-line options, validated."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", help="phantom sizes D (default 61 101 151 201)")
    ap.add_argument("--shapes", nargs="+", default=["torus", "ball"], help="torus and/or ball")
    ap.add_argument("--repeats", type=int, default=3, help="timed runs per method (best is kept)")
    ap.add_argument("--luz", help="luz binary (default $LUZ_BIN, else target/release/luz)")
    ap.add_argument("--csv", default=os.path.join(REPO, "docs", "normals", "surfaces_peers.csv"))
    ap.add_argument("--quick", action="store_true", help="D = 61 only")
    a = ap.parse_args()
    if a.quick and a.sizes:
        ap.error("--quick sets D = 61; leave out --sizes")
    a.sizes = [61] if a.quick else (a.sizes or [61, 101, 151, 201])
    if bad := [d for d in a.sizes if not 9 <= d <= 401]:
        ap.error(f"--sizes must lie in 9..=401, got {bad}")
    if bad := [s for s in a.shapes if s not in ("torus", "ball")]:
        ap.error(f"--shapes takes torus and ball, got {bad}")
    if not 1 <= a.repeats <= 100:
        ap.error(f"--repeats must lie in 1..=100, got {a.repeats}")
    a.luz = a.luz or os.environ.get("LUZ_BIN") or os.path.join(REPO, "target", "release", "luz")
    if not (os.path.isfile(a.luz) and os.access(a.luz, os.X_OK)):
        ap.error(f"no executable luz binary at {a.luz} (build it: cargo build --release)")
    if not os.path.isdir(os.path.dirname(os.path.abspath(a.csv))):
        ap.error(f"--csv: the directory of {a.csv} does not exist")
    return a


def check_phantoms(luz, kind, size, binary, gray):
    """Warn loudly when the numpy phantoms' boundary faces (object/background 6-neighbour pairs)
    are not as many as the faces `luz surface` tracks."""
    for label, mask, extra in (("binary", binary, []), ("gray >= 0.5", gray >= 0.5, ["--gray"])):
        m = np.pad(mask, 1).astype(np.int8)
        ours = sum(np.count_nonzero(np.diff(m, axis=a)) for a in range(3))
        theirs = luz_json(luz, ["surface", "--phantom", kind, "--size", str(size), *extra])[0]
        if ours != theirs["faces"]:
            print(f"\n!!! WARNING: {kind} D={size} {label}: the numpy phantom has {ours} boundary "
                  f"faces, luz surface tracks {theirs['faces']}: the peers do not see luz's "
                  "phantom !!!\n", file=sys.stderr, flush=True)


def measure_phantom(a, kind, size, has_surface, tmp):
    """All rows of one phantom: (input, tool, method, vertices, seconds, wall or None, errors)."""
    binary, gray, origin, solid = phantoms(kind, size)
    check_phantoms(a.luz, kind, size, binary, gray)
    gray_img, label_img = vtk_image(gray, origin), vtk_image(binary.astype(np.uint8), origin)
    itk_img = itk.image_from_array(gray)
    itk_img.SetOrigin([origin] * 3)
    peers = [("gray", "vtk", "FlyingEdges3D", lambda: run_flying_edges(gray_img)),
             ("gray", "skimage", "marching_cubes", lambda: run_skimage(gray, origin)),
             ("gray", "itk", "cuberille projected", lambda: run_cuberille(itk_img)),
             ("binary", "vtk", "SurfaceNets3D default", lambda: run_surface_nets(label_img)),
             ("binary", "vtk", "SurfaceNets3D 16 it", lambda: run_surface_nets(label_img, 16))]
    rows = []
    for inp, tool, method, run in peers:
        t, (pts, nrm) = min((run() for _ in range(a.repeats)), key=lambda r: r[0])
        rows.append((inp, tool, method, len(pts), t, None, errors(solid, pts, nrm)))
    for inp in ("gray", "binary"):
        for surface in ("voxel", "smooth") if has_surface else ("voxel",):
            ply = os.path.join(tmp, f"{kind}{size}_{inp}_{surface}.ply")
            t, wall, (pts, nrm) = run_luz(a.luz, kind, size, inp == "gray", surface, has_surface,
                                          a.repeats, ply)
            rows.append((inp, "luz", f"gman {surface}", len(pts), t, wall, errors(solid, pts, nrm)))
    return rows


def print_table(kind, size, rows):
    """One aligned table for one phantom."""
    print(f"\n{kind} D={size}")
    print(f"{'input':6} {'tool':7} {'method':22} {'vertices':>8} {'seconds':>8} {'wall s':>7} "
          f"{'mean°':>6} {'p95°':>6} {'max°':>6} {'pos mean':>8} {'pos max':>7}")
    for inp, tool, method, nv, t, wall, e in rows:
        w = f"{wall:7.3f}" if wall is not None else ""
        print(f"{inp:6} {tool:7} {method:22} {nv:8d} {t:8.4f} {w:>7} {e['normal_mean_deg']:6.2f} "
              f"{e['normal_p95_deg']:6.2f} {e['normal_max_deg']:6.2f} {e['pos_mean']:8.3f} "
              f"{e['pos_max']:7.3f}", flush=True)


def main():
    """Measure every (shape, size), print the tables and the time ratios, write the CSV."""
    a = parse_args()
    help_text = subprocess.run([a.luz, "normals", "--help"], capture_output=True, text=True).stdout
    has_surface = "--surface" in help_text
    if not has_surface:
        print(f"warning: {a.luz} has no `normals --surface` (older build): its luz rows are the "
              "voxel surface and the 'gman smooth' rows are skipped", file=sys.stderr)
    host = cpu_info()
    cpu, ext = host["cpu"], " ".join(host["vector_extensions"])
    vers = versions(a.luz)
    date = datetime.datetime.now().astimezone().isoformat(timespec="seconds")
    out, ratios = [], []
    with tempfile.TemporaryDirectory(prefix="luz-peers-") as tmp:
        for kind in a.shapes:
            for size in a.sizes:
                rows = measure_phantom(a, kind, size, has_surface, tmp)
                print_table(kind, size, rows)
                by = {(r[0], r[2]): r[4] for r in rows}
                luz_t = by.get(("gray", "gman smooth"))
                ratios.append((kind, size, luz_t and luz_t / by[("gray", "FlyingEdges3D")]))
                out += [dict(zip(COLUMNS, (date, cpu, ext, kind, size, inp, tool, method, nv, t,
                                           *(float(e[k]) for k in COLUMNS[10:15]), vers)))
                        for inp, tool, method, nv, t, _, e in rows]
    print("\nluz (gman, smooth, gray) time / VTK FlyingEdges3D (with normals) time:")
    for kind, size, ratio in ratios:
        shown = f"{ratio:6.2f}" if ratio else "   n/a (this luz has no smooth surface)"
        print(f"  {kind:5} D={size:<4} {shown}   [{cpu}; {ext}]")
    write_csv(a.csv, out)
    print(f"\nwrote {a.csv} ({len(out)} rows)")


if __name__ == "__main__":
    main()
