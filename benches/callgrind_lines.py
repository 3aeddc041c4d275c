#!/usr/bin/env python3
"""Instruction counts of a callgrind run by the luz function (or source line) they run in,
inlined code included: callgrind's own summaries give only the functions left out of line.

    CARGO_PROFILE_RELEASE_DEBUG=line-tables-only CARGO_TARGET_DIR=target/lines \\
        cargo build --release -p luz-trace --example trace_scene
    RAYON_NUM_THREADS=1 valgrind --tool=callgrind --dump-instr=yes --compress-pos=no \\
        --compress-strings=no --callgrind-out-file=run.cg \\
        target/lines/release/examples/trace_scene SCENE.toml 1
    python3 benches/callgrind_lines.py run.cg target/lines/release/examples/trace_scene \\
        [--within unblocked_packet_avx2] [--lines] [--top 25]

Each instruction's cost goes to the innermost frame of its inlining chain (addr2line -i)
that lies in this repository's crates/, so an AVX2 intrinsic counts for the luz function
that calls it. `--within NAME` keeps only the instructions of the out-of-line functions
whose name contains NAME (with what is inlined into them); `--lines` reports source lines
instead of functions (the function is the one whose source holds the line, closures
counting for the function they are written in). Shares are of the instructions kept.
"""
import argparse
import collections
import os
import re
import subprocess


def self_costs(path, within):
    """Self cost per instruction address of the functions whose name contains `within`."""
    cost = collections.Counter()
    fn, after_call = "", False
    for line in open(path):
        if line.startswith("fn="):
            fn = line[3:].strip()
        elif line.startswith("calls="):
            after_call = True  # the next cost line is the call's inclusive cost
        else:
            m = re.match(r"^(0x[0-9a-f]+)\s+\d+\s+(\d+)", line)
            if m:
                if not after_call and within in fn:
                    cost[int(m.group(1), 16)] += int(m.group(2))
                after_call = False
    return cost


def frames(binary, addrs):
    """Per address, its inlining chain as (function, file:line), innermost first."""
    out = subprocess.run(["addr2line", "-a", "-i", "-f", "-C", "-e", binary],
                         input="\n".join(hex(a) for a in addrs), capture_output=True,
                         text=True, check=True).stdout.splitlines()
    chains, cur = {}, None
    for line in out:
        if line.startswith("0x"):
            cur = int(line, 16)
            chains[cur] = []
        elif cur is not None and line.strip():
            chains[cur].append(line.strip())
    return {a: list(zip(c[0::2], c[1::2])) for a, c in chains.items()}


_sources = {}


def enclosing_fn(loc):
    """`file: fn` of the Rust function whose body holds `file:line` (closures count for the
    function they are written in), or `loc` itself outside this repository's sources."""
    path, _, line = loc.rpartition(":")
    if not line.isdigit() or not os.path.isfile(path):
        return loc
    if path not in _sources:
        _sources[path] = open(path).read().splitlines()
    for text in reversed(_sources[path][:int(line)]):
        m = re.match(r"\s*(?:pub(?:\([\w:]+\))?\s+)?(?:const\s+)?(?:unsafe\s+)?fn\s+(\w+)", text)
        if m:
            return f"{os.path.basename(path)}: {m.group(1)}"
    return loc


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("callgrind", help="a callgrind.out file recorded with --dump-instr=yes")
    ap.add_argument("binary", help="the binary it ran, built with line tables")
    ap.add_argument("--within", default="", help="only out-of-line functions whose name has this")
    ap.add_argument("--lines", action="store_true", help="by source line instead of function")
    ap.add_argument("--top", type=int, default=25)
    args = ap.parse_args()
    if args.top < 1:
        ap.error("--top must be at least 1")
    cost = self_costs(args.callgrind, args.within)
    if not cost:
        ap.error("no instructions: record with --dump-instr=yes, and check --within")
    chains = frames(args.binary, sorted(cost))
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    total = collections.Counter()
    for a, c in cost.items():
        ours = [(f, loc) for f, loc in chains.get(a, [])
                if loc.startswith(os.path.join(root, "crates", "")) or loc.startswith("crates/")]
        loc = (ours or chains.get(a) or [("?", "?:0")])[0][1].split(" ")[0]
        total[loc if args.lines else enclosing_fn(loc)] += c
    n = sum(total.values())
    print(f"{n:,} instructions")
    for key, c in total.most_common(args.top):
        print(f"{c / 1e6:10.1f} M {100 * c / n:5.1f} %  {key}")


if __name__ == "__main__":
    main()
