"""Logic neurons and the network of neurons sharing one rule base (joint training).

A :class:`LogicNeuron` controls one module. For its current inputs it takes, for every
candidate output y, the applicable rules concluding ``output(i) = y`` (most specific first)
and sends the output whose rule predicts the highest reward. With no applicable rule it
explores, and with a small probability it explores anyway.

A :class:`LogicNetwork` holds one neuron per module, records the experience every tick and
re-runs the SPI search when step cycles close. Exploration is a network-level policy
(DESIGN.md §3): ``"neuron"`` is the paper's scheme (every neuron draws on its own);
``"type"`` shares the exploration draw and the explored level among the modules of one
type; ``"gait"`` adds whole-gait exploration: at a cycle start, with probability
``gait_prob``, one type's output in one phase of the last cycle is switched to a non-greedy
level and held for ``gait_hold`` cycles.

With ``separate_on="mismatch"`` (the kit) a module whose measured level stops following
the level it was sent (a reversed, stuck or weakened motor) is *kept apart* from its type:
it explores on its own and its rules, learned from its own records, all name it (``i=j``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from multiped_lite.limits import (
    MAX_RECORDS,
    MAX_TICKS,
    check_bool,
    check_int,
    check_real,
    check_seed,
)

from .experience import Experience, check_span
from .formats import MAX_CODES
from .predicates import InputPredicate, NeuronPredicate, TypePredicate, Vocabulary
from .rules import Rule, RuleSet
from .spi import SPISearch

__all__ = ["Decision", "LogicNeuron", "LogicNetwork", "EXPLORATION"]

EXPLORATION = ("neuron", "type", "gait")
DECIDE_ON = ("estimate", "recent")
GAIT_MODES = ("phase", "cycle")
GREEDY_FALLBACKS = ("roots", "level0")
VARIANT_SCOPES = ("type", "module", "both")
VARIANT_ORDERS = ("random", "sweep")
VARIANT_CREDITS = ("all", "variant")
SEPARATE_ON = ("never", "mismatch")
MAX_WINDOW_TICKS = 100_000
"""The longest mismatch window (the ring holds that many ticks of every module)."""


def _check_random_state(random_state, generator_ok: bool = True):
    """None, a seed in 0..2**32-1 or (`generator_ok`) a numpy Generator; else an error."""
    if random_state is None or (generator_ok and isinstance(random_state, np.random.Generator)):
        return random_state
    return check_seed(random_state, "random_state")


@dataclass(frozen=True)
class Decision:
    """One neuron's decision at one tick and why it was taken."""

    neuron: int  # 0-based
    inputs: tuple[int, ...]
    level: int
    symbol: str
    rule: Rule | None  # the rule that decided (None: exploration or no rule)
    values: tuple[float, ...]  # predicted reward per level (nan: no applicable rule)
    reason: str  # "rule", "explore", "no rule", "gait variant"

    def __str__(self) -> str:
        head = f"module {self.neuron + 1}: input={list(self.inputs)} -> output(i)={self.symbol}"
        if self.reason == "rule":
            return f"{head} by rule #{self.rule.id} {self.rule}"
        if self.reason == "gait variant":
            return f"{head} (held gait variant under exploration)"
        if self.reason == "explore":
            return f"{head} (exploration)"
        return f"{head} (no applicable rule)"


class _RuleIndex:
    """Accepted rules grouped for fast lookup of the applicable rules of a neuron."""

    def __init__(
        self,
        rules: RuleSet | None,
        vocabulary: Vocabulary,
        use_roots: bool,
        values: dict[int, float] | None = None,
        separate=(),
    ) -> None:
        self.vocabulary = vocabulary
        self.separate = tuple(separate)  # neurons kept apart: only rules naming them apply
        self.decision_values = values or {}  # rule id -> value that decides (default: estimate)
        self.cache: dict[tuple[int, tuple[int, ...]], tuple[np.ndarray, tuple]] = {}
        self.entries: list[tuple[Rule, int, str | None, dict[int, int], int]] = []
        for r in rules or ():
            if r.is_root and not use_roots:
                continue
            neuron = next((p.j - 1 for p in r.premise if isinstance(p, NeuronPredicate)), -1)
            mtype = next((p.module_type for p in r.premise if isinstance(p, TypePredicate)), None)
            conds = {p.k - 1: p.value for p in r.premise if isinstance(p, InputPredicate)}
            sym = vocabulary.symbol_index.get(r.conclusion.symbol, -1)
            self.entries.append((r, neuron, mtype, conds, sym))
        self._arrays()

    def _arrays(self) -> None:
        """The entries as arrays, most specific first; then the higher estimate; then the
        lower id (the order in which a rule decides a level)."""
        voc = self.vocabulary
        ent = sorted(self.entries, key=lambda e: (-e[0].specificity, -e[0].estimate, e[0].id))
        R, n = len(ent), voc.n_neurons
        self.ranked = [e[0] for e in ent]
        dv = self.decision_values
        self.ranked_values = np.array([dv.get(r.id, r.estimate) for r in self.ranked], float)
        self.cond_on = np.zeros((R, voc.n_inputs), bool)
        self.cond_value = np.zeros((R, voc.n_inputs), np.int64)
        self.scope = np.zeros((R, n), bool)  # the rule speaks about neuron i
        self.level = np.full((R, n), -1, np.int64)  # neuron i's level of its conclusion
        ntypes = np.array(voc.neuron_types)
        for q, (_, j, mtype, conds, sym) in enumerate(ent):
            for k, v in conds.items():
                self.cond_on[q, k] = True
                self.cond_value[q, k] = v
            self.scope[q] = (ntypes == mtype) if mtype is not None else True
            if j >= 0:
                self.scope[q] &= np.arange(n) == j
            elif self.separate:
                self.scope[q, list(self.separate)] = False
            eq = voc.symbol_table == sym
            has = eq.any(axis=1)
            self.level[q] = np.where(has, eq.argmax(axis=1), -1)

    def values(self, neuron: int, inputs: tuple[int, ...]) -> tuple[np.ndarray, tuple]:
        """Predicted reward per level (nan if no rule) and the deciding rule per level."""
        key = (neuron, inputs)
        hit = self.cache.get(key)
        if hit is None:
            self._fill(inputs)
            hit = self.cache[key]
        return hit

    def _fill(self, inputs: tuple[int, ...]) -> None:
        """:meth:`values` of every neuron for ``inputs`` (one pass over the rules)."""
        voc = self.vocabulary
        L = voc.n_levels
        x = np.asarray(inputs, np.int64)
        applies = np.all(~self.cond_on | (self.cond_value == x), axis=1)
        hit = (applies[:, None] & self.scope)[:, :, None] & (
            self.level[:, :, None] == np.arange(L)
        )  # rule q decides level l of neuron i if it is the first such q
        ranked = self.ranked
        if not ranked:
            hit = np.zeros((1, *hit.shape[1:]), bool)
        found = hit.any(axis=0)
        first = hit.argmax(axis=0)
        vals = np.where(found, self.ranked_values[first] if ranked else 0.0, np.nan)
        for i in range(voc.n_neurons):
            best = tuple(ranked[first[i, lv]] if found[i, lv] else None for lv in range(L))
            self.cache[(i, inputs)] = (vals[i], best)


class LogicNeuron:
    """A trainable logic neuron controlling one module (0-based ``index``).

    Parameters
    ----------
    index : the module it controls (0-based; printed 1-based as in the paper).
    vocabulary : predicate sets of the network.
    rules : the (shared) rule base; None = no rules yet.
    epsilon : probability of exploring although a rule applies.
    use_roots : let the most general rules ``∀i (Y(i) → r)`` decide too (default off:
        with no accepted rule the neuron explores).
    random_state : seed of its own generator (used by :meth:`act`).
    """

    def __init__(
        self,
        index: int,
        vocabulary: Vocabulary,
        rules: RuleSet | None = None,
        epsilon: float = 0.05,
        use_roots: bool = False,
        random_state: int | np.random.Generator | None = None,
    ) -> None:
        if not isinstance(vocabulary, Vocabulary):
            raise TypeError(f"vocabulary={vocabulary!r} must be a Vocabulary")
        self.index = check_int(index, "neuron index", 0, vocabulary.n_neurons - 1)
        self.vocabulary = vocabulary
        check_real(epsilon, "epsilon", 0, 1)
        self.epsilon = epsilon
        self.use_roots = check_bool(use_roots, "use_roots")
        self.rng = np.random.default_rng(_check_random_state(random_state))
        self.set_rules(rules)

    def set_rules(self, rules: RuleSet | None, index: _RuleIndex | None = None) -> None:
        """Use ``rules`` from now on (``index``: a prebuilt shared lookup)."""
        if index is None:
            _check_vocabulary(rules, self.vocabulary)
        self.rules = rules
        self._index = index or _RuleIndex(rules, self.vocabulary, self.use_roots)
        self._greedy_cache: dict[tuple, Decision] = {}

    @property
    def module_type(self) -> str:
        return self.vocabulary.neuron_types[self.index]

    def values(self, inputs: Sequence[int]) -> np.ndarray:
        """Predicted reward of every output level (nan: no applicable rule)."""
        return self._index.values(self.index, tuple(int(x) for x in inputs))[0].copy()

    def greedy(self, inputs: Sequence[int], default_level: int = 0) -> Decision:
        """The decision without exploration (``default_level`` when no rule applies)."""
        inputs = tuple(int(x) for x in inputs)
        key = (inputs, default_level)
        d = self._greedy_cache.get(key)
        if d is not None:
            return d
        vals, rules = self._index.values(self.index, inputs)
        vl = vals.tolist()
        lv = -1  # the highest value, ties: the lowest level (np.nanargmax)
        for k, v in enumerate(vl):
            if v == v and (lv < 0 or v > vl[lv]):
                lv = k
        if lv < 0:
            lv, rule, reason = default_level, None, "no rule"
            sym = self.vocabulary.symbol(self.index, lv) if 0 <= lv < len(vl) else "?"
        else:
            rule, reason = rules[lv], "rule"
            sym = self.vocabulary.symbol(self.index, lv)
        d = Decision(self.index, inputs, lv, sym, rule, tuple(vl), reason)
        self._greedy_cache[key] = d
        return d

    def act(self, inputs: Sequence[int]) -> Decision:
        """Decide with the paper's exploration: random level with prob. epsilon or no rule."""
        d = self.greedy(inputs)
        u = self.rng.random()
        if d.reason == "no rule" or u < self.epsilon:
            lv = int(self.rng.integers(self.vocabulary.n_levels))
            return _replace(d, lv, self.vocabulary, "explore" if d.reason == "rule" else d.reason)
        return d

    def explain(self, inputs: Sequence[int]) -> str:
        """Which rule decides for these inputs and what every output is predicted to earn."""
        d = self.greedy(inputs)
        _, rules = self._index.values(self.index, d.inputs)
        lines = [str(d)]
        for lv, (v, r) in enumerate(zip(d.values, rules, strict=True)):
            sym = self.vocabulary.symbol(self.index, lv)
            lines.append(
                f"  {sym:>8}: "
                + ("no applicable rule" if r is None else f"r={v:.4g} by #{r.id} {r.formula}")
            )
        return "\n".join(lines)

    def __repr__(self) -> str:
        n = 0 if self.rules is None else len(self.rules.accepted())
        return (
            f"LogicNeuron(module {self.index + 1}, type {self.module_type}, "
            f"{n} rules, epsilon={self.epsilon})"
        )


def _ints(x, name: str, n: int | None = None, lo: int | None = None, hi: int | None = None):
    """`x` as a list of integers in lo..hi (of length `n` if given), or TypeError/ValueError."""
    if not isinstance(x, list) or (n is not None and len(x) != n):
        count = "" if n is None else f"{n} "
        raise TypeError(f"state {name}={x!r} must be a list of {count}integers")
    return [check_int(v, f"state {name}", lo, hi) for v in x]


def _check_state(state, n: int, L: int, n_inputs: int) -> dict:
    """The fields of a :meth:`LogicNetwork.state_dict` state, each typed and in range
    (``n`` neurons, ``L`` levels): ValueError / TypeError naming the first that is not."""
    if not isinstance(state, dict):
        raise TypeError(f"a network state must be a mapping, got {type(state).__name__}")
    for key in ("rng", "experience", "rules", "n_cycles", "variant", "tick_obs", "last_tick"):
        if key not in state:
            raise ValueError(f"the network state has no field {key!r}")
    check_int(state["n_cycles"], "state n_cycles", 0)
    check_int(state["last_tick"], "state last_tick", 0, none_ok=True)
    check_int(state.get("mismatch_n", 0), "state mismatch_n", 0)
    if state.get("sent") is not None:
        _ints(state["sent"], "sent", n, 0, L - 1)
    spans = state.get("rule_spans", {})
    if not isinstance(spans, dict) or not all(
        isinstance(sp, list) and all(isinstance(x, list) and len(x) == 2 for x in sp)
        for sp in spans.values()
    ):
        raise TypeError("state rule_spans must map formulas to lists of [from, to] ticks")
    for name, width in (("tick_obs", n_inputs), ("tick_act", n), ("tick_var", None)):
        rows = state.get(name, [])
        if not isinstance(rows, list) or not all(isinstance(r, list) and len(r) == 2 for r in rows):
            raise TypeError(f"state {name} must be a list of [tick, values]")
        for t, x in rows:
            check_int(t, f"state {name} tick", 0)
            _ints(x, name, width, 0)
    for name, width in (("separated", 2), ("rejoined", 3)):
        for row in _rows(state.get(name, []), name):
            _ints(row, name, width)
            check_int(row[0], f"state {name} neuron", 0, n - 1)
    for row in _rows(state.get("variant_queue", []), "variant_queue"):
        if len(row) != 4 or not isinstance(row[0], str):
            raise TypeError(
                f"state variant_queue entry {row!r} must be [group, members, phase, level]"
            )
        _ints(row[1], "variant_queue members", None, 0, n - 1)
        _ints(row[2], "variant_queue phase", n_inputs, 0)
        check_int(row[3], "state variant_queue level", 0, L - 1)
    _check_variant(state["variant"], n, L, n_inputs)
    return state


def _rows(x, name: str) -> list:
    if not isinstance(x, list) or not all(isinstance(r, list) for r in x):
        raise TypeError(f"state {name}={x!r} must be a list of lists")
    return x


def _check_variant(v, n: int, L: int, n_inputs: int) -> None:
    """A held gait variant of a saved state (None, a phase variant or a whole-cycle one)."""
    if v is None:
        return
    if not isinstance(v, dict) or not isinstance(v.get("type"), str):
        raise TypeError(f"state variant={v!r} must be a mapping with a 'type'")
    if "table" in v:
        for row in _rows(v["table"], "variant table"):
            _ints(row, "variant table", n, 0, L - 1)
        check_int(v.get("pos"), "state variant pos", 0)
        check_int(v.get("ticks"), "state variant ticks", 1)
        if not v["table"]:
            raise ValueError("state variant table is empty")
        return
    _ints(v.get("members"), "variant members", None, 0, n - 1)
    _ints(v.get("phase"), "variant phase", n_inputs, 0)
    check_int(v.get("level"), "state variant level", 0, L - 1)
    check_int(v.get("cycles_left"), "state variant cycles_left")


def _check_vocabulary(rules: RuleSet | None, voc: Vocabulary) -> None:
    """Refuse the rules of another robot (pattern, levels, inputs or output symbols)."""
    mine = None if rules is None else rules.vocabulary
    if mine is None or mine is voc:
        return
    if (mine.pattern, mine.n_levels, mine.input_sizes, mine.symbols) != (
        voc.pattern,
        voc.n_levels,
        voc.input_sizes,
        voc.symbols,
    ):
        raise ValueError(f"rules of the vocabulary {mine!r} do not fit a neuron of {voc!r}")


def _replace(d: Decision, level: int, voc: Vocabulary, reason: str) -> Decision:
    return Decision(d.neuron, d.inputs, level, voc.symbol(d.neuron, level), None, d.values, reason)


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
    pattern, n_levels, input_sizes, output_symbols, type_predicates : the vocabulary
        (see :class:`~.predicates.Vocabulary`); ``input_sizes`` default ``(n_levels,)*2``
        = (level of module 1 now, at the previous tick).
    exploration : ``"neuron"`` (paper), ``"type"`` (shared per type) or ``"gait"``
        (per type + whole-gait variants held for several cycles; default).
    epsilon : per-tick exploration probability (per neuron or per type).
    gait_prob, gait_hold : probability of starting a gait variant at a cycle start and the
        number of cycles it is held.
    variant_scope : who plays a gait variant: ``"type"`` (all modules of one type), ``"module"``
        (one module alone) or ``"both"`` (half of the time each).
    variant_order : ``"random"`` draws; ``"sweep"`` tries every single change of the greedy
        gait in turn (types first, then modules).
    variant_credit : ``"all"`` records of a variant's cycles get its reward; ``"variant"``
        only the changed outputs do (the others are no evidence).
    test, alpha, min_support, evidence, min_gain, max_depth : of the SPI search.
    separate_on : ``"never"`` (paper) or ``"mismatch"``: a module whose measured level
        (``info["levels"]``, passed to :meth:`observe_step`) differs from the level it was
        sent on at least ``mismatch_rate`` of the last ``mismatch_window`` ticks no longer
        behaves like its type: it is *kept apart* — it explores on its own, its records from
        before the mismatch are forgotten, and its rules are learned from its own records
        (every one names ``i=j``), while the other modules keep theirs (see
        :meth:`separate`; a deviation from the paper, README "Deviations"). A module kept
        apart that follows its commands again (no miss in ``mismatch_window`` ticks while
        sent different levels: repaired) rejoins its type (:meth:`rejoin`).
    window : keep only this many most recent records (None: all).
    refit_every : re-run the search every this many closed cycles.
    use_roots : let the root rules decide as well.
    random_state : seed; the same seed gives bitwise the same decisions and rules.

    Every parameter is checked here (so also when a checkpoint is resumed): a bad one is a
    ValueError / TypeError naming it, its value and what it may be.
    """

    def __init__(
        self,
        pattern: str = "SLSLSL",
        n_levels: int = 3,
        input_sizes: Sequence[int] | None = None,
        *,
        output_symbols="typed",
        type_predicates: bool = False,
        exploration: str = "gait",
        epsilon: float = 0.05,
        gait_prob: float = 0.2,
        gait_hold: int = 4,
        gait_mode: str = "phase",
        variant_scope: str = "type",
        variant_order: str = "random",
        variant_credit: str = "all",
        greedy_fallback: str = "roots",
        clock_group: bool = False,
        decide_on: str = "estimate",
        recent_records: int = 24,
        test: str = "mannwhitney",
        alpha: float = 0.05,
        min_support: float = 4,
        evidence: str = "cycle",
        min_gain: float = 0.0,
        max_depth: int | None = None,
        separate_on: str = "never",
        mismatch_window: int = 20,
        mismatch_rate: float = 0.25,
        window: int | None = None,
        refit_every: int = 1,
        use_roots: bool = False,
        random_state: int | None = None,
    ) -> None:
        self.pattern = pattern
        self.n_levels = check_int(n_levels, "n_levels", 2, MAX_CODES)
        self.input_sizes = input_sizes
        self.output_symbols = output_symbols
        self.type_predicates = check_bool(type_predicates, "type_predicates")
        self.exploration = exploration
        check_real(epsilon, "epsilon", 0, 1)
        check_real(gait_prob, "gait_prob", 0, 1)
        self.epsilon = epsilon
        self.gait_prob = gait_prob
        self.gait_hold = check_int(gait_hold, "gait_hold", 1, MAX_TICKS)
        for name, value, choices in (
            ("exploration", exploration, EXPLORATION),
            ("gait_mode", gait_mode, GAIT_MODES),
            ("variant_scope", variant_scope, VARIANT_SCOPES),
            ("variant_order", variant_order, VARIANT_ORDERS),
            ("variant_credit", variant_credit, VARIANT_CREDITS),
            ("greedy_fallback", greedy_fallback, GREEDY_FALLBACKS),
            ("decide_on", decide_on, DECIDE_ON),
            ("separate_on", separate_on, SEPARATE_ON),
        ):
            if not isinstance(value, str) or value not in choices:
                raise ValueError(f"{name} must be one of {choices}, got {value!r}")
        self.gait_mode = gait_mode
        self.variant_scope = variant_scope
        self.variant_order = variant_order
        self.variant_credit = variant_credit
        self.greedy_fallback = greedy_fallback
        self.clock_group = check_bool(clock_group, "clock_group")
        self.separate_on = separate_on
        self.mismatch_window = check_int(mismatch_window, "mismatch_window", 1, MAX_WINDOW_TICKS)
        self.mismatch_rate = check_real(mismatch_rate, "mismatch_rate", 0, 1, open_lo=True)
        self.decide_on = decide_on
        self.recent_records = check_int(recent_records, "recent_records", 1, MAX_RECORDS)
        self.test = test
        self.alpha = alpha
        self.min_support = min_support
        self.evidence = evidence
        self.min_gain = min_gain
        self.max_depth = max_depth
        self.window = window
        self.refit_every = check_int(refit_every, "refit_every", 1)
        self.use_roots = check_bool(use_roots, "use_roots")
        self.random_state = _check_random_state(random_state, generator_ok=False)
        self.reset()  # (checks the vocabulary, search and experience parameters)

    # ------------------------------------------------------------------ state
    def reset(self) -> LogicNetwork:
        """Forget experience, rules and exploration state (keep hyperparameters)."""
        self.vocabulary_ = Vocabulary(
            self.pattern,
            self.n_levels,
            self.input_sizes,
            self.output_symbols,
            type_predicates=self.type_predicates,
        )
        voc = self.vocabulary_
        # exploration groups: the module types, and with clock_group module 1 on its own
        self.groups_ = [
            "clock" if (self.clock_group and i == 0) else t for i, t in enumerate(voc.neuron_types)
        ]
        self.rng_ = np.random.default_rng(self.random_state)
        self.search_ = SPISearch(
            voc,
            test=self.test,
            alpha=self.alpha,
            min_support=self.min_support,
            evidence=self.evidence,
            min_gain=self.min_gain,
            max_depth=self.max_depth,
        )
        self.experience_ = Experience(
            voc.n_inputs, window=self.window, pattern=voc.pattern, n_levels=voc.n_levels
        )
        self.neurons_ = [
            LogicNeuron(i, voc, None, self.epsilon, self.use_roots, self.rng_)
            for i in range(voc.n_neurons)
        ]
        self.rules_ = RuleSet([], voc)
        self._fallback_levels = np.zeros(voc.n_neurons, dtype=np.int64)
        self._index = _RuleIndex(None, voc, self.use_roots)
        self._greedy_cache = {}
        self.decisions_: list[Decision] = []
        self.n_cycles_ = 0
        self.rule_spans_: dict[str, list[list]] = {}  # formula -> [[from, to or None], ...]
        self.variant_: dict | None = None
        self.variant_queue_: list = []  # variant_order="sweep": the changes still to try
        self._tick_obs: dict[int, tuple[int, ...]] = {}
        self._tick_act: dict[int, list[int]] = {}  # levels sent at each tick of open cycles
        self._tick_var: dict[int, list[int]] = {}  # neurons playing a gait variant, per tick
        self._last_tick: int | None = None
        self.separated_: list[list[int]] = []  # [neuron (0-based), tick kept apart from]
        self.rejoined_: list[list[int]] = []  # [neuron, kept apart from, rejoined from]
        W = self.mismatch_window
        self._mismatch = np.zeros((W, voc.n_neurons), bool)  # ring of the last W ticks
        self._mismatch_tick = np.full(W, -1, np.int64)
        self._sent_ring = np.full((W, voc.n_neurons), -1, np.int64)  # levels sent, same ring
        self._mismatch_n = 0
        self._sent: list[int] | None = None  # the levels sent at the last tick
        return self

    @property
    def n_neurons(self) -> int:
        return self.vocabulary_.n_neurons

    def _recent_values(self, rules: RuleSet) -> dict[int, float]:
        """Mean reward of each rule's `recent_records` most recent records (decide_on="recent").

        A rule's estimate pools every record since the start, most of them gathered under
        gaits the robot no longer walks; deciding on the recent ones compares a held gait
        variant with the incumbent under the same gait context (a deviation from the paper,
        see the README).
        """
        voc, exp = self.vocabulary_, self.experience_
        cols = exp.columns(rewarded_only=True)
        if not len(cols["reward"]):
            return {}
        reward = cols["reward"]
        out = {}
        for r in rules:
            idx = np.flatnonzero(r.covers(voc, cols, self._apart))[-self.recent_records :]
            if idx.size:
                out[r.id] = float(reward[idx].mean())
        return out

    def _set_rules(self, rules: RuleSet, tick: int | None) -> None:
        self.rules_ = rules
        values = self._recent_values(rules) if self.decide_on == "recent" else None
        self._fallback_levels = self._root_levels(rules)
        self._index = _RuleIndex(rules, self.vocabulary_, self.use_roots, values, self._apart)
        self._greedy_cache: dict[tuple, list[Decision]] = {}
        for n in self.neurons_:
            n.set_rules(rules, self._index)
        t = -1 if tick is None else tick
        now = {r.formula for r in rules.accepted()}
        for f in now:
            spans = self.rule_spans_.setdefault(f, [])
            if not spans or spans[-1][1] is not None:
                spans.append([t, None])
        for f, spans in self.rule_spans_.items():
            if f not in now and spans[-1][1] is None:
                spans[-1][1] = t

    @property
    def first_seen_(self) -> dict[str, int]:
        """Formula -> tick at which the rule was first accepted."""
        return {f: spans[0][0] for f, spans in self.rule_spans_.items()}

    def stable_since(self, formula: str) -> int | None:
        """Tick since which the rule has stayed in the rule base (None: not in it now)."""
        spans = self.rule_spans_.get(formula)
        if not spans or spans[-1][1] is not None:
            return None
        return spans[-1][0]

    def fit(self, experience: Experience | None = None) -> LogicNetwork:
        """Run SPI on ``experience`` (default: the network's own) and use the rules."""
        exp = self.experience_ if experience is None else experience
        if isinstance(exp, Experience):
            exp.check_fits(self.vocabulary_.pattern, self.vocabulary_.n_levels)
        self.search_.fit(exp)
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

    def _root_levels(self, rules: RuleSet) -> np.ndarray:
        """Per neuron, the level whose root rule ``∀i (output(i)=y → r)`` is highest."""
        voc = self.vocabulary_
        out = np.zeros(voc.n_neurons, dtype=np.int64)
        if self.greedy_fallback != "roots":
            return out
        best: dict = {}  # (neuron kept apart or None, symbol) -> estimate of its root
        for r in rules.roots():
            best[(None if r.module is None else r.module - 1, r.conclusion.symbol)] = r.estimate
        sep = self._apart
        for i in range(voc.n_neurons):
            own = i if i in sep else None
            vals = [best.get((own, voc.symbol(i, lv)), -np.inf) for lv in range(voc.n_levels)]
            if np.isfinite(max(vals)):
                out[i] = int(np.argmax(vals))
        return out

    def act(self, obs, tick: int) -> np.ndarray:
        """Decide every neuron's output level for this tick and record the experience."""
        tick = self.experience_.check_tick(tick)
        x = self._obs(obs)
        voc = self.vocabulary_
        L = voc.n_levels
        greedy = self._greedy_cache.get(x)
        if greedy is None:
            greedy = self._greedy_cache[x] = [n.greedy(x) for n in self.neurons_]
        v = self.variant_
        variant_active = v is not None  # (a whole-cycle variant may end during this tick)
        out: list[Decision] = []
        if v is not None and "table" in v:  # a whole-cycle variant, played open loop
            row = v["table"][v["pos"] % len(v["table"])]
            v["pos"] += 1
            if v["pos"] >= v["ticks"]:
                self.variant_ = None
            out = [_replace(d, row[d.neuron], voc, "gait variant") for d in greedy]
        elif self.exploration == "neuron":
            u = self.rng_.random(2 * len(greedy))  # per neuron: explore?, random level
            for k, d in enumerate(greedy):
                if d.reason == "no rule" or u[2 * k] < self.epsilon:
                    lv = min(int(u[2 * k + 1] * L), L - 1)
                    d = _replace(d, lv, voc, "explore" if d.reason == "rule" else "no rule")
                out.append(d)
        else:
            groups = list(dict.fromkeys(self.groups_))
            u = self.rng_.random(2 * len(groups))  # one draw and one random level per group
            draws = {
                g: (u[2 * k] < self.epsilon, min(int(u[2 * k + 1] * L), L - 1))
                for k, g in enumerate(groups)
            }
            for d in greedy:
                t = self.groups_[d.neuron]
                explore, lv = draws[t]
                if v is not None and d.neuron in v["members"] and v["phase"] == x:
                    d = _replace(d, v["level"], voc, "gait variant")
                elif d.reason == "no rule" or explore:
                    d = _replace(d, lv, voc, "explore" if d.reason == "rule" else "no rule")
                out.append(d)
        self.decisions_ = out
        levels = np.array([d.level for d in out], dtype=np.int64)
        self.experience_.record(tick, x, levels)
        self._tick_obs[tick] = x
        self._tick_act[tick] = levels.tolist()
        self._sent = levels.tolist()
        if self.variant_credit == "variant" and variant_active:
            self._tick_var[tick] = [d.neuron for d in out if d.reason == "gait variant"]
        if len(self._tick_obs) > 10_000:  # cycles never closed: keep memory bounded
            for t in sorted(self._tick_obs)[:5_000]:
                del self._tick_obs[t]
                self._tick_act.pop(t, None)
                self._tick_var.pop(t, None)
        self._last_tick = tick
        return levels

    # ------------------------------------------------------------------ learning
    def observe_step(self, obs, reward: float, info: dict) -> None:
        """After a tick (`multiped_lite.train` calls it): with ``separate_on="mismatch"``,
        compare every module's measured level ``info["levels"]`` with the level it was sent
        and keep apart a module that no longer follows its commands (:meth:`separate`)."""
        if self.separate_on == "never" or self._sent is None or "levels" not in info:
            return
        measured = np.asarray(info["levels"]).reshape(-1)
        if measured.shape[0] != self.n_neurons:
            n = measured.shape[0]
            raise ValueError(f"info['levels'] has {n} modules, the network {self.n_neurons}")
        W = self.mismatch_window
        k = self._mismatch_n % W
        self._mismatch[k] = measured != np.asarray(self._sent)
        self._mismatch_tick[k] = self._last_tick
        self._sent_ring[k] = self._sent
        self._mismatch_n += 1
        need = max(1, int(np.ceil(self.mismatch_rate * W)))
        apart = self._apart
        for j in np.flatnonzero(self._mismatch.sum(axis=0) >= need):
            if int(j) not in apart:
                self.separate(int(j), int(self._mismatch_tick[self._mismatch[:, j]].min()))
        if self._mismatch_n < W:
            return
        for j in apart:
            # repaired: no miss in the last W ticks although it was sent different levels
            # (a stuck module that is only ever sent its stuck level proves nothing)
            if not self._mismatch[:, j].any() and len(set(self._sent_ring[:, j])) > 1:
                self.rejoin(j, int(self._mismatch_tick.min()))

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
        if neuron in self._apart:
            return
        self.separated_.append([int(neuron), int(since_tick)])
        self.groups_[neuron] = f"module {neuron + 1}"
        self._regrouped(neuron, since_tick)

    def rejoin(self, neuron: int, since_tick: int) -> None:
        """Module ``neuron`` (0-based), kept apart, follows its commands again (repaired)
        since ``since_tick``: it rejoins its type. Its records from before that tick (of the
        broken module) are forgotten, its rules of its own go, it explores with its type
        again; the rules are refitted at once."""
        apart = {j: t for j, t in self.separated_}
        if neuron not in apart:
            return
        self.separated_ = [e for e in self.separated_ if e[0] != neuron]
        self.rejoined_.append([int(neuron), int(apart[neuron]), int(since_tick)])
        self.groups_[neuron] = self.vocabulary_.neuron_types[neuron]
        self._regrouped(neuron, since_tick)

    def _regrouped(self, neuron: int, since_tick: int) -> None:
        """After `neuron` left or rejoined its type: forget its records before
        `since_tick` (of the module as it was), drop the held variant (measured on the robot
        before the change) and refit the rules at once."""
        self.search_.separate = self._apart
        self.experience_.forget([neuron], since_tick)
        self.variant_ = None
        self.variant_queue_ = []
        self.search_.fit(self.experience_)
        self._set_rules(self.search_.rules_, self._last_tick)

    @property
    def _apart(self) -> tuple[int, ...]:
        """The neurons kept apart now (0-based, sorted)."""
        return tuple(sorted(j for j, _ in self.separated_))

    def observe_cycle(self, first_tick: int, last_tick: int, r: float, **info) -> int:
        """A step cycle closed: reward ticks ``first..last`` with ``r``, update the rules.

        Extra keys of the environment's ``info["cycle"]`` are ignored. Returns the number
        of records that got the reward.
        """
        first_tick, last_tick = check_span(first_tick, last_tick)
        span = range(first_tick, last_tick + 1)
        only = None
        if any(t in self._tick_var for t in span):  # variant_credit="variant"
            # a cycle played under a gait variant is evidence about the changed outputs only
            only = [(t, i) for t in span for i in self._tick_var.get(t, ())]
        n = self.experience_.assign_reward(first_tick, last_tick, r, only=only)
        self.n_cycles_ += 1
        if self.n_cycles_ % self.refit_every == 0:
            self.search_.fit(self.experience_)
            self._set_rules(self.search_.rules_, last_tick)
        phases = list(dict.fromkeys(self._tick_obs[t] for t in span if t in self._tick_obs))
        rows = [self._tick_act[t] for t in span if t in self._tick_act]
        if len(rows) != len(span):
            rows = []  # part of the cycle was not recorded here: no whole-cycle variant
        for t in [t for t in self._tick_obs if t <= last_tick]:
            del self._tick_obs[t]
            self._tick_act.pop(t, None)
            self._tick_var.pop(t, None)
        if self.exploration == "gait":
            self._gait_step(phases, rows)
        return n

    def _gait_step(self, phases: list[tuple[int, ...]], rows: list[list[int]]) -> None:
        """At a cycle start: count down the held variant or start a new one.

        ``gait_mode="phase"``: one group's output at one input (phase) is switched.
        ``gait_mode="cycle"``: the cycle that just closed (`rows`, the levels sent at each
        of its ticks) with one group's level at one of its ticks changed is played open
        loop for `gait_hold` cycles, so every phase of the variant gait recurs as it would
        if the variant were the greedy gait.
        """
        rng = self.rng_
        if self.variant_ is not None and "table" in self.variant_:
            return  # counted down tick by tick in act()
        if self.gait_mode == "cycle":
            if self.variant_ is None and rows and rng.random() < self.gait_prob:
                self.variant_ = self._cycle_variant(rows)
            return
        if self.variant_ is not None:
            self.variant_["cycles_left"] -= 1
            if self.variant_["cycles_left"] <= 0:
                self.variant_ = None
            return
        if not phases or rng.random() >= self.gait_prob:
            return
        if self.variant_order == "sweep":
            self.variant_ = self._next_in_sweep(phases)
            return
        voc = self.vocabulary_
        label, members = self._variant_members()
        phase = phases[int(rng.integers(len(phases)))]
        greedy = self.neurons_[members[0]].greedy(phase).level
        others = [lv for lv in range(voc.n_levels) if lv != greedy]
        level = others[int(rng.integers(len(others)))]
        self.variant_ = self._held_variant(label, members, phase, level)

    def _held_variant(self, label: str, members, phase, level: int) -> dict:
        """A phase variant: `members` send `level` at input `phase` for `gait_hold` cycles."""
        return {
            "type": label,
            "members": list(members),
            "phase": tuple(phase),
            "level": int(level),
            "cycles_left": self.gait_hold,
        }

    def _group_members(self, group: str) -> list[int]:
        return [i for i, g in enumerate(self.groups_) if g == group]

    def _next_in_sweep(self, phases: list[tuple[int, ...]]) -> dict | None:
        """``variant_order="sweep"``: the next untried single change of the greedy gait.

        The queue holds every (group, phase, level) change of the current cycle's phases —
        the module types first (general), then single modules (specific), each part in a
        random order; a change that no longer applies (its phase left the cycle or it is the
        greedy level now) is skipped, and an empty queue is refilled.
        """
        for refill in (False, True):
            if refill:
                self.variant_queue_ = self._sweep_queue(phases)
            while self.variant_queue_:
                label, members, phase, level = self.variant_queue_.pop(0)
                phase = tuple(phase)
                if phase in phases and self.neurons_[members[0]].greedy(phase).level != level:
                    return self._held_variant(label, members, phase, level)
        return None

    def _sweep_queue(self, phases: list[tuple[int, ...]]) -> list:
        groups = list(dict.fromkeys(self.groups_))
        parts = []
        if self.variant_scope in ("type", "both"):
            parts.append([(g, self._group_members(g)) for g in groups])
        if self.variant_scope in ("module", "both"):
            parts.append([(f"module {j + 1}", [j]) for j in range(self.n_neurons)])
        queue = []
        for part in parts:
            cands = [
                (label, members, list(ph), lv)
                for label, members in part
                for ph in phases
                for lv in range(self.vocabulary_.n_levels)
                if self.neurons_[members[0]].greedy(ph).level != lv
            ]
            order = self.rng_.permutation(len(cands))
            queue.extend(cands[k] for k in order)
        return queue

    def _variant_members(self) -> tuple[str, list[int]]:
        """Who plays the next gait variant: one exploration group (a module type) or, with
        ``variant_scope`` "module" (or "both", half of the time), one module alone."""
        rng = self.rng_
        scope = self.variant_scope
        if scope == "both":
            scope = "type" if rng.random() < 0.5 else "module"
        if scope == "module":
            j = int(rng.integers(self.n_neurons))
            return f"module {j + 1}", [j]
        groups = list(dict.fromkeys(self.groups_))
        g = groups[int(rng.integers(len(groups)))]
        return g, self._group_members(g)

    def _cycle_variant(self, rows: list[list[int]]) -> dict:
        rng, L = self.rng_, self.vocabulary_.n_levels
        g, members = self._variant_members()
        k = int(rng.integers(len(rows)))
        table = [list(r) for r in rows]
        others = [lv for lv in range(L) if lv != table[k][members[0]]]
        new = others[int(rng.integers(len(others)))]
        for i in members:
            table[k][i] = new
        return {"type": g, "table": table, "pos": 0, "ticks": self.gait_hold * len(table)}

    # ------------------------------------------------------------------ checkpoints
    _PARAMS = (
        "pattern",
        "n_levels",
        "input_sizes",
        "output_symbols",
        "type_predicates",
        "exploration",
        "epsilon",
        "gait_prob",
        "gait_hold",
        "gait_mode",
        "variant_scope",
        "variant_order",
        "variant_credit",
        "greedy_fallback",
        "clock_group",
        "decide_on",
        "recent_records",
        "separate_on",
        "mismatch_window",
        "mismatch_rate",
        "test",
        "alpha",
        "min_support",
        "evidence",
        "min_gain",
        "max_depth",
        "window",
        "refit_every",
        "use_roots",
        "random_state",
    )

    def get_params(self) -> dict:
        """The hyperparameters (JSON-able): ``LogicNetwork(**net.get_params())`` is a twin."""
        out = {k: getattr(self, k) for k in self._PARAMS}
        if out["input_sizes"] is not None:
            out["input_sizes"] = [int(s) for s in out["input_sizes"]]
        if not isinstance(out["output_symbols"], str):
            out["output_symbols"] = {k: list(v) for k, v in out["output_symbols"].items()}
        return out

    def state_dict(self) -> tuple[dict, dict[str, np.ndarray]]:
        """(JSON-able state, arrays) from which :meth:`load_state_dict` continues bitwise."""
        exp_head, arrays = self.experience_.state()
        v = self.variant_
        state = {
            "rng": self.rng_.bit_generator.state,
            "experience": exp_head,
            "rules": self.rules_.to_dict(),
            "n_cycles": self.n_cycles_,
            "variant": None
            if v is None
            else {**v, **({"phase": list(v["phase"])} if "phase" in v else {})},
            "variant_queue": [[lb, list(m), list(ph), lv] for lb, m, ph, lv in self.variant_queue_],
            "tick_obs": [[t, list(x)] for t, x in self._tick_obs.items()],
            "tick_act": [[t, a] for t, a in self._tick_act.items()],
            "tick_var": [[t, a] for t, a in self._tick_var.items()],
            "last_tick": self._last_tick,
            "rule_spans": self.rule_spans_,
            "separated": self.separated_,
            "rejoined": self.rejoined_,
            "mismatch_n": self._mismatch_n,
            "sent": self._sent,
        }
        out = {f"exp.{k}": a for k, a in arrays.items()}
        out["net.mismatch"] = self._mismatch.astype(np.uint8)
        out["net.mismatch_tick"] = self._mismatch_tick.copy()
        out["net.sent_ring"] = self._sent_ring.copy()
        return state, out

    def load_state_dict(self, state: dict, arrays: dict[str, np.ndarray]) -> None:
        """Restore a :meth:`state_dict` (into a network built with the same parameters);
        a state that does not fit raises ValueError / TypeError naming the field."""
        voc, n, W = self.vocabulary_, self.n_neurons, self.mismatch_window
        state = _check_state(state, n, voc.n_levels, voc.n_inputs)
        # everything is read and checked before the network changes (a bad state leaves it)
        exp_arrays = {k[4:]: a for k, a in arrays.items() if k.startswith("exp.")}
        head = state["experience"]
        if isinstance(head, dict):  # (a state of an older version knows no robot: this one)
            head = {**head, "pattern": head.get("pattern") or voc.pattern}
            head["n_levels"] = head.get("n_levels") or voc.n_levels
        fits = (voc.pattern, voc.n_levels)
        experience = Experience.from_state(head, exp_arrays, "state experience", fits)
        if experience.n_inputs != voc.n_inputs:
            raise ValueError("the saved experience does not fit this network's inputs")
        rules = RuleSet.from_dict(state["rules"], "state rules")
        _check_vocabulary(rules, voc)
        try:
            type(self.rng_.bit_generator)().state = state["rng"]
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(
                f"state rng is not a {type(self.rng_.bit_generator).__name__} state ({exc!r})"
            ) from None
        mm = arrays.get("net.mismatch")
        if mm is not None:
            for key, shape in (
                ("mismatch", (W, n)),
                ("mismatch_tick", (W,)),
                ("sent_ring", (W, n)),
            ):
                a = arrays.get(f"net.{key}")
                if a is None or a.shape != shape or a.dtype.kind not in "iub":
                    got = None if a is None else a.shape
                    raise ValueError(f"the saved {key} history {got} does not fit {shape}")
        self.reset()
        self.experience_ = experience
        spans = {f: [list(s) for s in sp] for f, sp in state.get("rule_spans", {}).items()}
        self.separated_ = [[int(j), int(t)] for j, t in state.get("separated", [])]
        self.rejoined_ = [[int(j), int(a), int(t)] for j, a, t in state.get("rejoined", [])]
        for j in self._apart:
            self.groups_[j] = f"module {j + 1}"
        self.search_.separate = self._apart
        if mm is not None:
            self._mismatch = mm.astype(bool)
            self._mismatch_tick = np.asarray(arrays["net.mismatch_tick"], np.int64).copy()
            self._sent_ring = np.asarray(arrays["net.sent_ring"], np.int64).copy()
        self._mismatch_n = int(state.get("mismatch_n", 0))
        self._sent = state.get("sent")
        self._set_rules(rules, None)
        self.rule_spans_ = spans
        self.rng_.bit_generator.state = state["rng"]
        self.n_cycles_ = int(state["n_cycles"])
        v = state["variant"]
        if v is not None and "phase" in v:
            v = {**v, "phase": tuple(v["phase"])}
        self.variant_ = v
        self.variant_queue_ = [
            (lb, list(m), list(ph), int(lv)) for lb, m, ph, lv in state.get("variant_queue", [])
        ]
        self._tick_obs = {int(t): tuple(x) for t, x in state["tick_obs"]}
        self._tick_act = {int(t): list(a) for t, a in state.get("tick_act", [])}
        self._tick_var = {int(t): list(a) for t, a in state.get("tick_var", [])}
        self._last_tick = state["last_tick"]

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
            head = "last decisions:" + (
                "" if self.variant_ is None else f" (gait variant held: {self.variant_})"
            )
            return "\n".join([head, *(str(d) for d in ds)])
        x = self._obs(obs)
        ids = range(self.n_neurons) if neuron is None else [neuron - 1]
        return "\n".join(self.neurons_[i].explain(x) for i in ids)

    def policy_table(self) -> dict[tuple[int, ...], np.ndarray]:
        """Greedy output level of every neuron for every input combination."""
        import itertools

        return {
            x: self.greedy_action(x)
            for x in itertools.product(*[range(s) for s in self.vocabulary_.input_sizes])
        }

    def __repr__(self) -> str:
        return (
            f"LogicNetwork(pattern={self.pattern!r}, n_levels={self.n_levels}, "
            f"exploration={self.exploration!r}, {len(self.experience_)} records, "
            f"{self.n_cycles_} cycles, {len(self.rules_.accepted())} rules)"
        )
