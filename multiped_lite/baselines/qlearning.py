"""Tabular Q-learning on the same inputs and outputs as the logic neurons.

The state is the shared input ``(level_now, level_prev)`` of module 1; the action one level
per module. ``mode="independent"``: one learner per module, each with its own table over
its own level, all fed the shared reward. ``mode="joint"``: one table over every joint
action (only where there are at most `max_joint_actions`). The reward is the dense
forward progress of each tick (``reward="progress"``, standard RL) or the paper's cycle
reward given to every tick of the cycle when it closes (``reward="cycle"``).
"""

from __future__ import annotations

import itertools

import numpy as np

from multiped_lite.baselines.simple import check_fraction, check_learner, check_positive
from multiped_lite.limits import check_choice, check_int

MODES = ("independent", "joint")
REWARDS = ("progress", "cycle")


class QLearning:
    """ε-greedy tabular Q-learning controller (``act`` / ``observe_step`` / ``greedy_action``)."""

    def __init__(
        self,
        pattern: str = "SLSLSL",
        n_levels: int = 3,
        *,
        mode: str = "independent",
        reward: str = "progress",
        alpha: float = 0.2,
        gamma: float = 0.9,
        epsilon: float = 0.1,
        reward_scale: float = 100.0,
        max_joint_actions: int = 4096,
        random_state: int | None = None,
    ) -> None:
        check_choice(mode, "mode", MODES)
        check_choice(reward, "reward", REWARDS)
        check_learner(pattern, n_levels, random_state)
        for name, v in (("alpha", alpha), ("gamma", gamma), ("epsilon", epsilon)):
            check_fraction(v, name)
        check_positive(reward_scale, "reward_scale")
        check_int(max_joint_actions, "max_joint_actions", 1)
        n = len(pattern)
        if mode == "joint" and n_levels**n > max_joint_actions:
            raise ValueError(
                f"a joint Q-table over {n_levels}^{n} actions is too large "
                f"(max_joint_actions={max_joint_actions}): use mode='independent'"
            )
        self.pattern, self.n_levels, self.mode, self.reward = pattern, n_levels, mode, reward
        self.alpha, self.gamma, self.epsilon = alpha, gamma, epsilon
        self.reward_scale = reward_scale
        self.random_state = random_state
        self.reset()

    def reset(self) -> QLearning:
        n, k = len(self.pattern), self.n_levels
        self.rng_ = np.random.default_rng(self.random_state)
        if self.mode == "independent":
            self.q_ = np.zeros((n, k * k, k))
        else:
            self.q_ = np.zeros((k * k, k**n))
            self._joint = np.array(list(itertools.product(range(k), repeat=n)), dtype=np.int64)
        self._pending: list[tuple[int, int, np.ndarray]] = []  # (tick, state, action)
        self._last: tuple[int, np.ndarray] | None = None
        return self

    def _state(self, obs) -> int:
        return int(obs[0]) * self.n_levels + int(obs[1])

    def _argmax(self, values: np.ndarray, rng) -> int:
        best = np.flatnonzero(values >= values.max() - 1e-12)
        return int(best[0] if rng is None else rng.choice(best))

    def _choose(self, s: int, explore: bool) -> np.ndarray:
        rng, k, n = self.rng_, self.n_levels, len(self.pattern)
        if self.mode == "independent":
            a = np.array([self._argmax(self.q_[i, s], rng if explore else None) for i in range(n)])
            if explore:
                mask = rng.random(n) < self.epsilon
                a[mask] = rng.integers(0, k, int(mask.sum()))
            return a.astype(np.int64)
        if explore and rng.random() < self.epsilon:
            j = int(rng.integers(self._joint.shape[0]))
        else:
            j = self._argmax(self.q_[s], rng if explore else None)
        return self._joint[j].copy()

    def act(self, obs, tick: int) -> np.ndarray:
        s = self._state(obs)
        a = self._choose(s, explore=True)
        self._last = (s, a)
        if self.reward == "cycle":
            self._pending.append((tick, s, a))
        return a

    def greedy_action(self, obs) -> np.ndarray:
        return self._choose(self._state(obs), explore=False)

    def _update(self, s: int, a: np.ndarray, r: float, s2: int) -> None:
        r = r * self.reward_scale
        if self.mode == "independent":
            idx = np.arange(len(self.pattern))
            target = r + self.gamma * self.q_[idx, s2].max(axis=1)
            self.q_[idx, s, a] += self.alpha * (target - self.q_[idx, s, a])
        else:
            j = int(np.ravel_multi_index(tuple(a), (self.n_levels,) * len(self.pattern)))
            target = r + self.gamma * self.q_[s2].max()
            self.q_[s, j] += self.alpha * (target - self.q_[s, j])

    def observe_step(self, obs, reward: float, info: dict) -> None:
        """After `env.step`: learn from the dense progress (reward="progress")."""
        if self.reward == "progress" and self._last is not None:
            s, a = self._last
            self._update(s, a, reward, self._state(obs))

    def observe_cycle(self, first_tick: int, last_tick: int, r: float, **info) -> None:
        """A step cycle closed: with reward="cycle", learn r for each of its ticks."""
        if self.reward != "cycle":
            return
        todo = [p for p in self._pending if first_tick <= p[0] <= last_tick]
        self._pending = [p for p in self._pending if p[0] > last_tick]
        for (_, s, a), nxt in zip(todo, todo[1:] + [None], strict=True):
            s2 = nxt[1] if nxt is not None else s
            self._update(s, a, r, s2)

    # --- checkpoints (see multiped_lite.checkpoint) ---------------------------------------
    def get_params(self) -> dict:
        keys = ["pattern", "n_levels", "mode", "reward", "alpha", "gamma", "epsilon"]
        keys += ["reward_scale", "random_state"]
        return {k: getattr(self, k) for k in keys}

    def state_dict(self) -> tuple[dict, dict]:
        pending = [[t, s, a.tolist()] for t, s, a in self._pending]
        last = None if self._last is None else [self._last[0], self._last[1].tolist()]
        state = {"rng": self.rng_.bit_generator.state, "pending": pending, "last": last}
        return state, {"q": self.q_}

    def load_state_dict(self, state: dict, arrays: dict) -> None:
        if arrays["q"].shape != self.q_.shape:
            raise ValueError(f"Q-table shape {arrays['q'].shape} does not fit {self.q_.shape}")
        self.q_ = np.array(arrays["q"], dtype=float)
        self.rng_.bit_generator.state = state["rng"]
        self._pending = [(t, s, np.array(a, dtype=np.int64)) for t, s, a in state["pending"]]
        last = state["last"]
        self._last = None if last is None else (last[0], np.array(last[1], dtype=np.int64))

    def __repr__(self) -> str:
        return f"QLearning(mode={self.mode!r}, reward={self.reward!r}, epsilon={self.epsilon})"
