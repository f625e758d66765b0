"""Rules ``∀i (P(i), X_1(i)..X_m(i), Y(i) → r)`` and the specialization tree (rule base).

A rule's *premise* is a set of predicates (input, neuron, type); its *conclusion* is an
output predicate ``output(i) = y``; ``r`` (the *estimate*) is the mean reward of all
rewarded records where premise and conclusion hold. A rule without a neuron predicate is
*general* (its statistics pool all neurons that have the output symbol); with ``i = j`` it
is *specific* to module j. The roots of the tree are the most general rules ``∀i (Y(i) → r)``
(no premise) and, for a module kept apart from its type (``SPISearch.fit(...,
separate=...)``), its own roots ``∀i (i=j, Y(i) → r)`` (``root=True``); every other rule in
a :class:`RuleSet` was accepted by the SPI search and links to the parent it refined.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from multiped_lite.limits import check_int, check_real

from .formats import FormatError, read_json, write_json
from .predicates import (
    InputPredicate,
    NeuronPredicate,
    OutputPredicate,
    Predicate,
    TypePredicate,
    Vocabulary,
    predicate_from_dict,
)

__all__ = ["Rule", "RuleSet"]

_KIND = "multiped-lite.rules"
_VERSION = 1


def _unknown(p: Predicate, voc: Vocabulary) -> str | None:
    """Why premise predicate `p` is not one of `voc`'s (None: it is)."""
    if isinstance(p, NeuronPredicate) and not p.j <= voc.n_neurons:
        return f"{p} names module {p.j}, the robot {voc.pattern!r} has {voc.n_neurons}"
    if isinstance(p, InputPredicate) and not (
        p.k <= voc.n_inputs and p.value < voc.input_sizes[p.k - 1]
    ):
        return f"{p} is not an input of the vocabulary (input sizes {list(voc.input_sizes)})"
    if isinstance(p, TypePredicate) and p.module_type not in voc.module_types:
        return f"{p}: no module of type {p.module_type!r} in {voc.pattern!r}"
    if isinstance(p, OutputPredicate):
        return f"{p}: an output predicate is a conclusion, not a premise"
    return None


def _canonical(premise: Iterable[Predicate]) -> tuple[Predicate, ...]:
    return tuple(sorted(set(premise), key=lambda p: p.sort_key()))


@dataclass(eq=False)
class Rule:
    """One rule of the rule base with its statistics.

    ``n_records``: support in records; ``support``: effective number of independent reward
    units (cycles) behind the estimate; ``p_value``: of the one-sided test that accepted the
    refinement against its parent (None for roots); ``parent``: id of that parent.
    """

    premise: tuple[Predicate, ...]
    conclusion: OutputPredicate
    estimate: float
    n_records: int
    support: float
    p_value: float | None = None
    parent: int | None = None
    id: int = -1
    maximal: bool = False
    children: list[int] = field(default_factory=list)
    root: bool = False  # a kept-apart module's own root ``∀i (i=j, Y(i) → r)``
    exception: bool = False  # accepted for a significantly *lower* estimate (a leaf)

    def __post_init__(self) -> None:
        self.premise = _canonical(self.premise)

    # ------------------------------------------------------------------ structure
    @property
    def is_root(self) -> bool:
        """The most general rule of an output: ``∀i (Y(i) → r)``, or a module's own root
        ``∀i (i=j, Y(i) → r)`` when the module is kept apart (``root=True``)."""
        return not self.premise or self.root

    @property
    def depth(self) -> int:
        return len(self.premise)

    @property
    def specificity(self) -> int:
        """Order used by "most specific first": premise size, ``i=j`` counting one more
        than ``type(i)=T`` (which it replaces in the type -> module hierarchy)."""
        return len(self.premise) + (self.module is not None)

    @property
    def module(self) -> int | None:
        """Module j (1-based) of a specific rule, None for general rules."""
        for p in self.premise:
            if isinstance(p, NeuronPredicate):
                return p.j
        return None

    @property
    def module_type(self) -> str | None:
        for p in self.premise:
            if isinstance(p, TypePredicate):
                return p.module_type
        return None

    @property
    def level(self) -> int:
        """The output level of the conclusion (every symbol of a vocabulary stands for one
        level); ValueError for a conclusion made by hand, outside any vocabulary."""
        if self.conclusion.level is None:
            raise ValueError(
                f"rule #{self.id}: the level of {self.conclusion} is unknown (a conclusion "
                "made outside a vocabulary): put the rule in RuleSet(rules, vocabulary) or "
                "use vocabulary.symbol_level(symbol)"
            )
        return self.conclusion.level

    @property
    def is_general(self) -> bool:
        return self.module is None

    @property
    def scope(self) -> str:
        """``"general"``, ``"type T"`` or ``"module j"``."""
        if self.module is not None:
            return f"module {self.module}"
        if self.module_type is not None:
            return f"type {self.module_type}"
        return "general"

    @property
    def key(self) -> tuple:
        """Identity of the rule's formula (premise set and conclusion)."""
        return (frozenset(self.premise), self.conclusion)

    def input_conditions(self) -> dict[int, int]:
        """Input number (1-based) -> required value."""
        return {p.k: p.value for p in self.premise if isinstance(p, InputPredicate)}

    def applies(self, vocabulary: Vocabulary, neuron: int, inputs: Sequence[int]) -> bool:
        """Premise holds for 0-based ``neuron`` with ``inputs`` and it has the conclusion."""
        if vocabulary.level_of(neuron, self.conclusion.symbol) is None:
            return False
        return all(vocabulary.holds(p, neuron, inputs, 0) for p in self.premise)

    def covers(
        self, vocabulary: Vocabulary, columns: dict[str, np.ndarray], separate=()
    ) -> np.ndarray:
        """Mask of the records (``Experience.columns``) where premise and conclusion hold;
        records of the 0-based neurons in ``separate`` (kept apart) only for rules naming
        them, as in the search."""
        neuron, inputs = columns["neuron"], columns["inputs"]
        symbols = vocabulary.symbol_table[
            neuron.astype(np.int64), columns["output"].astype(np.int64)
        ]
        m = vocabulary.mask(self.conclusion, neuron, inputs, symbols)
        for p in self.premise:
            m &= vocabulary.mask(p, neuron, inputs, symbols)
        if len(separate) and self.module is None:
            m &= ~np.isin(neuron, np.asarray(list(separate), np.int64))
        return m

    # ------------------------------------------------------------------ display
    @property
    def formula(self) -> str:
        """The rule in the paper's notation, e.g. ``∀i (i=3, input_1(i)=2, output(i)=back → r)``."""
        parts = [str(p) for p in self.premise] + [str(self.conclusion)]
        return f"∀i ({', '.join(parts)} → r)"

    def __str__(self) -> str:
        return self.formula[:-2] + f"r={self.estimate:.4g})"

    def __repr__(self) -> str:
        p = "root" if self.p_value is None else f"p={self.p_value:.3g}"
        par = "" if self.parent is None else f", parent #{self.parent}"
        return (
            f"Rule #{self.id}: {self} [{self.scope}{', exception' if self.exception else ''}, "
            f"{self.n_records} records, "
            f"support {self.support:.1f}, {p}{par}]"
        )

    def explain(self) -> str:
        """A few sentences on what the rule says and why it was kept."""
        who = "every module that has this output" if self.is_general else f"module {self.module}"
        if self.module_type is not None:
            who = f"the modules of type {self.module_type}"
        cond = ", ".join(str(p) for p in self.premise if not isinstance(p, NeuronPredicate))
        cond = f"when {cond}" if cond else "whatever its inputs"
        text = (
            f"Rule #{self.id} ({self.scope}): for {who}, {cond}, sending "
            f"{self.conclusion} earned a mean reward r={self.estimate:.4g} "
            f"over {self.n_records} records ({self.support:.1f} independent cycles)."
        )
        if self.is_root and self.premise:
            text += (
                f" It is a root of module {self.module}, kept apart from its type: the most "
                "general rule of that module for this output."
            )
        elif self.is_root:
            text += " It is a root: the most general rule for this output."
        elif self.exception:
            text += (
                f" It is an exception to rule #{self.parent}: this module's own records earn "
                f"less (one-sided p={self.p_value:.3g}) than the rule predicts, and less than "
                "every sub-rule, so for this module it replaces the rule's prediction."
            )
        else:
            text += (
                f" It refines rule #{self.parent} and was accepted because its estimate is "
                f"higher with a one-sided p={self.p_value:.3g}, and no sub-rule is as good."
            )
        if self.maximal:
            text += " It is maximally specific (no accepted refinement)."
        return text

    # ------------------------------------------------------------------ records
    def to_dict(self) -> dict[str, Any]:
        return {
            "id": self.id,
            "formula": self.formula,
            "premise": [p.to_dict() for p in self.premise],
            "conclusion": self.conclusion.to_dict(),
            "estimate": float(self.estimate),
            "n_records": int(self.n_records),
            "support": float(self.support),
            "p_value": None if self.p_value is None else float(self.p_value),
            "parent": self.parent,
            "scope": self.scope,
            "maximal": self.maximal,
            **({"root": True} if self.root else {}),
            **({"exception": True} if self.exception else {}),
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Rule:
        """Inverse of :meth:`to_dict`: every field typed (ValueError / TypeError naming it);
        see :meth:`check` for the values."""
        if not isinstance(d, dict):
            raise TypeError(f"a rule must be a mapping, got {d!r}")
        rid = check_int(d.get("id"), "rule id", -1)  # (-1: not in a rule set)
        try:
            premise = d.get("premise")
            if not isinstance(premise, list):
                raise TypeError(f"premise={premise!r} must be a list of predicates")
            concl = predicate_from_dict(d.get("conclusion"))
            if not isinstance(concl, OutputPredicate):
                raise ValueError(f"conclusion {concl} must be an output predicate")
            p_value, parent = d.get("p_value"), d.get("parent")
            for key in ("maximal", "root", "exception"):
                if not isinstance(d.get(key, False), bool):
                    raise TypeError(f"{key}={d[key]!r} must be true or false")
            return cls(
                premise=tuple(predicate_from_dict(p) for p in premise),
                conclusion=concl,
                estimate=check_real(d.get("estimate"), "estimate"),
                n_records=check_int(d.get("n_records"), "n_records", 0),
                support=check_real(d.get("support"), "support"),
                p_value=check_real(p_value, "p_value", none_ok=True),
                parent=check_int(parent, "parent", 0, none_ok=True),
                id=rid,
                maximal=d.get("maximal", False),
                root=d.get("root", False),
                exception=d.get("exception", False),
            )
        except (TypeError, ValueError) as exc:
            raise type(exc)(f"rule #{rid}: {exc}") from None

    def check(self, vocabulary: Vocabulary | None = None) -> None:
        """Its numbers finite and in range and, with a `vocabulary`, every predicate known
        to it (a rule naming module 99 of a 6-module robot is refused): ValueError."""
        bad = None
        if not math.isfinite(self.estimate):
            bad = f"estimate={self.estimate!r} is not a finite number"
        elif not (math.isfinite(self.support) and self.support >= 0):
            bad = f"support={self.support!r} must be a finite number >= 0"
        elif self.p_value is not None and not 0 <= self.p_value <= 1:
            bad = f"p_value={self.p_value!r} must be in 0..1"
        elif vocabulary is not None:
            bad = next(filter(None, (_unknown(p, vocabulary) for p in self.premise)), None)
            if bad is None and self.conclusion.symbol not in vocabulary.symbol_index:
                bad = f"conclusion {self.conclusion}: symbol unknown ({list(vocabulary.symbols)})"
        if bad is not None:
            raise ValueError(f"rule #{self.id}: {bad}")

    def same_as(self, other: Rule) -> bool:
        """Exact equality of formula, statistics and links."""
        return self.to_dict() == other.to_dict()


class RuleSet:
    """The rule base: roots and accepted rules with parent links (the specialization tree).

    Indexing by rule id; iteration in id order (roots first, then by depth).
    """

    def __init__(
        self,
        rules: Iterable[Rule] = (),
        vocabulary: Vocabulary | None = None,
        meta: dict[str, Any] | None = None,
    ) -> None:
        self.rules: list[Rule] = list(rules)
        self.vocabulary = vocabulary
        self.meta = dict(meta or {})
        for k, r in enumerate(self.rules):
            if r.id != k:
                raise ValueError(f"rule ids must be 0..n-1 in order (rule {k} has id {r.id})")
        for r in self.rules:
            r.children = []
            if vocabulary is not None and r.conclusion.symbol in vocabulary.symbol_index:
                r.conclusion = vocabulary.output_predicates[
                    vocabulary.symbol_index[r.conclusion.symbol]
                ]  # the same predicate, with its level
        for r in self.rules:
            if r.parent is not None:
                if not 0 <= r.parent < r.id:
                    raise ValueError(f"rule #{r.id} has invalid parent {r.parent}")
                self.rules[r.parent].children.append(r.id)
        self._by_key: dict[tuple, Rule] = {}
        for r in self.rules:
            twin = self._by_key.setdefault(r.key, r)
            if twin is not r:
                raise ValueError(f"rule #{r.id} {r.formula} duplicates rule #{twin.id}")

    def __len__(self) -> int:
        return len(self.rules)

    def __iter__(self) -> Iterator[Rule]:
        return iter(self.rules)

    def __getitem__(self, k: int) -> Rule:
        return self.rules[k]

    def roots(self) -> list[Rule]:
        return [r for r in self.rules if r.is_root]

    def accepted(self) -> list[Rule]:
        """Rules accepted by SPI (everything but the roots)."""
        return [r for r in self.rules if not r.is_root]

    def leaves(self) -> list[Rule]:
        """Maximally specific accepted rules."""
        return [r for r in self.rules if r.maximal]

    def general(self) -> list[Rule]:
        return [r for r in self.accepted() if r.is_general]

    def specific(self) -> list[Rule]:
        return [r for r in self.accepted() if not r.is_general]

    def find(self, premise: Iterable[Predicate], conclusion: OutputPredicate | str) -> Rule | None:
        """The rule with exactly this premise and conclusion, if present."""
        if isinstance(conclusion, str):
            conclusion = OutputPredicate(conclusion)
        return self._by_key.get((frozenset(premise), conclusion))

    def ancestors(self, rule: Rule) -> list[Rule]:
        out = []
        while rule.parent is not None:
            rule = self.rules[rule.parent]
            out.append(rule)
        return out

    # ------------------------------------------------------------------ display
    def __repr__(self) -> str:
        acc = self.accepted()
        n_gen = sum(r.scope == "general" for r in acc)
        n_type = sum(r.module is None and r.module_type is not None for r in acc)
        per_type = f", {n_type} per type" if n_type else ""
        return (
            f"RuleSet({len(self.roots())} roots, {len(acc)} accepted rules "
            f"({n_gen} general{per_type}, {len(acc) - n_gen - n_type} specific), "
            f"{len(self.leaves())} maximal)"
        )

    def tree(self, show_roots_without_children: bool = False) -> str:
        """The specialization tree, one rule per line, children indented under parents."""
        lines = [repr(self)]

        def walk(r: Rule, depth: int) -> None:
            p = "" if r.p_value is None else f"  p={r.p_value:.2g}"
            mark = " *" if r.maximal else " !" if r.exception else ""
            lines.append(
                f"{'  ' * depth}#{r.id} {r}  [{r.scope}, n={r.n_records}, "
                f"support={r.support:.1f}{p}]{mark}"
            )
            for c in r.children:
                walk(self.rules[c], depth + 1)

        for r in self.roots():
            if r.children or show_roots_without_children:
                walk(r, 0)
        lines.append(
            "(* = maximally specific"
            + (
                ", ! = an exception: lower for its module)"
                if any(r.exception for r in self)
                else ")"
            )
        )
        return "\n".join(lines)

    __str__ = tree

    # ------------------------------------------------------------------ records / io
    def to_records(self) -> list[dict[str, Any]]:
        """Plain records (one dict per rule), e.g. for ``pandas.DataFrame``."""
        return [r.to_dict() for r in self.rules]

    def to_json(self, **kwargs: Any) -> str:
        return json.dumps(self._payload(), ensure_ascii=False, allow_nan=False, **kwargs)

    def _payload(self) -> dict[str, Any]:
        return {
            "format": _KIND,
            "version": _VERSION,
            "vocabulary": None if self.vocabulary is None else self.vocabulary.to_dict(),
            "meta": self.meta,
            "rules": self.to_records(),
        }

    def save(self, path: str | os.PathLike) -> None:
        """Save as versioned JSON (atomically: a failing save leaves the old file as it was)."""
        for r in self.rules:
            try:
                r.check(self.vocabulary)
            except ValueError as exc:
                raise ValueError(f"{path}: cannot save these rules: {exc}") from None
        p = self._payload()
        write_json(
            path, _KIND, _VERSION, {k: v for k, v in p.items() if k not in ("format", "version")}
        )

    @classmethod
    def load(cls, path: str | os.PathLike) -> RuleSet:
        """Load a file written by :meth:`save`; :class:`FormatError` if corrupt or foreign."""
        return cls.from_dict(read_json(path, _KIND, _VERSION), source=str(path))

    def to_dict(self) -> dict[str, Any]:
        """The whole rule base as one JSON-able document (what :meth:`save` writes)."""
        return self._payload()

    @classmethod
    def from_dict(cls, doc: dict[str, Any], source: str = "rules") -> RuleSet:
        """Inverse of :meth:`to_dict`; :class:`FormatError` naming what is wrong."""
        try:
            if not isinstance(doc, dict):
                raise TypeError(f"a rules document must be a mapping, got {type(doc).__name__}")
            for key in ("vocabulary", "rules"):
                if key not in doc:
                    raise ValueError(f"field {key!r} is missing")
            voc = None if doc["vocabulary"] is None else Vocabulary.from_dict(doc["vocabulary"])
            meta = doc.get("meta")
            if not isinstance(doc["rules"], list) or not isinstance(meta, dict | None):
                raise TypeError("'rules' must be a list and 'meta' a mapping")
            rules = [Rule.from_dict(d) for d in doc["rules"]]
            for r in rules:
                r.check(voc)
            return cls(rules, voc, meta)
        except (TypeError, ValueError) as exc:
            raise FormatError(f"{source}: corrupt rules file: {exc}") from None

    def same_as(self, other: RuleSet) -> bool:
        """Exact equality of all rules, links and the vocabulary."""
        return (
            len(self) == len(other)
            and all(a.same_as(b) for a, b in zip(self.rules, other.rules, strict=True))
            and self.vocabulary == other.vocabulary
        )
