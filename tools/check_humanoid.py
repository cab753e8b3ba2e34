#!/usr/bin/env python3
"""Check robots/humanoid38.urdf with Pinocchio, independently of tools/make_humanoid.py's own sums.

    /work/pyenv/bin/python tools/check_humanoid.py      # any venv with `pip install pin==4.1.0`

Loads the URDF with a free-flyer root and prints: nq/nv, the joint orders (file and Pinocchio's),
the total mass, the height from the collision geometry at the zero posture, where the sole
frames are, whether the centre of mass lies over the support polygon of the two soles, the
closest pair of collision shapes on links not joined by one joint, and static gravity torques in
demanding postures against the URDF's effort limits. Exit status 1 on a failed check.
"""

from __future__ import annotations

import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parent.parent
URDF = ROOT / "robots" / "humanoid38.urdf"


def shape_z_extent(geom_obj, placement: pin.SE3) -> tuple[float, float]:
    """Lowest and highest world z of a primitive collision shape (box or cylinder)."""
    g = geom_obj.geometry
    r, c = placement.rotation, placement.translation
    name = type(g).__name__
    if name == "Box":
        ext = np.abs(r[2, :]) @ np.asarray(g.halfSide)
    elif name == "Cylinder":
        az = abs(r[2, 2])
        ext = g.halfLength * az + g.radius * np.sqrt(max(0.0, 1.0 - az * az))
    else:
        raise SystemExit(f"{URDF}: {geom_obj.name}: unexpected collision shape {name} (boxes and cylinders only)")
    return c[2] - ext, c[2] + ext


def check(ok: bool, cond, what: str) -> bool:
    if not cond:
        print(f"check failed: {what}")
    return ok and bool(cond)


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise hull of 2-D points (Andrew's monotone chain)."""
    pts = sorted(map(tuple, points))

    def turn(o, a, b) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    def half(seq):
        out = []
        for p in seq:
            while len(out) >= 2 and turn(out[-2], out[-1], p) <= 0:
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(reversed(pts))
    return np.array(lower[:-1] + upper[:-1])


def hull_margin(hull: np.ndarray, p: np.ndarray) -> float:
    """Signed distance of p inside a counter-clockwise convex polygon (negative: outside)."""
    margin = np.inf
    for a, b in zip(hull, np.roll(hull, -1, axis=0)):
        edge = b - a
        normal = np.array([-edge[1], edge[0]]) / np.linalg.norm(edge)  # inward for a CCW polygon
        margin = min(margin, float(normal @ (p - a)))
    return margin


def gravity_torques(model, data, q) -> np.ndarray:
    """Joint torques holding posture q against gravity with the pelvis held (free-flyer rows dropped)."""
    return pin.computeGeneralizedGravity(model, data, q)[6:]


def main() -> int:
    ok = True
    model = pin.buildModelFromUrdf(str(URDF), pin.JointModelFreeFlyer())
    data = model.createData()
    print(f"free flyer: nq = {model.nq}, nv = {model.nv}, joints = {model.njoints - 2} revolute + root_joint")
    ok = check(ok, (model.nq, model.nv) == (39, 38), "nq 39 / nv 38")
    ok = check(ok, all(model.joints[j].shortname().startswith("JointModelR") for j in range(2, model.njoints)),
               "all joints revolute")

    file_order = [j.get("name") for j in ET.parse(URDF).getroot().findall("joint") if j.get("type") != "fixed"]
    print("joint order, URDF file:", " ".join(file_order))
    same = file_order == list(model.names[2:])
    print(f"Pinocchio's order (siblings sorted by joint name) {'is the same' if same else 'differs: ' + ' '.join(model.names[2:])}")
    ok = check(ok, same, "file order = Pinocchio order")

    mass = pin.computeTotalMass(model)
    print(f"total mass {mass:.3f} kg")
    ok = check(ok, 85.0 < mass < 95.0, "mass ~90 kg")

    # Zero posture with the pelvis at the origin: find the ground from the collision geometry.
    q0 = pin.neutral(model)
    pin.framesForwardKinematics(model, data, q0)
    geom = pin.buildGeomFromUrdf(model, str(URDF), pin.GeometryType.COLLISION)
    gdata = geom.createData()
    pin.updateGeometryPlacements(model, data, geom, gdata, q0)
    lows, highs = zip(*(shape_z_extent(o, gdata.oMg[i]) for i, o in enumerate(geom.geometryObjects)))
    ground = min(lows)
    height = max(highs) - ground
    print(f"ground at z = {ground:.4f} m below the pelvis origin; height {height:.4f} m")
    ok = check(ok, 1.6 <= height <= 1.75, "height 1.6 ... 1.75 m")

    # Sole frames: on the ground, z up, at the centre of the foot box's bottom face.
    corners = []
    for side in ("left", "right"):
        sole = data.oMf[model.getFrameId(f"{side}_sole")]
        foot = [o for o in geom.geometryObjects if o.parentFrame == model.getFrameId(f"leg_{side}_6_link")]
        ok = check(ok, len(foot) == 1 and type(foot[0].geometry).__name__ == "Box", f"{side} foot: one box")
        box = foot[0]
        placement = gdata.oMg[geom.getGeometryId(box.name)]
        hx, hy, hz = box.geometry.halfSide
        bottom_centre = placement.act(np.array([0.0, 0.0, -hz]))
        print(f"{side}_sole at (x, y, height) {np.round(sole.translation - [0, 0, ground], 4)} m; "
              f"foot box {2 * hx:.3f} x {2 * hy:.3f} m")
        ok = check(ok, abs(sole.translation[2] - ground) < 1e-12, f"{side}_sole on the ground")
        ok = check(ok, np.allclose(sole.rotation, np.eye(3)), f"{side}_sole z up")
        ok = check(ok, np.allclose(sole.translation, bottom_centre), f"{side}_sole at the sole centre")
        for sx in (-1, 1):
            for sy in (-1, 1):
                corners.append(placement.act(np.array([sx * hx, sy * hy, -hz]))[:2])
        tool = data.oMf[model.getFrameId(f"{side}_hand_tool")]
        ok = check(ok, np.allclose(tool.rotation[:, 2], [0, 0, -1]), f"{side}_hand_tool z down at q = 0")

    com = pin.centerOfMass(model, data, q0)
    hull = convex_hull(np.array(corners))
    margin = hull_margin(hull, com[:2])
    print(f"CoM at the zero posture: {np.round(com[:2], 4)} m (x, y from the pelvis origin), {com[2] - ground:.4f} m "
          f"above the ground; inside the support polygon of the two soles by {margin:.3f} m")
    ok = check(ok, margin > 0.03, "CoM over the support polygon with a 3 cm margin")

    # No self-collision at the zero posture: every pair of shapes on links not joined by one joint.
    geom.addAllCollisionPairs()
    pairs = []
    for cp in geom.collisionPairs:
        ja, jb = geom.geometryObjects[cp.first].parentJoint, geom.geometryObjects[cp.second].parentJoint
        if ja != jb and model.parents[ja] != jb and model.parents[jb] != ja:
            pairs.append(cp)
    geom.removeAllCollisionPairs()
    for cp in pairs:
        geom.addCollisionPair(cp)
    gdata = geom.createData()
    pin.computeDistances(model, data, geom, gdata, q0)
    dist, a, b = min((gdata.distanceResults[k].min_distance, geom.geometryObjects[cp.first].name,
                      geom.geometryObjects[cp.second].name) for k, cp in enumerate(geom.collisionPairs))
    print(f"self-collision at the zero posture: closest non-adjacent shapes {a} / {b}, {dist * 1000:.1f} mm apart "
          f"({len(pairs)} pairs)")
    ok = check(ok, dist > 0.0, "no self-collision at q = 0")

    # Effort limits against static gravity torques (pelvis held, gravity -z).
    effort = model.effortLimit[6:]
    names = list(model.names[2:])

    def posture(**angles) -> np.ndarray:
        q = q0.copy()
        for name, val in angles.items():
            q[model.idx_qs[model.getJointId(name)]] = val
        return q

    cases = {
        "both arms straight forward": posture(arm_left_1_joint=-np.pi / 2, arm_right_1_joint=-np.pi / 2),
        "torso pitched 0.8 rad, arms forward": posture(torso_2_joint=0.8, arm_left_1_joint=-np.pi / 2 - 0.8,
                                                       arm_right_1_joint=-np.pi / 2 - 0.8),
        "forearms horizontal": posture(arm_left_4_joint=-np.pi / 2, arm_right_4_joint=-np.pi / 2),
        "head tilted down": posture(head_2_joint=0.8),
    }
    for label, q in cases.items():
        tau = np.abs(gravity_torques(model, data, q))
        k = int(np.argmax(tau / effort))
        print(f"gravity torque, {label}: worst {names[k]} {tau[k]:.1f} N m of {effort[k]:.0f} ({tau[k] / effort[k]:.0%})")
        ok = check(ok, np.all(tau < 0.6 * effort), f"{label}: gravity under 60% of the effort limit")
    # Deep squat on one leg: the supporting leg's knee holds the whole robot (sole on the ground,
    # pelvis free): the knee torque is the weight times the horizontal distance from the knee to
    # the CoM; compared with the knee's limit.
    q = posture(leg_left_3_joint=-1.0, leg_left_4_joint=2.0, leg_left_5_joint=-1.0)
    pin.framesForwardKinematics(model, data, q)
    com = pin.centerOfMass(model, data, q)
    knee = data.oMi[model.getJointId("leg_left_4_joint")].translation
    tau_knee = mass * 9.81 * abs(com[0] - knee[0])
    lim = effort[names.index("leg_left_4_joint")]
    print(f"one-leg squat (hip -1, knee 2, ankle -1 rad): knee holds {tau_knee:.0f} N m of {lim:.0f}")
    ok = check(ok, tau_knee < lim, "one-leg squat within the knee limit")

    print("all checks passed" if ok else "CHECK FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
