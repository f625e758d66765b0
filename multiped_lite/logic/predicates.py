"""Predicates of the logic neurons and the vocabulary that defines them.

The paper's rules are built from three sets of predicates over the neuron variable ``i``:

* input predicates ``X``: ``input_k(i) = x`` (the k-th input of neuron i has value x),
* output predicates ``Y``: ``output(i) = y`` (neuron i sends the output symbol y),
* neuron predicates ``P``: ``i = j`` (the rule speaks about module j only).

An output symbol that exists only for some neurons is false for all others. With the
default *type-specific* symbols (DESIGN.md §3, "mixed pooling") S modules output
``up/mid/down`` and L modules ``forward/mid/back``; a symbol spelled the same in two types
(``mid``) is qualified with its type (``mid_S``, ``mid_L``) so that a general rule on an L
output pools exactly the L modules. The paper's shared-symbol variant (``y0, y1, y2`` for
every module) is ``output_symbols="shared"``. Optional module-type predicates
``type(i) = S`` sit between general and module-specific rules (an extension, off by default).

Neurons are numbered 1..n in the notation (``i = 1`` is module 1); arrays are 0-based.

SPI on plain data (no robot): :meth:`Vocabulary.plain` has one shared output symbol per
level, :meth:`~.experience.Experience.from_arrays` takes the columns (units 1-based, as
rules print ``i=j``), ``Rule.level`` maps a conclusion back to its level. Planted here: the
output should equal the input, and unit 3 gains from level 1 whatever the input:

>>> import numpy as np
>>> from multiped_lite.logic import Experience, SPISearch, Vocabulary
>>> rng = np.random.default_rng(0)
>>> unit, x, y = rng.integers(1, 4, 3000), rng.integers(0, 2, 3000), rng.integers(0, 2, 3000)
>>> reward = (y == x) + (unit == 3) * (y == 1) + rng.normal(0, 0.5, 3000)
>>> voc = Vocabulary.plain(n_neurons=3, input_sizes=[2], n_levels=2)
>>> exp = Experience.from_arrays(unit, x, y, reward, vocabulary=voc)
>>> for r in SPISearch(voc).fit(exp).rules_.accepted():
...     print(r.formula, "level", r.level)
∀i (input_1(i)=0, output(i)=y0 → r) level 0
∀i (i=3, output(i)=y1 → r) level 1
∀i (input_1(i)=1, output(i)=y1 → r) level 1
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from multiped_lite.limits import check_choice, check_int

from .formats import MAX_CODES
from .options import LearnerConfig

__all__ = [
    "InputPredicate",
    "OutputPredicate",
    "NeuronPredicate",
    "TypePredicate",
    "Predicate",
    "Vocabulary",
    "default_symbols",
    "predicate_from_dict",
]

PLAIN_TYPE = "N"
"""The one unit type of a :meth:`Vocabulary.plain` vocabulary (not a robot module type)."""

_TYPED_3 = {"S": ("up", "mid", "down"), "L": ("forward", "mid", "back")}
_TYPED_2 = {"S": ("up", "down"), "L": ("forward", "back")}
_ENDS = {"S": ("up", "down"), "L": ("forward", "back")}


@dataclass(frozen=True)
class InputPredicate:
    """``input_k(i) = x``: the k-th input (1-based) of the neuron has value ``x``."""

    k: int
    value: int
    label: str | None = field(default=None, compare=False)

    family = "input"

    def __str__(self) -> str:
        shown = self.label if self.label is not None else self.value
        return f"input_{self.k}(i)={shown}"

    def sort_key(self) -> tuple:
        return (2, self.k, self.value)

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"kind": "input", "k": self.k, "value": self.value}
        if self.label is not None:
            d["label"] = self.label
        return d


@dataclass(frozen=True)
class OutputPredicate:
    """``output(i) = y``: the neuron sends output symbol ``y`` (false where y does not exist).

    ``level``: the output level the symbol stands for (set by a :class:`Vocabulary`; None
    when made by hand); not part of its identity, nor printed or saved.
    """

    symbol: str
    level: int | None = field(default=None, compare=False, repr=False)

    family = "output"

    def __str__(self) -> str:
        return f"output(i)={self.symbol}"

    def sort_key(self) -> tuple:
        return (3, self.symbol)

    def to_dict(self) -> dict[str, Any]:
        return {"kind": "output", "symbol": self.symbol}


@dataclass(frozen=True)
class NeuronPredicate:
    """``i = j``: narrows a rule's scope to module ``j`` (1-based)."""

    j: int

    family = "neuron"

    def __str__(self) -> str:
        return f"i={self.j}"

    def sort_key(self) -> tuple:
        return (1, self.j)

    def to_dict(self) -> dict[str, Any]:
        return {"kind": "neuron", "j": self.j}


@dataclass(frozen=True)
class TypePredicate:
    """``type(i) = T``: narrows a rule's scope to the modules of type ``T`` (extension)."""

    module_type: str

    family = "type"

    def __str__(self) -> str:
        return f"type(i)={self.module_type}"

    def sort_key(self) -> tuple:
        return (0, self.module_type)

    def to_dict(self) -> dict[str, Any]:
        return {"kind": "type", "module_type": self.module_type}


Predicate = InputPredicate | OutputPredicate | NeuronPredicate | TypePredicate


def predicate_from_dict(d: Mapping[str, Any]) -> Predicate:
    """Inverse of ``Predicate.to_dict`` (every field checked: ValueError / TypeError)."""
    if not isinstance(d, Mapping):
        raise TypeError(
            f"a predicate must be a mapping such as {{'kind': 'neuron', 'j': 1}}, got {d!r}"
        )
    kind = d.get("kind")
    if kind == "input":
        label = d.get("label")
        if label is not None and not isinstance(label, str):
            raise TypeError(f"input predicate label={label!r} must be a string")
        k = check_int(d.get("k"), "input predicate k", 1, MAX_CODES)
        return InputPredicate(k, check_int(d.get("value"), "input value", 0, MAX_CODES), label)
    if kind == "output":
        return OutputPredicate(_text(d.get("symbol"), "output predicate symbol"))
    if kind == "neuron":
        return NeuronPredicate(check_int(d.get("j"), "neuron predicate j", 1, MAX_CODES))
    if kind == "type":
        return TypePredicate(_text(d.get("module_type"), "type predicate module_type"))
    raise ValueError(f"unknown predicate kind {kind!r} in {dict(d)!r}")


def _text(value: Any, name: str) -> str:
    if not isinstance(value, str) or not value:
        raise TypeError(f"{name}={value!r} must be a non-empty string")
    return value


def default_symbols(module_type: str, n_levels: int) -> tuple[str, ...]:
    """Type-specific output symbols for ``n_levels`` levels (level 0 first).

    Level 0 = S limbs up / L limbs swept forward; the last level = S down / L back.
    """
    if n_levels < 2:
        raise ValueError("n_levels must be at least 2")
    if module_type not in _ENDS:
        raise ValueError(
            f"no default output symbols for module type {module_type!r}; "
            "pass output_symbols={type: (symbols...)}"
        )
    if n_levels == 3:
        return _TYPED_3[module_type]
    if n_levels == 2:
        return _TYPED_2[module_type]
    first, last = _ENDS[module_type]
    return (first, *[f"mid{k}" for k in range(1, n_levels - 1)], last)


def _input_sizes(input_sizes, n_levels: int) -> tuple[int, ...]:
    """The input sizes (default: two inputs of ``n_levels`` values), each checked."""
    if input_sizes is None:
        input_sizes = (n_levels, n_levels)
    if isinstance(input_sizes, str) or not isinstance(input_sizes, Sequence | np.ndarray):
        raise TypeError(f"input_sizes={input_sizes!r} must be a sequence of positive ints")
    sizes = tuple(
        check_int(s, f"input_sizes[{k}]", 1, MAX_CODES) for k, s in enumerate(input_sizes)
    )
    if not 0 < len(sizes) <= MAX_CODES:
        raise ValueError(f"input_sizes={input_sizes!r} must be a non-empty sequence")
    return sizes


class Vocabulary:
    """The predicate sets X, Y, P (and optionally type predicates) of one network.

    Parameters
    ----------
    pattern : module types, one letter per module, e.g. ``"SLSLSL"``.
    n_levels : number of output levels of every module.
    input_sizes : number of values of each input (all neurons share the same inputs);
        default ``(n_levels, n_levels)`` = (level of module 1 now, level at previous tick).
    output_symbols : ``"typed"`` (default, as :class:`~.options.LearnerConfig`'s;
        type-specific symbols), ``"shared"`` (the paper's shared symbols ``y0..y{m-1}``) or
        a mapping type -> symbols per level.
    type_predicates : add ``type(i) = T`` predicates (extension, default off as in
        LearnerConfig).
    neuron_predicates : add ``i = j`` predicates (default on).
    input_labels : optional per-input value labels used when printing.
    """

    def __init__(
        self,
        pattern: str = "SLSLSL",
        n_levels: int = 3,
        input_sizes: Sequence[int] | None = None,
        output_symbols: str | Mapping[str, Sequence[str]] = LearnerConfig.output_symbols,
        type_predicates: bool = LearnerConfig.type_predicates,
        neuron_predicates: bool = True,
        input_labels: Sequence[Sequence[str] | None] | None = None,
    ) -> None:
        if not isinstance(pattern, str) or not 0 < len(pattern) <= MAX_CODES:
            raise ValueError(f"pattern={pattern!r} must be a non-empty string such as 'SLSLSL'")
        self.pattern = pattern
        self.n_levels = check_int(n_levels, "n_levels", 2, MAX_CODES)
        self.input_sizes = sizes = _input_sizes(input_sizes, self.n_levels)
        self.type_predicates_enabled = bool(type_predicates)
        self.neuron_predicates_enabled = bool(neuron_predicates)
        self.output_symbols_spec = output_symbols
        self.input_labels = None if input_labels is None else tuple(input_labels)
        if self.input_labels is not None and (
            len(self.input_labels) != len(sizes)
            or any(
                x is not None and len(x) < s for x, s in zip(self.input_labels, sizes, strict=True)
            )
        ):
            raise ValueError("input_labels needs one entry (None or a label per value) per input")
        self.module_types: tuple[str, ...] = tuple(dict.fromkeys(pattern))
        self.neuron_types: tuple[str, ...] = tuple(pattern)
        self.type_codes = np.array([self.module_types.index(t) for t in pattern], dtype=np.int16)
        self._set_symbols(output_symbols)
        self._set_predicates()

    def _set_symbols(self, output_symbols) -> None:
        """The output symbols per type and their table (symbol id of neuron i, level l)."""
        pattern = self.pattern
        per_type = self._symbols_per_type(output_symbols)
        # qualify symbols spelled alike in different types, so that they stay distinct
        count: dict[str, set[str]] = {}
        for t, syms in per_type.items():
            for s in syms:
                count.setdefault(s, set()).add(t)
        shared = output_symbols == "shared"
        self.type_symbols: dict[str, tuple[str, ...]] = {
            t: tuple(s if (shared or len(count[s]) == 1) else f"{s}_{t}" for s in syms)
            for t, syms in per_type.items()
        }
        symbols: list[str] = []
        for t in self.module_types:
            for s in self.type_symbols[t]:
                if s not in symbols:
                    symbols.append(s)
        self.symbols: tuple[str, ...] = tuple(symbols)
        self.symbol_index = {s: k for k, s in enumerate(self.symbols)}
        self.symbol_table = np.array(
            [[self.symbol_index[s] for s in self.type_symbols[t]] for t in pattern],
            dtype=np.int16,
        )

        # every symbol stands for one level: a symbol spelled alike in two types is either
        # shared (the same level everywhere) or qualified with its type
        self.symbol_levels: dict[str, int] = {
            s: lv for syms in self.type_symbols.values() for lv, s in enumerate(syms)
        }

    def _set_predicates(self) -> None:
        """The predicate sets: output, input, neuron and type predicates."""
        sizes = self.input_sizes
        self.output_predicates = tuple(
            OutputPredicate(s, self.symbol_levels[s]) for s in self.symbols
        )
        self.input_predicates = tuple(
            InputPredicate(k + 1, v, self._label(k, v))
            for k, size in enumerate(sizes)
            for v in range(size)
        )
        self.neuron_predicates = (
            tuple(NeuronPredicate(j + 1) for j in range(self.n_neurons))
            if self.neuron_predicates_enabled
            else ()
        )
        self.type_predicates = (
            tuple(TypePredicate(t) for t in self.module_types)
            if self.type_predicates_enabled
            else ()
        )

    # ------------------------------------------------------------------ construction
    @classmethod
    def plain(
        cls,
        n_neurons: int,
        input_sizes: Sequence[int],
        n_levels: int,
        *,
        symbols: Sequence[str] | None = None,
        neuron_predicates: bool = True,
        input_labels: Sequence[Sequence[str] | None] | None = None,
    ) -> Vocabulary:
        """The vocabulary of plain data (no robot): ``n_neurons`` units numbered 1..n as
        in ``i=j``, inputs of ``input_sizes`` values each, and ONE output symbol per level
        shared by every unit (``symbols``, default ``y0..y{n_levels-1}``), so a general
        rule pools all units. Saved as a vocabulary of pattern ``"N" * n_neurons``."""
        n = check_int(n_neurons, "n_neurons", 1, MAX_CODES)
        n_levels = check_int(n_levels, "n_levels", 2, MAX_CODES)
        spec: str | dict[str, tuple[str, ...]] = "shared"
        if symbols is not None:
            if isinstance(symbols, str) or not isinstance(symbols, Sequence | np.ndarray):
                raise TypeError(f"symbols={symbols!r} must be a sequence of {n_levels} strings")
            spec = {PLAIN_TYPE: tuple(str(x) for x in symbols)}
        return cls(
            PLAIN_TYPE * n,
            n_levels,
            input_sizes,
            output_symbols=spec,
            neuron_predicates=neuron_predicates,
            input_labels=input_labels,
        )

    @property
    def is_plain(self) -> bool:
        """Made by :meth:`plain` (one unit type, one shared symbol per level)."""
        return set(self.pattern) == {PLAIN_TYPE} and not self.type_predicates_enabled

    def symbol_level(self, symbol: str) -> int:
        """The output level that ``symbol`` stands for (one per symbol), else ValueError."""
        level = self.symbol_levels.get(symbol)
        if level is None:
            raise ValueError(f"output symbol {symbol!r} is not one of {list(self.symbols)}")
        return level

    def _symbols_per_type(self, spec) -> dict[str, tuple[str, ...]]:
        if not isinstance(spec, Mapping):
            check_choice(spec, "output_symbols", ("typed", "shared"), " (or a mapping)")
        if spec == "typed":
            return {t: default_symbols(t, self.n_levels) for t in self.module_types}
        if spec == "shared":
            syms = tuple(f"y{k}" for k in range(self.n_levels))
            return {t: syms for t in self.module_types}
        out = {}  # a mapping type -> symbols
        for t in self.module_types:
            if t not in spec:
                raise ValueError(f"output_symbols has no entry for module type {t!r}")
            syms = tuple(str(s) for s in spec[t])
            if len(syms) != self.n_levels or len(set(syms)) != len(syms):
                raise ValueError(f"output_symbols[{t!r}] needs {self.n_levels} distinct symbols")
            out[t] = syms
        return out

    def _label(self, k: int, v: int) -> str | None:
        if self.input_labels is None or self.input_labels[k] is None:
            return None
        return str(self.input_labels[k][v])

    # ------------------------------------------------------------------ properties
    @property
    def n_neurons(self) -> int:
        return len(self.pattern)

    @property
    def n_inputs(self) -> int:
        return len(self.input_sizes)

    @property
    def n_input_combos(self) -> int:
        return math.prod(self.input_sizes)

    @property
    def refinement_predicates(self) -> tuple[Predicate, ...]:
        """Predicates that may be added to a premise, in search order (P, type, X)."""
        return (*self.type_predicates, *self.neuron_predicates, *self.input_predicates)

    def symbol(self, neuron: int, level: int) -> str:
        """Output symbol of 0-based ``neuron`` at ``level``."""
        return self.symbols[self.symbol_table[neuron, level]]

    def level_of(self, neuron: int, symbol: str) -> int | None:
        """Level at which 0-based ``neuron`` sends ``symbol`` (None: not its symbol)."""
        k = self.symbol_index.get(symbol)
        if k is None:
            return None
        hits = np.flatnonzero(self.symbol_table[neuron] == k)
        return int(hits[0]) if hits.size else None

    # ------------------------------------------------------------------ evaluation
    def mask(
        self,
        pred: Predicate,
        neuron: np.ndarray,
        inputs: np.ndarray,
        symbol_ids: np.ndarray,
    ) -> np.ndarray:
        """Vectorized truth value of ``pred`` over records (neuron, inputs, output symbol)."""
        if isinstance(pred, InputPredicate):
            return inputs[:, pred.k - 1] == pred.value
        if isinstance(pred, OutputPredicate):
            return symbol_ids == self.symbol_index.get(pred.symbol, -1)
        if isinstance(pred, NeuronPredicate):
            return neuron == pred.j - 1
        if isinstance(pred, TypePredicate):
            if pred.module_type not in self.module_types:
                return np.zeros(len(neuron), dtype=bool)
            return self.type_codes[neuron] == self.module_types.index(pred.module_type)
        raise TypeError(f"not a predicate: {pred!r}")

    def holds(self, pred: Predicate, neuron: int, inputs: Sequence[int], level: int) -> bool:
        """Truth value of ``pred`` for one record (0-based neuron)."""
        if isinstance(pred, InputPredicate):
            return int(inputs[pred.k - 1]) == pred.value
        if isinstance(pred, OutputPredicate):
            return self.symbol(neuron, level) == pred.symbol
        if isinstance(pred, NeuronPredicate):
            return neuron == pred.j - 1
        if isinstance(pred, TypePredicate):
            return self.neuron_types[neuron] == pred.module_type
        raise TypeError(f"not a predicate: {pred!r}")

    # ------------------------------------------------------------------ io / display
    def to_dict(self) -> dict[str, Any]:
        spec = self.output_symbols_spec
        return {
            "pattern": self.pattern,
            "n_levels": self.n_levels,
            "input_sizes": list(self.input_sizes),
            "output_symbols": spec
            if isinstance(spec, str)
            else {k: list(v) for k, v in spec.items()},
            "type_predicates": self.type_predicates_enabled,
            "neuron_predicates": self.neuron_predicates_enabled,
            "input_labels": None
            if self.input_labels is None
            else [None if x is None else list(x) for x in self.input_labels],
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Vocabulary:
        """Inverse of :meth:`to_dict` (every field checked: ValueError / TypeError)."""
        if not isinstance(d, Mapping):
            raise TypeError(f"vocabulary must be a mapping, got {type(d).__name__}")
        for key in ("pattern", "n_levels", "input_sizes", "output_symbols"):
            if key not in d:
                raise ValueError(f"vocabulary field {key!r} is missing")
        pattern, sizes = d["pattern"], d["input_sizes"]
        if not isinstance(pattern, str) or not 0 < len(pattern) <= MAX_CODES:
            raise TypeError(f"vocabulary pattern={pattern!r} must be a non-empty string")
        if not isinstance(sizes, list) or not 0 < len(sizes) <= MAX_CODES:
            raise TypeError(f"vocabulary input_sizes={sizes!r} must be a non-empty list")
        for key in ("type_predicates", "neuron_predicates"):
            if not isinstance(d.get(key, False), bool):
                raise TypeError(f"vocabulary {key}={d[key]!r} must be true or false")
        labels = d.get("input_labels")
        if labels is not None and not isinstance(labels, list):
            raise TypeError(f"vocabulary input_labels={labels!r}: one list (or null) per input")
        return cls(
            pattern=pattern,
            n_levels=check_int(d["n_levels"], "vocabulary n_levels", 2, MAX_CODES),
            input_sizes=[check_int(s, "vocabulary input size", 1, MAX_CODES) for s in sizes],
            output_symbols=d["output_symbols"],
            type_predicates=d.get("type_predicates", False),
            neuron_predicates=d.get("neuron_predicates", True),
            input_labels=labels,
        )

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Vocabulary) and self.to_dict() == other.to_dict()

    def __hash__(self) -> int:
        return hash((self.pattern, self.n_levels, self.input_sizes))

    def __repr__(self) -> str:
        if self.is_plain:
            spec = self.output_symbols_spec
            syms = "" if spec == "shared" else f", symbols={list(self.symbols)!r}"
            return (
                f"Vocabulary.plain(n_neurons={self.n_neurons}, input_sizes={self.input_sizes}, "
                f"n_levels={self.n_levels}{syms})"
            )
        return (
            f"Vocabulary(pattern={self.pattern!r}, n_levels={self.n_levels}, "
            f"input_sizes={self.input_sizes}, output_symbols={self.output_symbols_spec!r}, "
            f"type_predicates={self.type_predicates_enabled})"
        )

    def describe(self) -> str:
        """The predicate sets in the paper's notation."""
        lines = [repr(self)]
        lines.append("X: " + ", ".join(str(p) for p in self.input_predicates))
        lines.append("Y: " + ", ".join(str(p) for p in self.output_predicates))
        for t in self.module_types:
            who = "" if self.is_plain else f"type {t} "
            lines.append(f"   {who}outputs by level: " + ", ".join(self.type_symbols[t]))
        if self.neuron_predicates:
            lines.append("P: " + ", ".join(str(p) for p in self.neuron_predicates))
        if self.type_predicates:
            lines.append("types: " + ", ".join(str(p) for p in self.type_predicates))
        return "\n".join(lines)
