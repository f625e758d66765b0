"""Semantic probabilistic inference (SPI): directed search of rules over the experience.

Start from the most general rules ``∀i (output(i)=y → r)``, one per output symbol; refine
an accepted rule R by adding one predicate (input, neuron or, optionally, type) to its
premise. A refinement R' is *accepted* when

1. it has enough support (effective number of independent cycles >= ``min_support``),
2. its estimate (mean reward) is strictly higher than its parent's (by more than
   ``min_gain``),
3. a one-sided test of the rewards covered by R' against those covered by R but not R'
   gives p < ``alpha`` (cycle-level evidence, see :mod:`.significance`),
4. no sub-rule (one premise predicate dropped; with type predicates also ``i=j`` replaced
   by ``type(i)=type(j)``) has an estimate as high: every predicate must matter.

With type predicates (an extension) the scopes form a hierarchy: a neuron predicate
``i=j`` only specializes a rule with ``type(i)=type(j)`` (replacing it), so module rules
sit below type rules, which sit below general rules.

The parent is the accepted sub-rule with the highest estimate (the hardest comparison).
Accepted rules are refined further; rules without accepted refinements are maximally
specific. The result (``rules_``) is a :class:`~.rules.RuleSet` in a deterministic order.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy import stats

from multiped_lite.limits import check_bool, check_int, check_real

from .experience import Experience
from .predicates import (
    InputPredicate,
    NeuronPredicate,
    OutputPredicate,
    Predicate,
    TypePredicate,
    Vocabulary,
)
from .rules import Rule, RuleSet
from .significance import GroupComparison, compare_groups, mask_product
from .statistics import CellMasks, CycleStatistics, check_options, check_records

__all__ = ["EvidenceTable", "SPISearch"]


class EvidenceTable(CellMasks):
    """Sufficient statistics of an experience: cells, per-cell sums, per-cycle Gram matrices.

    A *cell* is a distinct (neuron, inputs, output level) combination; every predicate is a
    0/1 mask over cells, so any rule's statistics are a few matrix products. Built from
    all records at once (the search's ``incremental=False`` path and the reference of
    :class:`~.statistics.CycleEvidence`).
    """

    def __init__(
        self,
        vocabulary: Vocabulary,
        experience: Experience,
        test: str = "mannwhitney",
        evidence: str = "cycle",
        binarize_at: float | None = None,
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
        cycle = cols["cycle"]
        n = len(r)
        self.n_records = n
        if n:
            check_records(voc, neuron, inputs, level)
        # cell key = ((neuron * s1 + x1) * s2 + x2 ...) * L + level
        key = neuron.copy()
        for k, s in enumerate(voc.input_sizes):
            key = key * s + inputs[:, k]
        key = key * voc.n_levels + level
        space = voc.n_neurons * voc.n_input_combos * voc.n_levels
        if space <= 4 * n + (1 << 20):
            present = np.bincount(key, minlength=space) > 0
            cells = np.flatnonzero(present)
            remap = np.full(space, -1, np.int64)
            remap[cells] = np.arange(len(cells))
            inv = remap[key]
        else:
            cells, inv = np.unique(key, return_inverse=True)
        m = len(cells)
        self.n_cells = m
        rest = cells.copy()
        self.cell_level = rest % voc.n_levels
        rest //= voc.n_levels
        cell_inputs = np.zeros((m, voc.n_inputs), np.int64)
        for k in range(voc.n_inputs - 1, -1, -1):
            s = voc.input_sizes[k]
            cell_inputs[:, k] = rest % s
            rest //= s
        self.cell_inputs = cell_inputs
        self.cell_neuron = rest
        self.cell_symbol = (
            voc.symbol_table[self.cell_neuron, self.cell_level] if m else np.zeros(0, np.int64)
        )

        # test values
        if test == "welch":
            v = r.astype(float)
        elif test == "mannwhitney":
            v = stats.rankdata(r) / max(n, 1) if n else r.astype(float)
        else:
            thr = float(np.median(r)) if (binarize_at is None and n) else binarize_at
            self.threshold = thr
            v = (r > thr).astype(float) if n else r.astype(float)
        self.shift = float(v.mean()) if n else 0.0
        vc = v - self.shift
        self.cnt = np.bincount(inv, minlength=m).astype(float)
        self.sum_r = np.bincount(inv, weights=r, minlength=m)
        self.sum_v = np.bincount(inv, weights=vc, minlength=m)
        if evidence == "cycle" and n:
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
        else:
            self.n_cycles = n if evidence == "record" else 0
            self.G_nn = np.diag(self.cnt)
            self.G_vn = np.diag(self.sum_v)
            self.G_vv = np.diag(np.bincount(inv, weights=vc**2, minlength=m))
        self.vocabulary = voc
        self.test = test
        self._pred_masks: dict[Predicate, np.ndarray] = {}
        self._rule_masks: dict[tuple, np.ndarray] = {}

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

    def compare(self, rows: np.ndarray) -> GroupComparison:
        """All rows compared, p-values computed for ``rows`` only (1 for the others)."""
        blk, K1 = self.blk, self.K1
        G = (blk["G_vv"], blk["G_vn"], blk["G_nn"])
        return compare_groups(
            K1, 1.0 - K1, blk["cnt"], blk["sum_v"], *G, self.ev.test, self.ev.shift, rows=rows
        )

    def p_values(self, rows: np.ndarray) -> np.ndarray:
        """One-sided p-values of the rows ``rows`` (1 for the others)."""
        return self.compare(rows).p_value


@dataclass
class _Node:
    premise: tuple
    conclusion: OutputPredicate
    n: float
    est: float
    support: float
    p: float | None
    parent_key: tuple | None
    level: int


@dataclass(frozen=True)
class _Candidate:
    """A refinement: key (premise set, conclusion), sorted premise, sort key, and the keys
    of its generalizations (sub-rules)."""

    key: tuple
    premise: tuple
    conclusion: OutputPredicate
    order: tuple
    generalizations: list


def _key(premise, conclusion) -> tuple:
    return (frozenset(premise), conclusion)


def _sorted(premise) -> tuple:
    return tuple(sorted(premise, key=lambda p: p.sort_key()))


class SPISearch:
    """Semantic probabilistic inference over an :class:`~.experience.Experience`.

    Parameters
    ----------
    vocabulary : the predicates (module pattern, levels, inputs, symbols).
    test : ``"mannwhitney"`` (default), ``"welch"`` or ``"fisher"`` (on binarized rewards).
    alpha : significance level of the one-sided refinement test.
    min_support : minimum effective number of independent cycles covered by a refinement.
    evidence : ``"cycle"`` (default; records of a cycle share one reward and count as one
        unit) or ``"record"`` (naive: every record independent; for comparison only).
    min_gain : a refinement must beat its parent's estimate by more than this.
    max_depth : maximum number of premise predicates (None: no limit).
    binarize_at : reward threshold of the Fisher test (default: median reward).
    separate : 0-based neurons kept apart (a module that no longer behaves like its type,
        see ``LogicNetwork(separate_on=...)``): their records leave every rule that does not
        name them, each gets roots ``∀i (i=j, output(i)=y → r)`` of its own, and its rules
        are refined from its own records only (every such rule names ``i=j``).
    incremental : keep the experience's statistics between fits and add only the cycles
        closed since (:mod:`.statistics`; default). False rebuilds an
        :class:`EvidenceTable` from all records at every fit (the reference; same rules up
        to rounding in the p-values). The Fisher test always rebuilds: it rounds deflated
        counts to integers, and exact half-integers (integer-structured data) would be
        decided by rounding. An implementation switch, not a hyperparameter.

    The settings are checked here and again at every :meth:`fit` (ValueError / TypeError
    naming the setting and its value).

    Attributes after :meth:`fit`: ``rules_`` (RuleSet), ``n_candidates_`` (refinements with
    enough support), ``n_tests_`` (significance tests run), ``fit_seconds_``.
    """

    def __init__(
        self,
        vocabulary: Vocabulary,
        *,
        test: str = "mannwhitney",
        alpha: float = 0.05,
        min_support: float = 4,
        evidence: str = "cycle",
        min_gain: float = 0.0,
        max_depth: int | None = None,
        binarize_at: float | None = None,
        separate=(),
        incremental: bool = True,
    ) -> None:
        if not isinstance(vocabulary, Vocabulary):
            raise TypeError(
                f"vocabulary={vocabulary!r} must be a Vocabulary, e.g. Vocabulary('SLSLSL')"
            )
        self.vocabulary = vocabulary
        self.separate = separate
        self.test = test
        self.alpha = alpha
        self.min_support = min_support
        self.evidence = evidence
        self.min_gain = min_gain
        self.max_depth = max_depth
        self.binarize_at = binarize_at
        self.incremental = check_bool(incremental, "incremental")
        self.separate = self._check()
        self._statistics: CycleStatistics | None = None
        self._structure_cache: dict | None = None

    def _check(self) -> tuple[int, ...]:
        """The settings (as they are now: they may be set between fits) each typed and in
        range, or a ValueError / TypeError naming it; returns ``separate`` as sorted ints."""
        check_options(self.test, self.evidence)
        check_real(self.alpha, "alpha", 0, 1, open_lo=True, open_hi=True)
        check_real(self.min_support, "min_support", 0)
        check_real(self.min_gain, "min_gain", 0)
        check_int(self.max_depth, "max_depth", 0, none_ok=True)
        check_real(self.binarize_at, "binarize_at", none_ok=True)
        n = self.vocabulary.n_neurons
        sep = getattr(self, "separate", ())
        try:
            sep = tuple(sorted({check_int(j, "separate neuron", 0, n - 1) for j in sep}))
        except (TypeError, ValueError):
            raise ValueError(
                f"separate={list(sep) if isinstance(sep, list | tuple) else sep!r}: "
                f"neurons are 0..{n - 1}"
            ) from None
        return sep

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state["_statistics"] = None  # a cache, rebuilt from the experience at the next fit
        return state

    def get_params(self) -> dict:
        return {
            "test": self.test,
            "alpha": self.alpha,
            "min_support": self.min_support,
            "evidence": self.evidence,
            "min_gain": self.min_gain,
            "max_depth": self.max_depth,
            "binarize_at": self.binarize_at,
            "separate": list(self.separate),
        }

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.get_params().items())
        return f"SPISearch({args})"

    def summary(self) -> str:
        """What the last :meth:`fit` did, in a few lines."""
        if not hasattr(self, "rules_"):
            return f"{self!r}: not fitted yet"
        ev, rules = self.evidence_, self.rules_
        unit = "cycles" if self.evidence == "cycle" else "records (naive)"
        return "\n".join(
            [
                repr(self),
                f"experience: {ev.n_records} rewarded records, {ev.n_cycles} {unit}, "
                f"{ev.n_cells} distinct (neuron, inputs, output) cells",
                f"refinements with enough support: {self.n_candidates_}, significance tests: "
                f"{self.n_tests_}, accepted: {len(rules.accepted())} "
                f"(under pure noise about alpha x candidates = "
                f"{self.alpha * self.n_candidates_:.1f} would be accepted by chance)",
                f"search time: {self.fit_seconds_ * 1e3:.1f} ms",
                repr(rules),
            ]
        )

    # ------------------------------------------------------------------ search
    def _refinements(self, premise: tuple, conclusion: OutputPredicate) -> list[tuple]:
        voc = self.vocabulary
        have_inputs = {p.k for p in premise if isinstance(p, InputPredicate)}
        neuron = next((p for p in premise if isinstance(p, NeuronPredicate)), None)
        mtype = next((p for p in premise if isinstance(p, TypePredicate)), None)
        owners = {t for t in voc.module_types if conclusion.symbol in voc.type_symbols[t]}
        out = []
        for p in voc.refinement_predicates:
            if isinstance(p, InputPredicate):
                if p.k in have_inputs:
                    continue
                out.append((*premise, p))
            elif isinstance(p, NeuronPredicate):
                if neuron is not None:
                    continue
                t = voc.neuron_types[p.j - 1]
                if t not in owners:
                    continue
                if mtype is not None:
                    if mtype.module_type != t:
                        continue
                    out.append((*[q for q in premise if q != mtype], p))  # type -> module
                elif not voc.type_predicates_enabled:
                    out.append((*premise, p))
                # with type predicates, modules are reached through their type only:
                # general -> type(i)=T -> i=j
            elif isinstance(p, TypePredicate):
                if neuron is not None or mtype is not None or p.module_type not in owners:
                    continue
                out.append((*premise, p))
        return out

    def _structure(self) -> dict:
        """Caches of what depends on the vocabulary only (kept across fits)."""
        c = getattr(self, "_structure_cache", None)
        if c is None or c["vocabulary"] is not self.vocabulary or len(c["order"]) > 100_000:
            c = self._structure_cache = {"vocabulary": self.vocabulary, "order": {}, "cands": {}}
        return c

    def _order(self, premise, conclusion) -> tuple:
        """Sort key of a rule: output symbol, then premise."""
        cache = self._structure()["order"]
        k = (premise, conclusion)
        o = cache.get(k)
        if o is None:
            sym = self.vocabulary.output_predicates.index(conclusion)
            o = cache[k] = (sym, tuple(sorted(p.sort_key() for p in premise)))
        return o

    def _candidates(self, premise: tuple, conclusion: OutputPredicate) -> list[_Candidate]:
        """The refinements of an accepted rule with their keys and generalizations."""
        cache = self._structure()["cands"]
        out = cache.get((premise, conclusion))
        if out is None:
            out = []
            for prem in self._refinements(premise, conclusion):
                k = _key(prem, conclusion)
                # generalizations in the iteration order of this key's premise set
                gens = [_key(g, conclusion) for g in self._generalizations(tuple(k[0]))]
                srt = _sorted(prem)
                out.append(_Candidate(k, srt, conclusion, self._order(srt, conclusion), gens))
            cache[(premise, conclusion)] = out
        return out

    def _generalizations(self, premise: tuple) -> list[tuple]:
        out = [tuple(q for q in premise if q != p) for p in premise]
        if self.vocabulary.type_predicates_enabled:
            for p in premise:
                if isinstance(p, NeuronPredicate):
                    t = TypePredicate(self.vocabulary.neuron_types[p.j - 1])
                    out.append(tuple(t if q == p else q for q in premise))
        return out

    def fit(self, experience: Experience) -> SPISearch:
        """Search the rules of ``experience``; the result is in ``rules_``. Returns self."""
        sep = self._check()
        t0 = time.perf_counter()
        voc = self.vocabulary
        if not isinstance(experience, Experience):
            raise TypeError(f"fit needs an Experience, got {type(experience).__name__}")
        experience.check_fits(voc.pattern, voc.n_levels, "search")
        if self.incremental and self.test != "fisher":
            st = getattr(self, "_statistics", None)
            if st is None or st.vocabulary is not voc:
                st = self._statistics = CycleStatistics(voc)
            st.update(experience)  # (a rebuild empties the mask cache)
            if st.separate != sep:
                st.mask_cache.clear()  # rule masks depend on who is kept apart
                st.separate = sep
            ev = st.evidence(self.test, self.evidence, self.binarize_at)
        else:
            ev = EvidenceTable(voc, experience, self.test, self.evidence, self.binarize_at)
        ev.separate = sep
        self.evidence_ = ev
        kmask = ev.rule_mask
        order = self._order

        est_cache: dict[tuple, tuple[float, float]] = {}

        def estimates(keys: list[tuple]) -> None:
            todo = [k for k in dict.fromkeys(keys) if k not in est_cache]
            if not todo:
                return
            M = np.array([kmask(k) for k in todo])
            n, e = ev.estimate(M)
            for k, nk, ek in zip(todo, n, e, strict=True):
                est_cache[k] = (float(nk), float(ek))

        accepted: dict[tuple, _Node] = {}
        roots: list[_Node] = []
        if ev.n_records:
            # the roots: one per output symbol, and per neuron kept apart one per its symbols
            heads = [((), y) for y in voc.output_predicates] + [
                ((NeuronPredicate(j + 1),), y)
                for j in sep
                for y in voc.output_predicates
                if voc.level_of(j, y.symbol) is not None
            ]
            M = np.array([ev.mask(prem, y) for prem, y in heads], dtype=float)
            n, e = ev.estimate(M)
            s = ev.support(M)
            for (prem, y), nk, ek, sk in zip(heads, n, e, s, strict=True):
                if nk > 0:
                    node = _Node(prem, y, float(nk), float(ek), float(sk), None, None, 0)
                    roots.append(node)
                    accepted[_key(prem, y)] = node
                    est_cache[_key(prem, y)] = (float(nk), float(ek))
        tested: set[tuple] = set()
        n_candidates = n_tests = 0
        frontier = list(roots)
        level = 0
        while frontier:
            level += 1
            cands: dict[tuple, _Candidate] = {}
            for node in frontier:
                if self.max_depth is not None and len(node.premise) >= self.max_depth:
                    continue
                for c in self._candidates(node.premise, node.conclusion):
                    if c.key not in tested and c.key not in cands:
                        cands[c.key] = c
            if not cands:
                break
            items = sorted(cands.items(), key=lambda kv: kv[1].order)
            tested.update(cands)
            keys = [k for k, _ in items]
            gens = {k: c.generalizations for k, c in items}
            if sep:  # a rule of a neuron kept apart is compared with its rules only
                for k in keys:
                    j = _neuron_of(k[0])
                    if j in sep:
                        gens[k] = [g for g in gens[k] if _neuron_of(g[0]) == j]
            estimates(keys + [g for k in keys for g in gens[k]])
            # parent: accepted generalization with the highest estimate
            rows, parents, screened = [], [], []
            for idx, k in enumerate(keys):
                n_k, e_k = est_cache[k]
                if n_k <= 0:
                    continue
                acc = [g for g in gens[k] if g in accepted]
                if not acc:
                    continue
                par = min(acc, key=lambda g: (-accepted[g].est, order(*g)))
                if est_cache[par][0] - n_k <= 0:
                    continue  # same coverage as the parent: nothing to compare
                rows.append(idx)
                parents.append(par)
                tol = 1e-12 * max(1.0, abs(e_k))  # "strictly higher" beyond rounding
                screened.append(
                    e_k > accepted[par].est + self.min_gain + tol
                    and all(e_k > est_cache[g][1] + tol for g in gens[k])
                )
            if not rows:
                frontier = []
                continue
            # statistics per parent, restricted to the parent's cells (small dense blocks)
            sup = np.zeros(len(rows))
            pval = np.ones(len(rows))
            by_parent: dict[tuple, list[int]] = {}
            for j, par in enumerate(parents):
                by_parent.setdefault(par, []).append(j)
            enough_list = []
            for par, js in by_parent.items():
                idx = np.flatnonzero(kmask(par))
                K1 = np.array([kmask(keys[rows[j]])[idx] for j in js])
                split = ev.split(idx, K1)
                sup_js = split.support
                sup[js] = sup_js
                ok = sup_js >= self.min_support
                n_candidates += int(np.count_nonzero(ok))
                sel = np.flatnonzero(ok & np.array([screened[j] for j in js]))
                if not len(sel):
                    continue
                p_sel = split.p_values(sel)
                for q in sel:
                    pval[js[q]] = p_sel[q]
                    enough_list.append(js[q])
            enough = sorted(enough_list)
            n_tests += len(enough)
            cmp_p = pval
            new = []
            for j in enough:
                if cmp_p[j] < self.alpha:
                    k = keys[rows[j]]
                    prem, concl = cands[k].premise, cands[k].conclusion
                    n_k, e_k = est_cache[k]
                    node = _Node(
                        prem,
                        concl,
                        n_k,
                        e_k,
                        float(sup[j]),
                        float(cmp_p[j]),
                        parents[j],
                        level,
                    )
                    accepted[k] = node
                    new.append(node)
            frontier = new

        # ids: roots first, then by level, output symbol, premise
        nodes = sorted(
            accepted.values(), key=lambda nd: (nd.level, *order(nd.premise, nd.conclusion))
        )
        ids = {_key(nd.premise, nd.conclusion): k for k, nd in enumerate(nodes)}
        has_child = {nd.parent_key for nd in nodes if nd.parent_key is not None}
        rules = [
            Rule(
                premise=nd.premise,
                conclusion=nd.conclusion,
                estimate=nd.est,
                n_records=int(nd.n),
                support=nd.support,
                p_value=nd.p,
                parent=None if nd.parent_key is None else ids[nd.parent_key],
                id=k,
                maximal=(nd.level > 0 and _key(nd.premise, nd.conclusion) not in has_child),
                root=(nd.level == 0 and bool(nd.premise)),
            )
            for k, nd in enumerate(nodes)
        ]
        self.n_candidates_ = n_candidates
        self.n_tests_ = n_tests
        self.fit_seconds_ = time.perf_counter() - t0
        meta = {
            "search": self.get_params(),
            "n_records": ev.n_records,
            "n_cycles": ev.n_cycles,
            "n_candidates": n_candidates,
        }
        self.rules_ = RuleSet(rules, voc, meta)
        return self


def _neuron_of(premise) -> int | None:
    """0-based neuron named by ``i=j`` in a premise (None: none)."""
    return next((p.j - 1 for p in premise if isinstance(p, NeuronPredicate)), None)


def _unkey(k: tuple) -> tuple:
    return (tuple(sorted(k[0], key=lambda p: p.sort_key())), k[1])
