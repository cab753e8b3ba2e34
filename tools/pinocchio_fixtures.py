#!/usr/bin/env python3
"""Regenerate the reference-value fixtures crates/rbd/tests/fixtures/*.json with Pinocchio.

    python tools/pinocchio_fixtures.py [FIXTURE.json ...]   # in a venv with `pip install pin==4.1.0`

(no argument: every fixture; names: only those, e.g. panda_fixed_dynamics.json).

Pinocchio is the independent implementation the gid-rbd tests compare against (to 1e-9). The
fixtures are committed, so the tests need neither Python nor the network; rerun this only when a
model in robots/ or the fixture format changes. Output is deterministic (seeded states).

For each case (URDF, base) it draws 8 seeded random states in gid's conventions, converts them
to Pinocchio's, evaluates RNEA, CRBA, generalized gravity, ABA, centre of mass and every link's
placement and Jacobian (the *_dynamics cases: with armature, viscosity and external forces, and
the nonlinear effects), converts the results back to gid's conventions and writes
  {"urdf", "base", "generator", "notes", "gravity", "nq", "nv", "joints", "states", "results"}.
gid's conventions (DESIGN.md section 2 and 5) versus Pinocchio's:
  * spatial vectors and Jacobian rows are [angular; linear] (Pinocchio: [linear; angular]);
  * Jacobians are world-aligned at the link origin (Pinocchio's LOCAL_WORLD_ALIGNED);
  * a continuous joint has nq = 1, its angle (Pinocchio: nq = 2, (cos, sin));
  * the free joint: q = [x, y, z, qx, qy, qz, qw] (as Pinocchio), v = [omega; v] the body's
    spatial velocity in body coordinates, angular first (Pinocchio: [v; omega]); so its six
    entries are swapped in halves in v, a, tau, rnea, gravity, aba, the mass-matrix rows and
    columns and the Jacobian columns.
Before writing, it checks in Pinocchio and through the conversion: ABA(RNEA(a)) = a, H against
RNEA differences, J v against the frame velocities, kinetic energy, the angle round trip.
"""

from __future__ import annotations

import json
import math
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "crates" / "rbd" / "tests" / "fixtures"
N_STATES = 8

# (fixture file, URDF relative to the repository root, base, seed)
CASES = [
    ("panda_fixed.json", "robots/panda.urdf", "fixed", 1),
    ("mobile21_fixed.json", "robots/mobile21.urdf", "fixed", 2),
    ("humanoid38_free.json", "robots/humanoid38.urdf", "free", 3),
    ("mobile21_free.json", "robots/mobile21.urdf", "free", 4),
]

# The same evaluations with the terms of eq. 11 and external forces (issue 18): every 1-DOF joint
# gets a seeded armature I_a (Pinocchio's model.armature, which its CRBA, RNEA and ABA use) and
# viscosity nu_a; every state carries a wrench on every body (Pinocchio's fext, in the joint's
# frame). Pinocchio's RNEA and ABA do not use model.damping, so the viscous torque nu_a v, the one
# term written by hand, is added to rnea and nle and taken from tau before aba. The free root has
# neither armature nor viscosity (nothing drives it).
DYNAMICS_CASES = [
    ("panda_fixed_dynamics.json", "robots/panda.urdf", "fixed", 5),
    ("humanoid38_free_dynamics.json", "robots/humanoid38.urdf", "free", 6),
]
ARMATURE = (0.01, 0.5)  # kg m^2, uniform: the order of a geared motor's reflected rotor inertia
DAMPING = (0.1, 2.0)  # N m s, uniform
WRENCH = 5.0  # each wrench component uniform in [-WRENCH, WRENCH] (N m, N)

RIGID_NOTE = "Rigid-body terms only: joint armature, damping and friction are zero (URDF <dynamics> ignored)."
COMMON_NOTES = [
    "Reference values computed by Pinocchio (tools/pinocchio_fixtures.py), converted to gid's conventions.",
    "Joint order is Pinocchio's: depth-first, but sibling subtrees sorted by joint name (urdfdom keeps joints "
    "in a name-sorted map), which can differ from the URDF file order; q, v, a, tau and every result use this "
    "order, and 'joints' gives each joint's q_index/nq/v_index/nv in it: map by joint name. "
    "file_depth_first_order: the movable joints depth-first with each link's children in file order "
    "(gid's order; the free root joint, when present, comes first).",
    "Continuous joints: nq = 1, the angle (Pinocchio's (cos, sin) converted).",
    "Free joint 'root_joint': q = [x, y, z, qx, qy, qz, qw] (base origin in the world, unit quaternion base to "
    "world); v = [omega; v], the base's spatial velocity in base coordinates, angular first; a and tau alike.",
    RIGID_NOTE,
    "gravity: the world's gravitational acceleration used for rnea, gravity and aba.",
    "rnea: tau for (q, v, a); mass_matrix: H(q), rows; gravity: g(q) = rnea(q, 0, 0); aba: qdd for (q, v, tau).",
    "mass, com: the whole robot, every link including those welded to the world by a fixed base; "
    "mass_moving, com_moving: Pinocchio's centerOfMass convention, which leaves out the bodies welded to the "
    "world (with a free base both pairs are equal).",
    "frames: every URDF link (Pinocchio BODY frames, including links merged through fixed joints): rotation "
    "(3x3 rows, link frame to world), translation (link origin in world), jacobian (6 x nv rows, [angular; "
    "linear], the link origin's velocity and the link's angular velocity in world axes: LOCAL_WORLD_ALIGNED).",
]


# ------------------------------------------------------------------------------------------
# Joint bookkeeping and conversions
# ------------------------------------------------------------------------------------------


def joint_table(model: pin.Model) -> list[dict]:
    """Each joint (Pinocchio order, no universe) with its kind and its slices in both conventions."""
    table, q_gid = [], 0
    for j in range(1, model.njoints):
        jm = model.joints[j]
        short = jm.shortname()
        if jm.nq == 7 and jm.nv == 6:
            kind, nq = "free", 7
        elif jm.nq == 2 and jm.nv == 1:
            kind, nq = "continuous", 1
        elif jm.nq == 1 and jm.nv == 1:
            kind = "prismatic" if short.startswith("JointModelP") else "revolute"
            nq = 1
        else:
            raise SystemExit(f"joint {model.names[j]}: unsupported Pinocchio joint {short}")
        table.append({"name": model.names[j], "kind": kind, "q_index": q_gid, "nq": nq,
                      "v_index": jm.idx_v, "nv": jm.nv, "pin_q": jm.idx_q})
        q_gid += nq
    return table


def v_permutation(table: list[dict], nv: int) -> np.ndarray:
    """perm with x_gid = x_pin[perm] for every velocity-space vector (free joint: swap halves)."""
    perm = np.arange(nv)
    for j in table:
        if j["kind"] == "free":
            i = j["v_index"]
            perm[i:i + 6] = [i + 3, i + 4, i + 5, i, i + 1, i + 2]
    return perm


def q_gid_to_pin(table, q_gid: np.ndarray, nq_pin: int) -> np.ndarray:
    q = np.zeros(nq_pin)
    for j in table:
        g, p = j["q_index"], j["pin_q"]
        if j["kind"] == "continuous":
            q[p], q[p + 1] = math.cos(q_gid[g]), math.sin(q_gid[g])
        else:
            q[p:p + j["nq"]] = q_gid[g:g + j["nq"]]
    return q


def q_pin_to_gid(table, q_pin: np.ndarray) -> np.ndarray:
    out = []
    for j in table:
        p = j["pin_q"]
        if j["kind"] == "continuous":
            out.append(math.atan2(q_pin[p + 1], q_pin[p]))
        else:
            out.extend(q_pin[p:p + j["nq"]])
    return np.array(out)


def random_state(model, table, rng, nq_gid: int):
    """q within limits (continuous: angle in [-pi, pi]; free: position in [-1, 1]^3, uniform random unit
    quaternion); v, a, tau uniform in [-1, 1]; all in gid's conventions."""
    q = np.zeros(nq_gid)
    for j in table:
        g, p = j["q_index"], j["pin_q"]
        if j["kind"] == "continuous":
            q[g] = rng.uniform(-math.pi, math.pi)
        elif j["kind"] == "free":
            q[g:g + 3] = rng.uniform(-1.0, 1.0, 3)
            quat = rng.normal(size=4)
            q[g + 3:g + 7] = quat / np.linalg.norm(quat)
        else:
            lo, hi = model.lowerPositionLimit[p], model.upperPositionLimit[p]
            if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
                raise SystemExit(f"joint {j['name']}: bounded joint without finite limits ({lo}, {hi})")
            q[g] = rng.uniform(lo, hi)
    v, a, tau = (rng.uniform(-1.0, 1.0, model.nv) for _ in range(3))
    return q, v, a, tau


# ------------------------------------------------------------------------------------------
# Evaluation and self-checks
# ------------------------------------------------------------------------------------------


def pin_fext(model, table, wrenches) -> "pin.StdVec_Force":
    """Pinocchio's fext (one force per joint, universe first) from gid wrenches [n; f], one per
    entry of `table`, each in its joint's (body's) frame; None: no external force."""
    fext = pin.StdVec_Force()
    for _ in range(model.njoints):
        fext.append(pin.Force.Zero())
    if wrenches is not None:
        for j, w in zip(table, wrenches):
            fext[model.getJointId(j["name"])] = pin.Force(np.array(w[3:6]), np.array(w[0:3]))
    return fext


def evaluate(model, data, table, perm, body_frames, q_gid, v_gid, a_gid, tau_gid, checks, wrenches=None):
    inv = np.argsort(perm)  # x_pin = x_gid[inv]
    q = q_gid_to_pin(table, q_gid, model.nq)
    v, a, tau = v_gid[inv], a_gid[inv], tau_gid[inv]
    fext = pin_fext(model, table, wrenches)
    viscous = model.damping * v  # zero unless a *_dynamics case

    rnea = pin.rnea(model, data, q, v, a, fext).copy() + viscous
    mass_matrix = pin.crba(model, data, q).copy()
    mass_matrix = np.triu(mass_matrix) + np.triu(mass_matrix, 1).T  # Pinocchio fills the upper triangle
    gravity = pin.computeGeneralizedGravity(model, data, q).copy()
    nle = pin.nonLinearEffects(model, data, q, v).copy() + viscous
    aba = pin.aba(model, data, q, v, tau - viscous, fext).copy()

    com_moving = pin.centerOfMass(model, data, q).copy()
    mass_moving = float(data.mass[0])
    welded = model.inertias[0]  # bodies on the universe: the fixed base's root link and its fixed children
    mass = mass_moving + welded.mass
    com = (mass_moving * com_moving + welded.mass * welded.lever) / mass

    pin.forwardKinematics(model, data, q, v)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    rows = [3, 4, 5, 0, 1, 2]  # [linear; angular] -> [angular; linear]
    frames = {}
    for fid, name in body_frames:
        oMf = data.oMf[fid]
        jac = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        jac_gid = jac[rows][:, perm]
        frames[name] = {"rotation": oMf.rotation.copy(), "translation": oMf.translation.copy(), "jacobian": jac_gid}
        # Check the conversion: J_gid v_gid is the frame's [omega; v] in world axes.
        vel = pin.getFrameVelocity(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).vector[rows]
        checks["jacobian_vs_velocity"] = max(checks["jacobian_vs_velocity"], np.abs(jac_gid @ v_gid - vel).max())

    # Self-checks, all in Pinocchio (the sanity of the reference) and through the conversion.
    checks["aba_of_rnea"] = max(checks["aba_of_rnea"],
                                np.abs(pin.aba(model, data, q, v, rnea - viscous, fext) - a).max())
    h_cols = np.column_stack([pin.rnea(model, data, q, np.zeros(model.nv), e) - gravity for e in np.eye(model.nv)])
    checks["crba_vs_rnea"] = max(checks["crba_vs_rnea"], np.abs(h_cols - mass_matrix).max())
    m_gid = mass_matrix[perm][:, perm]
    # The rigid bodies' energy from Pinocchio, the rotors' 1/2 I_a v^2 by hand: with armature set,
    # Pinocchio 4.1's computeKineticEnergy disagrees with 1/2 v'Mv of its own CRBA on the humanoid.
    armature = model.armature.copy()
    model.armature[:] = 0.0
    ke = pin.computeKineticEnergy(model, data, q, v) + 0.5 * armature @ (v * v)
    model.armature[:] = armature
    checks["kinetic_energy"] = max(checks["kinetic_energy"], abs(0.5 * v_gid @ m_gid @ v_gid - ke))
    checks["angle_round_trip"] = max(checks["angle_round_trip"], np.abs(q_pin_to_gid(table, q) - q_gid).max())
    checks["aba_vs_crba"] = max(checks["aba_vs_crba"],
                                np.abs(np.linalg.solve(mass_matrix, tau - (pin.rnea(model, data, q, v, np.zeros(model.nv), fext)
                                                                           + viscous)) - aba).max())
    checks["nle_vs_rnea"] = max(checks["nle_vs_rnea"],
                                np.abs(pin.rnea(model, data, q, v, np.zeros(model.nv)) + viscous - nle).max())
    for j in table:
        if j["kind"] == "free":  # the base's spatial velocity in base coordinates, gid order [omega; v]
            jid = model.getJointId(j["name"])
            pin.forwardKinematics(model, data, q, v)
            i = j["v_index"]
            body_v = data.v[jid]
            checks["free_joint_velocity"] = max(checks["free_joint_velocity"], max(
                np.abs(body_v.angular - v_gid[i:i + 3]).max(), np.abs(body_v.linear - v_gid[i + 3:i + 6]).max()))

    out = {"rnea": rnea[perm], "mass_matrix": m_gid, "gravity": gravity[perm], "aba": aba[perm]}
    if wrenches is not None:
        out["nle"] = nle[perm]
    return out | {"com": com, "mass": mass, "com_moving": com_moving, "mass_moving": mass_moving, "frames": frames}


# ------------------------------------------------------------------------------------------
# JSON writing: 15 significant digits, one vector or matrix row per line
# ------------------------------------------------------------------------------------------


def num(x) -> str:
    x = float(f"{float(x):.15g}")
    if x == 0.0:
        return "0.0"  # also folds -0.0
    return repr(x)


def emit(obj, indent: int = 0) -> str:
    pad = " " * indent
    if isinstance(obj, np.ndarray):
        obj = obj.tolist()
    if isinstance(obj, dict):
        items = [f'{pad} {json.dumps(k)}: {emit(v, indent + 1).lstrip()}' for k, v in obj.items()]
        return pad + "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(obj, (list, tuple)):
        if all(isinstance(x, (int, float, np.floating, np.integer)) and not isinstance(x, bool) for x in obj):
            return pad + "[" + ", ".join(num(x) if isinstance(x, (float, np.floating)) else str(x) for x in obj) + "]"
        if all(isinstance(x, (list, tuple, np.ndarray)) for x in obj) and all(
                all(not isinstance(y, (list, tuple, dict, np.ndarray)) for y in x) for x in obj):
            return pad + "[\n" + ",\n".join(emit(x, indent + 1) for x in obj) + "\n" + pad + "]"
        return pad + "[\n" + ",\n".join(emit(x, indent + 1) for x in obj) + "\n" + pad + "]"
    if isinstance(obj, bool) or obj is None or isinstance(obj, str):
        return pad + json.dumps(obj)
    if isinstance(obj, (int, np.integer)):
        return pad + str(int(obj))
    return pad + num(obj)


def one_line(obj) -> str:
    """Compact JSON for small objects (a joint entry, a state)."""
    if isinstance(obj, dict):
        return "{" + ", ".join(f"{json.dumps(k)}: {one_line(v)}" for k, v in obj.items()) + "}"
    if isinstance(obj, (list, tuple, np.ndarray)):
        return "[" + ", ".join(one_line(x) for x in obj) + "]"
    if isinstance(obj, str) or obj is None or isinstance(obj, bool):
        return json.dumps(obj)
    if isinstance(obj, (int, np.integer)):
        return str(int(obj))
    return num(obj)


def write_fixture(path: Path, header: dict, joints: list[dict], states: list[dict], results: list[dict]) -> None:
    lines = ["{"]
    for k, v in header.items():
        lines.append(f" {json.dumps(k)}: {one_line(v) if not isinstance(v, list) else emit(v, 1).lstrip()},")
    lines.append(' "joints": [')
    lines.append(",\n".join("  " + one_line(j) for j in joints))
    lines.append(" ],")
    lines.append(' "states": [')
    lines.append(",\n".join("  {" + ",\n   ".join(f"{json.dumps(k)}: {one_line(v)}" for k, v in s.items()) + "}"
                            for s in states))
    lines.append(" ],")
    lines.append(' "results": [')
    blocks = []
    for r in results:
        parts = []
        for k, v in r.items():
            if k == "frames":
                fr = []
                for name, f in v.items():
                    fr.append(f'    {json.dumps(name)}: {{"rotation": {one_line(f["rotation"])},\n'
                              f'     "translation": {one_line(f["translation"])},\n'
                              f'     "jacobian": [\n      ' + ",\n      ".join(one_line(row) for row in f["jacobian"])
                              + "]}")
                parts.append('   "frames": {\n' + ",\n".join(fr) + "}")
            elif k == "mass_matrix":
                parts.append('   "mass_matrix": [\n    ' + ",\n    ".join(one_line(row) for row in v) + "]")
            else:
                parts.append(f"   {json.dumps(k)}: {one_line(v)}")
        blocks.append("  {\n" + ",\n".join(parts) + "}")
    lines.append(",\n".join(blocks))
    lines.append(" ]")
    lines.append("}")
    text = "\n".join(lines) + "\n"
    json.loads(text)  # the writer must produce valid JSON
    path.write_text(text)


# ------------------------------------------------------------------------------------------


def run_case(file_name: str, urdf: str, base: str, seed: int, dynamics: bool = False) -> dict:
    path = ROOT / urdf
    if base == "free":
        model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())  # root named "root_joint"
    else:
        model = pin.buildModelFromUrdf(str(path))  # mimic=False: mimic joints stay independent
    model.armature[:] = 0.0
    model.damping[:] = 0.0
    model.friction[:] = 0.0
    data = model.createData()
    table = joint_table(model)
    nq_gid = sum(j["nq"] for j in table)
    perm = v_permutation(table, model.nv)
    body_frames = [(i, f.name) for i, f in enumerate(model.frames) if f.type == pin.FrameType.BODY]
    names = [n for _, n in body_frames]
    if len(set(names)) != len(names):
        raise SystemExit(f"{urdf}: duplicate link names")

    notes = list(COMMON_NOTES)
    mimic = [j.get("name") for j in _joints_with_mimic(path)]
    if mimic:
        notes.append(f"Mimic joints ({', '.join(mimic)}) are independent joints here (Pinocchio's default, "
                     "mimic=False): each has its own q and v.")

    rng = np.random.default_rng(seed)
    if dynamics:
        for j in table:
            if j["kind"] != "free":
                j["armature"] = rng.uniform(*ARMATURE)
                j["damping"] = rng.uniform(*DAMPING)
                model.armature[j["v_index"]] = j["armature"]
                model.damping[j["v_index"]] = j["damping"]
        notes.remove(RIGID_NOTE)
        notes.append("Friction is zero (URDF <dynamics> ignored). Each joint's 'armature' (I_a, Pinocchio's model.armature) and 'damping' (viscosity nu_a) are "
                     "set; each state's 'fext' is a wrench [n; f] on the body of each entry of 'joints', in that "
                     "order, in the body's frame. rnea, nle and aba include I_a, nu_a v and fext (Pinocchio's rnea "
                     "and aba with fext; nu_a v added to rnea and nle and taken from tau before aba by hand); "
                     "gravity has none of them; nle: b(q, v) = rnea(q, v, 0) without fext, viscosity included. No "
                     "frames: the kinematics are those of the rigid-body fixtures.")
    checks = dict.fromkeys(["aba_of_rnea", "crba_vs_rnea", "aba_vs_crba", "nle_vs_rnea", "jacobian_vs_velocity",
                            "kinetic_energy", "angle_round_trip", "free_joint_velocity"], 0.0)
    states, results = [], []
    for _ in range(N_STATES):
        q, v, a, tau = random_state(model, table, rng, nq_gid)
        state = {"q": q, "v": v, "a": a, "tau": tau}
        wrenches = None
        if dynamics:
            wrenches = rng.uniform(-WRENCH, WRENCH, (len(table), 6))
            state["fext"] = wrenches
        states.append(state)
        result = evaluate(model, data, table, perm, body_frames, q, v, a, tau, checks, wrenches)
        if dynamics:
            del result["frames"]  # kinematics: the same as the rigid-body fixture's
        results.append(result)

    file_order = file_depth_first_order(path)
    if sorted(file_order) != sorted(j["name"] for j in table if j["kind"] != "free"):
        raise SystemExit(f"{urdf}: the URDF's movable joints differ from Pinocchio's")
    header = {"urdf": urdf, "base": base, "generator": f"pinocchio {pin.__version__}", "notes": notes,
              "gravity": [float(x) for x in model.gravity.linear], "nq": nq_gid, "nv": model.nv,
              "seed": seed, "file_depth_first_order": file_order}
    keys = ("name", "kind", "q_index", "nq", "v_index", "nv") + (("armature", "damping") if dynamics else ())
    joints = [{k: j.get(k, 0.0) for k in keys} for j in table]
    out = OUT / file_name
    write_fixture(out, header, joints, states, results)

    worst = max(checks.values())
    status = "ok" if worst < 1e-9 else "FAILED"
    print(f"{file_name:<26} {urdf:<28} {base:<5} nq={nq_gid:<3} nv={model.nv:<3} joints={len(table):<3} "
          f"links={len(body_frames):<3} {out.stat().st_size / 1024:7.1f} KiB  self-check {status}")
    for k, val in checks.items():
        print(f"    {k:<22} max |err| = {val:.2e}")
    return {"ok": worst < 1e-9}


def _joints_with_mimic(path: Path):
    """Movable joints with a <mimic> (a <mimic> on a fixed joint means nothing)."""
    return [j for j in ET.parse(path).getroot().findall("joint")
            if j.find("mimic") is not None and j.get("type") != "fixed"]


def file_depth_first_order(path: Path) -> list[str]:
    """Movable joints depth-first from the root link, each link's children in file order (gid's order)."""
    robot = ET.parse(path).getroot()
    joints = robot.findall("joint")  # direct children only (not <gazebo>/<transmission> references)
    children: dict[str, list] = {}
    for j in joints:
        children.setdefault(j.find("parent").get("link"), []).append(j)
    roots = {lk.get("name") for lk in robot.findall("link")} - {j.find("child").get("link") for j in joints}
    if len(roots) != 1:
        raise SystemExit(f"{path}: expected one root link, found {sorted(roots)}")
    order: list[str] = []

    def visit(link: str) -> None:
        for j in children.get(link, []):
            if j.get("type") != "fixed":
                order.append(j.get("name"))
            visit(j.find("child").get("link"))

    visit(roots.pop())
    return order


def main() -> int:
    if pin.__version__ != "4.1.0":
        print(f"warning: Pinocchio {pin.__version__}; the committed fixtures were made with 4.1.0", file=sys.stderr)
    OUT.mkdir(parents=True, exist_ok=True)
    only = set(sys.argv[1:])  # fixture file names to regenerate; none: all
    cases = [(c, False) for c in CASES] + [(c, True) for c in DYNAMICS_CASES]
    unknown = only - {c[0] for c, _ in cases}
    if unknown:
        raise SystemExit(f"unknown fixture(s) {sorted(unknown)}; known: {[c[0] for c, _ in cases]}")
    ok = all([run_case(*c, dynamics=d)["ok"] for c, d in cases if not only or c[0] in only])
    print("all self-checks passed" if ok else "SELF-CHECK FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
