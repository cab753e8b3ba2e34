#!/usr/bin/env python3
"""Runs a VI-B scenario file (e.g. scenarios/interaction.toml) under issue 13's variations and
prints one line per run: the base's push travel and twist rotation, the pull's hand and base
travel, the worst head and hand errors, and the checks that failed.

    cargo build --release -p gid
    python3 tools/vib/variations.py scenarios/interaction.toml [--gid target/release/gid]

Every number in tools/vib/README.md comes from this script. Runs go two at a time (two cores).
"""
import argparse
import json
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

VARIATIONS = [
    ("full", []),
    ("push alone", ["--only", "push"]),
    ("twist alone", ["--only", "twist"]),
    ("pull alone", ["--only", "pull"]),
    ("friction x0.5", ["--set", "plant.friction_scale=0.5"]),
    ("friction x2", ["--set", "plant.friction_scale=2.0"]),
    ("mass x0.9", ["--set", "plant.mass_scale=0.9"]),
    ("mass x1.1", ["--set", "plant.mass_scale=1.1"]),
    ("forces x0.75", ["--set", "events.push.force=[30.0,0.0,0.0]",
                      "--set", "events.twist.torque=[0.0,0.0,4.5]",
                      "--set", "events.pull.force=[11.25,0.0,0.0]"]),
    ("forces x1.25", ["--set", "events.push.force=[50.0,0.0,0.0]",
                      "--set", "events.twist.torque=[0.0,0.0,7.5]",
                      "--set", "events.pull.force=[18.75,0.0,0.0]"]),
    ("twist the other way", ["--set", "events.twist.torque=[0.0,0.0,-6.0]"]),
    ("seed 7", ["--set", "plant.seed=7"]),
]


def value(summary, name):
    for c in summary["checks"]:
        if c["name"] == name:
            return c["value"]
    return summary["metrics"].get(name)


def run(gid, scenario, tag, args, root):
    out = Path(root) / tag.replace(" ", "_")
    p = subprocess.run([gid, "run", scenario, "--out", str(out), *args],
                       capture_output=True, text=True)
    if p.returncode not in (0, 1):
        return tag, None, p.stderr.strip()
    return tag, json.loads((out / "summary.json").read_text()), None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scenario")
    ap.add_argument("--gid", default="target/release/gid")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as root, ThreadPoolExecutor(2) as pool:
        jobs = [pool.submit(run, a.gid, a.scenario, t, v, root) for t, v in VARIATIONS]
        print(f"{'variation':<20} {'push cm':>8} {'twist deg':>9} {'pull hand cm':>12} "
              f"{'pull base cm':>12} {'head cm':>8} {'hands cm':>8}  failed")
        for j in jobs:
            tag, s, err = j.result()
            if s is None:
                print(f"{tag:<20} error: {err}")
                continue
            def cm(n):
                v = value(s, n)
                return f"{100 * v:8.2f}" if isinstance(v, (int, float)) else f"{'-':>8}"
            tw = value(s, "twist_base_rotation_deg")
            head = [c["value"] for c in s["checks"] if "head_position_error" in c["name"]]
            hands = [c["value"] for c in s["checks"]
                     if "hand_position_error" in c["name"]]
            failed = [c["name"] for c in s["checks"] if not c["pass"]]
            print(f"{tag:<20} {cm('push_base_travel_m')} "
                  f"{(f'{tw:9.1f}' if tw is not None else f'{chr(45):>9}')} "
                  f"{cm('pull_right_hand_travel_m'):>12} {cm('pull_base_travel_m'):>12} "
                  f"{100 * max(head, default=0):8.2f} {100 * max(hands, default=0):8.2f}  "
                  f"{', '.join(failed) or '-'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
