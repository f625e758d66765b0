"""The one-shot evidence of a fit: cells, per-cell sums and per-cycle Gram matrices.

Built from all records at once: the SPI search's ``incremental=False`` path, the Fisher
test's, and the reference of :class:`~.statistics.CycleEvidence` (which gives the same
numbers from statistics kept between fits).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .cells import CellMasks, cell_keys, cell_space, check_options, check_records, test_values
from .experience import Experience
from .options import SearchConfig
from .predicates import Vocabulary
from .significance import GroupComparison, compare_groups, mask_product

__all__ = ["EvidenceTable"]


class EvidenceTable(CellMasks):
    """Sufficient statistics of an experience: cells, per-cell sums, per-cycle Gram matrices.

    A *cell* is a distinct (neuron, inputs, output level) combination (:mod:`.cells`); every
    predicate is a 0/1 mask over cells, so any rule's statistics are a few matrix products.
    ``separate``: the 0-based neurons kept apart (their records count only for rules that
    name them). ``test`` and ``evidence`` default to :class:`~.options.SearchConfig`'s.
    """

    def __init__(
        self,
        vocabulary: Vocabulary,
        experience: Experience,
        test: str = SearchConfig.test,
        evidence: str = SearchConfig.evidence,
        binarize_at: float | None = None,
        separate=(),
    ) -> None:
        check_options(test, evidence)
        voc = vocabulary
        if experience.n_inputs != voc.n_inputs:
            raise ValueError(
                f"experience has {experience.n_inputs} inputs, vocabulary {voc.n_inputs}"
            )
        cols = experience.columns(rewarded_only=True)
        neuron = cols["neuron"].astype(np.int64)
        inputs = cols["inputs"].astype(np.int64)
        level = cols["output"].astype(np.int64)
        r = cols["reward"]
        n = self.n_records = len(r)
        if n:
            check_records(voc, neuron, inputs, level)
        cells, inv = self._cells(voc, cell_keys(voc, neuron, inputs, level), n)
        self._set_cells(voc, cells, separate)
        self.test = test
        v, thr = test_values(test, r, np.ones(n, np.int64), binarize_at)
        if test == "fisher":
            self.threshold = thr
        self.shift = float(v.mean()) if n else 0.0
        vc = v - self.shift
        m = self.n_cells
        self.cnt = np.bincount(inv, minlength=m).astype(float)
        self.sum_r = np.bincount(inv, weights=r, minlength=m)
        self.sum_v = np.bincount(inv, weights=vc, minlength=m)
        if evidence == "cycle" and n:
            self._cycle_gram(inv, cols["cycle"], vc, m)
        else:
            self.n_cycles = n if evidence == "record" else 0
            self.G_nn = np.diag(self.cnt)
            self.G_vn = np.diag(self.sum_v)
            self.G_vv = np.diag(np.bincount(inv, weights=vc**2, minlength=m))
        self._rule_masks: dict[tuple, np.ndarray] = {}

    @staticmethod
    def _cells(voc: Vocabulary, key: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
        """(the distinct cell keys ascending, each record's cell index)."""
        space = cell_space(voc)
        if space <= 4 * n + (1 << 20):
            present = np.bincount(key, minlength=space) > 0
            cells = np.flatnonzero(present)
            remap = np.full(space, -1, np.int64)
            remap[cells] = np.arange(len(cells))
            return cells, remap[key]
        return np.unique(key, return_inverse=True)

    def _cycle_gram(self, inv, cycle, vc, m) -> None:
        """Gram matrices over cycles (records of one cycle share their reward)."""
        if np.all(np.diff(cycle) >= 0):
            # cycles are assigned in order: dense ids by run starts (no sort)
            cyc = np.cumsum(np.r_[0, np.diff(cycle) != 0])
            C = int(cyc[-1]) + 1
        else:
            _, cyc = np.unique(cycle, return_inverse=True)
            C = int(cyc.max()) + 1
        self.n_cycles = C
        sizes = np.bincount(cyc, minlength=C)
        if int(np.sum(sizes.astype(np.int64) ** 2)) <= 120_000:  # measured crossover
            self._pair_gram(inv, cyc, vc, m, sizes)
        else:
            self._sparse_gram(inv, cyc, vc, m, C)

    def _pair_gram(self, inv, cyc, vc, m, sizes) -> None:
        """Gram matrices by enumerating the record pairs of every cycle (small data)."""
        order = np.argsort(cyc, kind="stable")
        inv, cyc, vc = inv[order], cyc[order], vc[order]
        starts = np.cumsum(sizes) - sizes
        lens = sizes[cyc]  # per record: size of its cycle
        i = np.repeat(np.arange(len(inv)), lens)
        block = np.repeat(np.cumsum(lens) - lens, lens)
        j = starts[cyc[i]] + (np.arange(len(i)) - block)
        key = inv[i] * m + inv[j]
        mm = m * m
        self.G_nn = np.bincount(key, minlength=mm).reshape(m, m).astype(float)
        self.G_vn = np.bincount(key, weights=vc[i], minlength=mm).reshape(m, m)
        self.G_vv = np.bincount(key, weights=vc[i] * vc[j], minlength=mm).reshape(m, m)

    def _sparse_gram(self, inv, cyc, vc, m, C) -> None:
        """Gram matrices over cycles via sparse products (no multithreaded BLAS)."""
        n = len(inv)
        Mn = sp.csr_matrix((np.ones(n), (inv, cyc)), shape=(m, C))
        Mv = sp.csr_matrix((vc, (inv, cyc)), shape=(m, C))
        MnT = Mn.T.tocsc()
        self.G_nn = (Mn @ MnT).toarray()
        self.G_vn = (Mv @ MnT).toarray()
        self.G_vv = (Mv @ Mv.T.tocsc()).toarray()

    def rule_mask(self, key: tuple) -> np.ndarray:
        """Float cell mask of the rule ``key = (premises, conclusion)`` (cached)."""
        m = self._rule_masks.get(key)
        if m is None:
            m = self._rule_masks[key] = self.mask(key[0], key[1]).astype(float)
        return m

    def split(self, idx: np.ndarray, K1: np.ndarray) -> _GramSplit:
        """Refinements ``K1`` (rows: 0/1 over the parent's cells ``idx``) against the rest
        of the parent: support and, on demand, the one-sided test (Gram blocks)."""
        return _GramSplit(self, idx, K1)

    def block(self, idx: np.ndarray) -> dict[str, np.ndarray]:
        """Per-cell sums and Gram matrices restricted to the cells ``idx``."""
        ix = np.ix_(idx, idx)
        return {
            "cnt": self.cnt[idx],
            "sum_v": self.sum_v[idx],
            "G_nn": self.G_nn[ix],
            "G_vn": self.G_vn[ix],
            "G_vv": self.G_vv[ix],
        }

    def support(self, masks: np.ndarray, block: dict | None = None) -> np.ndarray:
        """Effective number of independent cycles, N^2 / Σ_c n_c^2, of each row
        (``masks`` over all cells, or over the cells of ``block``)."""
        cnt = self.cnt if block is None else block["cnt"]
        G = self.G_nn if block is None else block["G_nn"]
        n = masks @ cnt
        q = np.einsum("ij,ij->i", mask_product(masks, G), masks)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(q > 0, n**2 / q, 0.0)


class _GramSplit:
    """:meth:`EvidenceTable.split`: the statistics from the parent's Gram-matrix block."""

    def __init__(self, ev: EvidenceTable, idx: np.ndarray, K1: np.ndarray) -> None:
        self.ev, self.K1, self.blk = ev, K1, ev.block(idx)
        self.support = ev.support(K1, self.blk)

    def compare(self, rows: np.ndarray, alternative: str = "greater") -> GroupComparison:
        """All rows compared, p-values computed for ``rows`` only (1 for the others)."""
        blk, K1 = self.blk, self.K1
        G = (blk["G_vv"], blk["G_vn"], blk["G_nn"])
        ev = self.ev
        return compare_groups(
            K1, 1.0 - K1, blk["cnt"], blk["sum_v"], *G, ev.test, ev.shift, rows, alternative
        )

    def p_values(self, rows: np.ndarray, alternative: str = "greater") -> np.ndarray:
        """One-sided p-values of the rows ``rows`` (1 for the others)."""
        return self.compare(rows, alternative).p_value
