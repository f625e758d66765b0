"""The rule index: the accepted rules arranged so a neuron finds its applicable ones fast.

For one input combination, one pass over the rules gives every neuron, per output level,
the predicted reward and the rule that decides it: the most specific applicable rule
concluding that level, then the higher estimate, then the lower id; an exception (a rule
accepted for a lower estimate) decides a level only where another rule predicts it. A
neuron kept apart from its type (``separate``) is decided only by the rules that name it.
"""

from __future__ import annotations

import numpy as np

from .predicates import InputPredicate, NeuronPredicate, TypePredicate, Vocabulary
from .rules import RuleSet

__all__ = ["RuleIndex", "root_levels"]


class RuleIndex:
    """Accepted rules grouped for fast lookup of the applicable rules of a neuron."""

    def __init__(
        self,
        rules: RuleSet | None,
        vocabulary: Vocabulary,
        use_roots: bool,
        separate: tuple[int, ...] = (),
    ) -> None:
        self.vocabulary = vocabulary
        self.separate = tuple(separate)  # neurons kept apart: only rules naming them apply
        self.cache: dict[tuple[int, tuple[int, ...]], tuple[np.ndarray, tuple]] = {}
        self.entries: list[tuple] = []  # (rule, neuron or -1, type or None, inputs, symbol)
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
        self.ranked_values = np.array([r.estimate for r in self.ranked], float)
        # an exception only corrects a level that another rule predicts (None: no exception)
        counts = np.array([not r.exception for r in self.ranked], bool)
        self.counts = None if counts.all() else counts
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
        counts = self.counts
        found = (hit if counts is None else hit & counts[:, None, None]).any(axis=0)
        first = hit.argmax(axis=0)
        vals = np.where(found, self.ranked_values[first] if ranked else 0.0, np.nan)
        for i in range(voc.n_neurons):
            best = tuple(ranked[first[i, lv]] if found[i, lv] else None for lv in range(L))
            self.cache[(i, inputs)] = (vals[i], best)


def root_levels(rules: RuleSet, voc: Vocabulary, separate: tuple[int, ...] = ()) -> np.ndarray:
    """Per neuron, the level whose root rule ``∀i (output(i)=y → r)`` is highest (for a
    neuron kept apart: its own roots ``∀i (i=j, output(i)=y → r)``); 0 without roots."""
    out = np.zeros(voc.n_neurons, dtype=np.int64)
    best: dict = {}  # (neuron kept apart or None, symbol) -> estimate of its root
    for r in rules.roots():
        best[(None if r.module is None else r.module - 1, r.conclusion.symbol)] = r.estimate
    for i in range(voc.n_neurons):
        own = i if i in separate else None
        vals = [best.get((own, voc.symbol(i, lv)), -np.inf) for lv in range(voc.n_levels)]
        if np.isfinite(max(vals)):
            out[i] = int(np.argmax(vals))
    return out
