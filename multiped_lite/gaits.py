"""Hand-written open-loop gaits and a player that runs them.

A `Gait` gives, for each tick of one cycle, a level for the S modules and one for the L
modules, as a fraction of the level range (0 = level 0: S up / L forward; 1 = the last
level: S down / L back), so a gait works for any number of levels and any pattern: every
S module takes the S column, every L module the L column. `gait_table` turns it into the
per-module table of levels a robot plays; `play` runs any such table for N cycles.

>>> from multiped_lite.robot import RobotSpec
>>> gait_table("walk", RobotSpec(pattern="SL")).tolist()
[[0, 2], [2, 2], [2, 0], [0, 0]]
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from multiped_lite.limits import check_choice, check_int, max_ticks
from multiped_lite.robot import RobotSpec


@dataclass(frozen=True)
class Gait:
    """A named open-loop gait: per-tick S and L columns (fractions of the level range)."""

    name: str
    s: tuple[float, ...]
    l: tuple[float, ...]  # noqa: E741 - the paper's module type
    description: str = ""

    def __post_init__(self) -> None:
        if len(self.s) != len(self.l) or not self.s:
            raise ValueError(f"gait {self.name!r}: S and L columns need the same, non-zero length")
        for v in (*self.s, *self.l):
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"gait {self.name!r}: level fraction {v} is outside [0, 1]")

    @property
    def ticks(self) -> int:
        return len(self.s)


GAITS: dict[str, Gait] = {
    g.name: g
    for g in [
        Gait(
            "walk",
            s=(0, 1, 1, 0),
            l=(1, 1, 0, 0),
            description="push (S up, L back), lift (S down), swing (L forward), lower (S up)",
        ),
        Gait(
            "sweep-no-lift",
            s=(0, 0, 0, 0),
            l=(1, 1, 0, 0),
            description="the walk's L sweep with the S limbs kept up: feet never leave the ground",
        ),
        Gait(
            "reversed",
            s=(0, 1, 1, 0),
            l=(0, 0, 1, 1),
            description="the walk in reverse phase: push forward on the ground, swing back lifted",
        ),
        Gait("stand", s=(0,), l=(0,), description="hold the rest pose (S up, L forward)"),
    ]
}


@dataclass
class GaitRun:
    """What a played gait did."""

    ticks: int
    cycles: int
    forward_m: float
    yaw_deg: float
    body_length_m: float
    tick_s: float
    cycle_rewards: list[dict] = field(default_factory=list)
    forward_trace_m: list[float] = field(default_factory=list)
    frames: list[np.ndarray] = field(default_factory=list, repr=False)

    @property
    def bl_per_cycle(self) -> float:
        return self.forward_m / self.body_length_m / max(self.cycles, 1)

    @property
    def bl_per_s(self) -> float:
        return self.forward_m / self.body_length_m / (self.ticks * self.tick_s)

    def summary(self) -> dict:
        return {
            "cycles": self.cycles,
            "ticks": self.ticks,
            "forward_m": self.forward_m,
            "body_length_m": self.body_length_m,
            "bl_per_cycle": self.bl_per_cycle,
            "bl_per_s": self.bl_per_s,
            "yaw_deg": self.yaw_deg,
        }


def get_gait(name: str) -> Gait:
    """The hand-written gait called `name`, or a ValueError listing them."""
    return GAITS[check_choice(name, "gait", tuple(GAITS))]


def gait_table(gait: str | Gait, spec: RobotSpec) -> np.ndarray:
    """Per-tick, per-module levels, shape (ticks, n_modules): S modules take the S column."""
    g = get_gait(gait) if isinstance(gait, str) else gait
    top = spec.n_levels - 1
    s = np.rint(np.asarray(g.s, dtype=float) * top).astype(np.int64)
    lv = np.rint(np.asarray(g.l, dtype=float) * top).astype(np.int64)
    is_s = np.array(spec.module_types) == "S"
    return np.where(is_s[None, :], s[:, None], lv[:, None])


def play(
    env,
    gait: str | Gait | np.ndarray,
    cycles: int = 10,
    *,
    seed: int | None = None,
    record: bool = False,
) -> GaitRun:
    """Reset `env` and play a gait (name, `Gait` or a (ticks, n_modules) table) for N cycles.

    With ``record=True`` every tick's `env.render()` frame is kept (the env needs
    ``render_mode="rgb_array"``).
    """
    base = env.unwrapped
    spec = base.robot
    if isinstance(gait, str | Gait):
        table = gait_table(gait, spec)
    else:
        table = np.asarray(gait)
        if table.ndim != 2 or table.shape[1] != spec.n_modules or not len(table):
            raise ValueError(
                f"a gait table needs shape (ticks, {spec.n_modules}) with ticks >= 1, "
                f"got {table.shape}"
            )
    longest = max_ticks(spec.n_modules) // len(table)
    cycles = check_int(cycles, "cycles", 1, longest)
    if record and base.render_mode != "rgb_array":
        raise ValueError("record=True needs an env made with render_mode='rgb_array'")
    _, info = env.reset(seed=seed)
    run = GaitRun(0, int(cycles), 0.0, 0.0, spec.body_length_m, spec.tick_s)
    if record:
        run.frames.append(env.render())
    for _ in range(cycles):
        for levels in table:
            _, _, _, _, info = env.step(levels)
            run.forward_trace_m.append(info["forward_m"])
            if info["cycle"] is not None:
                run.cycle_rewards.append(info["cycle"])
            if record:
                run.frames.append(env.render())
    run.ticks = cycles * len(table)
    run.forward_m = info["forward_m"]
    run.yaw_deg = info["yaw_deg"]
    return run
