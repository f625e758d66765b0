"""Incremental sufficient statistics of an experience for the SPI search (issue 5).

All records of one cycle share one reward, so for the statistics a cycle is its reward and
its *count vector* n_c (records per cell; a cell is a (neuron, inputs, output level)
combination), and the test values (ranks of the rewards, the rewards, 0/1) are one number
v_c per cycle. Every rule's cells carry its conclusion's output symbol, so only the part of
n_c on one symbol's cells matters to a rule; across cycles these parts repeat (the same gait
phases again and again). :class:`CycleStatistics` keeps, per output symbol, the distinct
parts (*patterns*) and which cycles have them, and adds each cycle as it closes. A fit then
needs one pass over the cycles for the test values and gets every cycle sum of
:mod:`.significance` from the patterns, e.g. ``Σ_c v_c n_1(c)² = Σ_p w_p (N_p · k_1)²``
with ``w_p = Σ_{c in p} v_c``: products of (patterns x cells) matrices instead of cell x
cell Gram matrices rebuilt from all records.

What is kept between fits is exact (integer counts, ids in order of first appearance,
reward sums accumulated record by record) and depends on the rewarded records only, so it
is the same whether built cycle by cycle or at once: a run resumed from a checkpoint
rebuilds it and continues bitwise. Floating statistics are recomputed at every fit. When
records were dropped (the experience's window) or the experience changed otherwise than by
new cycles, the statistics are rebuilt from the experience.
"""

from __future__ import annotations

import weakref
from itertools import pairwise

import numpy as np

from .cells import (
    CellMasks,
    cell_keys,
    cell_space,
    check_options,
    check_records,
    test_values,
)
from .experience import Experience
from .options import SearchConfig
from .predicates import Vocabulary
from .significance import GroupComparison, compare_sums

__all__ = ["CycleStatistics", "CycleEvidence", "Split"]

_DENSE_SPACE = 1 << 22  # cell keys up to this are mapped with an array, beyond with a dict
_MAX_MASKS = 50_000  # rule masks kept across fits


class _Buffer:
    """A growable 1-D array (amortized appends)."""

    def __init__(self, dtype) -> None:
        self.data = np.zeros(64, dtype)
        self.n = 0

    def extend(self, values) -> None:
        values = np.asarray(values)
        need = self.n + len(values)
        if need > len(self.data):
            new = np.zeros(max(need, 2 * len(self.data)), self.data.dtype)
            new[: self.n] = self.data[: self.n]
            self.data = new
        self.data[self.n : need] = values
        self.n = need

    @property
    def view(self) -> np.ndarray:
        return self.data[: self.n]


class _Patterns:
    """The distinct count vectors of cycles on one output symbol's cells.

    ``counts[p, j]``: records of local cell j in a cycle of pattern p; ``cycles``: how many
    cycles have pattern p; per occurrence (cycle having this symbol) its pattern and cycle.
    """

    def __init__(self) -> None:
        self.index: dict[bytes, int] = {}
        self.counts = np.zeros((16, 16))
        self.n_patterns = 0
        self.n_cols = 0
        self.cycles = _Buffer(np.float64)
        self.occ_pattern = _Buffer(np.int64)
        self.occ_cycle = _Buffer(np.int64)

    def add_columns(self, k: int) -> np.ndarray:
        """``k`` new local cells; returns their columns."""
        if self.n_cols + k > self.counts.shape[1]:
            grow = max(self.n_cols + k, 2 * self.counts.shape[1]) - self.counts.shape[1]
            self.counts = np.pad(self.counts, ((0, 0), (0, grow)))
        self.n_cols += k
        return np.arange(self.n_cols - k, self.n_cols)

    def _pattern(self, cols: np.ndarray, counts: np.ndarray) -> int:
        """Id of the count vector ``counts`` on the local cells ``cols`` (new: the next)."""
        sig = cols.tobytes() + counts.tobytes()
        p = self.index.get(sig)
        if p is None:
            p = self.index[sig] = self.n_patterns
            if p == self.counts.shape[0]:
                self.counts = np.pad(self.counts, ((0, p), (0, 0)))
            self.counts[p, cols] = counts
            self.n_patterns += 1
            self.cycles.extend([0.0])
        return p

    def add(self, cycles: np.ndarray, bounds: np.ndarray, cols: np.ndarray, counts) -> None:
        """Cycle ``cycles[g]`` has ``counts[k]`` records in the local cell ``cols[k]`` for
        k in ``bounds[g]..bounds[g+1]-1`` (cells ascending); cycles in id order."""
        if len(cycles) <= 16:
            ids = [self._pattern(cols[a:b], counts[a:b]) for a, b in pairwise(bounds)]
        else:  # equal count vectors at once (one code per cell and count), new ones in order
            size = np.diff(bounds)
            g = np.repeat(np.arange(len(cycles)), size)
            code = np.full((len(cycles), size.max()), -1, np.int64)
            n = counts.astype(np.int64)
            code[g, np.arange(len(cols)) - bounds[g]] = cols * (n.max() + 1) + n
            _, first, inv = np.unique(code, axis=0, return_index=True, return_inverse=True)
            uid = np.empty(len(first), np.int64)
            for u in np.argsort(first, kind="stable"):
                a, b = bounds[first[u]], bounds[first[u] + 1]
                uid[u] = self._pattern(cols[a:b], counts[a:b])
            ids = uid[inv.reshape(-1)]
        ids = np.asarray(ids, np.int64)
        np.add.at(self.cycles.data, ids, 1.0)
        self.occ_pattern.extend(ids)
        self.occ_cycle.extend(cycles)

    def weights(self, vc: np.ndarray) -> np.ndarray:
        """(3 x patterns): cycles, Σ v_c and Σ v_c² over the cycles of each pattern."""
        P = self.n_patterns
        x = vc[self.occ_cycle.view]
        pat = self.occ_pattern.view
        return np.array(
            [
                self.cycles.view,
                np.bincount(pat, weights=x, minlength=P),
                np.bincount(pat, weights=x * x, minlength=P),
            ]
        )


class CycleStatistics:
    """Per-cycle statistics of one experience, brought up to date by :meth:`update`.

    Cells get *slots* in order of first appearance; per slot the record count and the sum
    of rewards (accumulated record by record, as a from-scratch pass would); per cycle its
    reward; per record its slot and cycle; per output symbol the cycle patterns.
    """

    def __init__(self, vocabulary: Vocabulary) -> None:
        self.vocabulary = vocabulary
        self.n_rebuilds = 0
        self.reset()

    def reset(self) -> None:
        """Forget everything (the next :meth:`update` rebuilds)."""
        voc = self.vocabulary
        self._ref = None  # weak reference to the experience
        self._next_cycle = 0  # cycle ids below this are included
        self._first = self._last = -1  # absolute index (n_dropped + position) of the first
        # and last included record
        self.n_records = 0
        self.space = cell_space(voc)
        self._slot_of: np.ndarray | dict = (
            np.full(self.space, -1, np.int64) if self.space <= _DENSE_SPACE else {}
        )
        self.slot_key = _Buffer(np.int64)
        self.slot_cnt = _Buffer(np.float64)
        self.slot_sum_r = _Buffer(np.float64)
        self.slot_col = _Buffer(np.int64)  # column in its symbol's pattern table
        self.rec_slot = _Buffer(np.int64)
        self.rec_cycle = _Buffer(np.int64)  # 0..n_cycles-1, in cycle-id order
        self.cycle_reward = _Buffer(np.float64)
        self.patterns = [_Patterns() for _ in voc.symbols]
        self._order: np.ndarray | None = None  # slots in cell-key order
        self.mask_cache: dict = {}  # rule key -> float cell mask, valid while cells stay
        self._mask_separate: tuple[int, ...] = ()  # who was kept apart when they were made

    @property
    def n_cells(self) -> int:
        return self.slot_key.n

    @property
    def n_cycles(self) -> int:
        return self.cycle_reward.n

    # ------------------------------------------------------------------ updating
    def update(self, experience: Experience) -> None:
        """Add the cycles closed since the last update (or rebuild from ``experience``)."""
        exp = experience
        if exp.n_inputs != self.vocabulary.n_inputs:
            raise ValueError(
                f"experience has {exp.n_inputs} inputs, vocabulary {self.vocabulary.n_inputs}"
            )
        same = self._ref is not None and self._ref() is exp
        if same and self.n_records and exp.n_dropped > self._first:
            same = False  # included records were dropped (window)
        if same:
            cyc = exp.cycle
            new = np.flatnonzero(cyc >= self._next_cycle)
            # nothing else changed: the rewarded records are the included and the new ones,
            # the new ones come after the included ones, in cycle order
            same = int(np.count_nonzero(cyc >= 0)) == self.n_records + len(new)
            if same and len(new):
                after = exp.n_dropped + int(new[0]) > self._last
                same = after and bool(np.all(np.diff(cyc[new]) >= 0))
            if same:
                if len(new):
                    self._add(exp, new)
                self._next_cycle = exp.next_cycle
                return
        self._rebuild(exp)

    def _rebuild(self, exp: Experience) -> None:
        self.reset()
        self.n_rebuilds += 1
        self._ref = weakref.ref(exp)
        pos = np.flatnonzero(exp.cycle >= 0)
        if len(pos):
            self._add(exp, pos)
        self._next_cycle = exp.next_cycle

    def _add(self, exp: Experience, pos: np.ndarray) -> None:
        """Add the rewarded records at positions ``pos`` (record order; whole cycles)."""
        voc = self.vocabulary
        neuron = exp.neuron[pos].astype(np.int64)
        inputs = exp.inputs[pos].astype(np.int64)
        level = exp.output[pos].astype(np.int64)
        reward = exp.reward[pos]
        ids = exp.cycle[pos]
        check_records(voc, neuron, inputs, level)
        slots = self._slots(cell_keys(voc, neuron, inputs, level))
        # cycles in id order (a rebuild may meet them out of record order)
        _, first, inv = np.unique(ids, return_index=True, return_inverse=True)
        c0 = self.n_cycles
        self.cycle_reward.extend(reward[first])
        self.rec_cycle.extend(c0 + inv)
        self.rec_slot.extend(slots)
        np.add.at(self.slot_cnt.data, slots, 1.0)
        np.add.at(self.slot_sum_r.data, slots, reward)  # record by record, in order
        if not self.n_records:
            self._first = exp.n_dropped + int(pos[0])
        self.n_records += len(pos)
        self._last = exp.n_dropped + int(pos[-1])
        # per cycle and symbol: the count vector on the symbol's cells
        S = self.n_cells
        pair, counts = np.unique(inv * S + slots, return_counts=True)
        pc, ps = np.divmod(pair, S)
        sym = voc.symbol_table[self._slot_neuron(ps), self.slot_key.view[ps] % voc.n_levels]
        cols = self.slot_col.view[ps]
        o = np.lexsort((cols, pc, sym))  # by symbol, then cycle, then cell
        pc, sym, cols, counts = pc[o], sym[o], cols[o], counts[o].astype(float)
        starts = np.flatnonzero(np.r_[True, (np.diff(pc) != 0) | (np.diff(sym) != 0)])
        ends = np.r_[starts[1:], len(pc)]
        gsym = sym[starts]
        for s in np.unique(gsym):
            g0, g1 = np.searchsorted(gsym, [s, s + 1])
            e0 = starts[g0]
            bounds = np.r_[starts[g0:g1], ends[g1 - 1]] - e0
            e1 = ends[g1 - 1]
            self.patterns[s].add(c0 + pc[starts[g0:g1]], bounds, cols[e0:e1], counts[e0:e1])

    def _slot_neuron(self, slots: np.ndarray) -> np.ndarray:
        voc = self.vocabulary
        return self.slot_key.view[slots] // (voc.n_input_combos * voc.n_levels)

    def _slots(self, key: np.ndarray) -> np.ndarray:
        """Slot of every cell key; unseen cells get new slots in order of appearance."""
        smap = self._slot_of
        if isinstance(smap, dict):
            slots = np.array([smap.get(int(k), -1) for k in key], np.int64)
        else:
            slots = smap[key]
        fresh = slots < 0
        if np.any(fresh):
            u, first = np.unique(key[fresh], return_index=True)
            new_keys = u[np.argsort(first, kind="stable")]
            voc = self.vocabulary
            L = voc.n_levels
            sym = voc.symbol_table[new_keys // (voc.n_input_combos * L), new_keys % L]
            cols = np.zeros(len(new_keys), np.int64)
            for s in np.unique(sym):
                at = np.flatnonzero(sym == s)
                cols[at] = self.patterns[s].add_columns(len(at))
            base = self.n_cells
            if isinstance(smap, dict):
                smap.update(zip(new_keys.tolist(), range(base, base + len(new_keys)), strict=True))
            else:
                smap[new_keys] = base + np.arange(len(new_keys))
            self.slot_col.extend(cols)
            self.slot_key.extend(new_keys)
            self.slot_cnt.extend(np.zeros(len(new_keys)))
            self.slot_sum_r.extend(np.zeros(len(new_keys)))
            self._order = None
            self.mask_cache = {}
            if isinstance(smap, dict):
                slots = np.array([smap[int(k)] for k in key], np.int64)
            else:
                slots = smap[key]
        return slots

    def cell_order(self) -> np.ndarray:
        """The slots in cell-key order (the cell order of :class:`~.table.EvidenceTable`)."""
        if self._order is None:
            self._order = np.argsort(self.slot_key.view, kind="stable")
        return self._order

    def masks_for(self, separate: tuple[int, ...]) -> dict:
        """The rule masks kept across fits, for these neurons kept apart (the masks of
        others are dropped)."""
        if separate != self._mask_separate:
            self.mask_cache.clear()
            self._mask_separate = separate
        return self.mask_cache

    # ------------------------------------------------------------------ per fit
    def evidence(
        self,
        test: str = SearchConfig.test,
        evidence: str = SearchConfig.evidence,
        binarize_at=None,
        separate=(),
    ) -> CycleEvidence:
        """The statistics of one fit (test values of the current rewards; ``separate``: the
        0-based neurons kept apart; ``test`` and ``evidence`` default to SearchConfig's)."""
        return CycleEvidence(self, test, evidence, binarize_at, separate)


class CycleEvidence(CellMasks):
    """One fit's view of :class:`CycleStatistics`, with the interface of
    :class:`~.table.EvidenceTable` (cells in key order, per-cell sums, estimates, support)
    and :meth:`split` computed from the cycle patterns."""

    def __init__(
        self,
        statistics: CycleStatistics,
        test: str = SearchConfig.test,
        evidence: str = SearchConfig.evidence,
        binarize_at: float | None = None,
        separate=(),
    ) -> None:
        check_options(test, evidence)
        st = self.statistics = statistics
        self.test, self.evidence = test, evidence
        order = self.slot = st.cell_order()  # cell index -> slot
        self._set_cells(st.vocabulary, st.slot_key.view[order], separate)
        self.n_records = n = st.n_records
        self.cnt = st.slot_cnt.view[order]
        self.sum_r = st.slot_sum_r.view[order]
        # test values, one per cycle (every record of a cycle has the cycle's reward)
        r = st.cycle_reward.view
        rec_cycle = st.rec_cycle.view
        v, thr = test_values(test, r, np.bincount(rec_cycle, minlength=len(r)), binarize_at)
        if test == "fisher":
            self.threshold = thr
        v_rec = v[rec_cycle]
        self.shift = float(v_rec.mean()) if n else 0.0
        vc_rec = v_rec - self.shift
        m = self.n_cells
        self.sum_v = np.bincount(st.rec_slot.view, weights=vc_rec, minlength=m)[order]
        self._vc = v - self.shift
        if evidence == "record":
            self.n_cycles = n
            self._sum_vv = np.bincount(st.rec_slot.view, weights=vc_rec**2, minlength=m)[order]
        else:
            self.n_cycles = st.n_cycles if n else 0
        self._weights: dict[int, np.ndarray] = {}
        self._masks = st.masks_for(self.separate)

    # ------------------------------------------------------------------ masks, estimates
    def rule_mask(self, key: tuple) -> np.ndarray:
        """Float cell mask of the rule ``key = (premises, conclusion)``, kept across fits
        while the cells stay the same."""
        cache = self._masks
        m = cache.get(key)
        if m is None:
            if len(cache) >= _MAX_MASKS:
                cache.clear()
            m = cache[key] = self.mask(key[0], key[1]).astype(float)
        return m

    # ------------------------------------------------------------------ cycle sums
    def _symbol_of(self, idx: np.ndarray) -> int:
        sym = self.cell_symbol[idx]
        if len(sym) == 0 or np.any(sym != sym[0]):
            raise ValueError("the cells of a rule must share one output symbol")
        return int(sym[0])

    def _patterns(self, idx: np.ndarray) -> tuple[np.ndarray | None, np.ndarray]:
        """(patterns x cells ``idx`` counts, 3 x patterns weights) of the cells' symbol;
        with record evidence every record is its own unit (counts: None = identity)."""
        if self.evidence == "record":
            w = np.array([self.cnt[idx], self.sum_v[idx], self._sum_vv[idx]])
            return None, w
        s = self._symbol_of(idx)
        tab = self.statistics.patterns[s]
        w = self._weights.get(s)
        if w is None:
            w = self._weights[s] = tab.weights(self._vc)
        cols = self.statistics.slot_col.view[self.slot[idx]]
        return tab.counts[: tab.n_patterns, cols], w

    def support(self, masks: np.ndarray) -> np.ndarray:
        """Effective number of independent cycles, N^2 / Σ_c n_c^2, of each row (each row's
        cells of one output symbol)."""
        n = masks @ self.cnt
        q = np.zeros(len(masks))
        for k, row in enumerate(masks):
            idx = np.flatnonzero(row)
            if len(idx):
                N, w = self._patterns(idx)
                a = row[idx] if N is None else N @ row[idx]
                q[k] = w[0] @ (a * a)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(q > 0, n**2 / q, 0.0)

    def split(self, idx: np.ndarray, K1: np.ndarray) -> Split:
        """Refinements ``K1`` (rows: 0/1 over the parent's cells ``idx``) against the rest
        of the parent: support and, on demand, the one-sided test."""
        N, w = self._patterns(idx)
        A1 = K1.T if N is None else N @ K1.T  # per pattern (cycle unit): group-1 records
        tot = np.ones(len(idx)) if N is None else N.sum(axis=1)
        return Split(A1, tot, w, K1, self.cnt[idx], self.sum_v[idx], self.test, self.shift)

    def block(self, idx: np.ndarray) -> dict[str, np.ndarray]:
        """Per-cell sums and Gram matrices restricted to the cells ``idx`` (one output
        symbol), as :meth:`~.table.EvidenceTable.block` (for inspection and tests)."""
        N, w = self._patterns(idx)
        if N is None:
            G = {k: np.diag(x) for k, x in zip(("G_nn", "G_vn", "G_vv"), w, strict=True)}
        else:
            G = {k: (N.T * x) @ N for k, x in zip(("G_nn", "G_vn", "G_vv"), w, strict=True)}
        return {"cnt": self.cnt[idx], "sum_v": self.sum_v[idx], **G}


class Split:
    """Statistics of splitting a parent rule's records into a refinement (group 1, rows of
    ``K1``) and the rest of the parent (group 0), from per-unit group counts.

    ``A1[p, j]``: records of refinement j in a cycle of pattern p; ``tot[p]``: the parent's;
    ``w``: per pattern the number of cycles, Σ v_c, Σ v_c².
    """

    def __init__(self, A1, tot, w, K1, cnt, sum_v, test, shift) -> None:
        self.A1, self.A0 = A1, tot[:, None] - A1
        self.w, self.K1, self.cnt, self.sum_v = w, K1, cnt, sum_v
        self.test, self.shift = test, shift
        self.n1 = K1 @ cnt
        q11 = w[0] @ (A1 * A1)
        with np.errstate(divide="ignore", invalid="ignore"):
            self.support = np.where(q11 > 0, self.n1**2 / q11, 0.0)

    def compare(self, rows: np.ndarray, alternative: str = "greater") -> GroupComparison:
        """The one-sided test of the refinements ``rows`` against the rest of the parent."""
        A1, A0 = self.A1[:, rows], self.A0[:, rows]
        k = len(rows)
        F = self.w @ np.hstack([A1 * A1, A0 * A0, A1 * A0])
        q = (F[0, :k], F[0, k : 2 * k], F[0, 2 * k :])
        b10 = F[1, 2 * k :]
        b = (F[1, :k], F[1, k : 2 * k], b10, b10)
        a = (F[2, :k], F[2, k : 2 * k], F[2, 2 * k :])
        K1 = self.K1
        K0 = 1.0 - K1
        s1, s0 = (K1 @ self.sum_v)[rows], (K0 @ self.sum_v)[rows]
        n0 = (K0 @ self.cnt)[rows]
        n1 = self.n1[rows]
        return compare_sums(n1, n0, s1, s0, q, b, a, self.test, self.shift, None, alternative)

    def p_values(self, rows: np.ndarray, alternative: str = "greater") -> np.ndarray:
        """One-sided p-values of the rows ``rows`` (1 for the others); ``alternative="less"``:
        H1 the refinement earns less (an exception)."""
        p = np.ones(len(self.n1))
        p[rows] = self.compare(rows, alternative).p_value
        return p
