"""The simulator protocol: what the environment needs from a physics model.

Each backend builds the robot from a `RobotSpec`, rebuilds its whole world on `reset`
(cached solver state would otherwise make runs depend on history), and advances one
control tick per `step`. Poses are in metres and radians; forward is +x at reset.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass

import numpy as np

from multiped_lite.robot import RobotSpec


@dataclass(frozen=True)
class BodyPose:
    """Planar pose of the body: centre of the row of modules (m) and heading (rad)."""

    x: float
    y: float
    z: float
    yaw: float


class Simulator(abc.ABC):
    """A physics model of the robot behind one interface (`bullet` 3D or `lite` 2.5D)."""

    name: str = ""

    def __init__(self, spec: RobotSpec) -> None:
        self.spec = spec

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

    def close(self) -> None:  # noqa: B027 - optional hook, most backends hold nothing
        """Release native resources."""
