#!/usr/bin/env python3
"""Check robots/mobile21.urdf with Pinocchio, independently of tools/make_robot.py's own sums.

    /work/pyenv/bin/python tools/check_robot.py      # any venv with `pip install pin==4.1.0`

Loads the URDF with a fixed base and with a free-flyer root, prints nq/nv, the joint orders
(file order and Pinocchio's), the total mass, the height (collision geometry at the zero
posture, from the ground the wheels and casters stand on) and whether the centre of mass lies
inside the support polygon (wheel contacts and caster contacts). Exit status 1 on a failed check.
"""

from __future__ import annotations

import sys
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parent.parent
URDF = ROOT / "robots" / "mobile21.urdf"
TOML = ROOT / "robots" / "mobile21.toml"


def shape_z_extent(geom_obj, placement: pin.SE3) -> tuple[float, float]:
    """Lowest and highest world z of a primitive collision shape (box, cylinder, sphere)."""
    g = geom_obj.geometry
    r, c = placement.rotation, placement.translation
    name = type(g).__name__
    if name == "Box":
        ext = np.abs(r[2, :]) @ np.asarray(g.halfSide)
    elif name == "Cylinder":
        az = abs(r[2, 2])
        ext = g.halfLength * az + g.radius * np.sqrt(max(0.0, 1.0 - az * az))
    elif name == "Sphere":
        ext = g.radius
    else:
        raise SystemExit(f"{URDF}: {geom_obj.name}: unexpected collision shape {name} (primitives only)")
    return c[2] - ext, c[2] + ext


def check(ok: bool, cond) -> bool:
    """Accumulate a check; say which line failed."""
    if not cond:
        import inspect

        print(f"check failed: tools/check_robot.py line {inspect.currentframe().f_back.f_lineno}")
    return ok and bool(cond)


def main() -> int:
    ok = True
    cfg = tomllib.loads(TOML.read_text())
    fixed = pin.buildModelFromUrdf(str(URDF))
    free = pin.buildModelFromUrdf(str(URDF), pin.JointModelFreeFlyer())
    print(f"fixed base: nq = {fixed.nq}, nv = {fixed.nv}, movable joints = {fixed.njoints - 1}")
    print(f"free flyer: nq = {free.nq}, nv = {free.nv}")
    # Continuous wheel joints are (cos, sin) in Pinocchio: nq = nv + 2.
    ok = check(ok, fixed.nv == 21 and fixed.nq == 23 and free.nv == 27 and free.nq == 30)

    file_order = [j.get("name") for j in ET.parse(URDF).getroot().findall("joint") if j.get("type") != "fixed"]
    print("joint order, URDF file (depth-first, children in file order):")
    print("  " + " ".join(file_order))
    print("joint order, Pinocchio (depth-first, siblings sorted by joint name, as urdfdom stores them):")
    print("  " + " ".join(fixed.names[1:]))
    ok = check(ok, sorted(file_order) == sorted(fixed.names[1:]))
    ijus = [n for n, j in cfg["joints"].items() if j["iju"]]
    print(f"IJUs ({len(ijus)}): {' '.join(ijus)}")
    ok = check(ok, len(ijus) == 16)

    data = fixed.createData()
    q0 = pin.neutral(fixed)  # every joint angle zero (continuous: cos 1, sin 0)
    # Pinocchio's centerOfMass/computeTotalMass leave out the bodies welded to the world (with a
    # fixed base: base_link and the casters, kept in inertias[0]); add them back.
    moving = pin.computeTotalMass(fixed)
    com = pin.centerOfMass(fixed, data, q0)
    base = fixed.inertias[0]
    mass = moving + base.mass
    com = (moving * com + base.mass * base.lever) / mass
    print(f"total mass {mass:.3f} kg (base_link with the casters {base.mass:.3f} kg, the rest {moving:.3f} kg); "
          f"free-flyer model: {pin.computeTotalMass(free):.3f} kg")
    ok = check(ok, 15.0 < mass < 25.0 and abs(pin.computeTotalMass(free) - mass) < 1e-9)

    geom = pin.buildGeomFromUrdf(fixed, str(URDF), pin.GeometryType.COLLISION)
    gdata = geom.createData()
    pin.updateGeometryPlacements(fixed, data, geom, gdata, q0)
    lows, highs = zip(*(shape_z_extent(o, gdata.oMg[i]) for i, o in enumerate(geom.geometryObjects)))
    ground = min(lows)  # the wheels and casters rest on it
    height = max(highs) - ground
    radius = cfg["base"]["radius"]
    print(f"ground at z = {ground:.4f} m in base_link (wheel radius {radius} m); height {height:.4f} m")
    ok = check(ok, abs(ground + radius) < 1e-9 and abs(height - 0.67) < 0.005)

    # No self-collision at the zero posture: every pair of collision shapes on links that are not
    # joined by one joint (those touch by design) must be apart.
    geom.addAllCollisionPairs()
    pairs = []
    for cp in geom.collisionPairs:
        ja, jb = geom.geometryObjects[cp.first].parentJoint, geom.geometryObjects[cp.second].parentJoint
        if ja != jb and fixed.parents[ja] != jb and fixed.parents[jb] != ja:
            pairs.append(cp)
    geom.removeAllCollisionPairs()
    for cp in pairs:
        geom.addCollisionPair(cp)
    gdata = geom.createData()
    pin.computeDistances(fixed, data, geom, gdata, q0)
    dist, a, b = min((gdata.distanceResults[k].min_distance, geom.geometryObjects[cp.first].name,
                      geom.geometryObjects[cp.second].name) for k, cp in enumerate(geom.collisionPairs))
    print(f"self-collision at zero posture: closest non-adjacent shapes {a} / {b}, {dist * 1000:.1f} mm apart "
          f"({len(pairs)} pairs)")
    ok = check(ok, dist > 0.0)

    pin.framesForwardKinematics(fixed, data, q0)
    for side, normal in (("l", -1.0), ("r", 1.0)):
        z = data.oMf[fixed.getFrameId(f"{side}_palm")].rotation[:, 2]
        ok = check(ok, np.allclose(z, [0.0, normal, 0.0]))  # palm normals face each other
    contact = {}
    for name in ("l_wheel", "r_wheel", "front_caster", "rear_caster"):
        p = data.oMf[fixed.getFrameId(name)].translation
        contact[name] = np.array([p[0], p[1]])  # contact point below the wheel/ball centre
    x_rear, x_front = contact["rear_caster"][0], contact["front_caster"][0]
    w = contact["l_wheel"][1]
    # Support polygon: the diamond front caster, left wheel, rear caster, right wheel.
    x = com[0]
    half_width = w * (1 - (x / x_front if x > 0 else x / x_rear))
    inside = x_rear < x < x_front and abs(com[1]) < half_width
    print(f"CoM at zero posture (base_link frame): {np.round(com, 4)} m; height above ground "
          f"{com[2] - ground:.4f} m")
    print(f"support polygon: casters x {x_rear:+.3f} / {x_front:+.3f}, wheels y +-{w:.3f}; CoM inside: {inside} "
          f"(margin {min(x - x_rear, x_front - x):.3f} m in x, {half_width - abs(com[1]):.3f} m in y)")
    ok = check(ok, bool(inside))

    # Reaching forward with both arms (shoulder pitch -pi/2): the CoM moves forward, still inside.
    q = q0.copy()
    for side in ("l", "r"):
        q[fixed.idx_qs[fixed.getJointId(f"{side}_shoulder_pitch")]] = -np.pi / 2
    c = (moving * pin.centerOfMass(fixed, data, q) + base.mass * base.lever) / mass
    print(f"CoM with both arms reaching forward: x = {c[0]:+.4f} m")
    ok = check(ok, x_rear < c[0] < x_front)

    print("all checks passed" if ok else "CHECK FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
