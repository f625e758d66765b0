"""Online hill climbing over the policy table: a yardstick for "a learner that compares fairly".

The controller plays a policy table (the controller's own class, `multiped_lite.policy`) and
improves it one entry at a time while the robot walks: it measures the incumbent's forward
progress over a few ticks, plays a trial table with one entry changed (one module's output
at one phase the robot visits, or with probability `p_type` the same change for every
other module of that module's type), measures the trial the same way, keeps the trial if it
went further and otherwise measures the incumbent again (so every comparison is made in the
same gait context, just before). A few `settle` ticks after each switch are not counted.

It has no model of the reward and no memory beyond the incumbent: what it reaches within a
tick budget shows how hard the gait landscape is for any learner that changes one thing at
a time, with the fairest comparison an online learner can make. Every tick counts toward
the budget (like SPI and Q-learning it learns on one robot, one tick per training tick).
"""

from __future__ import annotations

import numpy as np

from multiped_lite.baselines.simple import check_fraction, check_learner
from multiped_lite.limits import MAX_TICKS, check_choice, check_int

STAGES = ("settle", "measure")


class HillClimb:
    """Online coordinate ascent (``act`` / ``observe_step`` / ``greedy_action``).

    Parameters
    ----------
    pattern, n_levels : the robot (module types, output levels).
    settle : ticks after a switch of table that are not measured.
    measure : ticks over which a table's forward progress is summed.
    p_type : probability that a change applies to every module of the chosen module's type
        (never to module 1, whose output is the shared clock).
    random_state : seed (initial random table and the proposals).
    """

    def __init__(
        self,
        pattern: str = "SLSLSL",
        n_levels: int = 3,
        *,
        settle: int = 2,
        measure: int = 6,
        p_type: float = 0.5,
        random_state: int | None = None,
    ) -> None:
        check_learner(pattern, n_levels, random_state)
        check_int(settle, "settle", 0, MAX_TICKS)
        check_int(measure, "measure", 1, MAX_TICKS)
        check_fraction(p_type, "p_type")
        self.pattern, self.n_levels = pattern, n_levels
        self.settle, self.measure, self.p_type = settle, measure, p_type
        self.random_state = random_state
        self.reset()

    def reset(self) -> HillClimb:
        k, n = self.n_levels, len(self.pattern)
        self.rng_ = np.random.default_rng(self.random_state)
        self.table_ = self.rng_.integers(0, k, (k, k, n)).astype(np.int64)  # the incumbent
        self.trial_: np.ndarray | None = None  # the table on trial (None: incumbent plays)
        self.value_: float | None = None  # incumbent's progress over its last measurement
        self.n_trials_ = self.n_adopted_ = 0
        self._stage, self._left, self._sum = "settle", self.settle, 0.0
        self._phases: list[tuple[int, int]] = []  # inputs seen while measuring
        self._last_phases: list[tuple[int, int]] = []
        return self

    @property
    def playing(self) -> np.ndarray:
        return self.table_ if self.trial_ is None else self.trial_

    def act(self, obs, tick: int) -> np.ndarray:
        x = (int(obs[0]), int(obs[1]))
        if self._stage == "settle" and self._left <= 0:
            self._stage, self._left, self._sum, self._phases = "measure", self.measure, 0.0, []
        if self._stage == "measure":
            self._phases.append(x)
        return self.playing[x].copy()

    def greedy_action(self, obs) -> np.ndarray:
        return self.table_[int(obs[0]), int(obs[1])].copy()

    def observe_step(self, obs, reward: float, info: dict) -> None:
        """After `env.step`: count the tick's forward progress, switch tables when due."""
        self._left -= 1
        if self._stage != "measure":  # the stage act() played this tick in
            return
        self._sum += float(reward)
        if self._left > 0:
            return
        v, self._last_phases = self._sum, list(dict.fromkeys(self._phases))
        if self.trial_ is None:  # the incumbent was measured: propose a trial
            self.value_ = v
            self.trial_ = self._propose()
            self.n_trials_ += 1
        else:
            if v > self.value_ + 1e-12 or (v == self.value_ == 0.0):
                self.table_, self.value_ = self.trial_, v
                self.n_adopted_ += 1
                self.trial_ = self._propose()  # the new incumbent was just measured
                self.n_trials_ += 1
            else:
                self.trial_ = None  # measure the incumbent again, in the current context
        self._stage, self._left = "settle", self.settle

    def _propose(self) -> np.ndarray:
        """The incumbent with one entry (or one type's entries) at a visited phase changed."""
        rng, k, types = self.rng_, self.n_levels, self.pattern
        phases = self._last_phases or [(0, 0)]
        while True:
            now, prev = phases[int(rng.integers(len(phases)))]
            j = int(rng.integers(len(types)))
            level = int(rng.integers(k))
            if self.table_[now, prev, j] != level:
                break
        js = [j]
        if j > 0 and rng.random() < self.p_type:
            js = [i for i in range(1, len(types)) if types[i] == types[j]]
        trial = self.table_.copy()
        trial[now, prev, js] = level
        return trial

    def observe_cycle(self, first_tick: int, last_tick: int, r: float, **info) -> None:
        pass  # it measures forward progress directly, not the cycle reward

    # --- checkpoints (see multiped_lite.checkpoint) ---------------------------------------
    def get_params(self) -> dict:
        keys = ["pattern", "n_levels", "settle", "measure", "p_type", "random_state"]
        return {key: getattr(self, key) for key in keys}

    def state_dict(self) -> tuple[dict, dict]:
        state = {
            "rng": self.rng_.bit_generator.state,
            "value": self.value_,
            "n_trials": self.n_trials_,
            "n_adopted": self.n_adopted_,
            "stage": self._stage,
            "left": self._left,
            "sum": self._sum,
            "phases": [list(p) for p in self._phases],
            "last_phases": [list(p) for p in self._last_phases],
            "on_trial": self.trial_ is not None,
        }
        arrays = {"table": self.table_}
        if self.trial_ is not None:
            arrays["trial"] = self.trial_
        return state, arrays

    def load_state_dict(self, state: dict, arrays: dict) -> None:
        k, n = self.n_levels, len(self.pattern)
        for name in ("table", "trial") if state["on_trial"] else ("table",):
            a = np.asarray(arrays[name])
            if a.shape != (k, k, n) or a.min() < 0 or a.max() >= k:
                raise ValueError(f"hill-climb {name} of shape {a.shape} does not fit {(k, k, n)}")
        self.table_ = np.array(arrays["table"], dtype=np.int64)
        self.trial_ = np.array(arrays["trial"], dtype=np.int64) if state["on_trial"] else None
        self.rng_.bit_generator.state = state["rng"]
        self.value_ = state["value"]
        self.n_trials_, self.n_adopted_ = int(state["n_trials"]), int(state["n_adopted"])
        check_choice(state["stage"], "hill-climb stage", STAGES)
        self._stage, self._left, self._sum = state["stage"], int(state["left"]), state["sum"]
        self._phases = [tuple(p) for p in state["phases"]]
        self._last_phases = [tuple(p) for p in state["last_phases"]]

    def __repr__(self) -> str:
        return (
            f"HillClimb(settle={self.settle}, measure={self.measure}, p_type={self.p_type}, "
            f"{self.n_trials_} trials, {self.n_adopted_} adopted)"
        )
