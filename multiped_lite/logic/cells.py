"""Cells: what both evidence backends of the SPI search count records in.

A *cell* is one (neuron, inputs, output level) combination. Its key is the mixed-radix
number ``((neuron * s1 + x1) * s2 + x2 ...) * L + level`` (input sizes s_k, L levels), so
keys sort by neuron, then inputs, then level. Every predicate is a 0/1 mask over cells and
a rule's statistics are sums over its cells. This module holds what the one-shot table
(:class:`~.table.EvidenceTable`) and the incremental statistics
(:class:`~.statistics.CycleEvidence`) share: the key encoding and decoding, the checks of
the records and options, the test values, and the rule masks (:class:`CellMasks`), where a
neuron *kept apart* (``separate``) counts only for the rules that name it.

>>> from multiped_lite.logic import Vocabulary
>>> voc = Vocabulary("SL", 3)
>>> key = cell_keys(voc, np.array([1]), np.array([[2, 0]]), np.array([1]))
>>> key.tolist(), [a.tolist() for a in decode_cells(voc, key)[:3]]
([46], [[1], [[2, 0]], [1]])
"""

from __future__ import annotations

import numpy as np

from multiped_lite.limits import check_choice, check_int

from .options import EVIDENCE
from .predicates import NeuronPredicate, OutputPredicate, Predicate, Vocabulary
from .significance import TESTS

__all__ = [
    "EVIDENCE",
    "CellMasks",
    "cell_keys",
    "cell_space",
    "check_options",
    "check_records",
    "check_separate",
    "decode_cells",
    "mid_ranks",
    "test_values",
]


def check_options(test: str, evidence: str) -> None:
    """The significance test and the unit of evidence must be known ones."""
    check_choice(test, "test", TESTS)
    check_choice(evidence, "evidence", EVIDENCE)


def check_separate(separate, n_neurons: int) -> tuple[int, ...]:
    """The neurons kept apart as a sorted tuple of 0-based ints, or a ValueError."""
    try:
        return tuple(sorted({check_int(j, "separate neuron", 0, n_neurons - 1) for j in separate}))
    except (TypeError, ValueError):
        shown = list(separate) if isinstance(separate, list | tuple) else separate
        raise ValueError(f"separate={shown!r}: neurons are 0..{n_neurons - 1}") from None


def check_records(voc: Vocabulary, neuron, inputs, level) -> None:
    """Rewarded records (non-empty columns) of neurons, inputs and levels `voc` knows."""
    if neuron.min() < 0 or neuron.max() >= voc.n_neurons:
        j = int(neuron.min() if neuron.min() < 0 else neuron.max())
        raise ValueError(
            f"experience has neuron index {j}, outside 0..{voc.n_neurons - 1} of the "
            f"vocabulary of pattern {voc.pattern!r}"
        )
    if level.min() < 0 or level.max() >= voc.n_levels:
        lv = int(level.min() if level.min() < 0 else level.max())
        raise ValueError(
            f"experience has output level {lv}, outside 0..{voc.n_levels - 1} "
            f"(the vocabulary's {voc.n_levels} levels)"
        )
    if inputs.min() < 0 or np.any(inputs.max(axis=0) >= np.array(voc.input_sizes)):
        lo, hi = inputs.min(axis=0).tolist(), inputs.max(axis=0).tolist()
        raise ValueError(
            f"experience has inputs outside the ranges {voc.input_sizes} (min {lo}, max {hi})"
        )


def cell_space(voc: Vocabulary) -> int:
    """How many cell keys there are (neurons x input combinations x levels)."""
    return voc.n_neurons * voc.n_input_combos * voc.n_levels


def cell_keys(voc: Vocabulary, neuron, inputs, level) -> np.ndarray:
    """The cell key of every record (int64 columns: neuron, inputs (n x k), level)."""
    key = neuron.copy()
    for k, s in enumerate(voc.input_sizes):
        key = key * s + inputs[:, k]
    return key * voc.n_levels + level


def decode_cells(voc: Vocabulary, keys: np.ndarray):
    """(neuron, inputs, level, output symbol id) of every cell key."""
    m = len(keys)
    level = keys % voc.n_levels
    rest = keys // voc.n_levels
    inputs = np.zeros((m, voc.n_inputs), np.int64)
    for k in range(voc.n_inputs - 1, -1, -1):
        s = voc.input_sizes[k]
        inputs[:, k] = rest % s
        rest //= s
    symbol = voc.symbol_table[rest, level] if m else np.zeros(0, np.int64)
    return rest, inputs, level, symbol


def mid_ranks(values: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Mid-rank of each value among ``weights[i]`` copies of every ``values[i]`` (the ranks
    ``scipy.stats.rankdata`` gives the records, exactly)."""
    if not len(values):
        return values.astype(float)
    o = np.argsort(values, kind="stable")
    y, w = values[o], weights[o]
    start = np.r_[True, y[1:] != y[:-1]]
    grp = np.cumsum(start) - 1
    total = np.bincount(grp, weights=w)
    below = np.cumsum(total) - total
    ranks = np.empty(len(values))
    ranks[o] = (below + 1 + (total - 1) / 2)[grp]
    return ranks


def test_values(test: str, rewards: np.ndarray, weights: np.ndarray, binarize_at=None):
    """(test value of every unit, Fisher threshold or None): units are records or cycles,
    ``weights`` their records. Welch: the reward; Mann-Whitney: the mid-rank of the reward
    among all records / records; Fisher: ``reward > threshold`` (default: the records'
    median reward)."""
    n = int(weights.sum())
    if test == "welch":
        return rewards.astype(float), None
    if test == "mannwhitney":
        return mid_ranks(rewards, weights) / max(n, 1), None
    thr = (
        float(np.median(np.repeat(rewards, weights))) if binarize_at is None and n else binarize_at
    )
    return ((rewards > thr).astype(float) if n else rewards.astype(float)), thr


test_values.__test__ = False  # (not a test, for pytest)


class CellMasks:
    """Rule masks and estimates over cells, shared by the evidence of a fit.

    A subclass sets ``vocabulary``, ``separate`` (sorted 0-based neurons kept apart),
    ``cell_neuron``, ``cell_inputs``, ``cell_symbol``, ``cnt`` and ``sum_r`` (per cell:
    records and reward sum), e.g. with :meth:`_set_cells`.
    """

    def _set_cells(self, voc: Vocabulary, keys: np.ndarray, separate) -> None:
        """The cells of ``keys`` (ascending) and the neurons kept apart."""
        self.vocabulary = voc
        self.separate = check_separate(separate, voc.n_neurons)
        self.n_cells = len(keys)
        self.cell_neuron, self.cell_inputs, self.cell_level, self.cell_symbol = decode_cells(
            voc, keys
        )
        self._pred_masks: dict = {}

    def predicate_mask(self, pred: Predicate) -> np.ndarray:
        """Boolean mask over cells where ``pred`` holds."""
        m = self._pred_masks.get(pred)
        if m is None:
            m = self.vocabulary.mask(pred, self.cell_neuron, self.cell_inputs, self.cell_symbol)
            self._pred_masks[pred] = m
        return m

    def mask(self, premise, conclusion: OutputPredicate) -> np.ndarray:
        """Cell mask of a rule (premise and conclusion hold); the records of a neuron kept
        apart count only for rules that name it."""
        m = self.predicate_mask(conclusion).copy()
        named = None
        for p in premise:
            m &= self.predicate_mask(p)
            if isinstance(p, NeuronPredicate):
                named = p.j - 1
        if self.separate and named is None:
            m &= ~self._apart_cells()
        return m

    def _apart_cells(self) -> np.ndarray:
        """Mask of the cells of the neurons kept apart."""
        m = self._pred_masks.get("apart")
        if m is None:
            m = self._pred_masks["apart"] = np.isin(self.cell_neuron, self.separate)
        return m

    def estimate(self, masks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(records, mean reward) of each row of a (k x cells) 0/1 mask matrix."""
        n = masks @ self.cnt
        with np.errstate(divide="ignore", invalid="ignore"):
            return n, (masks @ self.sum_r) / n
