#!/usr/bin/env python3
"""Two `gid` binaries' controller cycles on one spec, alternated in one run.

Runs `A control bench SPEC --json` and `B control bench SPEC --json` alternately, ROUNDS times
(each side first in every other round), and prints per round each side's cycle median and mean
and the stage means, then the median over the rounds of B / A for the cycle median, the cycle
mean and each stage both report. Alternating rounds put
a load that comes and goes (or the machine's switching between speed modes) on both sides
alike, so the ratio is what to compare, not the absolute times. Standard library only.

    python3 tools/cycle_ab.py A B [--spec specs/humanoid38-stand.toml] [--rounds 7] [--budget 1]
"""

import argparse
import os
import statistics
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cycle_ratio import run_json  # noqa: E402  (a command's JSON, or exit naming it)


def bench(gid, spec, budget, extra):
    return run_json([gid, "control", "bench", spec, "--json", "--budget", str(budget)] + extra)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("a", help="the reference binary")
    ap.add_argument("b", help="the binary compared with it")
    ap.add_argument("--spec", default=os.path.join(ROOT, "specs", "humanoid38-stand.toml"))
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--budget", type=float, default=1.0)
    ap.add_argument("--states", default=None, help="passed to `control bench --states`")
    args = ap.parse_args()
    extra = ["--states", args.states] if args.states else []
    keys = None
    ratios = {}
    for r in range(args.rounds):
        # Which side runs first alternates too: the second run of a pair was measured about
        # 8 % slower than the first whatever the binary.
        if r % 2 == 0:
            a = bench(args.a, args.spec, args.budget, extra)
            b = bench(args.b, args.spec, args.budget, extra)
        else:
            b = bench(args.b, args.spec, args.budget, extra)
            a = bench(args.a, args.spec, args.budget, extra)
        if keys is None:
            both = sorted(set(a["stages"]) & set(b["stages"]))
            only = sorted(set(a["stages"]) ^ set(b["stages"]))
            if only:
                print(f"stages reported by one side only (not compared): {', '.join(only)}")
            keys = ["median_ns", "mean_ns"] + both
        row = []
        for k in keys:
            if k in ("median_ns", "mean_ns"):
                va, vb = a["cycle"][k], b["cycle"][k]
            else:
                va, vb = a["stages"][k]["mean_ns"], b["stages"][k]["mean_ns"]
            if va > 0:
                ratios.setdefault(k, []).append(vb / va)
            row.append(f"{k.replace('_ns', '')} {va / 1e3:.1f}/{vb / 1e3:.1f}")
        print(f"round {r + 1}: " + ", ".join(row) + " us (A/B)")
    print("median of the rounds' B / A:")
    for k in keys:
        r = ratios.get(k)
        print(f"  {k.replace('_ns', '')}: " + (f"{statistics.median(r):.3f}" if r else "-"))


if __name__ == "__main__":
    main()
