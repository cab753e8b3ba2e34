#!/usr/bin/env python3
"""TSID's cycle on issue 16's humanoid task set, on gid's own seeded states, beside gid's.

`gid control bench specs/humanoid38-stand.toml --save-states S --json` times GID on its seeded
held states (both soles where the initial posture puts them, at rest) and writes them; the same
states are then given to TSID (Prete et al.'s task-space inverse dynamics, the `tsid` wheel)
with the same task set: both soles as 6-D rigid contacts (the 0.24 x 0.13 m rectangle's four
corners, mu = 0.3, 50 N of minimum normal force per sole spread over its corners, the soles'
5 Hz gains), the centre of mass (1 Hz) and both hands as 6-D frames (2 Hz) at weight 1, the
posture (0.5 Hz) at weight 1e-3, the URDF's effort limits as actuation bounds, and TSID's
eiquadprog solver. A TSID cycle is `computeProblemData` plus `solve`, timed from Python around
the two calls (`time.perf_counter_ns`; the two calls' Python overhead, about a microsecond, is
counted against TSID). GID and TSID run alternately, ROUNDS times; the ratios are per round.

TSID 1.10.0's wheel needs a Pinocchio 4 that aborts it (README, issue 16); this tool uses
TSID 1.9.0 with Pinocchio 3.9.0, which share cmeel-boost 1.89. Its first run builds libtsid
1.9.0 from source into target/tsid/venv (about 5 minutes on 2 cores; the tests of that build
are switched off, they cannot find urdfdom at build time) and puts the two urdfdom versions
the wheels link side by side (`venv_python`). Nothing here is needed to build or
test gid, and CI never runs it.

    python3 tools/tsid_bench.py [--gid target/release/gid] [--rounds 5] [--budget 1.0]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
WORK = ROOT / "target" / "tsid"
SPEC = ROOT / "specs" / "humanoid38-stand.toml"
URDF = ROOT / "robots" / "humanoid38.urdf"

# The task set of specs/humanoid38-stand.toml (gains per unit inertia there; TSID's are
# accelerations per metre or radian, the same numbers).
FEET = ("left_sole", "right_sole")
HANDS = ("left_hand_tool", "right_hand_tool")
FOOT_KP, FOOT_KD = 990.0, 62.9
COM_KP, COM_KD = 39.5, 12.6
HAND_KP, HAND_KD = 158.0, 25.1
POSTURE_KP, POSTURE_KD = 9.87, 6.28
MU, MIN_NORMAL, HALF_X, HALF_Y = 0.3, 50.0, 0.12, 0.065


def cmeel_lib(py: Path) -> str:
    """The wheels' shared-library directory (site-packages/cmeel.prefix/lib): libtsid, built
    here, carries no run path to its neighbours."""
    code = "import sysconfig; print(sysconfig.get_paths()['purelib'])"
    site = subprocess.run([str(py), "-c", code], check=True, capture_output=True, text=True)
    return str(Path(site.stdout.strip()) / "cmeel.prefix" / "lib")


def importable(py: Path) -> bool:
    env = dict(os.environ, LD_LIBRARY_PATH=cmeel_lib(py))
    code = "import tsid, pinocchio"
    return subprocess.run([str(py), "-c", code], capture_output=True, env=env).returncode == 0


def copy_libs(py: Path, wheel: str, prefix: str) -> None:
    """Copies the shared libraries `lib/<prefix>*` of the cmeel wheel `wheel` (downloaded, not
    installed) into the venv's cmeel.prefix/lib, beside the other version's."""
    import zipfile

    dl = WORK / "wheels"
    subprocess.run(
        [str(py), "-m", "pip", "download", "-q", "--no-deps", "-d", str(dl), wheel], check=True
    )
    name = wheel.split("==")[0].replace("-", "_")
    version = wheel.split("==")[1]
    (whl,) = dl.glob(f"{name}-{version}-*.whl")
    lib = Path(cmeel_lib(py))
    with zipfile.ZipFile(whl) as z:
        for member in z.namelist():
            base = member.rsplit("/", 1)[-1]
            if member.startswith("cmeel.prefix/lib/") and base.startswith(prefix) and ".so." in base:
                (lib / base).write_bytes(z.read(member))


def venv_python() -> Path:
    venv = WORK / "venv"
    py = venv / "bin" / "python"
    if not py.exists():
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    if importable(py):
        return py
    env = dict(os.environ, CMEEL_RUN_TESTS="OFF")
    subprocess.run(
        [str(py), "-m", "pip", "install", "-q", "tsid==1.9.0", "pin==3.9.0"], check=True, env=env
    )
    # The registry's pin 3.9.0 wheel links urdfdom 4 (which links tinyxml2 10), the libtsid
    # built here urdfdom 6 (what `pin>=` resolves to): both versions side by side.
    subprocess.run([str(py), "-m", "pip", "install", "-q", "cmeel-urdfdom==4.0.1"], check=True)
    copy_libs(py, "cmeel-urdfdom==6.0.0", "liburdfdom_")
    copy_libs(py, "cmeel-tinyxml2==10.0.0", "libtinyxml2")
    if not importable(py):
        sys.exit("tsid_bench: tsid and pinocchio do not import in " + str(venv))
    return py


def inner(states_path: str, budget: float) -> None:
    """Runs under the venv's Python: TSID on the saved states, JSON on stdout."""
    import numpy as np
    import pinocchio as pin
    import tsid

    saved = json.loads(Path(states_path).read_text())
    robot = tsid.RobotWrapper(str(URDF), [str(URDF.parent)], pin.JointModelFreeFlyer(), False)
    model = robot.model()
    # gid's joint order to Pinocchio's, by name (the root's 7 and 6 entries first in both).
    qmap = list(range(7))
    vmap = list(range(6))
    for j in saved["joints"]:
        if j["name"] == "root_joint":
            continue
        jid = model.getJointId(j["name"])
        if jid >= model.njoints:
            sys.exit(f"tsid_bench: joint {j['name']} not in Pinocchio's model")
        qmap.append(model.joints[jid].idx_q)
        vmap.append(model.joints[jid].idx_v)

    def to_pin(x, index, n):
        out = np.zeros(n)
        for src, dst in enumerate(index):
            out[dst] = x[src]
        return out

    q0 = to_pin(saved["q0"], qmap, model.nq)
    states = [
        (to_pin(q, qmap, model.nq), to_pin(v, vmap, model.nv))
        for q, v in zip(saved["q"], saved["v"])
    ]

    form = tsid.InverseDynamicsFormulationAccForce("tsid", robot, False)
    form.computeProblemData(0.0, q0, np.zeros(model.nv))
    data = form.data()
    corners = np.array(
        [
            [-HALF_X, -HALF_X, HALF_X, HALF_X],
            [-HALF_Y, HALF_Y, -HALF_Y, HALF_Y],
            [0.0, 0.0, 0.0, 0.0],
        ]
    )
    keep = []
    for name in FEET:
        c = tsid.Contact6d(
            name, robot, name, corners, np.array([0.0, 0.0, 1.0]), MU, MIN_NORMAL / 4.0, 1e4
        )
        c.setKp(FOOT_KP * np.ones(6))
        c.setKd(FOOT_KD * np.ones(6))
        c.setReference(robot.framePosition(data, model.getFrameId(name)))
        form.addRigidContact(c, 1e-5, 1.0, 0)
        keep.append(c)
    com = tsid.TaskComEquality("com", robot)
    com.setKp(COM_KP * np.ones(3))
    com.setKd(COM_KD * np.ones(3))
    com_traj = tsid.TrajectoryEuclidianConstant("com", robot.com(data))
    com.setReference(com_traj.computeNext())
    form.addMotionTask(com, 1.0, 1, 0.0)
    keep += [com, com_traj]
    for name in HANDS:
        h = tsid.TaskSE3Equality(name, robot, name)
        h.setKp(HAND_KP * np.ones(6))
        h.setKd(HAND_KD * np.ones(6))
        traj = tsid.TrajectorySE3Constant(name, robot.framePosition(data, model.getFrameId(name)))
        h.setReference(traj.computeNext())
        form.addMotionTask(h, 1.0, 1, 0.0)
        keep += [h, traj]
    posture = tsid.TaskJointPosture("posture", robot)
    posture.setKp(POSTURE_KP * np.ones(model.nv - 6))
    posture.setKd(POSTURE_KD * np.ones(model.nv - 6))
    ptraj = tsid.TrajectoryEuclidianConstant("posture", q0[7:])
    posture.setReference(ptraj.computeNext())
    form.addMotionTask(posture, 1e-3, 1, 0.0)
    bounds = tsid.TaskActuationBounds("torques", robot)
    effort = np.array(model.effortLimit[6:])
    bounds.setBounds(-effort, effort)
    form.addActuationTask(bounds, 1.0, 0, 0.0)
    keep += [posture, ptraj, bounds]
    solver = tsid.SolverHQuadProgFast("qp")
    solver.resize(form.nVar, form.nEq, form.nIn)

    def cycle(q, v):
        t0 = time.perf_counter_ns()
        hqp = form.computeProblemData(0.0, q, v)
        sol = solver.solve(hqp)
        t1 = time.perf_counter_ns()
        return t1 - t0, sol.status

    for q, v in states[:8]:  # warm-up
        cycle(q, v)
    times, solved = [], 0
    end = time.perf_counter() + budget
    while time.perf_counter() < end:
        for q, v in states:
            dt, status = cycle(q, v)
            times.append(dt)
            solved += status == 0
    print(
        json.dumps(
            {
                "median_ns": statistics.median(times),
                "mean_ns": statistics.fmean(times),
                "cycles": len(times),
                "solved_fraction": solved / len(times),
                "n_var": form.nVar,
                "n_eq": form.nEq,
                "n_in": form.nIn,
                "tsid": tsid.__file__,
                "pinocchio": pin.__version__,
            }
        )
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--gid", default=str(ROOT / "target" / "release" / "gid"))
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--budget", type=float, default=1.0)
    ap.add_argument("--inner", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.inner:
        inner(args.inner, args.budget)
        return
    py = venv_python()
    lib = cmeel_lib(py)
    env = dict(os.environ, LD_LIBRARY_PATH=lib + os.pathsep + os.environ.get("LD_LIBRARY_PATH", ""))
    WORK.mkdir(parents=True, exist_ok=True)
    states = WORK / "states.json"
    rows = []
    for r in range(args.rounds):
        g = subprocess.run(
            [args.gid, "control", "bench", str(SPEC), "--json", "--budget", str(args.budget),
             "--save-states", str(states)],
            check=True, capture_output=True, text=True,
        )
        gid = json.loads(g.stdout)["cycle"]
        t = subprocess.run(
            [str(py), __file__, "--inner", str(states), "--budget", str(args.budget)],
            check=True, capture_output=True, text=True, env=env,
        )
        ts = json.loads(t.stdout)
        row = {
            "gid_median_us": gid["median_ns"] / 1e3,
            "gid_mean_us": gid["mean_ns"] / 1e3,
            "tsid_median_us": ts["median_ns"] / 1e3,
            "tsid_mean_us": ts["mean_ns"] / 1e3,
            "tsid_solved_fraction": ts["solved_fraction"],
        }
        row["ratio_median"] = row["gid_median_us"] / row["tsid_median_us"]
        row["ratio_mean"] = row["gid_mean_us"] / row["tsid_mean_us"]
        rows.append(row)
        print(
            f"round {r + 1}: GID {row['gid_median_us']:.1f} / {row['gid_mean_us']:.1f} us, "
            f"TSID {row['tsid_median_us']:.1f} / {row['tsid_mean_us']:.1f} us (median / mean; "
            f"TSID solved {100 * ts['solved_fraction']:.0f} %, {ts['n_var']} variables, "
            f"{ts['n_eq']} equalities, {ts['n_in']} inequalities), GID / TSID "
            f"{row['ratio_median']:.3f} / {row['ratio_mean']:.3f}"
        )
    for k in ("ratio_median", "ratio_mean"):
        vals = [r[k] for r in rows]
        print(f"{k}: median {statistics.median(vals):.3f} (min {min(vals):.3f}, max {max(vals):.3f})")


if __name__ == "__main__":
    main()
