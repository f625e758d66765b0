"""The kit's bounds on sizes and numbers, and the checks that name a bad value.

The bounds come from memory and time on a laptop-sized machine: a training run keeps its
history (inputs, actions, progress) and its experience (one record per module and tick) in
memory, so the longest run allowed is the one that fits in :data:`MEMORY_BUDGET_BYTES`, and
never more than :data:`MAX_TICKS` (about 29 days of robot time; hours of computing).

>>> check_seed(3)
3
>>> check_seed(-1)
Traceback (most recent call last):
...
ValueError: seed=-1 must be an integer in 0..4294967295
>>> max_ticks(6) > 10**6
True
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

MAX_SEED = 2**32 - 1
"""Seeds are 32-bit unsigned integers (what numpy, gymnasium and PyBullet all accept)."""

MAX_TICKS = 10_000_000
"""The longest run in ticks, whatever the robot (time: ~3 h of lite training at 6 modules)."""

MEMORY_BUDGET_BYTES = 4 * 2**30
"""What one run's history and experience may hold in memory."""

# one training tick keeps: obs (2 int64), actions (n int64), progress and forward (2 float64)
# in the history; one experience record per module (tick int64, neuron int16, 2 inputs
# int16, output int16, reward float64, cycle int64 = 32 bytes), doubled while it grows
_HISTORY_BYTES = 8 * 4
_RECORD_BYTES = 2 * 32

MAX_RECORDS = MEMORY_BUDGET_BYTES // _RECORD_BYTES
"""The most records an experience (in memory or in a file) may hold."""


def max_ticks(n_modules: int) -> int:
    """The longest training run for a robot of `n_modules` modules."""
    per_tick = _HISTORY_BYTES + 8 * n_modules + _RECORD_BYTES * n_modules
    return int(min(MAX_TICKS, MEMORY_BUDGET_BYTES // per_tick))


def check_int(
    value: Any, name: str, lo: int | None = None, hi: int | None = None, *, none_ok=False
) -> int | None:
    """`value` as an int within lo..hi (bools, floats and strings refused), or ValueError."""
    if value is None and none_ok:
        return None
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name}={value!r} must be an integer, got {type(value).__name__}")
    v = int(value)
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        lo_s = "" if lo is None else str(lo)
        hi_s = "" if hi is None else str(hi)
        if hi is None:
            raise ValueError(f"{name}={v} must be an integer >= {lo_s}")
        if lo is None:
            raise ValueError(f"{name}={v} must be an integer <= {hi_s}")
        raise ValueError(f"{name}={v} must be an integer in {lo_s}..{hi_s}")
    return v


def check_seed(seed: Any, name: str = "seed") -> int:
    """A seed in 0..MAX_SEED, or a ValueError / TypeError naming it."""
    return check_int(seed, name, 0, MAX_SEED)


def check_ticks(ticks: Any, n_modules: int, name: str = "ticks") -> int:
    """A run length in 1..max_ticks(n_modules), or an error naming the bound and why."""
    hi = max_ticks(n_modules)
    v = check_int(ticks, name, 1)
    if v > hi:
        raise ValueError(
            f"{name}={v} is more than {hi} ticks, the longest run the kit keeps in memory "
            f"for {n_modules} modules"
        )
    return v


def check_real(
    value: Any,
    name: str,
    lo: float | None = None,
    hi: float | None = None,
    *,
    open_lo: bool = False,
    open_hi: bool = False,
    none_ok: bool = False,
    of: str = "",
) -> float | None:
    """`value` as a finite float within lo..hi (open ends: `open_lo`, `open_hi`), or a
    TypeError / ValueError ``"{name}={value}{of} must be ..."``; bools and strings refused.

    >>> check_real(2, "alpha", 0, 1, open_lo=True, open_hi=True)
    Traceback (most recent call last):
    ...
    ValueError: alpha=2 must be a finite number in (0, 1)
    """
    if value is None and none_ok:
        return None
    if isinstance(value, np.ndarray) and value.shape == ():
        value = value[()]
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name}={value!r}{of} must be a number, got {type(value).__name__}")
    try:
        v = float(value)
    except OverflowError:
        raise ValueError(f"{name}={str(value)[:12]}...{of} is too large for a number") from None
    below = lo is not None and (v <= lo if open_lo else v < lo)
    above = hi is not None and (v >= hi if open_hi else v > hi)
    if not math.isfinite(v) or below or above:
        if lo is not None and hi is not None:
            span = f" in {'(' if open_lo else '['}{lo}, {hi}{')' if open_hi else ']'}"
        elif lo is not None:
            span = f" {'>' if open_lo else '>='} {lo}"
        elif hi is not None:
            span = f" {'<' if open_hi else '<='} {hi}"
        else:
            span = ""
        raise ValueError(f"{name}={value}{of} must be a finite number{span}")
    return v


def check_choice(value: Any, name: str, choices: tuple[str, ...], note: str = "") -> str:
    """`value` if it is one of the strings `choices`, else a ValueError listing them.

    >>> check_choice("lite", "sim", ("lite", "bullet"))
    'lite'
    >>> check_choice("mujoco", "sim", ("lite", "bullet"))
    Traceback (most recent call last):
    ...
    ValueError: unknown sim 'mujoco': use one of lite, bullet
    """
    if not isinstance(value, str) or value not in choices:
        shown = repr(value) if len(repr(value)) <= 100 else repr(value)[:100] + "..."
        raise ValueError(f"unknown {name} {shown}{note}: use one of {', '.join(choices)}")
    return value


def check_bool(value: Any, name: str) -> bool:
    """`value` if it is True or False, else a TypeError naming it."""
    if not isinstance(value, bool | np.bool_):
        raise TypeError(f"{name}={value!r} must be True or False, got {type(value).__name__}")
    return bool(value)
