"""The robot, described once: `RobotSpec` is what every simulator builds from.

A row of box modules, rigidly joined; module 1 is the front one. Each module is of
type ``S`` (a mirrored pair of straight limbs that swing in the vertical plane: down lifts
the body, up lowers it) or ``L`` (a mirrored pair of L-shaped limbs, an arm out sideways
and a shank down to a foot, that rotate about the vertical axis: the foot sweeps
forward/back). One motor command per module: the left limb mirrors the right.

A module's output is a level index ``0 .. n_levels-1``, the same meaning in every backend:

* level 0: S limbs up (the body rests on the L feet) / L limbs swept forward;
* last level: S limbs down (the body is lifted) / L limbs swept back.

>>> spec = RobotSpec()
>>> spec.pattern, spec.n_modules, spec.n_levels
('SLSLSL', 6, 3)
>>> spec.level_names("S"), spec.level_names("L")
(('up', 'mid', 'down'), ('forward', 'mid', 'back'))
>>> round(spec.body_length_m, 3)
0.6
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

import numpy as np

MODULE_TYPES = ("S", "L")
MAX_MODULES = 64
MAX_LEVELS = 64
"""The most output levels a module may have (tables grow as levels squared)."""

# the physical range of each kind of number (lo, hi, unit): from a tabletop robot of
# millimetre limbs and grams to one of metres and kilograms, far beyond the kit's own
# (values outside them only make the physics overflow or stall)
_RANGES = {
    "_m": (1e-3, 10.0, "m"),
    "_kg": (1e-4, 100.0, "kg"),
    "_s": (1e-3, 10.0, "s"),
    "_nm": (1e-4, 1e4, "N m"),
    "_rad_s": (1e-2, 1e3, "rad/s"),
    "_friction": (1e-3, 100.0, "(friction coefficient)"),
}


def _range(name: str) -> tuple[float, float, str]:
    """The (lo, hi, unit) range of the RobotSpec field `name` (a gap may be 0)."""
    for suffix in ("_rad_s", "_friction", "_m", "_kg", "_s", "_nm"):
        if name.endswith(suffix):
            lo, hi, unit = _RANGES[suffix]
            return (0.0 if name == "module_gap_m" else lo), hi, unit
    raise KeyError(name)


_NAMES = {
    "S": {2: ("up", "down"), 3: ("up", "mid", "down")},
    "L": {2: ("forward", "back"), 3: ("forward", "mid", "back")},
}


@dataclass(frozen=True)
class RobotSpec:
    """Geometry (metres, kilograms, radians, seconds) and control settings of the robot.

    Angles are the limb angle at level 0 and at the last level; the levels between are
    spaced evenly. Every number has a physical range (lengths 1 mm..10 m, masses
    0.1 g..100 kg, tick 1 ms..10 s, torque, speed and friction likewise), angles within
    [-pi/2, pi/2]. S angle: rotation below the horizontal (positive = tip down).
    L angle: sweep of the arm about the vertical (positive = foot toward the front).
    """

    pattern: str = "SLSLSL"
    n_levels: int = 3
    tick_s: float = 0.25  # simulated seconds per control tick
    # module box
    module_length_m: float = 0.10  # along the row (forward axis)
    module_width_m: float = 0.08
    module_height_m: float = 0.04
    module_mass_kg: float = 0.20
    module_gap_m: float = 0.0  # spacing between neighbouring boxes
    # S module: straight limbs
    s_limb_length_m: float = 0.09
    s_limb_radius_m: float = 0.008
    s_angle_up_rad: float = -0.30
    s_angle_down_rad: float = 1.00
    # L module: L-shaped limbs
    l_arm_length_m: float = 0.06
    l_shank_length_m: float = 0.05  # hip to foot centre, must reach below the belly
    l_foot_radius_m: float = 0.01
    l_angle_forward_rad: float = 0.50
    l_angle_back_rad: float = -0.50
    limb_mass_kg: float = 0.02
    # motors (position controlled)
    motor_torque_nm: float = 3.0
    motor_speed_rad_s: float = 8.0
    # contact
    foot_friction: float = 1.0
    body_friction: float = 0.3

    def __post_init__(self) -> None:
        p = self.pattern
        if not isinstance(p, str):
            raise ValueError(f"RobotSpec.pattern must be a string of 'S'/'L', got {p!r}")
        if not p:
            raise ValueError("RobotSpec.pattern is empty: give at least one module, e.g. 'SL'")
        bad = sorted(set(p) - set(MODULE_TYPES))
        if bad:
            raise ValueError(
                f"RobotSpec.pattern={p!r} has unknown module letter(s) {bad}: use 'S' or 'L'"
            )
        if len(p) > MAX_MODULES:
            raise ValueError(f"RobotSpec.pattern has {len(p)} modules; at most {MAX_MODULES}")
        if isinstance(self.n_levels, bool) or not isinstance(self.n_levels, int | np.integer):
            raise ValueError(f"RobotSpec.n_levels must be an integer, got {self.n_levels!r}")
        if not 2 <= self.n_levels <= MAX_LEVELS:
            raise ValueError(f"RobotSpec.n_levels={self.n_levels} must be in 2..{MAX_LEVELS}")
        for f in fields(self):
            if f.name in ("pattern", "n_levels"):
                continue
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, int | float | np.floating | np.integer):
                raise ValueError(f"RobotSpec.{f.name} must be a number, got {v!r}")
            if not math.isfinite(v):
                raise ValueError(f"RobotSpec.{f.name}={v!r} is not a finite number")
            if f.name.endswith("_rad"):
                if abs(v) > math.pi / 2:
                    raise ValueError(f"RobotSpec.{f.name}={v!r} is outside [-pi/2, pi/2]")
                continue
            lo, hi, unit = _range(f.name)
            if not lo <= v <= hi:
                raise ValueError(f"RobotSpec.{f.name}={v!r} must be in {lo:g}..{hi:g} {unit}")
        if self.s_angle_down_rad <= self.s_angle_up_rad:
            raise ValueError(
                f"RobotSpec.s_angle_down_rad={self.s_angle_down_rad} must exceed "
                f"s_angle_up_rad={self.s_angle_up_rad}"
            )
        if self.l_angle_back_rad >= self.l_angle_forward_rad:
            raise ValueError(
                f"RobotSpec.l_angle_back_rad={self.l_angle_back_rad} must be below "
                f"l_angle_forward_rad={self.l_angle_forward_rad}"
            )
        if self.l_shank_length_m <= self.module_height_m / 2:
            raise ValueError(
                f"RobotSpec.l_shank_length_m={self.l_shank_length_m} must exceed half the "
                f"module height ({self.module_height_m / 2}): the L feet must reach below the belly"
            )

    # --- derived values -------------------------------------------------------------
    @property
    def n_modules(self) -> int:
        return len(self.pattern)

    @property
    def module_types(self) -> tuple[str, ...]:
        return tuple(self.pattern)

    @property
    def body_length_m(self) -> float:
        """Length of the row of modules, front to back (metres)."""
        n = self.n_modules
        return n * self.module_length_m + (n - 1) * self.module_gap_m

    def module_offsets_m(self) -> np.ndarray:
        """Forward offset of each module's centre from module 1's centre (0, negative behind)."""
        pitch = self.module_length_m + self.module_gap_m
        return -pitch * np.arange(self.n_modules, dtype=float)

    def level_angles(self, module_type: str) -> np.ndarray:
        """Limb angle (rad) of each output level for a module type."""
        if module_type == "S":
            lo, hi = self.s_angle_up_rad, self.s_angle_down_rad
        elif module_type == "L":
            lo, hi = self.l_angle_forward_rad, self.l_angle_back_rad
        else:
            raise ValueError(f"unknown module type {module_type!r}: use 'S' or 'L'")
        return np.linspace(lo, hi, self.n_levels)

    def level_names(self, module_type: str) -> tuple[str, ...]:
        """Readable names of the levels (up/mid/down, forward/mid/back for 2–3 levels)."""
        if module_type not in MODULE_TYPES:
            raise ValueError(f"unknown module type {module_type!r}: use 'S' or 'L'")
        names = _NAMES[module_type].get(self.n_levels)
        if names is not None:
            return names
        lo, hi = _NAMES[module_type][2]
        return (lo,) + tuple(f"{module_type}{k}" for k in range(1, self.n_levels - 1)) + (hi,)

    def target_angles(self, levels: np.ndarray) -> np.ndarray:
        """Limb angle (rad) for each module given one level index per module."""
        s, lo = self.level_angles("S"), self.level_angles("L")
        levels = np.asarray(levels, dtype=int)
        return np.where(np.array(self.module_types) == "S", s[levels], lo[levels])

    def level_angle_table(self) -> np.ndarray:
        """Angle (rad) of every level of every module, shape (n_modules, n_levels)."""
        s, lo = self.level_angles("S"), self.level_angles("L")
        return np.array([s if t == "S" else lo for t in self.pattern])

    def quantize(self, module: int, angle: float) -> int:
        """The level whose angle is nearest to a measured limb angle of `module` (0-based)."""
        return int(np.argmin(np.abs(self.level_angles(self.pattern[module]) - angle)))

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> RobotSpec:
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - known)
        if unknown:
            raise ValueError(f"RobotSpec has no field(s) {unknown}")
        return cls(**d)
