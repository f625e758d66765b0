"""The simplest comparisons: a random policy, the hand-written gaits, and any fixed policy
run as a (non-learning) controller."""

from __future__ import annotations

import numpy as np

from multiped_lite.gaits import gait_table
from multiped_lite.policy import TablePolicy
from multiped_lite.robot import RobotSpec


class RandomPolicy:
    """Uniformly random levels every tick; it learns nothing."""

    def __init__(self, pattern: str = "SLSLSL", n_levels: int = 3, *, random_state=None):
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
