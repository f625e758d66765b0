"""Toy tasks for the logic network (no robot), with the environment's interface.

``reset() -> (obs, info)``, ``step(action) -> (obs, reward, terminated, truncated, info)``
with ``info["cycle"] = {"first_tick", "last_tick", "r"}`` when a cycle closes. As in the
robot, a cycle is one pass through the phases by default (``cycle_ticks=None``) and all its
ticks get its mean score (plus noise), so every phase of a cycle shares one reward;
``cycle_ticks=1`` rewards every tick on its own. :func:`run` is the online loop.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

__all__ = ["PhaseToy", "SyncToy", "run"]


class _Toy:
    n_phases: int
    pattern: str
    n_levels: int
    noise: float
    cycle_ticks: int | None

    def __init__(self, random_state: int | None = None) -> None:
        self.rng = np.random.default_rng(random_state)
        self.tick = 0
        self._scores: list[float] = []

    @property
    def input_sizes(self) -> tuple[int, ...]:
        return (self.n_phases,)

    def _obs(self) -> np.ndarray:
        return np.array([self.tick % self.n_phases], dtype=np.int64)

    def reset(self, seed: int | None = None) -> tuple[np.ndarray, dict]:
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        self.tick = 0
        self._scores = []
        return self._obs(), {}

    def step(self, action) -> tuple[np.ndarray, float, bool, bool, dict]:
        a = np.asarray(action, dtype=np.int64)
        phase = self.tick % self.n_phases
        score = self.score(phase, a)
        self._scores.append(score)
        self.tick += 1
        info: dict = {"cycle": None}
        length = self.cycle_ticks or self.n_phases
        if len(self._scores) == length:
            r = float(np.mean(self._scores) + self.rng.normal(0.0, self.noise))
            info["cycle"] = {"first_tick": self.tick - length + 1, "last_tick": self.tick, "r": r}
            self._scores = []
        return self._obs(), score, False, False, info

    def score(self, phase: int, action: np.ndarray) -> float:  # pragma: no cover - abstract
        raise NotImplementedError

    def optimal_action(self, phase: int) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError


class PhaseToy(_Toy):
    """A phase input, one right output per phase, one module different.

    The input is the phase ``t mod len(levels)``. In phase p every module should send
    ``levels[p]``, except module ``odd_module`` (1-based), which should send ``odd_level``
    in phase ``odd_phase``. The reward of a tick is the fraction of modules sending their
    right output (shared by all) plus normal noise.
    """

    def __init__(
        self,
        pattern: str = "SSSS",
        n_levels: int = 3,
        levels: Sequence[int] = (0, 2),
        odd_module: int = 3,
        odd_phase: int = 0,
        odd_level: int = 1,
        noise: float = 0.05,
        cycle_ticks: int | None = None,
        random_state: int | None = None,
    ) -> None:
        super().__init__(random_state)
        self.cycle_ticks = cycle_ticks
        self.pattern, self.n_levels, self.n_phases = pattern, n_levels, len(levels)
        self.odd_module, self.odd_phase, self.odd_level = odd_module, odd_phase, odd_level
        self.noise = noise
        self.targets = np.array([[lv] * len(pattern) for lv in levels], dtype=np.int64)
        self.targets[odd_phase, odd_module - 1] = odd_level

    def optimal_action(self, phase: int) -> np.ndarray:
        return self.targets[phase].copy()

    def score(self, phase: int, action: np.ndarray) -> float:
        return float(np.mean(action == self.targets[phase]))


class SyncToy(_Toy):
    """Reward only when two neuron groups change output together.

    Two phases; group S should send ``s_levels[p]`` and group L ``l_levels[p]`` in phase p
    (so both groups switch at every phase change). A tick scores 1 only when *every* module
    of *both* groups sends its target, else 0: a single module or a single group changing
    alone earns nothing. The cycle reward is the mean score of its ticks plus noise.
    """

    def __init__(
        self,
        pattern: str = "SLSLSL",
        n_levels: int = 3,
        s_levels: Sequence[int] = (2, 0),
        l_levels: Sequence[int] = (0, 2),
        noise: float = 0.05,
        cycle_ticks: int | None = None,
        random_state: int | None = None,
    ) -> None:
        super().__init__(random_state)
        self.cycle_ticks = cycle_ticks
        self.pattern, self.n_levels, self.n_phases = pattern, n_levels, len(s_levels)
        self.noise = noise
        is_s = np.array([c == "S" for c in pattern])
        self.targets = np.array(
            [np.where(is_s, s, el) for s, el in zip(s_levels, l_levels, strict=True)],
            dtype=np.int64,
        )

    def optimal_action(self, phase: int) -> np.ndarray:
        return self.targets[phase].copy()

    def score(self, phase: int, action: np.ndarray) -> float:
        return float(np.all(action == self.targets[phase]))


def run(
    net,
    env,
    n_ticks: int,
    eval_every: int = 0,
    evaluate: Callable | None = None,
) -> list[tuple[int, float]]:
    """The online loop: act, step, observe closed cycles. Returns ``[(tick, evaluate(net))]``
    every ``eval_every`` ticks (default evaluation: :func:`optimal_fraction`)."""
    evaluate = evaluate or (lambda n: optimal_fraction(n, env))
    curve = []
    obs, _ = env.reset()
    for t in range(1, n_ticks + 1):
        a = net.act(obs, t)
        obs, _, _, _, info = env.step(a)
        if info.get("cycle"):
            net.observe_cycle(**info["cycle"])
        if eval_every and t % eval_every == 0:
            curve.append((t, evaluate(net)))
    return curve


def optimal_fraction(net, env) -> float:
    """Fraction of (module, phase) pairs where the greedy output is the optimal one
    (a module without applicable rule counts as wrong)."""
    hits = [
        net.greedy_action([p], default_level=-1) == env.optimal_action(p)
        for p in range(env.n_phases)
    ]
    return float(np.mean(hits))
