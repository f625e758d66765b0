"""The simulator protocol: what the environment needs from a physics model.

Each backend builds the robot from a `RobotSpec`, rebuilds its whole world on `reset`
(cached solver state would otherwise make runs depend on history), and advances one
control tick per `step`. Poses are in metres and radians; forward is +x at reset.

Faults (`multiped_lite.faults`) are part of the robot a simulator models: `set_faults`
switches them at once (the next `step` drives the motors from the faulty level->angle
table `level_table`, and a friction fault changes the feet's contact friction now). They
stay across `reset` — a reset robot is still broken, its rest pose is "every command at
level 0" of the faulty table — until the next `set_faults`.

After `close` a simulator refuses `reset`, `step` and `render` with one clear error.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass

import numpy as np

from multiped_lite.faults import Fault, FaultsLike, check_faults, fault_table, friction_factor
from multiped_lite.limits import check_int
from multiped_lite.robot import RobotSpec

MAX_IMAGE_SIDE = 4096
"""The widest and tallest image a simulator renders (pixels)."""


def check_image_size(size, name: str = "render_size") -> tuple[int, int]:
    """`size` as (width, height), each an integer in 1..MAX_IMAGE_SIDE, or an error naming it."""
    if isinstance(size, str) or not hasattr(size, "__len__") or len(size) != 2:
        raise ValueError(f"{name}={size!r} must be a pair (width, height) of pixels")
    width, height = size
    for side, v in (("width", width), ("height", height)):
        check_int(v, f"{name}={tuple(size)!r}: {side}", 1, MAX_IMAGE_SIDE)
    return int(width), int(height)


@dataclass(frozen=True)
class BodyPose:
    """Planar pose of the body: centre of the row of modules (m) and heading (rad)."""

    x: float
    y: float
    z: float
    yaw: float


@dataclass(frozen=True)
class LiteSnapshot:
    """What the drawing of the lite model needs (`LiteSimulator.snapshot`, drawn by
    `multiped_lite.viz`): the robot in the plane and its vertical support.

    Support points are one per module (its S tips or L feet, both sides together), then the
    front and back end of the belly. Tips and hips run left, right per module.
    """

    pose: BodyPose
    pitch: float  # rad, nose up positive
    point_x: np.ndarray  # forward offset of each support point from the body centre (m)
    point_depth: np.ndarray  # its depth below the body centre (m)
    point_kind: tuple[str, ...]  # "S", "L" or "belly"
    point_load: np.ndarray  # normal force on it (N)
    angles: np.ndarray  # limb angle per module (rad)
    hips_xy: np.ndarray  # (2 n, 2) world positions of the hips
    tips_xy: np.ndarray  # (2 n, 2) world positions of the limb tips (top view)
    body_corners: np.ndarray  # (4, 2) world corners of the row of modules


class Simulator(abc.ABC):
    """A physics model of the robot behind one interface (`bullet` 3D or `lite` 2.5D)."""

    name: str = ""

    def __init__(self, spec: RobotSpec) -> None:
        self.spec = spec
        self.faults: tuple[Fault, ...] = ()
        # the angle (rad) each module's motors drive to for each commanded level
        self.level_table: np.ndarray = spec.level_angle_table()
        self.friction_factor = 1.0  # on the feet's ground friction
        self.closed = False

    def set_faults(self, faults: FaultsLike) -> None:
        """Make the robot faulty (or healthy with ``[]``) from now on (see the module doc)."""
        faults = check_faults(faults, self.spec)
        old = self.friction_factor
        self.faults = faults
        self.level_table = fault_table(self.spec, faults)
        self.friction_factor = friction_factor(faults)
        if self.friction_factor != old:
            self._friction_changed()

    def _friction_changed(self) -> None:  # noqa: B027 - optional hook
        """Apply `friction_factor` to the world now (backends with contacts override)."""

    @abc.abstractmethod
    def reset(self, seed: int | None = None) -> None:
        """Rebuild the world with the robot at rest, every limb at level 0."""

    @abc.abstractmethod
    def step(self, levels: np.ndarray) -> None:
        """Drive each module's motors toward its level for one tick (`spec.tick_s`)."""

    @abc.abstractmethod
    def limb_angles(self) -> np.ndarray:
        """Measured limb angle (rad) of each module, in the spec's sign convention."""

    @abc.abstractmethod
    def body_pose(self) -> BodyPose:
        """Where the body is now."""

    @abc.abstractmethod
    def render(self, width: int = 320, height: int = 240) -> np.ndarray:
        """An RGB image (height, width, 3) of the robot, uint8."""

    def check_open(self) -> None:
        """Raise a RuntimeError if the simulator was closed."""
        if self.closed:
            raise RuntimeError(
                f"the {self.name} model is closed: build a new one (make_env) to run again"
            )

    def close(self) -> None:
        """Release native resources (backends extend this); closing twice is fine."""
        self.closed = True
