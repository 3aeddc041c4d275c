#!/usr/bin/env python3
"""The cost of the Python binding around luz's normal estimators: the wall time of one
`luz.normals(...)` call against the estimator time it reports (`stats["seconds"]`, the
same clock `luz normals --json` reports as "seconds"), best of --repeat each, on the torus
phantom of --size. The difference is the binding: argument checks, the estimator's
construction, the V×3 result array and, with --error, the error statistics.

Usage: python3 benches/python_overhead.py [--size 201] [--repeat 7] [--luz target/release/luz]
"""

import argparse
import json
import subprocess
import time

import luz


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=201)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--methods", default="gman,ii,sobel-tricubic")
    ap.add_argument("--luz", default="target/release/luz", help="the tool, for its --json seconds")
    a = ap.parse_args()
    v, _ = luz.phantom("torus", a.size)
    t0 = time.perf_counter()
    s = luz.track(v)
    track_call = time.perf_counter() - t0
    for m in a.methods.split(","):
        for error in (False, True):
            kw = {"error_against": ("torus", a.size)} if error else {}
            calls, inner = [], []
            for _ in range(a.repeat):
                t0 = time.perf_counter()
                _, st = luz.normals(v, s, m, **kw)
                calls.append(time.perf_counter() - t0)
                inner.append(st["seconds"])
            tool = [json.loads(subprocess.run(
                [a.luz, "normals", "--phantom", "torus", "--size", str(a.size), "--method", m,
                 "--json"], check=True, capture_output=True, text=True).stdout)["seconds"]
                for _ in range(3)]
            print(json.dumps({
                "method": m, "error_stats": error, "vertices": st["vertices"],
                "python_call_s": min(calls), "estimator_s": min(inner),
                "overhead_s": min(calls) - min(inner), "tool_estimator_s": min(tool),
                "track_call_s": track_call,
            }))


if __name__ == "__main__":
    main()
