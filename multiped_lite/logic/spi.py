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

Three options of :class:`~.options.SearchConfig` widen this scheme (all off by default):

- ``base_depth=d > 1``: every conjunction of up to d predicates is a candidate, not only
  the refinements of accepted rules (as Vityaev and Pak's probconcepts starts). An
  exception whose one-predicate sub-rules are both below their root is then reached. Its
  parent is the best accepted rule more general than it at any depth (at worst the root:
  its sub-rules may all have been rejected); conditions 1-4 are the same.
- ``fdr="bh"``: the candidates of one level are decided together by the Benjamini-Hochberg
  procedure at level ``alpha`` instead of each at ``alpha``, so among the hundreds of
  candidates of a search the expected share of false acceptances stays below ``alpha``.
- ``exceptions=True``: the refinement ``i=j`` of an accepted shared (general or type) rule
  is also accepted when module j earns significantly *less* (conditions 1-4 turned round:
  an estimate below its lowest shared parent's and every sub-rule's, the one-sided test
  "less"). An exception is a leaf (``Rule.exception``) that, for module j, replaces the
  shared rule's prediction (see :mod:`.index`).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from multiped_lite.limits import check_bool, check_real

from .cells import check_separate
from .experience import Experience
from .options import SearchConfig
from .predicates import (
    InputPredicate,
    NeuronPredicate,
    OutputPredicate,
    TypePredicate,
    Vocabulary,
)
from .rules import Rule, RuleSet
from .statistics import CycleStatistics
from .table import EvidenceTable

__all__ = ["EvidenceTable", "SPISearch", "bh_cutoff"]


@dataclass
class _Node:
    """An accepted rule while the search runs."""

    premise: tuple
    conclusion: OutputPredicate
    n: float
    est: float
    support: float
    p: float | None
    parent_key: tuple | None
    level: int
    exception: bool = False


@dataclass(frozen=True)
class _Candidate:
    """A refinement: key (premise set, conclusion), sorted premise, sort key, and the keys
    of its generalizations (sub-rules)."""

    key: tuple
    premise: tuple
    conclusion: OutputPredicate
    order: tuple
    generalizations: list


@dataclass(frozen=True)
class _Tested:
    """A candidate that has a parent to be compared with."""

    row: int  # position among the level's candidates
    parent: tuple  # key of the parent rule
    screened: bool  # beats the parent and every sub-rule: worth a significance test
    lower: bool = False  # screened as an exception: below the parent and every sub-rule


def bh_cutoff(p_values: np.ndarray, m: int, q: float) -> float:
    """The Benjamini-Hochberg cutoff: hypotheses with p <= it are rejected, at false
    discovery rate ``q`` among ``m`` hypotheses of which ``p_values`` are those tested
    (the others count with p = 1). -1 when none is rejected.

    >>> bh_cutoff(np.array([0.001, 0.02, 0.03, 0.5]), 4, 0.05)
    0.03
    """
    if m < len(p_values):
        raise ValueError(f"m={m} hypotheses cannot be fewer than the {len(p_values)} p-values")
    ps = np.sort(np.asarray(p_values, float))
    below = np.flatnonzero(ps <= q * np.arange(1, len(ps) + 1) / m)
    return float(ps[below[-1]]) if len(below) else -1.0


def _key(premise, conclusion) -> tuple:
    return (frozenset(premise), conclusion)


def _sorted(premise) -> tuple:
    return tuple(sorted(premise, key=lambda p: p.sort_key()))


def _neuron_of(premise) -> int | None:
    """0-based neuron named by ``i=j`` in a premise (None: none)."""
    return next((p.j - 1 for p in premise if isinstance(p, NeuronPredicate)), None)


class SPISearch:
    """Semantic probabilistic inference over an :class:`~.experience.Experience`.

    Parameters
    ----------
    vocabulary : the predicates (module pattern, levels, inputs, symbols).
    config : the search's hyperparameters, a :class:`~.options.SearchConfig` (None: its
        defaults): test, alpha, min_support, evidence, min_gain, max_depth, base_depth, fdr.
    **options : fields of that config given by name (``SPISearch(voc, alpha=0.01)``), each
        replacing the config's; an unknown name is a TypeError listing them.
    binarize_at : reward threshold of the Fisher test (default: median reward).
    incremental : keep the experience's statistics between fits and add only the cycles
        closed since (:mod:`.statistics`; default). False rebuilds an
        :class:`~.table.EvidenceTable` from all records at every fit (the reference; same
        rules up to rounding in the p-values). The Fisher test always rebuilds: it rounds
        deflated counts to integers, and exact half-integers (integer-structured data) would
        be decided by rounding. An implementation switch, not a hyperparameter.

    Every config field is also an attribute (``search.alpha = 0.01`` between fits makes a
    new, checked config). Bad settings are a ValueError / TypeError naming the setting and
    its value. Who is kept apart is an argument of :meth:`fit`.

    Attributes after :meth:`fit`: ``rules_`` (RuleSet), ``n_candidates_`` (refinements with
    enough support), ``n_tests_`` (significance tests run), ``n_fdr_rejected_``
    (refinements significant at alpha on their own but not under ``fdr="bh"``),
    ``fit_seconds_``.
    """

    def __init__(
        self,
        vocabulary: Vocabulary,
        config: SearchConfig | None = None,
        *,
        binarize_at: float | None = None,
        incremental: bool = True,
        **options,
    ) -> None:
        if not isinstance(vocabulary, Vocabulary):
            raise TypeError(
                f"vocabulary={vocabulary!r} must be a Vocabulary, e.g. Vocabulary('SLSLSL')"
            )
        if config is not None and not isinstance(config, SearchConfig):
            raise TypeError(f"config={config!r} must be a SearchConfig (or None)")
        unknown = [k for k in options if k not in _FIELDS]
        if unknown:
            known = ", ".join([*_FIELDS, "binarize_at", "incremental"])
            raise TypeError(f"unknown search option {unknown[0]!r}: use one of {known}")
        self.vocabulary = vocabulary
        self.config = dataclasses.replace(config or SearchConfig(), **options)
        self.binarize_at = binarize_at
        self.incremental = check_bool(incremental, "incremental")
        self._check()
        self._statistics: CycleStatistics | None = None
        self._structure_cache: dict | None = None

    def _check(self) -> None:
        """The settings besides the config (checked when it is made), as they are now."""
        check_real(self.binarize_at, "binarize_at", none_ok=True)
        check_bool(self.incremental, "incremental")

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state["_statistics"] = None  # a cache, rebuilt from the experience at the next fit
        return state

    def get_params(self) -> dict:
        """The config's fields and ``binarize_at`` (JSON-able)."""
        return {**{k: getattr(self.config, k) for k in _FIELDS}, "binarize_at": self.binarize_at}

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.get_params().items())
        return f"SPISearch({args})"

    def summary(self) -> str:
        """What the last :meth:`fit` did, in a few lines."""
        if not hasattr(self, "rules_"):
            return f"{self!r}: not fitted yet"
        ev, rules = self.evidence_, self.rules_
        unit = "cycles" if self.evidence == "cycle" else "records (naive)"
        apart = f", kept apart: {[j + 1 for j in ev.separate]}" if ev.separate else ""
        if self.fdr == "bh":
            chance = (
                f"Benjamini-Hochberg per level at {self.alpha}: {self.n_fdr_rejected_} "
                "significant on their own were not accepted"
            )
        else:
            chance = (
                f"under pure noise about alpha x candidates = "
                f"{self.alpha * self.n_candidates_:.1f} would be accepted by chance"
            )
        return "\n".join(
            [
                repr(self) + apart,
                f"experience: {ev.n_records} rewarded records, {ev.n_cycles} {unit}, "
                f"{ev.n_cells} distinct (neuron, inputs, output) cells",
                f"refinements with enough support: {self.n_candidates_}, significance tests: "
                f"{self.n_tests_}, accepted: {len(rules.accepted())} ({chance})",
                f"search time: {self.fit_seconds_ * 1e3:.1f} ms",
                repr(rules),
            ]
        )

    # ------------------------------------------------------------------ refinements
    def _refinements(self, premise: tuple, conclusion: OutputPredicate) -> list[tuple]:
        voc = self.vocabulary
        have_inputs = {p.k for p in premise if isinstance(p, InputPredicate)}
        neuron = next((p for p in premise if isinstance(p, NeuronPredicate)), None)
        mtype = next((p for p in premise if isinstance(p, TypePredicate)), None)
        owners = {t for t in voc.module_types if conclusion.symbol in voc.type_symbols[t]}
        out = []
        for p in voc.refinement_predicates:
            if isinstance(p, InputPredicate):
                if p.k not in have_inputs:
                    out.append((*premise, p))
            elif isinstance(p, NeuronPredicate):
                out.extend(self._module_refinement(premise, p, neuron, mtype, owners))
            elif isinstance(p, TypePredicate):
                if neuron is None and mtype is None and p.module_type in owners:
                    out.append((*premise, p))
        return out

    def _module_refinement(self, premise, p, neuron, mtype, owners) -> list[tuple]:
        """Adding ``i=j`` (``p``) to a premise: none if it names a neuron or j's type does
        not have the conclusion; with type predicates modules are reached through their type
        only (general -> ``type(i)=T`` -> ``i=j``, which replaces the type)."""
        voc = self.vocabulary
        t = voc.neuron_types[p.j - 1]
        if neuron is not None or t not in owners:
            return []
        if mtype is not None:
            return [] if mtype.module_type != t else [(*[q for q in premise if q != mtype], p)]
        return [] if voc.type_predicates_enabled else [(*premise, p)]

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

    # ------------------------------------------------------------------ fit
    def fit(self, experience: Experience, separate=()) -> SPISearch:
        """Search the rules of ``experience``; the result is in ``rules_``. Returns self.

        ``separate``: 0-based neurons kept apart (a module that no longer behaves like its
        type, see :mod:`.separation`): their records leave every rule that does not name
        them, each gets roots ``∀i (i=j, output(i)=y → r)`` of its own, and its rules are
        refined from its own records only (every such rule names ``i=j``).
        """
        self._check()
        voc = self.vocabulary
        sep = check_separate(separate, voc.n_neurons)
        t0 = time.perf_counter()
        if not isinstance(experience, Experience):
            raise TypeError(f"fit needs an Experience, got {type(experience).__name__}")
        experience.check_fits(voc.pattern, voc.n_levels, "search")
        ev = self.evidence_ = self._evidence(experience, sep)
        run = _Fit(self, ev)
        frontier = run.roots()
        level = 0
        while frontier:
            level += 1
            accepted = run.refine(frontier, level)
            # within the base depth every conjunction is refined, beyond only accepted rules
            frontier = run.open if level < self.base_depth else accepted
        rules = run.rules()
        self.n_candidates_ = run.n_candidates
        self.n_tests_ = run.n_tests
        self.n_fdr_rejected_ = run.n_fdr_rejected
        self.fit_seconds_ = time.perf_counter() - t0
        meta = {
            "search": self.get_params(),
            "separate": list(sep),
            "n_records": ev.n_records,
            "n_cycles": ev.n_cycles,
            "n_candidates": run.n_candidates,
        }
        self.rules_ = RuleSet(rules, voc, meta)
        return self

    def _evidence(self, experience: Experience, separate: tuple[int, ...]):
        """The statistics of this fit: kept between fits (incremental) or built anew."""
        voc = self.vocabulary
        if self.incremental and self.test != "fisher":
            st = getattr(self, "_statistics", None)
            if st is None or st.vocabulary is not voc:
                st = self._statistics = CycleStatistics(voc)
            st.update(experience)
            return st.evidence(self.test, self.evidence, self.binarize_at, separate)
        return EvidenceTable(voc, experience, self.test, self.evidence, self.binarize_at, separate)


_FIELDS = tuple(f.name for f in dataclasses.fields(SearchConfig))


def _config_field(name: str) -> property:
    """An attribute of the search that reads its config's field and, when set, replaces
    the config by a checked copy with the new value."""

    def get(self):
        return getattr(self.config, name)

    def set_(self, value) -> None:
        self.config = dataclasses.replace(self.config, **{name: value})

    return property(get, set_, doc=f"The config's ``{name}`` (see SearchConfig).")


for _name in _FIELDS:
    setattr(SPISearch, _name, _config_field(_name))


class _Fit:
    """One run of the search over the evidence of one fit."""

    def __init__(self, search: SPISearch, ev) -> None:
        self.search, self.ev = search, ev
        self.separate = ev.separate
        self.est: dict[tuple, tuple[float, float]] = {}  # rule key -> (records, estimate)
        self.accepted: dict[tuple, _Node] = {}
        self.exceptions: dict[tuple, _Node] = {}  # leaves, never parents
        self.tested: set[tuple] = set()
        self.n_candidates = self.n_tests = self.n_fdr_rejected = 0
        self.open: list[_Candidate] = []  # within the base depth: the rules to refine next

    def estimates(self, keys: list[tuple]) -> None:
        """Records and estimate of every rule of ``keys`` not estimated yet."""
        todo = [k for k in dict.fromkeys(keys) if k not in self.est]
        if not todo:
            return
        M = np.array([self.ev.rule_mask(k) for k in todo])
        n, e = self.ev.estimate(M)
        for k, nk, ek in zip(todo, n, e, strict=True):
            self.est[k] = (float(nk), float(ek))

    def roots(self) -> list[_Node]:
        """The roots: one per output symbol, and per neuron kept apart one per its symbols."""
        ev, voc = self.ev, self.search.vocabulary
        if not ev.n_records:
            return []
        heads = [((), y) for y in voc.output_predicates] + [
            ((NeuronPredicate(j + 1),), y)
            for j in self.separate
            for y in voc.output_predicates
            if voc.level_of(j, y.symbol) is not None
        ]
        M = np.array([ev.mask(prem, y) for prem, y in heads], dtype=float)
        n, e = ev.estimate(M)
        s = ev.support(M)
        roots = []
        for (prem, y), nk, ek, sk in zip(heads, n, e, s, strict=True):
            if nk > 0:
                node = _Node(prem, y, float(nk), float(ek), float(sk), None, None, 0)
                roots.append(node)
                self.accepted[_key(prem, y)] = node
                self.est[_key(prem, y)] = (float(nk), float(ek))
        return roots

    def refine(self, frontier: list, level: int) -> list[_Node]:
        """The refinements of the rules ``frontier`` (accepted at depth ``level - 1``, or
        within the base depth all rules of that depth) that are accepted at ``level``;
        ``open`` becomes the candidates of this level that may have refinements."""
        cands = self._untested(frontier)
        self.open = []
        if not cands:
            return []
        items = sorted(cands.items(), key=lambda kv: kv[1].order)
        self.tested.update(cands)
        keys = [k for k, _ in items]
        gens = self._generalizations(items)
        self.estimates(keys + [g for k in keys for g in gens[k]])
        if level < self.search.base_depth:
            least = max(self.search.min_support, 1e-12)  # support <= records
            self.open = [cands[k] for k in keys if self.est[k][0] >= least]
        tested = self._with_parents(keys, gens)
        if not tested:
            return []
        support, p_value, enough, m = self._test(keys, tested)
        self.n_tests += len(enough)
        new = []
        for j in self._significant(p_value, enough, m):
            k, t = keys[tested[j].row], tested[j]
            n_k, e_k = self.est[k]
            c = cands[k]
            sup, p = float(support[j]), float(p_value[j])
            node = _Node(c.premise, c.conclusion, n_k, e_k, sup, p, t.parent, level, t.lower)
            if t.lower:
                self.exceptions[k] = node
            else:
                self.accepted[k] = node
                new.append(node)
        return new

    def _significant(self, p_value: np.ndarray, enough: list[int], m: int) -> list[int]:
        """The tested candidates ``enough`` that are accepted: p < alpha, or with
        ``fdr="bh"`` Benjamini-Hochberg at level alpha over the ``m`` candidates of the
        level with enough support (those not tested count with p = 1)."""
        alpha = self.search.alpha
        plain = [j for j in enough if p_value[j] < alpha]
        if self.search.fdr == "none" or not enough:
            return plain
        cut = bh_cutoff(p_value[enough], m, alpha)
        out = [j for j in enough if p_value[j] <= cut]
        self.n_fdr_rejected += len(set(plain) - set(out))
        return out

    def _untested(self, frontier: list[_Node]) -> dict[tuple, _Candidate]:
        """The refinements of ``frontier`` not tested before (within ``max_depth``)."""
        depth = self.search.max_depth
        cands: dict[tuple, _Candidate] = {}
        for node in frontier:
            if depth is not None and len(node.premise) >= depth:
                continue
            for c in self.search._candidates(node.premise, node.conclusion):
                if c.key not in self.tested and c.key not in cands:
                    cands[c.key] = c
        return cands

    def _generalizations(self, items) -> dict[tuple, list]:
        """The sub-rules of every candidate; a rule of a neuron kept apart is compared with
        its rules only."""
        gens = {k: c.generalizations for k, c in items}
        if self.separate:
            for k in gens:
                j = _neuron_of(k[0])
                if j in self.separate:
                    gens[k] = [g for g in gens[k] if _neuron_of(g[0]) == j]
        return gens

    def _with_parents(self, keys: list[tuple], gens: dict) -> list[_Tested]:
        """The candidates with a parent (the accepted sub-rule with the highest estimate;
        with a base depth > 1, whose conjunctions may have no accepted sub-rule, the best
        accepted rule more general at any depth, at worst the root) that covers more
        records, and whether each beats the parent and every sub-rule (with ``exceptions``
        a module rule below its shared parent is tested against it the other way)."""
        est, acc, order = self.est, self.accepted, self.search._order
        deep = self.search.base_depth > 1
        exceptions = self.search.exceptions
        out = []
        for idx, k in enumerate(keys):
            n_k, e_k = est[k]
            if n_k <= 0:
                continue
            parents = [g for g in gens[k] if g in acc]
            if deep:
                parents += self._accepted_above(gens[k])
            if not parents:
                continue
            par = min(parents, key=lambda g: (-acc[g].est, order(*g)))
            if est[par][0] - n_k <= 0:
                continue  # same coverage as the parent: nothing to compare
            tol = 1e-12 * max(1.0, abs(e_k))  # "strictly higher" beyond rounding
            screened = e_k > acc[par].est + self.search.min_gain + tol and all(
                e_k > est[g][1] + tol for g in gens[k]
            )
            if not screened and exceptions and _neuron_of(k[0]) is not None:
                low = self._exception_parent(k, gens[k], tol)
                if low is not None:
                    out.append(_Tested(idx, low, True, lower=True))
                    continue
            out.append(_Tested(idx, par, screened))
        return out

    def _exception_parent(self, k: tuple, gens: list[tuple], tol: float) -> tuple | None:
        """The shared rule that the module rule `k` is an exception to: its accepted sub-rule
        naming no neuron with the lowest estimate (the hardest comparison), when `k` covers
        fewer records, estimates below it by more than ``min_gain`` and below every sub-rule
        (beyond rounding, `tol`); else None."""
        est, acc = self.est, self.accepted
        shared = [g for g in gens if g in acc and _neuron_of(g[0]) is None]
        if not shared:
            return None
        low = min(shared, key=lambda g: (acc[g].est, self.search._order(*g)))
        n_k, e_k = est[k]
        if est[low][0] - n_k <= 0 or not e_k < acc[low].est - self.search.min_gain - tol:
            return None
        return low if all(e_k < est[g][1] - tol for g in gens) else None

    def _accepted_above(self, gens: list[tuple]) -> list[tuple]:
        """The accepted rules among the generalizations of the rules ``gens``, all the way
        to the roots (the rules of a neuron kept apart: its own only)."""
        seen, todo, out = set(gens), list(gens), []
        while todo:
            k = todo.pop()
            up = [_key(g, k[1]) for g in self.search._generalizations(tuple(k[0]))]
            j = _neuron_of(k[0])
            if j in self.separate:
                up = [g for g in up if _neuron_of(g[0]) == j]
            for g in up:
                if g not in seen:
                    seen.add(g)
                    todo.append(g)
                    if g in self.accepted:
                        out.append(g)
        return out

    def _test(self, keys: list[tuple], tested: list[_Tested]):
        """(support, p-value, sorted positions of those tested, how many have enough
        support) of the candidates ``tested``, per parent restricted to the parent's cells
        (small dense blocks)."""
        support = np.zeros(len(tested))
        p_value = np.ones(len(tested))
        by_parent: dict[tuple, list[int]] = {}
        for j, t in enumerate(tested):
            by_parent.setdefault(t.parent, []).append(j)
        kmask = self.ev.rule_mask
        enough, m = [], 0
        for par, js in by_parent.items():
            idx = np.flatnonzero(kmask(par))
            K1 = np.array([kmask(keys[tested[j].row])[idx] for j in js])
            split = self.ev.split(idx, K1)
            support[js] = split.support
            ok = split.support >= self.search.min_support
            m += int(np.count_nonzero(ok))
            sel = np.flatnonzero(ok & np.array([tested[j].screened for j in js]))
            if not len(sel):
                continue
            low = np.array([tested[js[q]].lower for q in sel], bool)
            p_sel = np.ones(len(js))
            for rows, alternative in ((sel[~low], "greater"), (sel[low], "less")):
                if len(rows):  # (exceptions: the test the other way)
                    p_sel[rows] = split.p_values(rows, alternative)[rows]
            for q in sel:
                p_value[js[q]] = p_sel[q]
                enough.append(js[q])
        self.n_candidates += m
        return support, p_value, sorted(enough), m

    def rules(self) -> list[Rule]:
        """The accepted rules; ids: roots first, then by level, output symbol, premise."""
        order = self.search._order
        nodes = sorted(
            [*self.accepted.values(), *self.exceptions.values()],
            key=lambda nd: (nd.level, *order(nd.premise, nd.conclusion)),
        )
        ids = {_key(nd.premise, nd.conclusion): k for k, nd in enumerate(nodes)}
        has_child = {
            nd.parent_key for nd in nodes if nd.parent_key is not None and not nd.exception
        }
        return [
            Rule(
                premise=nd.premise,
                conclusion=nd.conclusion,
                estimate=nd.est,
                n_records=int(nd.n),
                support=nd.support,
                p_value=nd.p,
                parent=None if nd.parent_key is None else ids[nd.parent_key],
                id=k,
                maximal=(
                    nd.level > 0
                    and not nd.exception
                    and _key(nd.premise, nd.conclusion) not in has_child
                ),
                root=(nd.level == 0 and bool(nd.premise)),
                exception=nd.exception,
            )
            for k, nd in enumerate(nodes)
        ]
