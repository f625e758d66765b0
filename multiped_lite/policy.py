"""The controller's policy class and how fast a policy walks.

The logic network, run greedily, is a *deterministic map from the shared input to each
module's output*: `TablePolicy` holds it as a table indexed by the observation
``(level_now, level_prev)`` of module 1. Module 1's own column fixes the cycle of phases
(its next level is its output), so a periodic gait table belongs to the class exactly when
module 1's column never repeats a (level, previous level) pair within its cycle —
`TablePolicy.from_gait` checks that and builds the table, routing the unused inputs into
the cycle.

`evaluate` runs a policy closed-loop from reset and measures its steady speed over a whole
number of its periods, in body lengths per simulated second.

>>> from multiped_lite.robot import RobotSpec
>>> from multiped_lite.gaits import gait_table
>>> spec = RobotSpec()
>>> pi = TablePolicy.from_gait(gait_table("walk", spec), n_levels=3)
>>> pi.act([0, 2]).tolist()   # after "lower" (module 1 came up from down): push
[0, 2, 0, 2, 0, 2]
"""

from __future__ import annotations

import itertools
from dataclasses import asdict, dataclass

import numpy as np

from multiped_lite.limits import MAX_TICKS, check_int, check_ticks


def _integers(a: np.ndarray) -> bool:
    return np.issubdtype(a.dtype, np.integer) and a.dtype != np.bool_


class TablePolicy:
    """A deterministic map ``(level_now, level_prev) -> one level per module``."""

    def __init__(self, table: np.ndarray) -> None:
        t = np.asarray(table)
        if t.ndim != 3 or t.shape[0] != t.shape[1] or not t.size or not _integers(t):
            raise ValueError(
                f"a policy table needs integer shape (k, k, n), got {t.shape} {t.dtype}"
            )
        if t.min() < 0 or t.max() >= t.shape[0]:
            raise ValueError(f"policy table levels must be in 0..{t.shape[0] - 1}")
        self.table = t.astype(np.int64)

    @property
    def n_levels(self) -> int:
        return self.table.shape[0]

    @property
    def n_modules(self) -> int:
        return self.table.shape[2]

    def act(self, obs) -> np.ndarray:
        now, prev = int(obs[0]), int(obs[1])
        return self.table[now, prev].copy()

    __call__ = act

    @classmethod
    def from_gait(cls, gait: np.ndarray, n_levels: int) -> TablePolicy:
        """The policy that plays a periodic gait table (ticks, modules) once it is in phase."""
        g = np.asarray(gait)
        if g.ndim != 2 or not g.size or not _integers(g):
            raise ValueError(
                f"a gait table needs integer levels of shape (ticks, modules), got {g.shape} "
                f"{g.dtype}"
            )
        g = g.astype(np.int64)
        n_levels = check_int(n_levels, "n_levels", 2)
        if g.min() < 0 or g.max() >= n_levels:
            raise ValueError(f"gait levels must be in 0..{n_levels - 1}")
        p, n = g.shape
        m1 = g[:, 0]
        # before row t is played, module 1 is at m1[t-1] and was at m1[t-2]
        states = [(int(m1[(t - 1) % p]), int(m1[(t - 2) % p])) for t in range(p)]
        if len(set(states)) != p:
            raise ValueError(
                f"module 1's column {m1.tolist()} repeats a (level, previous level) pair: "
                "its input cannot tell those phases apart, so no input->output map plays it"
            )
        table = np.full((n_levels, n_levels, n), -1, dtype=np.int64)
        for t, (now, prev) in enumerate(states):
            table[now, prev] = g[t]
        # every other input: move module 1 toward the cycle's first state (a, b) in two
        # ticks — go to b, then a — and let the other modules play row 0
        a, b = states[0]
        for now, prev in itertools.product(range(n_levels), repeat=2):
            if table[now, prev, 0] < 0:
                row = g[0].copy()
                row[0] = a if now == b else b
                table[now, prev] = row
        return cls(table)

    def __repr__(self) -> str:
        return f"TablePolicy(n_levels={self.n_levels}, n_modules={self.n_modules})"


@dataclass(frozen=True)
class PolicySpeed:
    """Steady speed of a policy: forward metres over `ticks` whole-period ticks."""

    bl_per_s: float
    forward_m: float
    ticks: int
    period: int

    def to_dict(self) -> dict:
        return asdict(self)


def evaluate(env, policy, *, warmup: int = 12, min_ticks: int = 24, seed: int = 0) -> PolicySpeed:
    """Steady speed of `policy` (obs -> action) closed-loop on `env` from reset.

    After `warmup` ticks the input sequence of a deterministic policy on a deterministic
    robot is periodic; its period is found as the first repeated input, and the speed is
    measured over the smallest whole number of periods covering at least `min_ticks` ticks.
    """
    spec = env.unwrapped.robot
    check_int(warmup, "warmup", 0, MAX_TICKS)
    check_int(min_ticks, "min_ticks", 1, MAX_TICKS)
    obs, info = env.reset(seed=seed)
    for _ in range(warmup):
        obs, _, _, _, info = env.step(policy(obs))
    seen: dict[tuple[int, int], int] = {}
    t, key = 0, (int(obs[0]), int(obs[1]))
    while key not in seen:
        seen[key] = t
        obs, _, _, _, info = env.step(policy(obs))
        t, key = t + 1, (int(obs[0]), int(obs[1]))
    period = t - seen[key]
    ticks = period * -(-min_ticks // period)
    start = info["forward_m"]
    for _ in range(ticks):
        obs, _, _, _, info = env.step(policy(obs))
    forward = info["forward_m"] - start
    bl_per_s = forward / spec.body_length_m / (ticks * spec.tick_s)
    return PolicySpeed(float(bl_per_s), float(forward), int(ticks), int(period))


def rollout(env, policy, ticks: int, *, seed: int = 0, record: bool = False):
    """Run `policy` closed-loop from reset: levels commanded per tick (ticks, modules),
    the forward position after each tick, and the rendered frames when `record`."""
    check_ticks(ticks, env.unwrapped.robot.n_modules)
    obs, info = env.reset(seed=seed)
    levels, forward, frames = [], [], []
    if record:
        frames.append(env.render())
    for _ in range(ticks):
        a = np.asarray(policy(obs))
        obs, _, _, _, info = env.step(a)
        levels.append(a)
        forward.append(info["forward_m"])
        if record:
            frames.append(env.render())
    return np.array(levels, dtype=np.int64), np.array(forward), frames
