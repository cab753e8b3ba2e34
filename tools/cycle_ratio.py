#!/usr/bin/env python3
"""The ratio of issue 16 (part 3): one GID cycle against RNEA + CRBA of the same model.

Runs `gid control bench SCENARIO --json` and `gid model bench URDF --base B --lock ... --json`
alternately, ROUNDS times, in one run, and prints per round the cycle median, the RNEA and CRBA
medians and `cycle / (RNEA + CRBA)`, then the median of the rounds' ratios (alternating rounds,
so that a load that comes and goes on a shared machine touches both sides alike), and the
ratio of the smallest cycle median to the smallest RNEA + CRBA over the rounds (each side at its
least disturbed: on a machine whose speed switches between modes, rounds that straddle a switch
spoil their own ratio, never both minima).

Defaults: the VI-B task set (`scenarios/interaction.toml`) on mobile21, whose controller model
is the URDF on the wheel-equivalent planar base with both wheels locked into it (nv = 21).
Needs `cargo build --release -p gid` first (or `--gid PATH`). Standard library only.

    python3 tools/cycle_ratio.py [--rounds 9] [--budget 0.3] [--json]
"""

import argparse
import json
import os
import statistics
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run_json(cmd):
    res = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if res.returncode != 0:
        sys.exit(f"{' '.join(cmd)} exited {res.returncode}: {res.stderr.strip()}")
    try:
        return json.loads(res.stdout)
    except json.JSONDecodeError as e:
        sys.exit(f"{' '.join(cmd)}: not JSON ({e})")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--gid", default=os.path.join(ROOT, "target", "release", "gid"))
    ap.add_argument("--scenario", default=os.path.join(ROOT, "scenarios", "interaction.toml"))
    ap.add_argument("--urdf", default=os.path.join(ROOT, "robots", "mobile21.urdf"))
    ap.add_argument("--base", default="planar")
    ap.add_argument("--lock", default="l_wheel_joint,r_wheel_joint")
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--budget", type=float, default=0.3, help="seconds per bench call")
    ap.add_argument("--json", action="store_true", help="print JSON instead of a table")
    a = ap.parse_args()
    if a.rounds < 1 or not a.budget > 0:
        sys.exit("--rounds must be >= 1 and --budget > 0")
    if not os.access(a.gid, os.X_OK):
        sys.exit(f"{a.gid}: not found; run `cargo build --release -p gid` first")
    ctrl_cmd = [a.gid, "control", "bench", a.scenario, "--json", "--budget", str(a.budget)]
    model_cmd = [a.gid, "model", "bench", a.urdf, "--base", a.base, "--json",
                 "--budget", str(a.budget / 2)]
    if a.lock:
        model_cmd += ["--lock", a.lock]
    rounds = []
    for _ in range(a.rounds):
        c = run_json(ctrl_cmd)
        m = run_json(model_cmd)
        if c["nv"] != m["nv"]:
            sys.exit(f"the controller's model has nv = {c['nv']}, the bench's {m['nv']}: "
                     "give the same base and locked joints")
        cy, rn, cr = c["cycle"]["median_ns"], m["rnea"]["median_ns"], m["crba"]["median_ns"]
        st = c["stages"]
        rounds.append({
            "cycle_ns": cy, "rnea_ns": rn, "crba_ns": cr, "ratio": cy / (rn + cr),
            "stages_median_ns": {k: st[k]["median_ns"] for k in
                                 ("kinematics", "dynamics", "levels", "real_force")},
        })
    ratio = statistics.median(r["ratio"] for r in rounds)
    best = min(r["cycle_ns"] for r in rounds) / min(r["rnea_ns"] + r["crba_ns"] for r in rounds)
    if a.json:
        print(json.dumps({"nv": c["nv"], "rounds": rounds, "median_ratio": ratio,
                          "ratio_of_minima": best}, indent=2))
        return
    print(f"{os.path.relpath(a.scenario, ROOT)} on {os.path.relpath(a.urdf, ROOT)} "
          f"(nv = {c['nv']}), {a.rounds} alternating rounds:")
    for i, r in enumerate(rounds):
        s = r["stages_median_ns"]
        print(f"  round {i + 1}: cycle {r['cycle_ns'] / 1e3:7.2f} us | RNEA {r['rnea_ns'] / 1e3:5.2f}"
              f" + CRBA {r['crba_ns'] / 1e3:5.2f} us | ratio {r['ratio']:5.2f}   (stage medians us:"
              f" kin {s['kinematics'] / 1e3:.2f}, dyn {s['dynamics'] / 1e3:.2f},"
              f" levels {s['levels'] / 1e3:.2f}, rf {s['real_force'] / 1e3:.2f})")
    print(f"median cycle / (RNEA + CRBA) = {ratio:.2f}; ratio of the minima = {best:.2f}")


if __name__ == "__main__":
    main()
