"""The learner's options: one frozen dataclass per concept, one documented field per option.

A :class:`LearnerConfig` holds what a :class:`~.network.LogicNetwork` is built with besides
its robot: the SPI search (:class:`SearchConfig`), exploration (:class:`ExplorationConfig`)
and the separation of a broken module (:class:`SeparationConfig`). Every field is checked
when the dataclass is made, so a bad option is an error naming it before any work.

Configs are plain JSON both ways (:func:`to_dict`, :func:`from_dict`), and a flat keyword
form (``exploration="type", alpha=0.1``) is what ``LogicNetwork(**options)`` takes:

>>> cfg = LearnerConfig().replace(exploration="type", alpha=0.1)
>>> cfg.exploration.scheme, cfg.search.alpha
('type', 0.1)
>>> from_dict(LearnerConfig, to_dict(cfg)) == cfg
True
>>> LearnerConfig().replace(alpha=2)
Traceback (most recent call last):
...
ValueError: alpha=2 must be a finite number in (0, 1)
"""

from __future__ import annotations

import dataclasses
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from multiped_lite.limits import (
    MAX_RECORDS,
    MAX_TICKS,
    check_bool,
    check_choice,
    check_int,
    check_real,
)

from .significance import TESTS

__all__ = [
    "SearchConfig",
    "ExplorationConfig",
    "SeparationConfig",
    "LearnerConfig",
    "to_dict",
    "from_dict",
    "EXPLORATION",
    "VARIANT_SCOPES",
    "GREEDY_FALLBACKS",
    "SEPARATE_ON",
    "OUTPUT_SYMBOLS",
    "REMOVED_OPTIONS",
    "removed_option",
    "EVIDENCE",
    "FDR",
]

EVIDENCE = ("cycle", "record")
"""Units of evidence: a step cycle (its records share one reward) or every record."""
FDR = ("none", "bh")
"""Control of false discoveries over a level's candidates: none (every test at alpha) or
Benjamini-Hochberg."""

EXPLORATION = ("neuron", "type", "gait")
VARIANT_SCOPES = ("type", "module", "both")
GREEDY_FALLBACKS = ("roots", "level0")
SEPARATE_ON = ("never", "mismatch")
OUTPUT_SYMBOLS = ("typed", "shared")
MAX_BASE_DEPTH = 4
"""The deepest base (every conjunction of that many predicates is a candidate: their number
grows as the power of the depth)."""
MAX_WINDOW_TICKS = 100_000
"""The longest mismatch window (the ring holds that many ticks of every module)."""

REMOVED_OPTIONS: dict[str, Any] = {
    "gait_mode": "phase",
    "variant_order": "random",
    "variant_credit": "all",
    "decide_on": "estimate",
    "clock_group": False,
    "recent_records": None,  # (any value: it acted only with decide_on="recent")
}
"""Options that lost every measurement and were removed (docs/learner.md, "Options that were
removed"), with the default they had: parameters saved before (``get_params``, checkpoints)
still load when they hold it; another value is a ValueError."""


def removed_option(name: str, value, what: str = "") -> ValueError:
    """The error for a removed option used with a value other than its old default."""
    where = f" ({what})" if what else ""
    return ValueError(
        f"{name}={value!r}{where}: the option {name} was removed (it never beat the default; "
        "its measured results are in docs/learner.md, 'Options that were removed')"
    )


def _check_removed(name: str, value) -> None:
    old = REMOVED_OPTIONS[name]
    if old is None:
        return
    kind = (bool, np.bool_) if isinstance(old, bool) else str
    if not isinstance(value, kind) or value != old:
        raise removed_option(name, value)


def _plain(value):
    """A numpy scalar as the Python number it holds (configs stay JSON-able)."""
    return value.item() if isinstance(value, np.generic) else value


def _set(obj, name: str, value) -> None:
    object.__setattr__(obj, name, _plain(value))


@dataclass(frozen=True)
class SearchConfig:
    """The SPI search (DESIGN.md §3): which rules are tested and when one is accepted."""

    test: str = "mannwhitney"
    """Significance test of a refinement: ``"mannwhitney"``, ``"welch"`` or ``"fisher"``."""
    alpha: float = 0.05
    """Level of that test, in (0, 1): a refinement is accepted when p < alpha (with
    ``fdr="bh"``: the false discovery rate allowed among each level's accepted rules)."""
    min_support: float = 4
    """Least support a refinement needs to be tested: its effective number of independent
    cycles (with ``evidence="record"``: its records)."""
    evidence: str = "cycle"
    """Unit of evidence: ``"cycle"`` (the records of one step cycle count once, the kit) or
    ``"record"`` (every record counts, the paper's literal reading)."""
    min_gain: float = 0.0
    """Least rise of the estimate over the parent rule for a refinement to count (>= 0)."""
    max_depth: int | None = None
    """Most input conditions in one rule (None: as many as the inputs allow)."""
    base_depth: int = 1
    """Premises of up to this many predicates are tried straight from the roots, as every
    conjunction (each still tested against its best accepted sub-rule, at worst its root);
    deeper rules only refine accepted ones. 1: refine accepted rules only (the paper's
    scheme). 2 reaches an exception whose one-predicate sub-rules are both below the root."""
    fdr: str = "none"
    """``"none"``: every refinement tested at ``alpha`` on its own; ``"bh"``:
    Benjamini-Hochberg over each level's candidates, so ``alpha`` bounds the expected share
    of false rules among a level's accepted ones."""
    exceptions: bool = False
    """Also accept a module's *exception*: the refinement ``i=j`` of an accepted rule whose
    estimate is significantly *lower* than its parent's (and below every sub-rule), so module
    j stops following a shared rule its own records contradict. An exception is a leaf (not
    refined further) and only corrects a level that another rule predicts (an extension;
    the paper keeps only refinements that raise an estimate)."""

    def __post_init__(self) -> None:
        check_choice(self.test, "test", TESTS)
        check_bool(self.exceptions, "exceptions")
        check_choice(self.evidence, "evidence", EVIDENCE)
        check_choice(self.fdr, "fdr", FDR)
        check_real(self.alpha, "alpha", 0, 1, open_lo=True, open_hi=True)
        check_real(self.min_support, "min_support", 0)
        check_real(self.min_gain, "min_gain", 0)
        check_int(self.max_depth, "max_depth", 0, none_ok=True)
        check_int(self.base_depth, "base_depth", 1, MAX_BASE_DEPTH)
        for name in ("alpha", "min_support", "min_gain", "max_depth", "base_depth", "exceptions"):
            _set(self, name, getattr(self, name))


@dataclass(frozen=True)
class ExplorationConfig:
    """How the network tries outputs its rules do not choose (DESIGN.md §3)."""

    scheme: str = "gait"
    """``"neuron"``: every neuron draws on its own (the paper); ``"type"``: one draw and one
    explored level per module type; ``"gait"``: as ``"type"``, plus whole-gait variants held
    for several cycles (the kit). Its keyword form is ``exploration=``."""
    epsilon: float = 0.05
    """Per-tick probability of exploring although a rule applies (per neuron or per type)."""
    gait_prob: float = 0.2
    """``"gait"``: probability of starting a gait variant when a step cycle closes."""
    gait_hold: int = 4
    """``"gait"``: cycles a gait variant is held (so its reward is measured, not guessed)."""
    variant_scope: str = "type"
    """Who plays a gait variant: ``"type"`` (every module of one type), ``"module"`` (one
    module alone) or ``"both"`` (half of the time each)."""

    def __post_init__(self) -> None:
        check_choice(self.scheme, "exploration", EXPLORATION)
        check_choice(self.variant_scope, "variant_scope", VARIANT_SCOPES)
        check_real(self.epsilon, "epsilon", 0, 1)
        check_real(self.gait_prob, "gait_prob", 0, 1)
        check_int(self.gait_hold, "gait_hold", 1, MAX_TICKS)
        for name in ("epsilon", "gait_prob", "gait_hold"):
            _set(self, name, getattr(self, name))


@dataclass(frozen=True)
class SeparationConfig:
    """Keeping a broken module apart from its type (a deviation from the paper)."""

    separate_on: str = "never"
    """``"never"`` (the paper) or ``"mismatch"``: a module whose measured level stops
    following the level it was sent is kept apart: it explores on its own and its rules are
    learned from its own records; when it follows again it rejoins its type."""
    mismatch_window: int = 20
    """Ticks over which a module's misses are counted (1..100000)."""
    mismatch_rate: float = 0.25
    """Share of those ticks, in (0, 1], on which a module must miss to be kept apart."""

    def __post_init__(self) -> None:
        check_choice(self.separate_on, "separate_on", SEPARATE_ON)
        check_int(self.mismatch_window, "mismatch_window", 1, MAX_WINDOW_TICKS)
        check_real(self.mismatch_rate, "mismatch_rate", 0, 1, open_lo=True)
        for name in ("mismatch_window", "mismatch_rate"):
            _set(self, name, getattr(self, name))


@dataclass(frozen=True)
class LearnerConfig:
    """Everything a `LogicNetwork` is built with besides its robot and its seed."""

    output_symbols: str | Mapping[str, tuple[str, ...]] = "typed"
    """``"typed"``: each module type has output symbols of its own (the kit); ``"shared"``:
    one alphabet ``y0..`` for every module (the paper); or a mapping type -> symbols."""
    type_predicates: bool = False
    """Offer the module-type predicates ``type(i)=S`` to the search as well."""
    greedy_fallback: str = "roots"
    """Where no accepted rule applies when acting greedily: ``"roots"`` (the output whose
    most general rule earns most) or ``"level0"`` (rest)."""
    window: int | None = None
    """Keep only this many most recent records (None: all)."""
    refit_every: int = 1
    """Re-run the search every this many closed step cycles."""
    reward_baseline: float | None = None
    """None: a cycle's records get its reward (the paper). A rate in (0, 1]: they get the
    reward minus the exponential moving average (at that rate) of the earlier cycles'
    rewards, so a rule's estimate is how much better than the robot's recent gait its
    records did (a deviation; docs/learner.md)."""
    use_roots: bool = False
    """Let the most general rules ``∀i (output(i)=y → r)`` decide while exploring too."""
    search: SearchConfig = field(default_factory=SearchConfig)
    """The SPI search."""
    exploration: ExplorationConfig = field(default_factory=ExplorationConfig)
    """Exploration."""
    separation: SeparationConfig = field(default_factory=SeparationConfig)
    """Keeping a broken module apart."""

    def __post_init__(self) -> None:
        syms = self.output_symbols
        if isinstance(syms, Mapping):
            if not all(isinstance(k, str) for k in syms) or not all(
                not isinstance(v, str) and all(isinstance(s, str) for s in v) for v in syms.values()
            ):
                raise TypeError(
                    f"output_symbols={syms!r} must map module types to lists of symbols"
                )
            _set(self, "output_symbols", {k: tuple(v) for k, v in syms.items()})
        else:
            check_choice(syms, "output_symbols", OUTPUT_SYMBOLS, " (or a mapping)")
        check_bool(self.type_predicates, "type_predicates")
        check_bool(self.use_roots, "use_roots")
        check_choice(self.greedy_fallback, "greedy_fallback", GREEDY_FALLBACKS)
        check_int(self.window, "window", 1, MAX_RECORDS, none_ok=True)
        check_int(self.refit_every, "refit_every", 1)
        check_real(self.reward_baseline, "reward_baseline", 0, 1, open_lo=True, none_ok=True)
        _set(self, "reward_baseline", self.reward_baseline)
        for name in ("type_predicates", "use_roots", "window", "refit_every"):
            v = getattr(self, name)
            _set(self, name, bool(v) if isinstance(v, bool | np.bool_) else v)
        for name, cls in (
            ("search", SearchConfig),
            ("exploration", ExplorationConfig),
            ("separation", SeparationConfig),
        ):
            if not isinstance(getattr(self, name), cls):
                raise TypeError(f"{name}={getattr(self, name)!r} must be a {cls.__name__}")

    def replace(self, **options) -> LearnerConfig:
        """This config with options changed, given flat as ``LogicNetwork`` takes them
        (``alpha=0.1``, ``exploration="type"``, ``separate_on="mismatch"``...) or as whole
        parts (``search=SearchConfig(...)``); an unknown name is a TypeError listing them.
        A removed option (:data:`REMOVED_OPTIONS`) at its old default is ignored."""
        top, parts = {}, {}
        for name, value in options.items():
            if name in ("search", "exploration", "separation") and dataclasses.is_dataclass(value):
                top[name] = value
                continue
            if name in REMOVED_OPTIONS:
                _check_removed(name, value)
                continue
            where = FLAT_OPTIONS.get(name)
            if where is None:
                known = ", ".join(FLAT_OPTIONS)
                raise TypeError(f"unknown learner option {name!r}: use one of {known}")
            part, key = where
            if part is None:
                top[key] = value
            else:
                parts.setdefault(part, {})[key] = value
        for part, changes in parts.items():
            top[part] = dataclasses.replace(top.get(part, getattr(self, part)), **changes)
        return dataclasses.replace(self, **top)

    def options(self) -> dict:
        """The flat keyword form: ``LearnerConfig().replace(**cfg.options()) == cfg``."""
        out = {}
        for name, (part, key) in FLAT_OPTIONS.items():
            v = getattr(self if part is None else getattr(self, part), key)
            out[name] = {k: list(s) for k, s in v.items()} if isinstance(v, Mapping) else v
        return out


def _flat_options() -> dict[str, tuple[str | None, str]]:
    out: dict[str, tuple[str | None, str]] = {}
    for f in dataclasses.fields(LearnerConfig):
        if f.name not in ("search", "exploration", "separation"):
            out[f.name] = (None, f.name)
    for part, cls in (
        ("search", SearchConfig),
        ("exploration", ExplorationConfig),
        ("separation", SeparationConfig),
    ):
        for f in dataclasses.fields(cls):
            out["exploration" if f.name == "scheme" else f.name] = (part, f.name)
    return out


FLAT_OPTIONS = _flat_options()
"""Flat option name (as ``LogicNetwork`` takes it) -> (part of the config or None, field).
The flat ``exploration=`` names the scheme; ``search=``, ``exploration=`` and
``separation=`` given to :meth:`LearnerConfig.replace` as dataclasses replace whole parts."""


# ---------------------------------------------------------------------------- JSON
def to_dict(config) -> dict:
    """A config dataclass (nested ones too) as plain JSON-able data."""
    out = {}
    for f in dataclasses.fields(config):
        v = getattr(config, f.name)
        if dataclasses.is_dataclass(v):
            v = to_dict(v)
        elif isinstance(v, Mapping):
            v = {k: list(s) if isinstance(s, tuple) else s for k, s in v.items()}
        elif isinstance(v, tuple):
            v = [to_dict(x) if dataclasses.is_dataclass(x) else _listed(x) for x in v]
        out[f.name] = v
    return out


def _listed(x):
    return [_listed(y) for y in x] if isinstance(x, tuple | list) else x


def from_dict(cls, data: Any, where: str | None = None):
    """The config `cls` from :func:`to_dict` data: missing fields take their defaults, an
    unknown field or a bad value is a ValueError / TypeError naming it (and `where`)."""
    where = where or cls.__name__
    if not isinstance(data, Mapping):
        raise TypeError(f"{where} must be a mapping of fields, got {type(data).__name__}")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = [k for k in data if k not in fields]
    if unknown:
        raise ValueError(f"{where} has no field {unknown[0]!r}: its fields are {', '.join(fields)}")
    hints = typing.get_type_hints(cls)
    kwargs = {}
    for name, value in data.items():
        sub = hints[name]
        if dataclasses.is_dataclass(sub):
            value = from_dict(sub, value, f"{where}.{name}")
        elif isinstance(value, list):
            value = tuple(_tupled(v) for v in value)
        kwargs[name] = value
    return cls(**kwargs)


def _tupled(x):
    return tuple(_tupled(y) for y in x) if isinstance(x, list) else x
