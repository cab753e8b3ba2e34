#!/usr/bin/env python3
"""Runs a VI-B scenario file (e.g. scenarios/interaction.toml) under issue 13's variations and
prints one line per run: the base's push travel and twist rotation, the pull's hand and base
travel (each along its event's direction, from where the event found the body), the worst head
and hand errors, and the checks that failed.

    cargo build --release -p gid
    python3 tools/vib/variations.py scenarios/interaction.toml [--gid target/release/gid] [--only TAG]

The file's pull checks are named for the pulled hand (`pull_hand_*`, the event's link) and the
other one (`pull_other_hand_*`, link `l_palm`): a variation that pulls the left hand points the
latter at `r_palm`.

A differential-drive base can only translate along its heading (its wheels do not slide
sideways). Under a sideways push or pull the base's travel along the event cannot reach any
threshold whatever the controller does: that check is listed as waived, not passed. Under an
oblique pull the base's travel is measured along its heading (`direction` of the check), the
only way it can follow.

Exit status: 0 when every run ends (exit 0 or 1) and every check not waived holds, 1 otherwise.
Every number in tools/vib/README.md comes from this script. Runs go two at a time (two cores).
"""
import argparse
import json
import math
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

PUSH_POINT = [0.2, 0.0, 0.05]


def s(key, value):
    return ["--set", f"{key}={json.dumps(value)}"]


def scale_forces(k):
    return (s("events.push.force", [40.0 * k, 0.0, 0.0])
            + s("events.twist.torque", [0.0, 0.0, 6.0 * k])
            + s("events.pull.force", [15.0 * k, 0.0, 0.0]))


# Not a `gid run` argument: the run's scenario gets `direction = D` in its pull_base_travel_m
# check (a --set cannot add a key the file leaves out).
HEADING = "--base-travel-direction"


def pull(force, link="r_palm"):
    args = ["--only", "pull"] + s("events.pull.force", force)
    if force[1] != 0.0 and force[0] != 0.0:
        # Oblique: the base can only roll along its heading; its travel is measured there.
        args += [HEADING, json.dumps([math.copysign(1.0, force[0]), 0.0, 0.0])]
    if link == "l_palm":
        args += s("events.pull.link", "l_palm")
        for c in ("pull_other_hand_position_error_max_m", "pull_other_hand_error_after_return_m"):
            args += s(f"checks.{c}.link", "r_palm")
    return args


def push(force, point=PUSH_POINT):
    return ["--only", "push"] + s("events.push.force", force) + s("events.push.point", point)


def deg(angle, mag):
    a = math.radians(angle)
    return [round(mag * math.cos(a), 6), round(mag * math.sin(a), 6), 0.0]


SIDEWAYS = "a differential base cannot translate sideways"

# (tag, gid run arguments, {check: why it is waived}, the run's role)
# role "checks": every check not waived must hold; "survive": nothing may diverge or fault
# (force x1.5, beyond the range the checks are stated for).
VARIATIONS = [
    ("full", [], {}, "checks"),
    ("push alone", ["--only", "push"], {}, "checks"),
    ("twist alone", ["--only", "twist"], {}, "checks"),
    ("pull alone", ["--only", "pull"], {}, "checks"),
    ("friction x0.5", s("plant.friction_scale", 0.5), {}, "checks"),
    ("friction x2", s("plant.friction_scale", 2.0), {}, "checks"),
    ("mass x0.9", s("plant.mass_scale", 0.9), {}, "checks"),
    ("mass x1.1", s("plant.mass_scale", 1.1), {}, "checks"),
    ("forces x0.75", scale_forces(0.75), {}, "checks"),
    ("forces x1.25", scale_forces(1.25), {}, "checks"),
    ("twist the other way", s("events.twist.torque", [0.0, 0.0, -6.0]), {}, "checks"),
    ("pull x0.75 only", s("events.pull.force", [11.25, 0.0, 0.0]), {}, "checks"),
    ("pull x1.25 only", s("events.pull.force", [18.75, 0.0, 0.0]), {}, "checks"),
    # A person holding the hand by a 300 N/m spring and walking off at 6 cm/s (up to 21 N).
    ("spring pull walking off", s("events.pull.force", [0.0, 0.0, 0.0])
     + s("events.pull.stiffness", 300.0) + s("events.pull.damping", 20.0)
     + s("events.pull.velocity", [0.06, 0.0, 0.0]), {}, "checks"),
    ("seed 7", s("plant.seed", 7), {}, "checks"),
    ("seed 42", s("plant.seed", 42), {}, "checks"),
    # Pulls on either hand, from several horizontal directions.
    ("pull left hand", pull([15.0, 0.0, 0.0], "l_palm"), {}, "checks"),
    ("pull right 30 deg out", pull(deg(-30, 15.0)), {}, "checks"),
    ("pull left 30 deg out", pull(deg(30, 15.0), "l_palm"), {}, "checks"),
    ("pull right 30 deg in", pull(deg(30, 15.0)), {}, "checks"),
    ("pull right sideways", pull([0.0, -15.0, 0.0]),
     {"pull_base_travel_m": SIDEWAYS}, "checks"),
    ("pull left sideways", pull([0.0, 15.0, 0.0], "l_palm"),
     {"pull_base_travel_m": SIDEWAYS}, "checks"),
    ("push right hand back", pull([-15.0, 0.0, 0.0]), {}, "checks"),
    # Added after the stiffness objective (session 9), not tuned to: more directions on either
    # hand, and pairs of extremes.
    ("push left hand back", pull([-15.0, 0.0, 0.0], "l_palm"), {}, "checks"),
    ("pull right 45 deg out", pull(deg(-45, 15.0)), {}, "checks"),
    ("push right hand back 45 deg", pull(deg(-135, 15.0)), {}, "checks"),
    ("pull left x1.25 fric x0.5", pull([18.75, 0.0, 0.0], "l_palm")
     + s("plant.friction_scale", 0.5), {}, "checks"),
    ("fric x2 f x0.75", s("plant.friction_scale", 2.0) + scale_forces(0.75), {}, "checks"),
    ("fric x2 mass x1.1", s("plant.friction_scale", 2.0) + s("plant.mass_scale", 1.1), {},
     "checks"),
    ("mass x1.1 f x0.75", s("plant.mass_scale", 1.1) + scale_forces(0.75), {}, "checks"),
    ("mass x0.9 f x1.25 twist back", s("plant.mass_scale", 0.9) + scale_forces(1.25)
     + s("events.twist.torque", [0.0, 0.0, -7.5]), {}, "checks"),
    # Added in session 10, after the palms' orientation rows became 10 N m/rad: the pull
    # directions between those above.
    ("pull right 45 deg in", pull(deg(45, 15.0)), {}, "checks"),
    ("pull left 45 deg in", pull(deg(-45, 15.0), "l_palm"), {}, "checks"),
    ("pull right 60 deg out", pull(deg(-60, 15.0)), {}, "checks"),
    ("push right hand back 60 deg out", pull(deg(-120, 15.0)), {}, "checks"),
    # Pushes on the base from several directions and points.
    ("push from behind", push([40.0, 0.0, 0.0], [-0.2, 0.0, 0.05]), {}, "checks"),
    ("push front backward", push([-40.0, 0.0, 0.0]), {}, "checks"),
    ("push off-centre", push([40.0, 0.0, 0.0], [0.2, 0.15, 0.05]), {}, "checks"),
    ("push 30 deg", push(deg(30, 40.0)), {}, "checks"),
    ("push sideways", push([0.0, 40.0, 0.0], [0.0, -0.25, 0.05]),
     {"push_base_travel_m": SIDEWAYS}, "checks"),
    # Combinations.
    ("fric x2 mass x1.1 f x0.75", s("plant.friction_scale", 2.0) + s("plant.mass_scale", 1.1)
     + scale_forces(0.75), {}, "checks"),
    ("fric x0.5 mass x0.9 f x1.25", s("plant.friction_scale", 0.5) + s("plant.mass_scale", 0.9)
     + scale_forces(1.25), {}, "checks"),
    ("left pull fric x2 seed 7", pull([15.0, 0.0, 0.0], "l_palm") + s("plant.friction_scale", 2.0)
     + s("plant.seed", 7), {}, "checks"),
    # Added in session 13 after the stiffness block and the waist's observer, not tuned to:
    # more directions and points with friction, masses and forces at their extremes.
    ("pull left 45 in fric x2", pull(deg(-45, 15.0), "l_palm") + s("plant.friction_scale", 2.0),
     {}, "checks"),
    ("pull right 45 out fric x2 mass x1.1", pull(deg(-45, 15.0)) + s("plant.friction_scale", 2.0)
     + s("plant.mass_scale", 1.1), {}, "checks"),
    ("push off-centre fric x0.5 mass x1.1", push([40.0, 0.0, 0.0], [0.2, 0.15, 0.05])
     + s("plant.friction_scale", 0.5) + s("plant.mass_scale", 1.1), {}, "checks"),
    ("push off-centre left x1.25", push([50.0, 0.0, 0.0], [0.2, -0.15, 0.05]), {}, "checks"),
    ("twist x1.25 fric x2", ["--only", "twist"] + s("events.twist.torque", [0.0, 0.0, 7.5])
     + s("plant.friction_scale", 2.0), {}, "checks"),
    ("twist x0.75 back fric x2 mass x0.9", ["--only", "twist"]
     + s("events.twist.torque", [0.0, 0.0, -4.5]) + s("plant.friction_scale", 2.0)
     + s("plant.mass_scale", 0.9), {}, "checks"),
    ("pull right 15 deg in", pull(deg(15, 15.0)), {}, "checks"),
    ("pull right 75 deg out", pull(deg(-75, 15.0)), {}, "checks"),
    ("push left hand back 30 deg out", pull(deg(150, 15.0), "l_palm"), {}, "checks"),
    ("push left hand back 60 deg out", pull(deg(120, 15.0), "l_palm"), {}, "checks"),
    ("pull left x0.75 fric x2", pull([11.25, 0.0, 0.0], "l_palm") + s("plant.friction_scale", 2.0),
     {}, "checks"),
    ("push from behind x0.75 fric x2", push([30.0, 0.0, 0.0], [-0.2, 0.0, 0.05])
     + s("plant.friction_scale", 2.0), {}, "checks"),
    ("friction x1.5 seed 3", s("plant.friction_scale", 1.5) + s("plant.seed", 3), {}, "checks"),
    ("mass x0.95 f x1.1", s("plant.mass_scale", 0.95) + scale_forces(1.1), {}, "checks"),
    # Beyond the checks' range: nothing may diverge or fault.
    ("forces x1.5", scale_forces(1.5), {}, "survive"),
    ("forces x1.5 fric x0.5", scale_forces(1.5) + s("plant.friction_scale", 0.5), {}, "survive"),
]


def value(summary, name):
    for c in summary["checks"]:
        if c["name"] == name:
            return c["value"]
    return summary["metrics"].get(name)


def run(gid, scenario, tag, args, root):
    out = Path(root) / tag.replace(" ", "_")
    copy = None
    if HEADING in args:
        i = args.index(HEADING)
        direction, args = args[i + 1], args[:i] + args[i + 2:]
        text = Path(scenario).read_text()
        header = "[checks.pull_base_travel_m]\n"
        if header not in text:
            return None, f"{scenario} has no {header.strip()}"
        # Beside the original, so that its relative paths (the robot file) still resolve.
        copy = Path(scenario).parent / f".vib-{tag.replace(' ', '_')}.toml"
        copy.write_text(text.replace(header, header + f"direction = {direction}\n"))
        scenario = str(copy)
    try:
        p = subprocess.run([gid, "run", scenario, "--out", str(out), *args],
                           capture_output=True, text=True)
    finally:
        if copy is not None:
            copy.unlink()
    if p.returncode not in (0, 1):
        return None, f"exit {p.returncode}: {p.stderr.strip()[-300:]}"
    return json.loads((out / "summary.json").read_text()), None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scenario")
    ap.add_argument("--gid", default="target/release/gid")
    ap.add_argument("--only", action="append", help="run only the variations with this tag")
    a = ap.parse_args()
    todo = [v for v in VARIATIONS if not a.only or v[0] in a.only]
    ok = True
    results = {}
    with tempfile.TemporaryDirectory() as root, ThreadPoolExecutor(2) as pool:
        jobs = [(v, pool.submit(run, a.gid, a.scenario, v[0], v[1], root)) for v in todo]
        print(f"{'variation':<28} {'push cm':>7} {'twist deg':>9} {'pull hand cm':>12} "
              f"{'pull base cm':>12} {'head cm':>7} {'hands cm':>8}  failed")
        for (tag, _, waived, role), j in jobs:
            summary, err = j.result()
            if summary is None:
                ok = False
                print(f"{tag:<28} {err}")
                continue
            results[tag] = summary

            def cm(n, width):
                v = value(summary, n)
                return f"{100 * v:{width}.2f}" if isinstance(v, (int, float)) else f"{'-':>{width}}"
            tw = value(summary, "twist_base_rotation_deg")
            head = [c["value"] for c in summary["checks"]
                    if "head_position_error" in c["name"] and c["value"] is not None]
            hands = [c["value"] for c in summary["checks"]
                     if "hand_position_error" in c["name"] and c["value"] is not None]
            failed = [c["name"] for c in summary["checks"]
                      if not c["pass"] and c["name"] not in waived]
            wv = [f"{c['name']} waived: {waived[c['name']]}" for c in summary["checks"]
                  if not c["pass"] and c["name"] in waived]
            if role == "survive":
                # Past the stated range checks may fail; the run must end without a fault.
                bad = [k for k in ("diverged", "fault", "faults") if summary.get(k)]
                status = ", ".join(bad) or f"ran ({len(failed)} checks past their range)"
                ok &= not bad
            else:
                status = ", ".join(failed + wv) or "-"
                ok &= not failed
            print(f"{tag:<28} {cm('push_base_travel_m', 7)} "
                  f"{(f'{tw:9.1f}' if isinstance(tw, (int, float)) else f'{chr(45):>9}')} "
                  f"{cm('pull_hand_travel_m', 12)} {cm('pull_base_travel_m', 12)} "
                  f"{100 * max(head, default=0):7.2f} {100 * max(hands, default=0):8.2f}  "
                  f"{status}")
    # The bounds on the base's compliance: the full run's push travel and twist rotation
    # within x0.8 ... x1.25 of each event alone (history does not set compliance), and within
    # x1/1.5 ... x1.5 of nominal at friction x0.5 and x2.
    def ratio(a, b, name):
        va, vb = (value(results[t], name) if t in results else None for t in (a, b))
        if not all(isinstance(v, (int, float)) and v != 0 for v in (va, vb)):
            return None
        return va / vb
    bounds = [("full", "push alone", "push_base_travel_m", 0.8, 1.25),
              ("full", "twist alone", "twist_base_rotation_deg", 0.8, 1.25)]
    for f in ("friction x0.5", "friction x2"):
        bounds += [(f, "full", "push_base_travel_m", 1 / 1.5, 1.5),
                   (f, "full", "twist_base_rotation_deg", 1 / 1.5, 1.5)]
    for a, b, name, lo, hi in bounds:
        r = ratio(a, b, name)
        if r is None:
            continue
        good = lo <= r <= hi
        ok &= good
        print(f"{name} {a} / {b}: x{r:.2f} (bounds x{lo:.2f} ... x{hi:.2f}) "
              f"{'ok' if good else 'OUT OF BOUNDS'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
