#!/usr/bin/env python3
"""Generate robots/humanoid38.urdf, this project's humanoid benchmark model (TALOS-sized).

    python3 tools/make_humanoid.py         # writes robots/humanoid38.urdf, prints the mass table
    /work/pyenv/bin/python tools/check_humanoid.py   # independent checks in Pinocchio

Needs Python >= 3.11 and numpy. Every dimension, mass, range and actuator limit is in the
parameter table at the top of this file; edit it there and rerun, never the URDF.

What it is for. gid-rbd is benchmarked and cross-checked against Pinocchio on a humanoid-sized
floating-base model. PAL Robotics' TALOS (example-robot-data's talos_reduced.urdf) is the model
Pinocchio's published timings use, but its licence does not let us ship a modified copy (see
robots/THIRD_PARTY.md). humanoid38 is our own design with TALOS's size and kinematic topology:
1.73 m, about 90 kg, 32 revolute joints (torso yaw/pitch, head yaw/pitch, per arm 7 + a 1-DOF
gripper, per leg 6), nv = 38 with a free base, the same tree shape (pelvis -> legs, pelvis ->
torso -> arms and head), so the algorithms see the same sparsity. Its numbers are not TALOS's:
lengths, masses, inertias and limits are estimated below from simple geometry.

How the inertial parameters are estimated
-----------------------------------------
Each link is a list of parts, each a primitive with a pose in the link frame:
  * structure as hollow aluminium (2700 kg/m^3) boxes and tubes with a wall thickness (ABS,
    1050 kg/m^3, for the head cover); mass and inertia exact for the hollow solid (outer solid
    minus inner solid);
  * lumped components of known mass (joint drives: frameless motor + harmonic gear + encoders +
    housing; battery; computers; sensors) as uniform solid cylinders/boxes of their envelope.
A link's mass, centre of mass and inertia about it are the sum of its parts with the
parallel-axis theorem. A drive's housing belongs to the link carrying its stator (the joint's
parent link); its output flange drives the child. The collision geometry is the envelope of the
parts that matter (boxes and cylinders only, no meshes), chosen so that no two collision shapes
of links that are not joined by one joint touch at the zero posture (tools/check_humanoid.py).

Frames and the zero posture
---------------------------
World and every link frame at q = 0: x forward, y left, z up; every joint frame is parallel to
the pelvis at q = 0, so each joint axis is a base axis (the only rotated frames are the fixed
tool frames). Zero posture: standing straight on flat ground, legs straight and parallel, arms
hanging beside the body, palms facing inward, head level; the pelvis origin is PELVIS_HEIGHT
above the ground and both soles are flat on it. The right side is the mirror image of the left
(y -> -y): the same joint axes, with the ranges of roll and yaw joints mirrored and the gripper
axis flipped so that positive always closes.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
URDF_OUT = ROOT / "robots" / "humanoid38.urdf"

# =============================================================================================
# Parameter table (SI units: m, kg, rad, N m, rad/s). Frames: x forward, y left, z up at q = 0.
# =============================================================================================

ALU = 2700.0  # aluminium [kg/m^3]
ABS = 1050.0  # head cover
RUBBER = 1200.0  # sole

# --- Drive classes: (mass [kg], envelope radius [m], envelope length [m], effort [N m],
# velocity [rad/s]). Effort is the drive's peak output torque, velocity its no-load output speed
# (motor speed through the gear). Sizing from static gravity torques on this model (Pinocchio,
# tools/check_humanoid.py): both arms straight forward need 21 N m at the shoulder pitch, forearms
# horizontal 8 N m at the elbow, and a 3 kg payload at the tool frame adds 20 / 12 N m; the torso leaned
# fully forward (0.8 rad) with the arms forward needs 108 N m at the torso pitch; a deep squat on
# one leg (hip -1, knee 2, ankle -1 rad) 265 N m at the knee; standing on one leg ~80 N m at the
# hip roll. The limits leave room for acceleration and contact forces.
DRIVES = {
    "leg_xl": (3.0, 0.060, 0.13, 300.0, 6.0),  # knee, torso pitch
    "leg_l": (2.4, 0.055, 0.12, 180.0, 6.0),  # hip roll, hip pitch, ankle pitch
    "leg_m": (1.6, 0.050, 0.10, 100.0, 5.0),  # hip yaw, ankle roll, torso yaw
    "arm_l": (1.2, 0.045, 0.09, 50.0, 3.0),  # shoulder pitch, shoulder roll
    "arm_m": (0.9, 0.040, 0.08, 25.0, 4.0),  # shoulder yaw, elbow
    "arm_s": (0.5, 0.030, 0.07, 8.0, 4.0),  # wrist yaw, roll, pitch; neck yaw, pitch
    "gripper": (0.25, 0.015, 0.06, 3.0, 2.0),  # finger drive (motor + worm gear) in the hand
}

# --- Legs (left leg; the right is the mirror image) -----------------------------------------
PELVIS_HEIGHT = 1.00  # pelvis origin above the ground at the zero posture
HIP_Y = 0.09  # hip yaw axes at y = +-HIP_Y
PELVIS_TO_HIP_YAW = 0.10  # hip yaw joint origin below the pelvis origin (pelvis box bottom)
HIP_YAW_TO_HIP = 0.07  # hip yaw joint -> hip centre (hip roll and pitch axes meet there)
THIGH = 0.37  # hip centre -> knee axis
SHANK = 0.36  # knee axis -> ankle centre (ankle pitch and roll axes meet there)
ANKLE_HEIGHT = 0.10  # ankle centre above the sole
FOOT = ((-0.095, 0.145), (-0.065, 0.065), 0.03)  # foot box: x range, y range, thickness (sole up)
THIGH_TUBE = (0.060, 0.004)  # radius, wall
SHANK_TUBE = (0.050, 0.004)
LEG_BRACKET_MASS = {"hip_yaw": 0.6, "hip_roll": 0.4, "ankle_pitch": 0.3}  # aluminium brackets
THIGH_COVER_MASS = 1.6  # covers, cabling, joint boards of the thigh
SHANK_COVER_MASS = 1.0
FOOT_FT_MASS = 0.35  # 6-axis force/torque sensor in the foot
SOLE_PLATE_T = 0.012  # aluminium sole plate (the rest of FOOT thickness: rubber, sensor)
SOLE_RUBBER_T = 0.006

# --- Pelvis and torso -------------------------------------------------------------------------
PELVIS_BOX = ((-0.11, 0.11), (-0.15, 0.15), (-0.10, 0.08))  # in the pelvis frame
PELVIS_SHELL_T = 0.004
PELVIS_COMPONENTS = [  # (label, mass, size xyz, centre xyz in the pelvis frame)
    ("power distribution, leg joint boards", 1.5, (0.14, 0.20, 0.05), (-0.03, 0.0, 0.0)),
    ("IMU", 0.15, (0.05, 0.05, 0.03), (0.0, 0.0, 0.04)),
    ("cabling, harness", 0.5, (0.18, 0.24, 0.02), (0.0, 0.0, -0.07)),
]
TORSO_YAW_Z = 0.10  # torso yaw joint above the pelvis origin
TORSO_PITCH_Z = 0.05  # torso pitch axis above the torso yaw joint (world z 1.15)
TORSO_YAW_LINK_MASS = 0.8  # bracket between the waist drives
CHEST_BOX = ((-0.12, 0.12), (-0.16, 0.16), (0.04, 0.40))  # in the torso_2 frame (pitch axis)
CHEST_SHELL_T = 0.003
CHEST_COMPONENTS = [
    ("battery (Li-ion 48 V, 1.3 kWh)", 9.0, (0.12, 0.26, 0.14), (-0.04, 0.0, 0.13)),
    ("control computer", 1.5, (0.16, 0.16, 0.05), (0.03, 0.0, 0.27)),
    ("perception computer", 1.5, (0.16, 0.16, 0.05), (0.03, 0.0, 0.33)),
    ("power electronics, arm joint boards", 1.5, (0.06, 0.24, 0.12), (0.07, 0.0, 0.12)),
    ("cooling, cabling, harness", 1.0, (0.20, 0.28, 0.04), (0.0, 0.0, 0.06)),
]
SHOULDER_Y = 0.25  # shoulder centre (the three shoulder axes meet there) at y = +-0.25
SHOULDER_Z = 0.30  # above the torso pitch axis (world z 1.45)
NECK_Z = 0.41  # head yaw joint above the torso pitch axis (world z 1.56)
NECK_LENGTH = 0.06  # head yaw joint -> head pitch axis
HEAD_BOX = ((-0.08, 0.10), (-0.08, 0.08), (-0.02, 0.11))  # in the head_2 frame (pitch axis)
HEAD_SHELL_T = 0.003
HEAD_COMPONENTS = [
    ("stereo/depth camera", 0.4, (0.04, 0.14, 0.04), (0.07, 0.0, 0.05)),
    ("head electronics", 0.4, (0.08, 0.10, 0.04), (-0.02, 0.0, 0.05)),
]
NECK_BRACKET_MASS = 0.2

# --- Arm (left arm; the right is the mirror image) -------------------------------------------
SHOULDER_YAW_OFFSET = 0.14  # shoulder centre -> shoulder yaw joint (the yaw drive's flange)
UPPER_ARM = 0.27  # shoulder centre -> elbow axis
FOREARM = 0.25  # elbow axis -> wrist centre (wrist roll and pitch axes meet there)
WRIST_YAW_OFFSET = 0.17  # elbow axis -> wrist yaw joint (the wrist yaw drive's flange)
UPPER_ARM_TUBE = (0.040, 0.003)  # radius, wall
FOREARM_TUBE = (0.035, 0.003)
ARM_BRACKET_MASS = {"shoulder_pitch": 0.4, "shoulder_roll": 0.3, "wrist_yaw": 0.1, "wrist_roll": 0.05}
ARM_BOARD_MASS = 0.1  # a joint board in the upper arm and one in the forearm
ARM_COVER_MASS = (0.25, 0.2)  # covers and cabling of the upper arm and of the forearm
HAND = ((-0.04, 0.04), (-0.025, 0.025), (-0.14, -0.04))  # palm box in the arm_7 frame (wrist centre)
HAND_COMPONENTS = [
    ("wrist force/torque sensor", 0.3, (0.06, 0.06, 0.02), (0.0, 0.0, -0.03)),
    ("palm frame (aluminium)", 0.5, (0.08, 0.05, 0.10), (0.0, 0.0, -0.09)),
]
FINGER = (0.06, 0.015, 0.07)  # aluminium plate, x y z (z along the finger at q = 0)
TOOL_DEPTH = 0.16  # the *_hand_tool frame: on the hand axis, this far below the wrist centre

# --- Joint ranges (left side; right side mirrored for roll and yaw joints) ---------------------
# Signs are the right-hand rule about +axis. Pitch (axis y): positive turns forward-pointing parts
# down and hanging parts backward: it leans the torso forward, tilts the head down, swings a
# hanging arm or leg backward, bends the knee (shank backward), points the toes down. So raising
# an arm or a leg to the front is negative shoulder/hip pitch, and bending the elbow is negative
# elbow pitch. Roll (axis x), left side: positive moves the limb outward (abduction), and
# positive ankle roll lifts the inner edge of the foot. Yaw (axis z), left: positive turns the
# limb's front outward (to the left).
RANGES = {
    "torso_1": (-1.0, 1.0),  # torso yaw
    "torso_2": (-0.3, 0.8),  # torso pitch
    "head_1": (-1.2, 1.2),  # head yaw
    "head_2": (-0.5, 0.8),  # head pitch
    "arm_1": (-3.0, 1.2),  # shoulder pitch
    "arm_2": (0.0, 2.8),  # shoulder roll (left; right -2.8 ... 0)
    "arm_3": (-2.4, 2.4),  # shoulder yaw
    "arm_4": (-2.4, 0.0),  # elbow (0 = straight)
    "arm_5": (-2.5, 2.5),  # wrist yaw
    "arm_6": (-1.4, 1.4),  # wrist roll
    "arm_7": (-0.9, 0.9),  # wrist pitch
    "gripper": (0.0, 1.5),  # finger: 0 = open (in line with the palm), 1.5 = closed under the palm
    "leg_1": (-0.4, 1.2),  # hip yaw (left; right -1.2 ... 0.4)
    "leg_2": (-0.35, 0.55),  # hip roll (left; right -0.55 ... 0.35)
    "leg_3": (-2.1, 0.5),  # hip pitch
    "leg_4": (0.0, 2.5),  # knee (0 = straight)
    "leg_5": (-1.2, 0.7),  # ankle pitch
    "leg_6": (-0.5, 0.5),  # ankle roll
}
MIRRORED = {"arm_2", "arm_3", "arm_5", "arm_6", "leg_1", "leg_2", "leg_6"}  # roll and yaw joints
AXES = {"torso_1": "z", "torso_2": "y", "head_1": "z", "head_2": "y",
        "arm_1": "y", "arm_2": "x", "arm_3": "z", "arm_4": "y", "arm_5": "z", "arm_6": "x", "arm_7": "y",
        "gripper": "x", "leg_1": "z", "leg_2": "x", "leg_3": "y", "leg_4": "y", "leg_5": "y", "leg_6": "x"}
DRIVE_OF = {"torso_1": "leg_m", "torso_2": "leg_xl", "head_1": "arm_s", "head_2": "arm_s",
            "arm_1": "arm_l", "arm_2": "arm_l", "arm_3": "arm_m", "arm_4": "arm_m",
            "arm_5": "arm_s", "arm_6": "arm_s", "arm_7": "arm_s", "gripper": "gripper",
            "leg_1": "leg_m", "leg_2": "leg_l", "leg_3": "leg_l", "leg_4": "leg_xl", "leg_5": "leg_l",
            "leg_6": "leg_m"}


# =============================================================================================
# Rigid-body parts (mass, centre, inertia about the centre, all in link coordinates)
# =============================================================================================


@dataclass
class Part:
    label: str
    mass: float
    com: np.ndarray
    inertia: np.ndarray  # about com, link axes


# Rotation taking a primitive's own z axis (a cylinder's axis) to link axis x, y or z, and the
# URDF rpy that does it.
AXIS_RPY = {"z": (0.0, 0.0, 0.0), "y": (math.pi / 2, 0.0, 0.0), "x": (0.0, math.pi / 2, 0.0)}
AXIS_VEC = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}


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
    i_axial = 0.5 * mass * radius**2
    i_perp = mass * (3 * radius**2 + length**2) / 12.0
    r = rot_rpy(*AXIS_RPY[axis])
    return Part(label, mass, np.array(centre, float), r @ np.diag([i_perp, i_perp, i_axial]) @ r.T)


def hollow_box(label, density, size, wall, centre) -> Part:
    """Closed thin-walled box: outer solid minus inner solid of the same density."""
    outer = np.array(size, float)
    inner = outer - 2 * wall
    po = solid_box("", density * outer.prod(), outer, centre)
    pi = solid_box("", density * inner.prod(), inner, centre)
    return Part(label, po.mass - pi.mass, po.com, po.inertia - pi.inertia)


def tube(label, density, radius, wall, length, axis, centre) -> Part:
    """Open tube: outer cylinder minus bore."""
    po = solid_cyl("", density * math.pi * radius**2 * length, radius, length, axis, centre)
    pi = solid_cyl("", density * math.pi * (radius - wall) ** 2 * length, radius - wall, length, axis, centre)
    return Part(label, po.mass - pi.mass, po.com, po.inertia - pi.inertia)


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
    kind: str  # box | cylinder
    dims: tuple  # box: size xyz; cylinder: (radius, length)
    xyz: tuple = (0.0, 0.0, 0.0)
    rpy: tuple = (0.0, 0.0, 0.0)


@dataclass
class Link:
    name: str
    parts: list = field(default_factory=list)  # empty: a massless frame
    geoms: list = field(default_factory=list)
    comment: str = ""


@dataclass
class Joint:
    name: str
    kind: str  # revolute | fixed
    parent: str
    child: str
    xyz: tuple
    rpy: tuple = (0.0, 0.0, 0.0)
    axis: tuple | None = None
    limits: tuple | None = None
    drive: str | None = None
    comment: str = ""


def bounds(bx, by, bz):
    """Size and centre of an axis-aligned box given as coordinate ranges."""
    size = (bx[1] - bx[0], by[1] - by[0], bz[1] - bz[0])
    return size, ((bx[0] + bx[1]) / 2, (by[0] + by[1]) / 2, (bz[0] + bz[1]) / 2)


def drive(label: str, cls: str, axis: str, centre) -> tuple[Part, Geom]:
    """A joint drive: its mass as a solid cylinder along the joint axis, and that cylinder as collision."""
    m, r, length = DRIVES[cls][:3]
    return solid_cyl(f"{label} drive ({cls})", m, r, length, axis, centre), \
        Geom("cylinder", (r, length), tuple(centre), AXIS_RPY[axis])


def joint(name: str, key: str, parent: str, child: str, xyz, s: int = 1, comment: str = "") -> Joint:
    """A revolute joint of the table: axis, range (mirrored on the right side), drive class."""
    lo, hi = RANGES[key]
    if s < 0 and key in MIRRORED:
        lo, hi = -hi, -lo
    axis = AXIS_VEC[AXES[key]]
    if key == "gripper":
        axis = tuple(s * a for a in axis)  # mirrored axis: positive closes on both hands
    return Joint(name, "revolute", parent, child, tuple(xyz), axis=axis, limits=(lo, hi),
                 drive=DRIVE_OF[key], comment=comment)


def build_leg(side: str, s: int, links: list, joints: list) -> None:
    p = f"leg_{side}_"
    # Hip yaw link: carries the hip roll drive, coaxial with the roll axis behind the hip centre.
    joints.append(joint(p + "1_joint", "leg_1", "pelvis", p + "1_link", (0.0, s * HIP_Y, -PELVIS_TO_HIP_YAW), s,
                        f"hip yaw; the hip centre (roll and pitch axes) is {HIP_YAW_TO_HIP} m below"))
    d, g = drive("hip roll", DRIVE_OF["leg_2"], "x", (-0.11, 0.0, -HIP_YAW_TO_HIP))
    links.append(Link(p + "1_link", [d, solid_box("bracket (aluminium)", LEG_BRACKET_MASS["hip_yaw"],
                                                  (0.16, 0.06, 0.02), (-0.06, 0.0, -0.01))], [g]))
    # Hip roll link: carries the hip pitch drive, coaxial with the pitch axis, outboard.
    joints.append(joint(p + "2_joint", "leg_2", p + "1_link", p + "2_link", (0.0, 0.0, -HIP_YAW_TO_HIP), s,
                        "hip roll, at the hip centre"))
    length = DRIVES[DRIVE_OF["leg_3"]][2]
    d, g = drive("hip pitch", DRIVE_OF["leg_3"], "y", (0.0, s * length / 2, 0.0))
    links.append(Link(p + "2_link", [d, solid_box("bracket (aluminium)", LEG_BRACKET_MASS["hip_roll"],
                                                  (0.06, 0.04, 0.10), (-0.06, 0.0, 0.0))], [g]))
    # Thigh: tube from below the hip drives to above the knee drive, the knee drive at the bottom.
    joints.append(joint(p + "3_joint", "leg_3", p + "2_link", p + "3_link", (0.0, 0.0, 0.0), s,
                        "hip pitch, at the hip centre"))
    r_knee = DRIVES[DRIVE_OF["leg_4"]][1]
    top, bottom = -0.075, -(THIGH - r_knee - 0.005)
    d, g = drive("knee", DRIVE_OF["leg_4"], "y", (0.0, 0.0, -THIGH))
    links.append(Link(p + "3_link", [
        tube("thigh tube (aluminium)", ALU, *THIGH_TUBE, top - bottom, "z", (0.0, 0.0, (top + bottom) / 2)),
        solid_cyl("covers, cabling, joint boards", THIGH_COVER_MASS, THIGH_TUBE[0], top - bottom, "z",
                  (0.0, 0.0, (top + bottom) / 2)),
        d], [Geom("cylinder", (THIGH_TUBE[0], top - bottom), (0.0, 0.0, (top + bottom) / 2)), g],
        "thigh"))
    # Shank: tube, the ankle pitch drive at the bottom.
    joints.append(joint(p + "4_joint", "leg_4", p + "3_link", p + "4_link", (0.0, 0.0, -THIGH), s, "knee"))
    r_ank = DRIVES[DRIVE_OF["leg_5"]][1]
    top, bottom = -(r_knee + 0.005), -(SHANK - r_ank - 0.005)
    d, g = drive("ankle pitch", DRIVE_OF["leg_5"], "y", (0.0, 0.0, -SHANK))
    links.append(Link(p + "4_link", [
        tube("shank tube (aluminium)", ALU, *SHANK_TUBE, top - bottom, "z", (0.0, 0.0, (top + bottom) / 2)),
        solid_cyl("covers, cabling", SHANK_COVER_MASS, SHANK_TUBE[0], top - bottom, "z", (0.0, 0.0, (top + bottom) / 2)),
        d], [Geom("cylinder", (SHANK_TUBE[0], top - bottom), (0.0, 0.0, (top + bottom) / 2)), g], "shank"))
    # Ankle pitch link: the ankle roll drive, coaxial with the roll axis, in front of the ankle.
    joints.append(joint(p + "5_joint", "leg_5", p + "4_link", p + "5_link", (0.0, 0.0, -SHANK), s,
                        "ankle pitch, at the ankle centre"))
    d, g = drive("ankle roll", DRIVE_OF["leg_6"], "x", (0.11, 0.0, 0.0))
    links.append(Link(p + "5_link", [d, solid_box("bracket (aluminium)", LEG_BRACKET_MASS["ankle_pitch"],
                                                  (0.06, 0.10, 0.03), (0.03, 0.0, -0.02))], [g]))
    # Foot (ankle roll link): sole plate, rubber, force/torque sensor.
    joints.append(joint(p + "6_joint", "leg_6", p + "5_link", p + "6_link", (0.0, 0.0, 0.0), s,
                        "ankle roll, at the ankle centre"))
    fx, fy, ft = FOOT
    size, centre = bounds(fx, fy, (-ANKLE_HEIGHT, -ANKLE_HEIGHT + ft))
    plate = (size[0], size[1], SOLE_PLATE_T)
    rubber = (size[0], size[1], SOLE_RUBBER_T)
    links.append(Link(p + "6_link", [
        solid_box("sole rubber", RUBBER * np.prod(rubber), rubber, (centre[0], 0.0, -ANKLE_HEIGHT + SOLE_RUBBER_T / 2)),
        solid_box("sole plate (aluminium)", ALU * np.prod(plate), plate,
                  (centre[0], 0.0, -ANKLE_HEIGHT + SOLE_RUBBER_T + SOLE_PLATE_T / 2)),
        solid_cyl("foot force/torque sensor", FOOT_FT_MASS, 0.04, 0.012, "z",
                  (0.0, 0.0, -ANKLE_HEIGHT + SOLE_RUBBER_T + SOLE_PLATE_T + 0.006))],
        [Geom("box", size, centre)], "foot: origin at the ankle centre, ANKLE_HEIGHT above the sole"))
    # Sole frame: the centre of the sole's contact face, axes as the foot's (z up at q = 0).
    joints.append(Joint(f"{side}_sole_joint", "fixed", p + "6_link", f"{side}_sole",
                        (centre[0], 0.0, -ANKLE_HEIGHT), comment="sole centre, on the ground at q = 0"))
    links.append(Link(f"{side}_sole", comment="massless frame at the centre of the sole's contact face"))


def build_arm(side: str, s: int, links: list, joints: list) -> None:
    p = f"arm_{side}_"
    # Shoulder pitch link: the shoulder roll drive, coaxial with the roll axis at the shoulder centre.
    joints.append(joint(p + "1_joint", "arm_1", "torso_2_link", p + "1_link",
                        (0.0, s * SHOULDER_Y, SHOULDER_Z), s, "shoulder pitch, at the shoulder centre"))
    d, g = drive("shoulder roll", DRIVE_OF["arm_2"], "x", (0.0, 0.0, 0.0))
    links.append(Link(p + "1_link", [d, solid_box("bracket (aluminium)", ARM_BRACKET_MASS["shoulder_pitch"],
                                                  (0.04, 0.06, 0.08), (0.0, -s * 0.02, 0.05))], [g]))
    # Shoulder roll link: the shoulder yaw drive along the upper-arm axis, its flange at the yaw joint.
    joints.append(joint(p + "2_joint", "arm_2", p + "1_link", p + "2_link", (0.0, 0.0, 0.0), s, "shoulder roll"))
    length = DRIVES[DRIVE_OF["arm_3"]][2]
    d, g = drive("shoulder yaw", DRIVE_OF["arm_3"], "z", (0.0, 0.0, -SHOULDER_YAW_OFFSET + length / 2))
    links.append(Link(p + "2_link", [d, solid_box("bracket (aluminium)", ARM_BRACKET_MASS["shoulder_roll"],
                                                  (0.09, 0.03, 0.03), (0.0, 0.0, -0.04))], [g]))
    # Upper arm: tube to the elbow drive.
    joints.append(joint(p + "3_joint", "arm_3", p + "2_link", p + "3_link", (0.0, 0.0, -SHOULDER_YAW_OFFSET), s,
                        "shoulder yaw, at the yaw drive's flange below the shoulder centre"))
    r_el = DRIVES[DRIVE_OF["arm_4"]][1]
    elbow = -(UPPER_ARM - SHOULDER_YAW_OFFSET)
    top, bottom = -0.005, elbow + r_el + 0.005
    d, g = drive("elbow", DRIVE_OF["arm_4"], "y", (0.0, 0.0, elbow))
    links.append(Link(p + "3_link", [
        tube("upper-arm tube (aluminium)", ALU, *UPPER_ARM_TUBE, top - bottom, "z", (0.0, 0.0, (top + bottom) / 2)),
        solid_box("joint board", ARM_BOARD_MASS, (0.03, 0.005, 0.04), (-0.02, 0.0, (top + bottom) / 2)),
        solid_cyl("covers, cabling", ARM_COVER_MASS[0], UPPER_ARM_TUBE[0], top - bottom, "z", (0.0, 0.0, (top + bottom) / 2)),
        d], [Geom("cylinder", (UPPER_ARM_TUBE[0], top - bottom), (0.0, 0.0, (top + bottom) / 2)), g],
        "upper arm"))
    # Forearm: tube, then the wrist yaw drive ending at its flange (the wrist yaw joint).
    joints.append(joint(p + "4_joint", "arm_4", p + "3_link", p + "4_link", (0.0, 0.0, elbow), s, "elbow"))
    length = DRIVES[DRIVE_OF["arm_5"]][2]
    top, bottom = -(r_el + 0.005), -(WRIST_YAW_OFFSET - length)
    d, g = drive("wrist yaw", DRIVE_OF["arm_5"], "z", (0.0, 0.0, -WRIST_YAW_OFFSET + length / 2))
    links.append(Link(p + "4_link", [
        tube("forearm tube (aluminium)", ALU, *FOREARM_TUBE, top - bottom, "z", (0.0, 0.0, (top + bottom) / 2)),
        solid_box("joint board", ARM_BOARD_MASS, (0.03, 0.005, 0.04), (-0.02, 0.0, (top + bottom) / 2)),
        solid_cyl("covers, cabling", ARM_COVER_MASS[1], FOREARM_TUBE[0], top - bottom, "z", (0.0, 0.0, (top + bottom) / 2)),
        d], [Geom("cylinder", (FOREARM_TUBE[0], top - bottom), (0.0, 0.0, (top + bottom) / 2)), g], "forearm"))
    # Wrist yaw link: the wrist roll drive at the wrist centre.
    joints.append(joint(p + "5_joint", "arm_5", p + "4_link", p + "5_link", (0.0, 0.0, -WRIST_YAW_OFFSET), s,
                        f"wrist yaw; the wrist centre is {FOREARM - WRIST_YAW_OFFSET:.6g} m below"))
    wrist = -(FOREARM - WRIST_YAW_OFFSET)
    d, g = drive("wrist roll", DRIVE_OF["arm_6"], "x", (0.0, 0.0, wrist))
    links.append(Link(p + "5_link", [d, solid_box("bracket (aluminium)", ARM_BRACKET_MASS["wrist_yaw"],
                                                  (0.03, 0.03, 0.04), (0.0, 0.0, wrist / 2))], [g]))
    # Wrist roll link: the wrist pitch drive at the wrist centre.
    joints.append(joint(p + "6_joint", "arm_6", p + "5_link", p + "6_link", (0.0, 0.0, wrist), s,
                        "wrist roll, at the wrist centre"))
    d, g = drive("wrist pitch", DRIVE_OF["arm_7"], "y", (0.0, 0.0, 0.0))
    links.append(Link(p + "6_link", [d, solid_box("bracket (aluminium)", ARM_BRACKET_MASS["wrist_roll"],
                                                  (0.03, 0.03, 0.01), (0.0, 0.0, -0.02))], []))
    # Hand (wrist pitch link): F/T sensor, palm, the finger drive.
    joints.append(joint(p + "7_joint", "arm_7", p + "6_link", p + "7_link", (0.0, 0.0, 0.0), s,
                        "wrist pitch, at the wrist centre"))
    size, centre = bounds(*HAND)
    parts = [solid_box(label, m, sz, c) for label, m, sz, c in HAND_COMPONENTS]
    m_g, r_g, l_g = DRIVES["gripper"][:3]
    parts.append(solid_cyl("finger drive (gripper)", m_g, r_g, l_g, "x", (0.0, s * 0.005, HAND[2][0] + 0.02)))
    links.append(Link(p + "7_link", parts, [Geom("box", size, centre)],
                      "hand: origin at the wrist centre; palm face on the inner side (-y left, +y right)"))
    # Finger: hinged at the palm's inner bottom edge; at q = 0 it continues the palm face downward.
    hinge = (0.0, -s * HAND[1][1], HAND[2][0])
    joints.append(joint(f"gripper_{side}_joint", "gripper", p + "7_link", f"gripper_{side}_link", hinge, s,
                        "finger hinge at the palm's inner bottom edge; positive curls the finger under the palm"))
    fx, fy, fz = FINGER
    centre = (0.0, s * fy / 2, -fz / 2)
    links.append(Link(f"gripper_{side}_link", [solid_box("finger plate (aluminium)", ALU * fx * fy * fz, FINGER, centre)],
                      [Geom("box", FINGER, centre)]))
    # Tool frame: on the hand axis below the palm; z = approach direction (out of the hand, down at q = 0).
    joints.append(Joint(f"{side}_hand_tool_joint", "fixed", p + "7_link", f"{side}_hand_tool",
                        (0.0, 0.0, -TOOL_DEPTH), rpy=(math.pi, 0.0, 0.0),
                        comment="tool frame: x as the hand's, z out of the hand along the forearm axis"))
    links.append(Link(f"{side}_hand_tool", comment="massless tool frame"))


def build():
    """Links and joints in file order: pelvis, left leg, right leg, torso, left arm, right arm, head.

    This is also Pinocchio's order (urdfdom sorts each link's child joints by name: leg_left <
    leg_right < torso, arm_left < arm_right < head), so the two tools number the joints alike."""
    links: list[Link] = []
    joints: list[Joint] = []
    size, centre = bounds(*PELVIS_BOX)
    parts = [hollow_box("pelvis shell (aluminium)", ALU, size, PELVIS_SHELL_T, centre)]
    parts += [solid_box(label, m, sz, c) for label, m, sz, c in PELVIS_COMPONENTS]
    m_d, r_d, l_d = DRIVES[DRIVE_OF["leg_1"]][:3]
    for s in (1, -1):  # the hip yaw drives, their flanges at the bottom of the pelvis
        parts.append(solid_cyl("hip yaw drive (leg_m)", m_d, r_d, l_d, "z", (0.0, s * HIP_Y, -PELVIS_TO_HIP_YAW + l_d / 2)))
    m_d, r_d, l_d = DRIVES[DRIVE_OF["torso_1"]][:3]
    parts.append(solid_cyl("torso yaw drive (leg_m)", m_d, r_d, l_d, "z", (0.0, 0.0, TORSO_YAW_Z - l_d / 2)))
    links.append(Link("pelvis", parts, [Geom("box", size, centre),
                                        Geom("cylinder", (r_d, l_d), (0.0, 0.0, TORSO_YAW_Z - l_d / 2))],
                      f"pelvis (the free-floating base): origin {PELVIS_HEIGHT} m above the ground at q = 0"))
    build_leg("left", 1, links, joints)
    build_leg("right", -1, links, joints)

    joints.append(joint("torso_1_joint", "torso_1", "pelvis", "torso_1_link", (0.0, 0.0, TORSO_YAW_Z),
                        comment="torso yaw"))
    d, g = drive("torso pitch", DRIVE_OF["torso_2"], "y", (0.0, 0.0, TORSO_PITCH_Z))
    links.append(Link("torso_1_link", [d, solid_box("bracket (aluminium)", TORSO_YAW_LINK_MASS, (0.10, 0.16, 0.02),
                                                    (0.0, 0.0, 0.0))], [g]))
    joints.append(joint("torso_2_joint", "torso_2", "torso_1_link", "torso_2_link", (0.0, 0.0, TORSO_PITCH_Z),
                        comment="torso pitch"))
    size, centre = bounds(*CHEST_BOX)
    parts = [hollow_box("chest shell (aluminium)", ALU, size, CHEST_SHELL_T, centre)]
    parts += [solid_box(label, m, sz, c) for label, m, sz, c in CHEST_COMPONENTS]
    m_d, r_d, l_d = DRIVES[DRIVE_OF["arm_1"]][:3]
    shoulder_drive_y = CHEST_BOX[1][1] + 0.005
    for s in (1, -1):  # shoulder pitch drives in the chest sides, coaxial with the pitch axes
        parts.append(solid_cyl("shoulder pitch drive (arm_l)", m_d, r_d, l_d, "y", (0.0, s * shoulder_drive_y, SHOULDER_Z)))
    m_n, r_n, l_n = DRIVES[DRIVE_OF["head_1"]][:3]
    parts.append(solid_cyl("head yaw drive (arm_s)", m_n, r_n, l_n, "z", (0.0, 0.0, NECK_Z - l_n / 2)))
    geoms = [Geom("box", size, centre)]
    geoms += [Geom("cylinder", (r_d, l_d), (0.0, s * shoulder_drive_y, SHOULDER_Z), AXIS_RPY["y"]) for s in (1, -1)]
    links.append(Link("torso_2_link", parts, geoms, "chest: origin on the torso pitch axis"))

    build_arm("left", 1, links, joints)
    build_arm("right", -1, links, joints)

    joints.append(joint("head_1_joint", "head_1", "torso_2_link", "head_1_link", (0.0, 0.0, NECK_Z), comment="head yaw"))
    d, g = drive("head pitch", DRIVE_OF["head_2"], "y", (0.0, 0.0, NECK_LENGTH))
    links.append(Link("head_1_link", [d, solid_box("neck bracket (aluminium)", NECK_BRACKET_MASS, (0.04, 0.04, 0.04),
                                                   (0.0, 0.0, 0.02))], [g]))
    joints.append(joint("head_2_joint", "head_2", "head_1_link", "head_2_link", (0.0, 0.0, NECK_LENGTH),
                        comment="head pitch"))
    size, centre = bounds(*HEAD_BOX)
    parts = [hollow_box("head cover (ABS)", ABS, size, HEAD_SHELL_T, centre)]
    parts += [solid_box(label, m, sz, c) for label, m, sz, c in HEAD_COMPONENTS]
    links.append(Link("head_2_link", parts, [Geom("box", size, centre)], "head: origin on the head pitch axis"))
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
    """Angles (multiples of pi/2 here) in full precision: 1.5708 would tilt a frame by 4e-6 rad."""
    return " ".join("0" if x == 0 else f"{x:.17g}" for x in t)


def geom_xml(geo: Geom) -> str:
    if geo.kind == "box":
        shape = f'<box size="{v3(geo.dims)}"/>'
    else:
        shape = f'<cylinder radius="{g(geo.dims[0])}" length="{g(geo.dims[1])}"/>'
    return f'<origin xyz="{v3(geo.xyz)}" rpy="{rpy3(geo.rpy)}"/><geometry>{shape}</geometry>'


def write_urdf(links, joints) -> str:
    by_child = {j.child: j for j in joints}
    out = ['<?xml version="1.0"?>',
           "<!-- GENERATED by tools/make_humanoid.py from its parameter table: edit that and rerun",
           "     `python3 tools/make_humanoid.py`, never this file.",
           "     humanoid38: this project's TALOS-sized humanoid benchmark model (32 revolute joints,",
           "     nv = 38 with a free base); dimensions and inertias are an estimate from simple geometry,",
           "     see robots/README.md. Frames: x forward, y left, z up at the zero posture (standing,",
           f"     arms hanging, palms inward); pelvis origin {PELVIS_HEIGHT} m above the ground, soles on it.",
           "     Part of gid, licensed as the repository (MIT OR Apache-2.0). -->",
           '<robot name="humanoid38">',
           '  <material name="shell"><color rgba="0.85 0.85 0.88 1"/></material>',
           '  <material name="dark"><color rgba="0.2 0.2 0.22 1"/></material>']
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
                effort, velocity = DRIVES[j.drive][3:]
                out.append(f'    <limit lower="{g(j.limits[0])}" upper="{g(j.limits[1])}" '
                           f'effort="{g(effort)}" velocity="{g(velocity)}"/>')
            out.append("  </joint>")
        if link.comment:
            out.append(f"  <!-- {link.comment} -->")
        out.append(f'  <link name="{link.name}">')
        if link.parts:
            m, c, i = combine(link.parts)
            out.append("    <inertial>")
            out.append(f'      <origin xyz="{v3(c)}" rpy="0 0 0"/>')
            out.append(f'      <mass value="{g(m)}"/>')
            out.append(f'      <inertia ixx="{g(i[0, 0])}" ixy="{g(i[0, 1])}" ixz="{g(i[0, 2])}" '
                       f'iyy="{g(i[1, 1])}" iyz="{g(i[1, 2])}" izz="{g(i[2, 2])}"/>')
            out.append("    </inertial>")
        for geo in link.geoms:
            mat = "dark" if geo.kind == "cylinder" else "shell"
            out.append(f'    <visual>{geom_xml(geo)}<material name="{mat}"/></visual>')
        for geo in link.geoms:
            out.append(f"    <collision>{geom_xml(geo)}</collision>")
        out.append("  </link>")
    out.append("</robot>")
    return "\n".join(out) + "\n"


# =============================================================================================
# Summary at the zero posture (independent checks with Pinocchio: tools/check_humanoid.py)
# =============================================================================================


def zero_posture_world(joints):
    """Link frames in the world at q = 0 (ground at z = 0): rotation and origin."""
    pose = {"pelvis": (np.eye(3), np.array([0.0, 0.0, PELVIS_HEIGHT]))}
    for j in joints:  # file order: parents first
        rp, pp = pose[j.parent]
        pose[j.child] = (rp @ rot_rpy(*j.rpy), pp + rp @ np.array(j.xyz, float))
    return pose


def geom_z_extent(rot, pos, geo: Geom) -> tuple[float, float]:
    r = rot @ rot_rpy(*geo.rpy)
    c = pos + rot @ np.array(geo.xyz, float)
    if geo.kind == "box":
        ext = np.abs(r[2, :]) @ (np.array(geo.dims) / 2)
    else:
        rad, length = geo.dims
        az = abs(r[2, 2])
        ext = length / 2 * az + rad * math.sqrt(max(0.0, 1 - az * az))
    return c[2] - ext, c[2] + ext


def main() -> int:
    links, joints = build()
    movable = [j for j in joints if j.kind != "fixed"]
    URDF_OUT.write_text(write_urdf(links, joints))

    pose = zero_posture_world(joints)
    total_m, total_c = 0.0, np.zeros(3)
    print(f"{'link':<20} {'mass kg':>8}   com in link frame [m]      com height [m]")
    for link in links:
        if not link.parts:
            continue
        m, c, _ = combine(link.parts)
        rot, pos = pose[link.name]
        w = pos + rot @ c
        total_m += m
        total_c += m * w
        print(f"{link.name:<20} {m:8.3f}   {c[0]:+.3f} {c[1]:+.3f} {c[2]:+.3f}       {w[2]:.3f}")
    total_c /= total_m
    lows, highs = zip(*(geom_z_extent(*pose[lk.name], geo) for lk in links for geo in lk.geoms))
    print(f"total mass {total_m:.3f} kg; CoM at the zero posture {np.round(total_c, 4)} m (ground z = 0)")
    print(f"height {max(highs):.4f} m; lowest point {min(lows):.4f} m")
    print(f"revolute joints ({len(movable)}): {' '.join(j.name for j in movable)}")
    fx, fy, _ = FOOT
    inside = fx[0] < total_c[0] < fx[1] and abs(total_c[1]) < HIP_Y + fy[1]
    print(f"CoM over the feet (x in {fx}, |y| < {HIP_Y + fy[1]}): {inside}")
    print(f"wrote {URDF_OUT.relative_to(ROOT)}")
    ok = inside and len(movable) == 32 and abs(min(lows)) < 1e-12 and 1.6 <= max(highs) <= 1.75
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
