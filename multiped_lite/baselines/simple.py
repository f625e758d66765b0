"""The simplest comparisons: a random policy, the hand-written gaits, and any fixed policy
run as a (non-learning) controller."""

from __future__ import annotations

import math
import numbers

import numpy as np

from multiped_lite.gaits import gait_table
from multiped_lite.limits import MAX_SEED, check_int
from multiped_lite.policy import TablePolicy
from multiped_lite.robot import RobotSpec


def check_learner(pattern, n_levels, random_state) -> None:
    """A learner's robot (as `RobotSpec` checks it) and seed (None or 0..MAX_SEED)."""
    RobotSpec(pattern=pattern, n_levels=n_levels)
    check_int(random_state, "random_state", 0, MAX_SEED, none_ok=True)


def check_fraction(value, name: str) -> float:
    """`value` as a float in [0, 1], or an error naming it."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not 0 <= value <= 1:
        raise ValueError(f"{name}={value!r} must be a number in [0, 1]")
    return float(value)


def check_positive(value, name: str) -> float:
    """`value` as a finite float > 0, or an error naming it."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not 0 < value < math.inf:
        raise ValueError(f"{name}={value!r} must be a finite number > 0")
    return float(value)


class RandomPolicy:
    """Uniformly random levels every tick; it learns nothing."""

    def __init__(self, pattern: str = "SLSLSL", n_levels: int = 3, *, random_state=None):
        check_learner(pattern, n_levels, random_state)
        self.pattern, self.n_levels, self.random_state = pattern, n_levels, random_state
        self.rng_ = np.random.default_rng(random_state)

    def act(self, obs, tick: int) -> np.ndarray:
        return self.rng_.integers(0, self.n_levels, len(self.pattern)).astype(np.int64)

    greedy_action = None  # no greedy policy: it is measured by its own play

    def observe_cycle(self, first_tick: int, last_tick: int, r: float, **info) -> None:
        pass

    def get_params(self) -> dict:
        return {
            "pattern": self.pattern,
            "n_levels": self.n_levels,
            "random_state": self.random_state,
        }

    def state_dict(self) -> tuple[dict, dict]:
        return {"rng": self.rng_.bit_generator.state}, {}

    def load_state_dict(self, state: dict, arrays: dict) -> None:
        self.rng_.bit_generator.state = state["rng"]


def hand_policy(gait: str, spec: RobotSpec) -> TablePolicy:
    """A hand-written gait (e.g. ``"walk"``) as a policy of the controller's class."""
    return TablePolicy.from_gait(gait_table(gait, spec), spec.n_levels)


class FixedPolicy:
    """A fixed policy (obs -> levels, e.g. a `TablePolicy`) as a controller for
    `multiped_lite.train.train`: it acts and is greedy the same way and learns nothing."""

    def __init__(self, policy) -> None:
        self.policy = policy

    def act(self, obs, tick: int) -> np.ndarray:
        return self.policy(obs)

    def greedy_action(self, obs) -> np.ndarray:
        return self.policy(obs)

    def observe_cycle(self, first_tick: int, last_tick: int, r: float, **info) -> None:
        pass
