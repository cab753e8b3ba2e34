#!/usr/bin/env python3
"""Generate robots/mobile21.urdf, the 21-DOF two-armed two-wheeled robot of the paper (section V-B).

Every dimension and mass of the robot is in the parameter table at the top of this file; edit it
there and rerun:

    python3 tools/make_robot.py            # writes robots/mobile21.urdf, prints the mass table

Needs Python >= 3.11 and numpy. The actuator classes (which joints are IJUs, effort and velocity
limits) are read from robots/mobile21.toml, so each fact lives in exactly one place: geometry and
masses here, actuator data there. The script checks that the wheel radius and half track in the
TOML equal the geometry here and that every movable joint has an actuator.

How the inertial parameters are estimated (a CAD-like estimate from the link geometry)
-------------------------------------------------------------------------------------
Each link is a list of parts, each part a primitive with a pose in the link frame:
  * structural shells: hollow boxes/tubes of aluminium (2700 kg/m^3) or ABS (1050 kg/m^3) with a
    wall thickness; their mass and inertia are exact for the hollow solid (outer solid minus
    inner solid of the same density);
  * lumped components of known mass (an IJU module: frameless BLDC motor + Harmonic Drive gear +
    torque transducer + encoder in an aluminium housing; battery; PCs; cameras; control boards)
    as solid cylinders/boxes of uniform density with that mass and the component's envelope.
The link's mass, centre of mass and inertia about the centre of mass are the sum of the parts,
with the parallel-axis theorem. An actuator's housing belongs to the link that carries its stator
(the joint's parent link); its output flange drives the child link.
"""

from __future__ import annotations

import math
import sys
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
URDF_OUT = ROOT / "robots" / "mobile21.urdf"
TOML_IN = ROOT / "robots" / "mobile21.toml"

# =============================================================================================
# Parameter table (SI units: m, kg). Frames: x forward, y left, z up at the zero posture.
# =============================================================================================

# Materials [kg/m^3].
ALU = 2700.0
ABS = 1050.0
RUBBER = 1200.0

# --- Mobile base ------------------------------------------------------------------------------
# base_link origin: on the wheel axle, midway between the wheels, at the axle height R above the
# ground (so the wheel-equivalent joint of eq. 8 rotates about base z through this point and
# translates along base x).
WHEEL_RADIUS = 0.07  # R of eq. 9
WHEEL_HALF_TRACK = 0.12  # W of eq. 9: half the distance between the wheel mid-planes
WHEEL_WIDTH = 0.03
WHEEL_HUB_RADIUS = 0.055  # rubber tyre from hub radius to R
WHEEL_HUB_THICKNESS = 0.008  # aluminium hub disc

BASE_BOX_X = (-0.18, 0.18)  # chassis envelope in base_link coordinates
BASE_BOX_Y = (-0.10, 0.10)  # wheels sit just outside (|y| from W - w/2 = 0.105)
BASE_BOX_Z = (-0.04, 0.15)  # 3 cm ground clearance
BASE_SHELL_T = 0.002  # aluminium chassis skin
BASE_PLATE_T = 0.006  # aluminium floor plate carrying the components

CASTER_RADIUS = 0.02  # passive ball casters on the centre line
CASTER_X = (0.15, -0.15)  # front, rear
CASTER_MASS = 0.05  # ball + housing

# Lumped components in the base: (name, mass, size xyz, centre xyz).
BASE_COMPONENTS = [
    ("battery (Li-ion 24 V 10 Ah)", 2.5, (0.15, 0.10, 0.07), (-0.10, 0.0, 0.0)),
    ("main controller PC (Core 2 Duo, RTAI)", 0.8, (0.15, 0.15, 0.04), (0.10, 0.0, 0.0)),
    ("cognitive-processing PC", 0.8, (0.15, 0.15, 0.04), (0.10, 0.0, 0.05)),
    ("power electronics, motor drivers, wiring", 1.0, (0.30, 0.18, 0.03), (0.0, 0.0, 0.10)),
]
# Wheel drive units (brushless motor + 10:1 planetary, "small reduction ratio", paper V-B):
# solid cylinders along y next to each wheel.
WHEEL_DRIVE_MASS = 0.5
WHEEL_DRIVE_SIZE = (0.022, 0.08)  # radius, length
WHEEL_DRIVE_Y = 0.055
# Waist drive (frameless motor + a 50:1 low-friction reduction, no IJU), stator in the base top.
WAIST_DRIVE_MASS = 0.9
WAIST_DRIVE_SIZE = (0.035, 0.09)
WAIST_Z = 0.16  # waist pitch axis above the axle (world height R + 0.16 = 0.23 m)

# --- Upper body -----------------------------------------------------------------------------
TORSO_BOX = ((-0.08, 0.08), (-0.11, 0.11), (0.01, 0.25))  # in torso frame (waist axis)
TORSO_SHELL_T = 0.002  # ABS cover
TORSO_FRAME_MASS = 0.5  # aluminium inner frame, modelled as a thin plate in the mid-plane
TORSO_BOARDS = 0.3  # control boards (each drives two joints, paper V-B) in the torso
SHOULDER_Y = 0.175  # shoulder centre (all three shoulder axes meet there) at y = +-0.175
SHOULDER_Z = 0.21  # above the waist axis: world height 0.44 m
NECK_Z = 0.26  # neck yaw axis above the waist axis
NECK_LENGTH = 0.05  # neck yaw -> neck pitch
NECK_BRACKET = 0.08
HEAD_BOX = ((-0.05, 0.07), (-0.08, 0.08), (-0.01, 0.13))  # head frame at the neck pitch axis
HEAD_SHELL_T = 0.002  # ABS
HEAD_COMPONENTS = [
    ("stereo camera pair", 0.25, (0.03, 0.12, 0.03), (0.05, 0.0, 0.06)),
    ("omnidirectional camera", 0.20, (0.05, 0.05, 0.05), (0.0, 0.0, 0.09)),
    ("head frame and neck bracket", 0.10, (0.08, 0.12, 0.01), (0.0, 0.0, 0.0)),
]
HEAD_CAMERA_XYZ = (0.07, 0.0, 0.06)  # head_camera frame on the front face, axes as the head's

# --- Arm (left arm; the right arm is its mirror image in the x-z plane) ---------------------
UPPER_ARM_YAW_OFFSET = 0.04  # shoulder centre -> shoulder yaw joint origin (along the yaw axis)
UPPER_ARM_LENGTH = 0.14  # shoulder centre -> elbow pitch axis
ELBOW_YAW_OFFSET = 0.03  # elbow pitch axis -> elbow yaw joint origin (along the yaw axis)
FOREARM_LENGTH = 0.13  # elbow pitch axis -> wrist centre (roll and pitch axes meet there)
HAND_SIZE = (0.06, 0.03, 0.07)  # x (width), y (thickness), z (length)
HAND_TOP = 0.018  # hand box from z = -0.018 to -0.088 below the wrist centre (clears the wrist drive)
PALM_DEPTH = 0.05  # palm centre below the wrist centre (reach 0.14 + 0.13 + 0.05 = 0.32 m)
FINGER_SIZE = (0.05, 0.012, 0.05)
FINGER_MASS = 0.065  # aluminium plate
GRIPPER_STROKE = 0.08  # finger-to-palm opening
ARM_TUBE_T = 0.0015  # aluminium tube walls
UPPER_ARM_TUBE_R = 0.03
FOREARM_TUBE_R = 0.025
BRACKET_MASS = {"shoulder_link": 0.08, "upper_arm_roll": 0.06, "elbow_link": 0.05, "wrist_link": 0.03}
ARM_BOARD_MASS = 0.08  # one control board in the upper arm, one in the forearm
HAND_COMPONENTS = [
    ("palm frame (aluminium)", 0.12, (0.06, 0.03, 0.07), (0.0, 0.0, -0.05)),
    ("6-axis F/T sensor in the wrist (paper V-B)", 0.10, (0.04, 0.04, 0.015), (0.0, 0.0, -0.0225)),
    ("gripper motor + lead screw", 0.08, (0.02, 0.02, 0.05), (0.0, 0.0, -0.05)),
]

# Actuator modules: mass and envelope (radius, length) of each actuator class named in
# robots/mobile21.toml. IJU = frameless BLDC + Harmonic Drive + torque transducer + encoder.
MODULES = {
    "iju_large": (0.40, 0.025, 0.065),  # CSF-14 class
    "iju_medium": (0.25, 0.020, 0.055),  # CSF-11 class
    "iju_small": (0.15, 0.017, 0.050),  # CSF-8 class
}

# Joint ranges [rad] (or [m] for the gripper). Zero posture: upper body upright, head level,
# arms hanging straight down beside the torso with the palms facing inward (the left palm
# normal points to -y, towards the right hand). Signs are the right-hand rule about the axis:
# positive waist/neck/shoulder/elbow pitch moves forward-pointing parts down, i.e. leans the
# torso forward, tilts the head down, and swings a hanging arm backward; so raising an arm to
# the front is NEGATIVE shoulder pitch and bending the elbow is NEGATIVE elbow pitch (reaching
# forward with both arms is shoulder_pitch = -pi/2). Left arm: positive roll = abduction.
RANGES = {
    "waist_pitch": (-0.35, 1.2),
    "neck_yaw": (-1.6, 1.6),
    "neck_pitch": (-0.6, 0.9),
    "shoulder_pitch": (-3.1, 1.0),
    "shoulder_roll": (-0.35, 1.8),  # left arm; right arm mirrored: (-1.8, 0.35)
    "shoulder_yaw": (-1.6, 1.6),  # left; right mirrored
    "elbow_pitch": (-2.5, 0.0),
    "elbow_yaw": (-2.0, 2.0),  # left; right mirrored
    "wrist_roll": (-1.5, 1.5),  # left; right mirrored
    "wrist_pitch": (-1.2, 1.2),
    "gripper": (0.0, GRIPPER_STROKE),
}


# =============================================================================================
# Rigid-body parts (mass, centre, inertia about the centre, all in link coordinates)
# =============================================================================================


@dataclass
class Part:
    label: str
    mass: float
    com: np.ndarray
    inertia: np.ndarray  # about com, link axes


def _axis_rot(axis: str) -> np.ndarray:
    """Rotation taking a primitive's own z axis to link axis x, y or z."""
    if axis == "z":
        return np.eye(3)
    if axis == "y":
        return rot_rpy(math.pi / 2, 0.0, 0.0)
    if axis == "x":
        return rot_rpy(0.0, math.pi / 2, 0.0)
    raise ValueError(axis)


def rot_rpy(r: float, p: float, y: float) -> np.ndarray:
    """URDF fixed-axis roll-pitch-yaw: R = Rz(y) Ry(p) Rx(r)."""
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def solid_box(label, mass, size, centre) -> Part:
    a, b, c = size
    inertia = mass / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    return Part(label, mass, np.array(centre, float), inertia)


def solid_cyl(label, mass, radius, length, axis, centre) -> Part:
    i_ax = 0.5 * mass * radius**2
    i_perp = mass * (3 * radius**2 + length**2) / 12.0
    r = _axis_rot(axis)
    inertia = r @ np.diag([i_perp, i_perp, i_ax]) @ r.T
    return Part(label, mass, np.array(centre, float), inertia)


def hollow_box(label, density, size, thickness, centre) -> Part:
    """Closed thin-walled box: outer solid minus inner solid."""
    outer = np.array(size, float)
    inner = outer - 2 * thickness
    m_o, m_i = density * outer.prod(), density * inner.prod()
    po = solid_box("", m_o, outer, centre)
    pi = solid_box("", m_i, inner, centre)
    return Part(label, m_o - m_i, po.com, po.inertia - pi.inertia)


def tube(label, density, radius, length, thickness, axis, centre) -> Part:
    """Open aluminium tube: outer cylinder minus bore."""
    m_o = density * math.pi * radius**2 * length
    m_i = density * math.pi * (radius - thickness) ** 2 * length
    po = solid_cyl("", m_o, radius, length, axis, centre)
    pi = solid_cyl("", m_i, radius - thickness, length, axis, centre)
    return Part(label, m_o - m_i, po.com, po.inertia - pi.inertia)


def ring(label, density, r_out, r_in, width, axis, centre) -> Part:
    m_o = density * math.pi * r_out**2 * width
    m_i = density * math.pi * r_in**2 * width
    po = solid_cyl("", m_o, r_out, width, axis, centre)
    pi = solid_cyl("", m_i, r_in, width, axis, centre)
    return Part(label, m_o - m_i, po.com, po.inertia - pi.inertia)


def combine(parts: list[Part]) -> tuple[float, np.ndarray, np.ndarray]:
    """Total mass, centre of mass and inertia about it (parallel-axis theorem)."""
    m = sum(p.mass for p in parts)
    c = sum(p.mass * p.com for p in parts) / m
    inertia = np.zeros((3, 3))
    for p in parts:
        d = p.com - c
        inertia += p.inertia + p.mass * (d @ d * np.eye(3) - np.outer(d, d))
    return m, c, inertia


# =============================================================================================
# Robot description
# =============================================================================================


@dataclass
class Geom:
    kind: str  # box | cylinder | sphere
    dims: tuple  # box: size xyz; cylinder: (radius, length); sphere: (radius,)
    xyz: tuple = (0.0, 0.0, 0.0)
    rpy: tuple = (0.0, 0.0, 0.0)


@dataclass
class Link:
    name: str
    parts: list = field(default_factory=list)  # empty: massless frame
    geoms: list = field(default_factory=list)
    comment: str = ""


@dataclass
class Joint:
    name: str
    kind: str
    parent: str
    child: str
    xyz: tuple
    rpy: tuple = (0.0, 0.0, 0.0)
    axis: tuple | None = None
    limits: tuple | None = None  # (lower, upper) or None for continuous/fixed
    comment: str = ""


def cyl_geom(radius, length, axis, xyz) -> Geom:
    rpy = {"z": (0.0, 0.0, 0.0), "y": (math.pi / 2, 0.0, 0.0), "x": (0.0, math.pi / 2, 0.0)}[axis]
    return Geom("cylinder", (radius, length), xyz, rpy)


def box_from_bounds(bx, by, bz):
    size = (bx[1] - bx[0], by[1] - by[0], bz[1] - bz[0])
    centre = ((bx[0] + bx[1]) / 2, (by[0] + by[1]) / 2, (bz[0] + bz[1]) / 2)
    return size, centre


def module(label, cls, axis, centre) -> Part:
    m, r, length = MODULES[cls]
    return solid_cyl(f"{label} ({cls})", m, r, length, axis, centre)


def build(actuator_of: dict[str, str]):
    """Links and joints in file order (depth-first: waist, neck, left arm, right arm, wheels, casters)."""
    links: list[Link] = []
    joints: list[Joint] = []
    R, W = WHEEL_RADIUS, WHEEL_HALF_TRACK

    # ---- base_link
    size, centre = box_from_bounds(BASE_BOX_X, BASE_BOX_Y, BASE_BOX_Z)
    parts = [hollow_box("chassis skin (aluminium)", ALU, size, BASE_SHELL_T, centre)]
    plate = (size[0] - 0.02, size[1] - 0.02, BASE_PLATE_T)
    parts.append(solid_box("floor plate (aluminium)", ALU * np.prod(plate), plate,
                           (0.0, 0.0, BASE_BOX_Z[0] + 0.005 + BASE_PLATE_T / 2)))
    for label, m, sz, c in BASE_COMPONENTS:
        parts.append(solid_box(label, m, sz, c))
    for s in (1, -1):
        parts.append(solid_cyl("wheel drive unit", WHEEL_DRIVE_MASS, *WHEEL_DRIVE_SIZE, "y",
                               (0.0, s * WHEEL_DRIVE_Y, 0.0)))
    parts.append(solid_cyl("waist drive (50:1)", WAIST_DRIVE_MASS, *WAIST_DRIVE_SIZE, "y",
                           (0.0, 0.0, WAIST_Z - 0.03)))
    links.append(Link("base_link", parts, [Geom("box", size, centre)],
                      "mobile base: origin on the wheel axle midway between the wheels, x forward, z up"))

    # ---- waist / torso
    joints.append(Joint("waist_pitch", "revolute", "base_link", "torso", (0.0, 0.0, WAIST_Z),
                        axis=(0, 1, 0), limits=RANGES["waist_pitch"]))
    size, centre = box_from_bounds(*TORSO_BOX)
    parts = [hollow_box("torso cover (ABS)", ABS, size, TORSO_SHELL_T, centre),
             solid_box("torso inner frame (aluminium)", TORSO_FRAME_MASS, (0.005, size[1] - 0.01, size[2] - 0.01), centre),
             solid_box("control boards", TORSO_BOARDS, (0.02, 0.15, 0.15), (-0.05, 0.0, 0.12))]
    for s in (1, -1):
        side = "l" if s > 0 else "r"
        # Shoulder pitch module coaxial with the pitch axis, inside the torso side wall.
        parts.append(module(f"{side}_shoulder_pitch drive", actuator_of[f"{side}_shoulder_pitch"], "y",
                            (0.0, s * (SHOULDER_Y - 0.05), SHOULDER_Z)))
    parts.append(module("neck_yaw drive", actuator_of["neck_yaw"], "z", (0.0, 0.0, NECK_Z - 0.03)))
    links.append(Link("torso", parts, [Geom("box", size, centre)], "torso: origin on the waist pitch axis"))

    # ---- neck / head
    joints.append(Joint("neck_yaw", "revolute", "torso", "neck", (0.0, 0.0, NECK_Z),
                        axis=(0, 0, 1), limits=RANGES["neck_yaw"]))
    parts = [solid_box("neck bracket", NECK_BRACKET, (0.04, 0.05, 0.04), (0.0, 0.0, 0.02)),
             module("neck_pitch drive", actuator_of["neck_pitch"], "y", (0.0, 0.0, NECK_LENGTH))]
    links.append(Link("neck", parts, [cyl_geom(0.025, NECK_LENGTH, "z", (0.0, 0.0, NECK_LENGTH / 2))]))
    joints.append(Joint("neck_pitch", "revolute", "neck", "head", (0.0, 0.0, NECK_LENGTH),
                        axis=(0, 1, 0), limits=RANGES["neck_pitch"]))
    size, centre = box_from_bounds(*HEAD_BOX)
    parts = [hollow_box("head shell (ABS)", ABS, size, HEAD_SHELL_T, centre)]
    for label, m, sz, c in HEAD_COMPONENTS:
        parts.append(solid_box(label, m, sz, c))
    links.append(Link("head", parts, [Geom("box", size, centre)], "head: origin on the neck pitch axis"))
    joints.append(Joint("head_camera_joint", "fixed", "head", "head_camera", HEAD_CAMERA_XYZ,
                        comment="stereo camera centre on the head's front face; axes as the head's (x forward)"))
    links.append(Link("head_camera", comment="massless frame"))

    # ---- arms
    for s, side in ((1, "l"), (-1, "r")):
        def mir(lo_hi, s=s):
            # Mirror in the x-z plane: a joint about x or z turns the other way.
            return lo_hi if s > 0 else (-lo_hi[1], -lo_hi[0])

        p = side + "_"
        joints.append(Joint(p + "shoulder_pitch", "revolute", "torso", p + "shoulder_link",
                            (0.0, s * SHOULDER_Y, SHOULDER_Z), axis=(0, 1, 0), limits=RANGES["shoulder_pitch"],
                            comment="shoulder centre: pitch, roll and yaw axes meet here"))
        parts = [solid_box("bracket", BRACKET_MASS["shoulder_link"], (0.04, 0.04, 0.04), (0.0, 0.0, 0.0)),
                 module("shoulder_roll drive", actuator_of[p + "shoulder_roll"], "x", (-0.035, 0.0, 0.0))]
        links.append(Link(p + "shoulder_link", parts, [cyl_geom(0.025, 0.065, "x", (-0.035, 0.0, 0.0))]))

        joints.append(Joint(p + "shoulder_roll", "revolute", p + "shoulder_link", p + "upper_arm_roll",
                            (0.0, 0.0, 0.0), axis=(1, 0, 0), limits=mir(RANGES["shoulder_roll"])))
        parts = [solid_box("bracket", BRACKET_MASS["upper_arm_roll"], (0.04, 0.04, 0.02), (0.0, 0.0, -0.01)),
                 module("shoulder_yaw drive", actuator_of[p + "shoulder_yaw"], "z", (0.0, 0.0, -0.035))]
        links.append(Link(p + "upper_arm_roll", parts, [cyl_geom(0.022, 0.05, "z", (0.0, 0.0, -0.03))]))

        # Yaw joint origin placed along its own axis: the three shoulder axes still meet.
        joints.append(Joint(p + "shoulder_yaw", "revolute", p + "upper_arm_roll", p + "upper_arm",
                            (0.0, 0.0, -UPPER_ARM_YAW_OFFSET), axis=(0, 0, 1), limits=mir(RANGES["shoulder_yaw"])))
        ua = UPPER_ARM_LENGTH - UPPER_ARM_YAW_OFFSET
        parts = [tube("upper arm tube (aluminium)", ALU, UPPER_ARM_TUBE_R, ua - 0.02, ARM_TUBE_T, "z",
                      (0.0, 0.0, -(ua - 0.02) / 2)),
                 solid_box("control board", ARM_BOARD_MASS, (0.03, 0.005, 0.06), (-0.02, 0.0, -0.04)),
                 module("elbow_pitch drive", actuator_of[p + "elbow_pitch"], "y", (0.0, 0.0, -ua))]
        links.append(Link(p + "upper_arm", parts,
                          [cyl_geom(UPPER_ARM_TUBE_R, ua - 0.02, "z", (0.0, 0.0, -(ua - 0.02) / 2)),
                           cyl_geom(0.025, 0.065, "y", (0.0, 0.0, -ua))]))

        joints.append(Joint(p + "elbow_pitch", "revolute", p + "upper_arm", p + "elbow_link",
                            (0.0, 0.0, -ua), axis=(0, 1, 0), limits=RANGES["elbow_pitch"]))
        parts = [solid_box("bracket", BRACKET_MASS["elbow_link"], (0.04, 0.04, 0.02), (0.0, 0.0, -0.01)),
                 module("elbow_yaw drive", actuator_of[p + "elbow_yaw"], "z", (0.0, 0.0, -0.025))]
        links.append(Link(p + "elbow_link", parts, [cyl_geom(0.02, 0.045, "z", (0.0, 0.0, -0.025))]))

        joints.append(Joint(p + "elbow_yaw", "revolute", p + "elbow_link", p + "forearm",
                            (0.0, 0.0, -ELBOW_YAW_OFFSET), axis=(0, 0, 1), limits=mir(RANGES["elbow_yaw"])))
        fa = FOREARM_LENGTH - ELBOW_YAW_OFFSET
        parts = [tube("forearm tube (aluminium)", ALU, FOREARM_TUBE_R, fa - 0.02, ARM_TUBE_T, "z",
                      (0.0, 0.0, -(fa - 0.02) / 2)),
                 solid_box("control board", ARM_BOARD_MASS, (0.03, 0.005, 0.05), (-0.02, 0.0, -0.035)),
                 module("wrist_roll drive", actuator_of[p + "wrist_roll"], "x", (0.0, 0.0, -fa))]
        links.append(Link(p + "forearm", parts,
                          [cyl_geom(FOREARM_TUBE_R, fa - 0.02, "z", (0.0, 0.0, -(fa - 0.02) / 2)),
                           cyl_geom(0.017, 0.05, "x", (0.0, 0.0, -fa))]))

        joints.append(Joint(p + "wrist_roll", "revolute", p + "forearm", p + "wrist_link",
                            (0.0, 0.0, -fa), axis=(1, 0, 0), limits=mir(RANGES["wrist_roll"]),
                            comment="wrist centre: roll and pitch axes meet here"))
        parts = [solid_box("bracket", BRACKET_MASS["wrist_link"], (0.03, 0.03, 0.01), (0.0, 0.0, 0.0)),
                 module("wrist_pitch drive", actuator_of[p + "wrist_pitch"], "y", (0.0, 0.0, 0.0))]
        links.append(Link(p + "wrist_link", parts, [cyl_geom(0.017, 0.05, "y", (0.0, 0.0, 0.0))]))

        joints.append(Joint(p + "wrist_pitch", "revolute", p + "wrist_link", p + "hand",
                            (0.0, 0.0, 0.0), axis=(0, 1, 0), limits=RANGES["wrist_pitch"]))
        _, hy, hz = HAND_SIZE
        parts = [solid_box(label, m, sz, c) for label, m, sz, c in HAND_COMPONENTS]
        links.append(Link(p + "hand", parts, [Geom("box", HAND_SIZE, (0.0, 0.0, -HAND_TOP - hz / 2))],
                          "hand: origin at the wrist centre; palm on the inner (-y for left, +y for right) face"))

        palm_centre = (0.0, -s * hy / 2, -PALM_DEPTH)
        joints.append(Joint(p + "gripper", "prismatic", p + "hand", p + "finger", palm_centre,
                            axis=(0, -s, 0), limits=RANGES["gripper"],
                            comment="q = finger-to-palm opening; the finger moves along the outward palm normal"))
        fy = FINGER_SIZE[1]
        links.append(Link(p + "finger", [solid_box("finger plate (aluminium)", FINGER_MASS, FINGER_SIZE,
                                                   (0.0, -s * fy / 2, 0.0))],
                          [Geom("box", FINGER_SIZE, (0.0, -s * fy / 2, 0.0))]))
        # Palm frame: z = outward palm normal (-y of the hand for the left hand, +y for the right),
        # x = hand x (forward at the zero posture). Left: y points to the wrist; right: y points to
        # the fingertips (the mirror image cannot keep both).
        joints.append(Joint(p + "palm_joint", "fixed", p + "hand", p + "palm", palm_centre,
                            rpy=(s * math.pi / 2, 0.0, 0.0),
                            comment="palm contact-point centre; z = outward palm normal"))
        links.append(Link(p + "palm", comment="massless frame at the palm contact point"))

    # ---- wheels
    for s, side in ((1, "l"), (-1, "r")):
        hub = solid_cyl("hub (aluminium)", ALU * math.pi * WHEEL_HUB_RADIUS**2 * WHEEL_HUB_THICKNESS,
                        WHEEL_HUB_RADIUS, WHEEL_HUB_THICKNESS, "y", (0.0, 0.0, 0.0))
        tyre = ring("tyre (rubber)", RUBBER, R, WHEEL_HUB_RADIUS, WHEEL_WIDTH, "y", (0.0, 0.0, 0.0))
        joints.append(Joint(f"{side}_wheel_joint", "continuous", "base_link", f"{side}_wheel", (0.0, s * W, 0.0),
                            axis=(0, 1, 0), comment="positive rotation drives the robot forward"))
        links.append(Link(f"{side}_wheel", [hub, tyre], [cyl_geom(R, WHEEL_WIDTH, "y", (0.0, 0.0, 0.0))]))

    # ---- passive ball casters (fixed; the sphere touches the ground at the zero configuration)
    for name, x in zip(("front_caster", "rear_caster"), CASTER_X):
        joints.append(Joint(name + "_joint", "fixed", "base_link", name, (x, 0.0, -(R - CASTER_RADIUS)),
                            comment="ball caster centre; contact point 'radius' below, on the ground"))
        links.append(Link(name, [solid_cyl("ball + housing", CASTER_MASS, CASTER_RADIUS, 0.03, "z", (0.0, 0.0, 0.0))],
                          [Geom("sphere", (CASTER_RADIUS,))]))
    return links, joints


# =============================================================================================
# URDF writer
# =============================================================================================


def g(x: float) -> str:
    """Number formatting: 6 significant digits, no '-0' or 1e-20."""
    if abs(x) < 1e-12:  # rounding noise of the parallel-axis sums
        return "0"
    return f"{x:.6g}"


def v3(t) -> str:
    return " ".join(g(x) for x in t)


def rpy3(t) -> str:
    """Angles (multiples of pi/2 here) in full precision: 1.5708 would tilt a wheel by 4e-6 rad."""
    return " ".join("0" if x == 0 else f"{x:.17g}" for x in t)


def geom_xml(geo: Geom) -> str:
    if geo.kind == "box":
        shape = f'<box size="{v3(geo.dims)}"/>'
    elif geo.kind == "cylinder":
        shape = f'<cylinder radius="{g(geo.dims[0])}" length="{g(geo.dims[1])}"/>'
    else:
        shape = f'<sphere radius="{g(geo.dims[0])}"/>'
    return f'<origin xyz="{v3(geo.xyz)}" rpy="{rpy3(geo.rpy)}"/><geometry>{shape}</geometry>'


def write_urdf(links, joints, actuators, actuator_of) -> str:
    # Each link is preceded by the joint that carries it, so the file reads depth-first.
    by_child = {j.child: j for j in joints}
    out = ['<?xml version="1.0"?>',
           "<!-- GENERATED by tools/make_robot.py from its parameter table and robots/mobile21.toml:",
           "     edit those and rerun `python3 tools/make_robot.py`, never this file.",
           "     mobile21: the 21-DOF two-armed two-wheeled mobile robot of Nagasaka et al. (paper V-B);",
           "     dimensions and inertias are a CAD-like estimate, see robots/README.md.",
           "     Frames: x forward, y left, z up at the zero posture (upright, arms hanging, palms inward).",
           f"     base_link origin: wheel axle centre, {WHEEL_RADIUS} m above the ground, midway between",
           f"     the wheels. Wheel radius R = {WHEEL_RADIUS} m, half track W = {WHEEL_HALF_TRACK} m (eq. 9). -->",
           '<robot name="mobile21">',
           '  <material name="shell"><color rgba="0.85 0.85 0.88 1"/></material>',
           '  <material name="dark"><color rgba="0.15 0.15 0.15 1"/></material>']
    dark = {"l_wheel", "r_wheel", "front_caster", "rear_caster", "neck", "l_wrist_link", "r_wrist_link"}
    for link in links:
        j = by_child.get(link.name)
        if j is not None:
            if j.comment:
                out.append(f"  <!-- {j.comment} -->")
            out.append(f'  <joint name="{j.name}" type="{j.kind}">')
            out.append(f'    <parent link="{j.parent}"/><child link="{j.child}"/>')
            out.append(f'    <origin xyz="{v3(j.xyz)}" rpy="{rpy3(j.rpy)}"/>')
            if j.axis is not None:
                out.append(f'    <axis xyz="{v3(j.axis)}"/>')
            if j.kind != "fixed":
                act = actuators[actuator_of[j.name]]
                lim = f'effort="{g(act["max_effort"])}" velocity="{g(act["max_velocity"])}"'
                if j.limits is not None:
                    lim = f'lower="{g(j.limits[0])}" upper="{g(j.limits[1])}" ' + lim
                out.append(f"    <limit {lim}/>")
            out.append("  </joint>")
        if link.comment:
            out.append(f"  <!-- {link.comment} -->")
        out.append(f'  <link name="{link.name}">')
        if link.parts:
            m, c, inertia = combine(link.parts)
            out.append("    <inertial>")
            out.append(f'      <origin xyz="{v3(c)}" rpy="0 0 0"/>')
            out.append(f'      <mass value="{g(m)}"/>')
            i = inertia
            out.append(f'      <inertia ixx="{g(i[0, 0])}" ixy="{g(i[0, 1])}" ixz="{g(i[0, 2])}" '
                       f'iyy="{g(i[1, 1])}" iyz="{g(i[1, 2])}" izz="{g(i[2, 2])}"/>')
            out.append("    </inertial>")
        mat = "dark" if link.name in dark else "shell"
        for geo in link.geoms:
            out.append(f'    <visual>{geom_xml(geo)}<material name="{mat}"/></visual>')
        for geo in link.geoms:
            out.append(f"    <collision>{geom_xml(geo)}</collision>")
        out.append("  </link>")
    out.append("</robot>")
    return "\n".join(out) + "\n"


# =============================================================================================
# Checks at the zero posture (independent checks with Pinocchio: tools/check_robot.py)
# =============================================================================================


def zero_posture_world(links, joints):
    """Link origin positions in the world at q = 0 (ground z = 0) and link rotations."""
    pose = {"base_link": (np.eye(3), np.array([0.0, 0.0, WHEEL_RADIUS]))}
    for j in joints:  # file order is parents first
        rp, pp = pose[j.parent]
        pose[j.child] = (rp @ rot_rpy(*j.rpy), pp + rp @ np.array(j.xyz, float))
    return pose


def geom_max_z(rot, pos, geo: Geom) -> tuple[float, float]:
    r = rot @ rot_rpy(*geo.rpy)
    c = pos + rot @ np.array(geo.xyz, float)
    if geo.kind == "box":
        half = np.abs(r) @ (np.array(geo.dims) / 2)
        return c[2] + half[2], c[2] - half[2]
    if geo.kind == "cylinder":
        rad, length = geo.dims
        az = abs(r[2, 2])
        ext = length / 2 * az + rad * math.sqrt(max(0.0, 1 - az * az))
        return c[2] + ext, c[2] - ext
    return c[2] + geo.dims[0], c[2] - geo.dims[0]


def main() -> int:
    cfg = tomllib.loads(TOML_IN.read_text())
    actuators = cfg["actuators"]
    actuator_of = {name: j["actuator"] for name, j in cfg["joints"].items()}
    for name, cls in actuator_of.items():
        if cls not in actuators:
            sys.exit(f"{TOML_IN}: joint {name}: unknown actuator class {cls!r}")
    wh = cfg["base"]
    if not (math.isclose(wh["radius"], WHEEL_RADIUS) and math.isclose(wh["half_track"], WHEEL_HALF_TRACK)):
        sys.exit(f"{TOML_IN}: [base] radius/half_track {wh['radius']}/{wh['half_track']} differ from "
                 f"tools/make_robot.py {WHEEL_RADIUS}/{WHEEL_HALF_TRACK}")

    links, joints = build(actuator_of)
    movable = [j.name for j in joints if j.kind != "fixed"]
    missing = [n for n in movable if n not in actuator_of]
    extra = [n for n in actuator_of if n not in movable]
    if missing or extra:
        sys.exit(f"{TOML_IN}: [joints] must list exactly the movable joints; missing {missing}, unknown {extra}")
    if [wh["left_joint"], wh["right_joint"]] != ["l_wheel_joint", "r_wheel_joint"]:
        sys.exit(f"{TOML_IN}: [wheels] joints must be l_wheel_joint, r_wheel_joint")

    URDF_OUT.write_text(write_urdf(links, joints, actuators, actuator_of))

    # Summary: the mass table, the height and the static check.
    pose = zero_posture_world(links, joints)
    total_m, total_c = 0.0, np.zeros(3)
    print(f"{'link':<18} {'mass kg':>8}   com in link frame [m]")
    for link in links:
        if not link.parts:
            continue
        m, c, _ = combine(link.parts)
        rot, pos = pose[link.name]
        total_m += m
        total_c += m * (pos + rot @ c)
        print(f"{link.name:<18} {m:8.3f}   {c[0]:+.3f} {c[1]:+.3f} {c[2]:+.3f}")
    total_c /= total_m
    zmax = max(geom_max_z(*pose[link.name], geo)[0] for link in links for geo in link.geoms)
    zmin = min(geom_max_z(*pose[link.name], geo)[1] for link in links for geo in link.geoms)
    print(f"total mass {total_m:.3f} kg; CoM in world at zero posture {np.round(total_c, 4)} m")
    print(f"height (max z of collision geometry) {zmax:.4f} m; lowest point {zmin:.4f} m")
    print(f"movable joints ({len(movable)}): {' '.join(movable)}")
    ok = CASTER_X[1] < total_c[0] < CASTER_X[0]
    print(f"CoM x {total_c[0]:+.4f} m within casters ({CASTER_X[1]}, {CASTER_X[0]}): {ok}")
    print(f"wrote {URDF_OUT.relative_to(ROOT)}")
    return 0 if ok and abs(zmax - 0.67) < 0.005 and abs(zmin) < 1e-9 else 1


if __name__ == "__main__":
    sys.exit(main())
