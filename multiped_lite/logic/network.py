"""The network of logic neurons sharing one rule base (joint training), learning online.

A :class:`LogicNetwork` holds one :class:`~.neuron.LogicNeuron` per module, records the
experience every tick and re-runs the SPI search when step cycles close. What it is built
with besides its robot is one :class:`~.options.LearnerConfig`; its parts are an
exploration strategy (:mod:`.exploration`), the separation of a broken module
(:mod:`.separation`) and the search (:mod:`.spi`).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np

from multiped_lite.limits import check_int, check_real

from .experience import Experience, check_span
from .exploration import check_removed_state, make_exploration
from .formats import MAX_CODES
from .history import RuleHistory
from .index import RuleIndex, root_levels
from .neuron import Decision, LogicNeuron, check_random_state, check_vocabulary
from .options import LearnerConfig
from .predicates import Vocabulary
from .rules import RuleSet
from .separation import Separation
from .spi import SPISearch
from .state import check_network_state

__all__ = ["LogicNetwork"]


class LogicNetwork:
    """n logic neurons sharing one rule base, learning online from step cycles.

    Typical loop::

        obs, info = env.reset()
        for t in range(1, n_ticks + 1):
            a = net.act(obs, t)
            obs, r, _, _, info = env.step(a)
            net.observe_step(obs, r, info)  # (separate_on="mismatch": the measured levels)
            if info.get("cycle"):
                net.observe_cycle(**info["cycle"])

    Parameters
    ----------
    pattern, n_levels, input_sizes : the robot (see :class:`~.predicates.Vocabulary`);
        ``input_sizes`` default ``(n_levels,)*2`` = (level of module 1 now, at the
        previous tick).
    config : the learner's options (:class:`~.options.LearnerConfig`; default: its defaults).
    random_state : seed; the same seed gives bitwise the same decisions and rules.
    **options : learner options in their flat form, each a field of the config
        (``exploration="type"``, ``alpha=0.1``, ``separate_on="mismatch"``...; see
        :data:`~.options.FLAT_OPTIONS`); they change ``config``.

    Everything is checked here (so also when a checkpoint is resumed): a bad option is a
    ValueError / TypeError naming it, its value and what it may be.

    Attributes: ``config``, ``vocabulary_``, ``neurons_``, ``rules_``, ``experience_``,
    ``search_`` (:class:`~.spi.SPISearch`), ``exploration_`` (the strategy),
    ``separation_`` (:class:`~.separation.Separation`), ``decisions_`` (the last tick's),
    ``n_cycles_``, ``history_`` (:class:`~.history.RuleHistory`: when each rule was in).
    """

    def __init__(
        self,
        pattern: str = "SLSLSL",
        n_levels: int = 3,
        input_sizes: Sequence[int] | None = None,
        *,
        config: LearnerConfig | None = None,
        random_state: int | None = None,
        **options,
    ) -> None:
        if config is not None and not isinstance(config, LearnerConfig):
            raise TypeError(f"config={config!r} must be a LearnerConfig")
        self.config = (config or LearnerConfig()).replace(**options)
        self.pattern = pattern
        self.n_levels = check_int(n_levels, "n_levels", 2, MAX_CODES)
        self.input_sizes = input_sizes
        self.random_state = check_random_state(random_state, generator_ok=False)
        self.reset()  # (checks the robot)

    # ------------------------------------------------------------------ state
    def reset(self) -> LogicNetwork:
        """Forget experience, rules and exploration state (keep the options)."""
        cfg = self.config
        voc = self.vocabulary_ = Vocabulary(
            self.pattern,
            self.n_levels,
            self.input_sizes,
            cfg.output_symbols,
            type_predicates=cfg.type_predicates,
        )
        self.rng_ = np.random.default_rng(self.random_state)
        self.search_ = SPISearch(voc, cfg.search)
        self.experience_ = Experience(
            voc.n_inputs, window=cfg.window, pattern=voc.pattern, n_levels=voc.n_levels
        )
        eps = cfg.exploration.epsilon
        self.neurons_ = [
            LogicNeuron(i, voc, None, eps, cfg.use_roots, self.rng_) for i in range(voc.n_neurons)
        ]
        self.exploration_ = make_exploration(cfg.exploration, voc)
        self.separation_ = Separation(cfg.separation, voc.n_neurons)
        self.groups_ = self.separation_.groups(voc.neuron_types)  # exploration groups
        self.rules_ = RuleSet([], voc)
        self._fallback_levels = np.zeros(voc.n_neurons, dtype=np.int64)
        self.decisions_: list[Decision] = []
        self.n_cycles_ = 0
        self.baseline_: float | None = None  # reward_baseline: the moving average so far
        self.history_ = RuleHistory()
        self._last_tick: int | None = None
        self._sent: list[int] | None = None  # the levels sent at the last tick
        return self

    @property
    def n_neurons(self) -> int:
        return self.vocabulary_.n_neurons

    @property
    def variant_(self) -> dict | None:
        """The held gait variant (None: none; ``exploration="gait"`` only)."""
        return self.exploration_.variant

    @property
    def separated_(self) -> list[list[int]]:
        """[neuron (0-based), tick it is kept apart from] of every module kept apart now."""
        return self.separation_.separated

    @property
    def rejoined_(self) -> list[list[int]]:
        """[neuron, tick kept apart from, tick rejoined from] of every module that rejoined."""
        return self.separation_.rejoined

    def _set_rules(self, rules: RuleSet, tick: int | None) -> None:
        """Decide by ``rules`` from now on (found at ``tick``: the rule history)."""
        voc, apart = self.vocabulary_, self.separation_.apart
        self.rules_ = rules
        self._fallback_levels = (
            root_levels(rules, voc, apart)
            if self.config.greedy_fallback == "roots"
            else np.zeros(voc.n_neurons, dtype=np.int64)
        )
        index = RuleIndex(rules, voc, self.config.use_roots, apart)
        for n in self.neurons_:
            n.set_rules(rules, index)
        self.history_.update(rules, tick)

    @property
    def rule_spans_(self) -> dict[str, list[list]]:
        """Formula -> [[from tick, to tick or None], ...]: when the rule was accepted."""
        return self.history_.spans

    @property
    def first_seen_(self) -> dict[str, int]:
        """Formula -> tick at which the rule was first accepted."""
        return self.history_.first_seen()

    def stable_since(self, formula: str) -> int | None:
        """Tick since which the rule has stayed in the rule base (None: not in it now)."""
        return self.history_.stable_since(formula)

    def fit(self, experience: Experience | None = None) -> LogicNetwork:
        """Run SPI on ``experience`` (default: the network's own) and use the rules."""
        exp = self.experience_ if experience is None else experience
        if isinstance(exp, Experience):
            exp.check_fits(self.vocabulary_.pattern, self.vocabulary_.n_levels)
        self.search_.fit(exp, separate=self.separation_.apart)
        self._set_rules(self.search_.rules_, exp.last_tick)
        return self

    @property
    def fit_seconds_(self) -> float:
        return getattr(self.search_, "fit_seconds_", 0.0)

    # ------------------------------------------------------------------ acting
    def _obs(self, obs) -> tuple[int, ...]:
        x = np.asarray(obs).reshape(-1)
        voc = self.vocabulary_
        if x.shape[0] != voc.n_inputs:
            raise ValueError(f"expected {voc.n_inputs} inputs, got {x.shape[0]}")
        xi = tuple(int(v) for v in x)
        if any(not 0 <= v < s for v, s in zip(xi, voc.input_sizes, strict=True)):
            raise ValueError(f"inputs {xi} outside the ranges {voc.input_sizes}")
        return xi

    def greedy_action(self, obs, default_level: int | None = None) -> np.ndarray:
        """Decisions without exploration and without recording (for evaluation).

        Where no accepted rule applies, ``default_level`` if given (e.g. -1 to mark those
        neurons), else by ``greedy_fallback``: ``"roots"`` — the most general rules decide
        (the output with the best mean reward of the neuron's type), ``"level0"`` — rest.
        """
        x = self._obs(obs)
        if default_level is not None:
            return np.array([n.greedy(x, default_level).level for n in self.neurons_])
        lv = np.array([n.greedy(x, -1).level for n in self.neurons_], dtype=np.int64)
        return np.where(lv < 0, self._fallback_levels, lv)

    def act(self, obs, tick: int) -> np.ndarray:
        """Decide every neuron's output level for this tick and record the experience."""
        tick = self.experience_.check_tick(tick)
        x = self._obs(obs)
        out = self.exploration_.decide(x, self.neurons_, self.groups_, self.rng_)
        self.decisions_ = out
        levels = np.array([d.level for d in out], dtype=np.int64)
        self.experience_.record(tick, x, levels)
        self.exploration_.record(tick, x)
        self._sent = levels.tolist()
        self._last_tick = tick
        return levels

    # ------------------------------------------------------------------ learning
    def observe_step(self, obs, reward: float, info: dict) -> None:
        """After a tick (`multiped_lite.train` calls it): with ``separate_on="mismatch"``,
        compare every module's measured level ``info["levels"]`` with the level it was sent
        and keep apart a module that no longer follows its commands (:meth:`separate`), or
        let one that follows again rejoin its type (:meth:`rejoin`)."""
        if self.config.separation.separate_on == "never" or self._sent is None:
            return
        if "levels" not in info:
            return
        leave, back = self.separation_.observe(self._sent, info["levels"], self._last_tick)
        for j, since in leave:
            self.separate(j, since)
        for j, since in back:
            self.rejoin(j, since)

    def separate(self, neuron: int, since_tick: int) -> None:
        """Keep module ``neuron`` (0-based) apart from its type from ``since_tick`` on.

        Its records before that tick describe a module that no longer exists and are
        forgotten; it becomes its own exploration group (explores and plays gait variants on
        its own); the search gives it roots of its own and learns its rules from its own
        records (all name ``i=j``), while the general and type rules keep being learned from
        the others. The rules are refitted at once.
        """
        if not 0 <= neuron < self.n_neurons:
            raise ValueError(f"neuron {neuron} outside 0..{self.n_neurons - 1}")
        if self.separation_.keep_apart(neuron, since_tick):
            self._regrouped(neuron, since_tick)

    def rejoin(self, neuron: int, since_tick: int) -> None:
        """Module ``neuron`` (0-based), kept apart, follows its commands again (repaired)
        since ``since_tick``: it rejoins its type. Its records from before that tick (of the
        broken module) are forgotten, its rules of its own go, it explores with its type
        again; the rules are refitted at once."""
        if self.separation_.rejoin(neuron, since_tick):
            self._regrouped(neuron, since_tick)

    def _regrouped(self, neuron: int, since_tick: int) -> None:
        """After `neuron` left or rejoined its type: forget its records before
        `since_tick` (of the module as it was), drop the held variant (measured on the robot
        before the change) and refit the rules at once."""
        self.groups_ = self.separation_.groups(self.vocabulary_.neuron_types)
        self.experience_.forget([neuron], since_tick)
        self.exploration_.drop_variant()
        self.search_.fit(self.experience_, separate=self.separation_.apart)
        self._set_rules(self.search_.rules_, self._last_tick)

    def observe_cycle(self, first_tick: int, last_tick: int, r: float, **info) -> int:
        """A step cycle closed: reward ticks ``first..last`` with ``r``, update the rules.

        Extra keys of the environment's ``info["cycle"]`` are ignored. Returns the number
        of records that got the reward.
        """
        first_tick, last_tick = check_span(first_tick, last_tick)
        n = self.experience_.assign_reward(first_tick, last_tick, self._relative(r))
        self.n_cycles_ += 1
        if self.n_cycles_ % self.config.refit_every == 0:
            self.search_.fit(self.experience_, separate=self.separation_.apart)
            self._set_rules(self.search_.rules_, last_tick)
        self.exploration_.cycle_closed(
            first_tick, last_tick, self.neurons_, self.groups_, self.rng_
        )
        return n

    def _relative(self, r: float) -> float:
        """The reward the records of a cycle get: `r`, or with ``reward_baseline`` `r`
        minus the moving average of the earlier cycles' rewards (0 for the first cycle),
        the average then updated with `r`."""
        rate = self.config.reward_baseline
        if rate is None:
            return r
        r = check_real(r, "the cycle's reward r")
        base = self.baseline_
        self.baseline_ = float(r) if base is None else (1 - rate) * base + rate * float(r)
        return 0.0 if base is None else float(r) - base

    # ------------------------------------------------------------------ checkpoints
    def get_params(self) -> dict:
        """The parameters (JSON-able): ``LogicNetwork(**net.get_params())`` is a twin."""
        sizes = self.input_sizes
        return {
            "pattern": self.pattern,
            "n_levels": self.n_levels,
            "input_sizes": None if sizes is None else [int(s) for s in sizes],
            "random_state": self.random_state,
            **self.config.options(),
        }

    def state_dict(self) -> tuple[dict, dict[str, np.ndarray]]:
        """(JSON-able state, arrays) from which :meth:`load_state_dict` continues bitwise
        (a snapshot: nothing in it changes with the network)."""
        exp_head, arrays = self.experience_.state()
        apart, apart_arrays = self.separation_.state()
        state = {
            "rng": self.rng_.bit_generator.state,
            "experience": exp_head,
            "rules": self.rules_.to_dict(),
            "n_cycles": self.n_cycles_,
            **self.exploration_.state(),
            "last_tick": self._last_tick,
            "rule_spans": {f: [list(s) for s in sp] for f, sp in self.rule_spans_.items()},
            **apart,
            "sent": self._sent,
            "baseline": self.baseline_,
        }
        return state, {**{f"exp.{k}": a for k, a in arrays.items()}, **apart_arrays}

    def load_state_dict(self, state: dict, arrays: dict[str, np.ndarray]) -> None:
        """Restore a :meth:`state_dict` (into a network built with the same parameters);
        a state that does not fit raises ValueError / TypeError naming the field, and
        leaves the network as it was."""
        voc, n = self.vocabulary_, self.n_neurons
        state = check_network_state(state, n, voc.n_levels, self.rng_)
        check_removed_state(state)
        experience = self._saved_experience(state, arrays)
        rules = RuleSet.from_dict(state["rules"], "state rules")
        check_vocabulary(rules, voc)
        exploration = make_exploration(self.config.exploration, voc)
        exploration.load_state(state)
        separation = Separation(self.config.separation, n)
        separation.load_state(state, arrays)
        self.reset()  # (everything is checked: from here on the network changes)
        self.experience_ = experience
        self.exploration_, self.separation_ = exploration, separation
        self.groups_ = separation.groups(voc.neuron_types)
        self._sent = state.get("sent")
        self._set_rules(rules, None)
        spans = state.get("rule_spans", {})
        self.history_ = RuleHistory({f: [list(s) for s in sp] for f, sp in spans.items()})
        self.rng_.bit_generator.state = state["rng"]
        self.n_cycles_ = int(state["n_cycles"])
        self.baseline_ = state.get("baseline")
        self._last_tick = state["last_tick"]

    def _saved_experience(self, state: dict, arrays: dict) -> Experience:
        """The experience of a saved state (one of an older version knows no robot: this)."""
        voc = self.vocabulary_
        head = state["experience"]
        if isinstance(head, dict):
            head = {**head, "pattern": head.get("pattern") or voc.pattern}
            head["n_levels"] = head.get("n_levels") or voc.n_levels
        exp_arrays = {k[4:]: a for k, a in arrays.items() if k.startswith("exp.")}
        fits = (voc.pattern, voc.n_levels)
        experience = Experience.from_state(head, exp_arrays, "state experience", fits)
        if experience.n_inputs != voc.n_inputs:
            raise ValueError("the saved experience does not fit this network's inputs")
        return experience

    # ------------------------------------------------------------------ explaining
    def explain(self, obs=None, neuron: int | None = None) -> str:
        """Which rule decided for each neuron: the last decisions, or greedy ones for ``obs``.

        ``neuron`` is 1-based (module number) as in the paper.
        """
        if obs is None:
            if not self.decisions_:
                return "no decision yet"
            ds = self.decisions_
            if neuron is not None:
                return str(ds[neuron - 1])
            v = self.variant_
            head = "last decisions:" + ("" if v is None else f" (gait variant held: {v})")
            return "\n".join([head, *(str(d) for d in ds)])
        x = self._obs(obs)
        ids = range(self.n_neurons) if neuron is None else [neuron - 1]
        return "\n".join(self.neurons_[i].explain(x) for i in ids)

    def policy_table(self) -> dict[tuple[int, ...], np.ndarray]:
        """Greedy output level of every neuron for every input combination."""
        sizes = self.vocabulary_.input_sizes
        return {x: self.greedy_action(x) for x in itertools.product(*[range(s) for s in sizes])}

    def __repr__(self) -> str:
        return (
            f"LogicNetwork(pattern={self.pattern!r}, n_levels={self.n_levels}, "
            f"exploration={self.config.exploration.scheme!r}, {len(self.experience_)} records, "
            f"{self.n_cycles_} cycles, {len(self.rules_.accepted())} rules)"
        )
