"""The landscape around a gait: every one-move change of its policy table, and its speed.

A gait of the policy class is played as its `TablePolicy` (`policy.TablePolicy.from_gait`).
A *move* changes the table's output in one input that the gait visits (module 1's
``(level_now, level_prev)`` before a row is played) for one module, for every module of one
type, or for every module of module 1's type except module 1 — the module whose motion is
every neuron's input. `neighbours` measures every move's steady speed (`policy.evaluate`):
a learner that changes one type (or one module) at a time is stuck where no move is faster.

>>> from multiped_lite.robot import RobotSpec
>>> from multiped_lite.gaits import gait_table
>>> visited(gait_table("walk", RobotSpec()))
[(0, 2), (0, 0), (2, 0), (2, 2)]
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from multiped_lite.gaits import GAITS, gait_table
from multiped_lite.limits import check_int
from multiped_lite.policy import TablePolicy, evaluate
from multiped_lite.robot import RobotSpec

__all__ = ["Move", "moves", "neighbours", "parse_gait", "visited"]


@dataclass(frozen=True)
class Move:
    """One change of a gait's table: who (``group``), in which input, to which level."""

    group: str  # "module 3", "type S", "type S without module 1"
    inputs: tuple[int, int]  # module 1's (level_now, level_prev)
    level: int
    bl_per_s: float = float("nan")  # its steady speed (`neighbours`)

    def __str__(self) -> str:
        return f"{self.group} at {self.inputs} -> {self.level}"


def parse_gait(text: str, spec: RobotSpec) -> np.ndarray:
    """A gait name or a table ``row/row/...`` (one digit per module) as levels (ticks, n)."""
    if text in GAITS:
        return gait_table(text, spec)
    rows = text.split("/")
    if not all(len(r) == spec.n_modules and r.isdigit() for r in rows):
        raise ValueError(
            f"gait {text!r}: give a name ({', '.join(GAITS)}) or rows of "
            f"{spec.n_modules} digits separated by '/'"
        )
    g = np.array([[int(c) for c in r] for r in rows], dtype=np.int64)
    if g.max() >= spec.n_levels:
        raise ValueError(f"gait {text!r}: levels must be in 0..{spec.n_levels - 1}")
    return g


def visited(gait: np.ndarray) -> list[tuple[int, int]]:
    """The inputs ``(level_now, level_prev)`` of module 1 before each row is played."""
    m1, p = np.asarray(gait)[:, 0], len(gait)
    return [(int(m1[(t - 1) % p]), int(m1[(t - 2) % p])) for t in range(p)]


def _groups(spec: RobotSpec) -> list[tuple[str, list[int]]]:
    n = spec.n_modules
    out = [(f"module {j + 1}", [j]) for j in range(n)]
    for t in dict.fromkeys(spec.pattern):
        members = [j for j in range(n) if spec.pattern[j] == t]
        out.append((f"type {t}", members))
        if 0 in members and len(members) > 2:
            out.append((f"type {t} without module 1", members[1:]))
    return out


def moves(gait: np.ndarray, spec: RobotSpec) -> Iterator[tuple[Move, TablePolicy]]:
    """Every one-move change of `gait` (each resulting table once) with its policy."""
    policy = TablePolicy.from_gait(gait, spec.n_levels)
    seen = {policy.table.tobytes()}
    for x in visited(gait):
        for group, members in _groups(spec):
            for level in range(spec.n_levels):
                table = policy.table.copy()
                table[x[0], x[1], members] = level
                if table.tobytes() in seen:
                    continue
                seen.add(table.tobytes())
                yield Move(group, x, level), TablePolicy(table)


def neighbours(env, gait, *, top: int | None = None) -> list[Move]:
    """The moves of `gait` (a table, or as `parse_gait` reads it) with their speeds on
    `env`, fastest first (`top`: only that many)."""
    spec = env.unwrapped.robot
    g = parse_gait(gait, spec) if isinstance(gait, str) else np.asarray(gait)
    check_int(top, "top", 1, none_ok=True)
    out = [Move(m.group, m.inputs, m.level, evaluate(env, pi).bl_per_s) for m, pi in moves(g, spec)]
    out.sort(key=lambda m: -m.bl_per_s)
    return out[:top]
