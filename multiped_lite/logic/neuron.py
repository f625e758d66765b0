"""A logic neuron: one module's controller, deciding by the most specific applicable rule.

For its current inputs a :class:`LogicNeuron` takes, for every candidate output y, the
applicable rules concluding ``output(i) = y`` (most specific first) and sends the output
whose rule predicts the highest reward (:meth:`LogicNeuron.greedy`). With no applicable rule
it explores, and with probability ``epsilon`` it explores anyway (:meth:`LogicNeuron.act`,
the paper's exploration). A :class:`Decision` says what was sent and why.

The network of neurons sharing one rule base is :class:`~.network.LogicNetwork`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from multiped_lite.limits import check_bool, check_int, check_real, check_seed

from .index import RuleIndex
from .options import ExplorationConfig, LearnerConfig
from .predicates import Vocabulary
from .rules import Rule, RuleSet

__all__ = ["Decision", "LogicNeuron"]


def check_random_state(random_state, generator_ok: bool = True):
    """None, a seed in 0..2**32-1 or (`generator_ok`) a numpy Generator; else an error."""
    if random_state is None or (generator_ok and isinstance(random_state, np.random.Generator)):
        return random_state
    return check_seed(random_state, "random_state")


def check_vocabulary(rules: RuleSet | None, voc: Vocabulary) -> None:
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


class LogicNeuron:
    """A trainable logic neuron controlling one module (0-based ``index``).

    Parameters
    ----------
    index : the module it controls (0-based; printed 1-based as in the paper).
    vocabulary : predicate sets of the network.
    rules : the (shared) rule base; None = no rules yet.
    epsilon : probability of exploring although a rule applies (default: the learner's,
        :class:`~.options.ExplorationConfig`).
    use_roots : let the most general rules ``∀i (Y(i) → r)`` decide too (default, as
        :class:`~.options.LearnerConfig`'s, off: with no accepted rule the neuron explores).
    random_state : seed of its own generator, or a generator (used by :meth:`act` when it
        is given no draw).
    """

    def __init__(
        self,
        index: int,
        vocabulary: Vocabulary,
        rules: RuleSet | None = None,
        epsilon: float = ExplorationConfig.epsilon,
        use_roots: bool = LearnerConfig.use_roots,
        random_state: int | np.random.Generator | None = None,
    ) -> None:
        if not isinstance(vocabulary, Vocabulary):
            raise TypeError(f"vocabulary={vocabulary!r} must be a Vocabulary")
        self.index = check_int(index, "neuron index", 0, vocabulary.n_neurons - 1)
        self.vocabulary = vocabulary
        check_real(epsilon, "epsilon", 0, 1)
        self.epsilon = epsilon
        self.use_roots = check_bool(use_roots, "use_roots")
        self.rng = np.random.default_rng(check_random_state(random_state))
        self.set_rules(rules)

    def set_rules(self, rules: RuleSet | None, index: RuleIndex | None = None) -> None:
        """Use ``rules`` from now on (``index``: a prebuilt shared lookup)."""
        if index is None:
            check_vocabulary(rules, self.vocabulary)
        self.rules = rules
        self._index = index or RuleIndex(rules, self.vocabulary, self.use_roots)
        self._greedy_cache: dict[tuple, Decision] = {}

    @property
    def module_type(self) -> str:
        return self.vocabulary.neuron_types[self.index]

    def values(self, inputs: Sequence[int]) -> np.ndarray:
        """Predicted reward of every output level (nan: no applicable rule)."""
        return self._index.values(self.index, tuple(int(x) for x in inputs))[0].copy()

    def greedy(self, inputs: Sequence[int], default_level: int = 0) -> Decision:
        """The decision without exploration (``default_level`` when no rule applies)."""
        if isinstance(inputs, tuple):  # (the network's inputs: a cached decision at once)
            d = self._greedy_cache.get((inputs, default_level))
            if d is not None:
                return d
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

    def act(self, inputs: Sequence[int], draw: Sequence[float] | None = None) -> Decision:
        """Decide with the paper's exploration: a random level with probability epsilon, or
        when no rule applies.

        ``draw``: the two uniform numbers in [0, 1) to use (explore if the first is below
        epsilon; the second picks the level), e.g. one draw shared by the modules of a type
        (:mod:`.exploration`); default: two from the neuron's own generator.
        """
        d = self.greedy(inputs)
        u, v = self.rng.random(2) if draw is None else draw
        if d.reason == "no rule" or u < self.epsilon:
            L = self.vocabulary.n_levels
            return self._sent(
                d, min(int(v * L), L - 1), "explore" if d.reason == "rule" else d.reason
            )
        return d

    def send(self, inputs: Sequence[int], level: int, reason: str) -> Decision:
        """The decision to send ``level`` instead of the greedy one (e.g. a gait variant)."""
        return self._sent(self.greedy(inputs), level, reason)

    def _sent(self, d: Decision, level: int, reason: str) -> Decision:
        sym = self.vocabulary.symbol(self.index, level)
        return Decision(d.neuron, d.inputs, level, sym, None, d.values, reason)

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
                + (" (an exception)" if r is not None and r.exception else "")
            )
        return "\n".join(lines)

    def __repr__(self) -> str:
        n = 0 if self.rules is None else len(self.rules.accepted())
        return (
            f"LogicNeuron(module {self.index + 1}, type {self.module_type}, "
            f"{n} rules, epsilon={self.epsilon})"
        )
