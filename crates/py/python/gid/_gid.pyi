"""Type stubs of the native module ``gid._gid`` (see the docstrings for the details)."""

from os import PathLike
from typing import Any, Literal, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = Union[npt.ArrayLike, Sequence[float]]
Vector = npt.NDArray[np.float64]
Matrix = npt.NDArray[np.float64]
Pose = Tuple[Matrix, Vector]
StrPath = Union[str, "PathLike[str]"]

class Model:
    """A rigid-body model (from a URDF) with its own buffers: every call reuses them."""

    @staticmethod
    def from_urdf(
        path: StrPath,
        base: Literal["fixed", "planar", "free"] = "fixed",
        lock: Sequence[str] = (),
        inertia: Literal["refuse", "repair"] = "refuse",
        mimic: Literal["independent", "refuse"] = "independent",
    ) -> "Model":
        """Loads a URDF; ValueError names the file, line, link or joint at fault."""
    @property
    def name(self) -> str: ...
    @property
    def nq(self) -> int:
        """Configuration dimension."""
    @property
    def nv(self) -> int:
        """Velocity dimension."""
    @property
    def joint_names(self) -> list[str]:
        """The moving joints, in order."""
    @property
    def link_names(self) -> list[str]:
        """Every link (frame) name."""
    @property
    def mass(self) -> float:
        """The mass of the moving bodies [kg]."""
    @property
    def gravity_vector(self) -> Vector:
        """Gravity in the world [m/s²]."""
    def idx_q(self, name: str) -> int:
        """The index of a joint's first entry in q."""
    def idx_v(self, name: str) -> int:
        """The index of a joint's first entry in v."""
    def rnea(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> Vector:
        """Inverse dynamics τ = H(q) a + b(q, v)."""
    def crba(self, q: ArrayLike) -> Matrix:
        """The joint-space inertia matrix H(q), nv × nv."""
    def aba(self, q: ArrayLike, v: ArrayLike, tau: ArrayLike) -> Vector:
        """Forward dynamics q̈ = H⁻¹ (τ − b)."""
    def gravity(self, q: ArrayLike) -> Vector:
        """The generalized gravity g(q)."""
    def com(self, q: ArrayLike) -> Vector:
        """The centre of mass of the moving bodies in the world [m]."""
    def frame_placement(self, name: str, q: ArrayLike) -> Pose:
        """The world pose (rotation 3×3, translation 3) of a link."""
    def frame_jacobian(
        self,
        name: str,
        q: ArrayLike,
        reference: Literal["local_world_aligned", "world", "local"] = "local_world_aligned",
    ) -> Matrix:
        """The 6 × nv Jacobian [angular; linear] of a link."""
    def integrate(self, q: ArrayLike, v: ArrayLike) -> Vector:
        """q ⊕ v (unit time)."""
    def difference(self, q0: ArrayLike, q1: ArrayLike) -> Vector:
        """q1 ⊖ q0 (unit time)."""
    def neutral(self) -> Vector:
        """The neutral configuration."""
    def random_configuration(self, seed: int) -> Vector:
        """A seeded random configuration within the joint limits."""

class Controller:
    """A Generalized Inverse Dynamics controller; tasks are addressed by name."""

    @staticmethod
    def from_spec(spec: StrPath, robot: Optional[StrPath] = None) -> "Controller":
        """From a controller or scenario file, or TOML text; targets set from the initial state."""
    @property
    def model(self) -> Model:
        """A copy of the controller's model."""
    @property
    def nq(self) -> int: ...
    @property
    def nv(self) -> int: ...
    @property
    def task_names(self) -> list[str]: ...
    @property
    def initial_configuration(self) -> Vector:
        """The configuration the targets were set from at construction."""
    def compute(self, q: ArrayLike, v: ArrayLike) -> dict[str, Any]:
        """One cycle: tau, virtual_tau, wheel_torques, contact_wrenches(_world), report."""
    def output(self) -> dict[str, Any]:
        """The last cycle's output."""
    def set_targets_from_state(self, q: ArrayLike) -> None: ...
    def task_dim(self, name: str) -> int: ...
    def task_pose(self, name: str, q: ArrayLike) -> Pose: ...
    def set_pose_target(self, name: str, rotation: ArrayLike, translation: ArrayLike) -> None: ...
    def set_position_target(self, name: str, p: ArrayLike) -> None: ...
    def set_joint_target(self, name: str, q: ArrayLike) -> None: ...
    def set_velocity_target(self, name: str, v: ArrayLike) -> None: ...
    def set_acceleration_target(self, name: str, a: ArrayLike) -> None: ...
    def set_force(self, name: str, f: ArrayLike) -> None: ...
    def set_gains(
        self, name: str, stiffness: Union[float, ArrayLike], damping: Union[float, ArrayLike]
    ) -> None: ...
    def set_enabled(self, name: str, enabled: bool) -> None: ...
    def enabled(self, name: str) -> bool: ...

class ClosedLoop:
    """Plant, boards, estimation and GID in closed loop."""

    def __init__(
        self,
        robot: StrPath,
        controller: Controller,
        q0: Optional[ArrayLike] = None,
        observer: Optional[bool] = None,
        friction_compensation: Optional[float] = None,
    ) -> None:
        """The loop of a robot file; the controller moves into it."""
    @staticmethod
    def from_scenario(
        scenario: StrPath, set: Optional[Mapping[str, Any]] = None
    ) -> "ClosedLoop":
        """The loop of a scenario: robot, controller, initial posture, settings, events."""
    @property
    def controller(self) -> Controller:
        """The loop's controller (targets, gains, tasks on and off)."""
    def step(self, n: int = 1) -> None:
        """Runs n board periods."""
    def run_for(self, seconds: float) -> float:
        """Runs for a simulated time; returns the time reached."""
    @property
    def time(self) -> float: ...
    @property
    def board_dt(self) -> float: ...
    @property
    def control_dt(self) -> float: ...
    def sensors(self) -> dict[str, Any]:
        """encoder_counts, joint_torque, drive_names, estimated_q, estimated_v."""
    def truth(self) -> dict[str, Any]:
        """The plant's t, q, v and kinetic energy (for evaluation only)."""
    @property
    def plant_model(self) -> Model: ...
    def frame_pose(self, name: str) -> Pose:
        """The true world pose of a link."""
    def report(self) -> dict[str, Any]:
        """The controller's last output and report."""
    @property
    def gid_torques(self) -> Vector: ...
    @property
    def wheel_torques(self) -> Vector: ...
    def stats(self) -> dict[str, Any]: ...
    def apply(
        self,
        name: str,
        link: str,
        force: Optional[ArrayLike] = None,
        torque: Optional[ArrayLike] = None,
        point: Optional[ArrayLike] = None,
        start: Optional[float] = None,
        duration: float = 1e6,
        ramp: float = 0.0,
        stiffness: float = 0.0,
        damping: float = 0.0,
        offset: Optional[ArrayLike] = None,
        velocity: Optional[ArrayLike] = None,
    ) -> None:
        """Applies a named force/moment or spring interaction."""
    def remove(self, name: str) -> None:
        """Removes a named interaction."""
    def interaction_wrench(self, name: str) -> Tuple[Vector, Vector]:
        """(force, moment) that an interaction applied in the last step."""

def run(
    scenario: StrPath,
    set: Optional[Mapping[str, Any]] = None,
    duration: Optional[float] = None,
) -> Tuple[dict[str, Any], dict[str, Vector]]:
    """Runs a closed-loop scenario: (summary as summary.json, log as numpy columns)."""
