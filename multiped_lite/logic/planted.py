"""Planted plain data with exceptions below their root, and optionally a noise input.

The data the search's base depth and false-discovery control are measured on
(``benchmarks/spi_planted.py``, issue 17). Every tick draws a phase (``input_1``, 4
values) and, optionally, a pure-noise input (``input_2``, 2 values), shared by the tick's
``n_units`` records; every unit picks one of 4 output levels at random. In phase p the
*general* best output is level p (every unit but one earns 1 with it); the *exception*
unit earns ``amplitudes[p]`` with level p + 1 (mod 4) instead. A tick's reward is the mean
of its units' shares plus normal noise, and the tick is one cycle (one unit of evidence).

The exception's one-predicate sub-rules pool what it is not: ``input_1(i)=p`` with level
p + 1 pools the general units (which earn 0 there), ``i=e`` with level p + 1 pools the
other phases (where the exception earns 0). In expectation the first is below its root
when ``amplitudes[p] < 7/3``, the second when ``amplitudes[p] < 1`` (8 units), so a search
that refines accepted rules only never tries those exceptions; ``base_depth=2`` does:

>>> from multiped_lite.logic import SPISearch
>>> voc, exp, truth = exception_data(4000, amplitudes=(0.9,) * 4, random_state=0)
>>> voc.n_neurons, voc.input_sizes, len(exp), truth.exceptions[0]
(8, (4,), 4000, (3, 0, 1))
>>> [exceptions_found(SPISearch(voc, base_depth=d).fit(exp).rules_, truth) for d in (1, 2)]
[0, 4]
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from multiped_lite.limits import check_int, check_real

from .experience import Experience
from .neuron import LogicNeuron
from .predicates import InputPredicate, NeuronPredicate, Vocabulary
from .rules import RuleSet

__all__ = [
    "PlantedTruth",
    "exception_acted",
    "exception_data",
    "exceptions_found",
    "lowerings_found",
    "noise_rules",
]

N_PHASES = 4  # values of input_1 and output levels


@dataclass(frozen=True)
class PlantedTruth:
    """What was planted: the general rules ``(phase, level)``, the exceptions ``(unit,
    phase, level)`` (units 1-based as rules print them) and the noise input (1-based, or
    None)."""

    general: tuple[tuple[int, int], ...]
    exceptions: tuple[tuple[int, int, int], ...]
    noise_input: int | None


def exception_data(
    n_records: int,
    *,
    n_units: int = 8,
    exception_unit: int = 3,
    amplitudes: Sequence[float] = (1.6, 1.3, 0.8, 0.6),
    noise_input: bool = False,
    noise: float = 0.1,
    random_state: int | None = None,
) -> tuple[Vocabulary, Experience, PlantedTruth]:
    """(vocabulary, experience, truth) of ``n_records // n_units`` ticks of planted data
    (see the module docstring); ``exception_unit`` is 1-based."""
    n_units = check_int(n_units, "n_units", 2, 1000)
    e = check_int(exception_unit, "exception_unit", 1, n_units)
    n_ticks = check_int(n_records, "n_records", n_units, 10**8) // n_units
    amp = np.array([check_real(a, "amplitude", 0) for a in amplitudes], float)
    if len(amp) != N_PHASES:
        raise ValueError(f"amplitudes={list(amplitudes)!r} needs one per phase ({N_PHASES})")
    check_real(noise, "noise", 0)
    rng = np.random.default_rng(random_state)
    phase = rng.integers(0, N_PHASES, n_ticks)
    columns = [phase] + ([rng.integers(0, 2, n_ticks)] if noise_input else [])
    level = rng.integers(0, N_PHASES, (n_ticks, n_units))
    share = (level == phase[:, None]).astype(float)
    share[:, e - 1] = amp[phase] * (level[:, e - 1] == (phase + 1) % N_PHASES)
    reward = share.mean(axis=1) + rng.normal(0.0, noise, n_ticks)
    voc = Vocabulary.plain(n_units, [N_PHASES] + [2] * noise_input, N_PHASES)
    exp = Experience.from_arrays(
        np.tile(np.arange(1, n_units + 1), n_ticks),
        np.repeat(np.stack(columns, axis=1), n_units, axis=0),
        level.reshape(-1),
        np.repeat(reward, n_units),
        tick=np.repeat(np.arange(n_ticks), n_units),
        vocabulary=voc,
    )
    truth = PlantedTruth(
        general=tuple((p, p) for p in range(N_PHASES)),
        exceptions=tuple((e, p, (p + 1) % N_PHASES) for p in range(N_PHASES)),
        noise_input=2 if noise_input else None,
    )
    return voc, exp, truth


def _found(rules: RuleSet, cells, exception: bool) -> int:
    """How many rules ``i=e, input_1(i)=p`` concluding level lv, for ``(e, p, lv)`` in
    `cells`, are in `rules` as exception rules (`exception`) or as the other accepted ones."""
    found = {(frozenset(r.premise), r.level) for r in rules.accepted() if r.exception == exception}
    return sum(
        (frozenset({NeuronPredicate(e), InputPredicate(1, p)}), lv) in found for e, p, lv in cells
    )


def exceptions_found(rules: RuleSet, truth: PlantedTruth) -> int:
    """How many planted exceptions are accepted rules (premise exactly ``i=e`` and
    ``input_1(i)=p``, concluding the exception's level)."""
    return _found(rules, truth.exceptions, exception=False)


def lowerings_found(rules: RuleSet, truth: PlantedTruth) -> int:
    """How many of the exception unit's *lowering* exceptions are exception rules
    (``SearchConfig.exceptions``): ``i=e, input_1(i)=p`` concluding the general level p,
    which earns the exception unit nothing."""
    return _found(rules, [(e, p, p) for e, p, _ in truth.exceptions], exception=True)


def exception_acted(rules: RuleSet, vocabulary: Vocabulary, truth: PlantedTruth) -> int:
    """In how many phases the exception unit's greedy output (`LogicNeuron.greedy`) is its
    exception's level, whatever the other inputs."""
    neuron = LogicNeuron(truth.exceptions[0][0] - 1, vocabulary, rules)
    acted = 0
    for _, p, lv in truth.exceptions:
        rest = itertools.product(*map(range, vocabulary.input_sizes[1:]))
        decisions = [neuron.greedy((p, *x)) for x in rest]
        acted += all(d.reason == "rule" and d.level == lv for d in decisions)
    return acted


def noise_rules(rules: RuleSet, truth: PlantedTruth) -> int:
    """How many accepted rules name the noise input (every one of them is false)."""
    k = truth.noise_input
    return sum(
        any(isinstance(p, InputPredicate) and p.k == k for p in r.premise) for r in rules.accepted()
    )
