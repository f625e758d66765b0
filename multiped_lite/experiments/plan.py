"""The runs of a benchmark, planned once: :class:`BenchmarkPlan`.

A plan says which methods run on which robots and simulators, how many seeds, and the tick
budget: SPI trains `ticks` ticks, every baseline `ticks` x `baseline_factor` (every
simulated tick counts). It is checked when it is made (a bad value is an error naming it),
so the CLI and `run_benchmark` refuse bad input before any folder or run exists;
:meth:`BenchmarkPlan.jobs` gives one :class:`~multiped_lite.config.Experiment` per run.

>>> plan = BenchmarkPlan(methods=("spi", "walk"), patterns=("SL",), seeds=2, ticks=100)
>>> [(m, e.seed, e.ticks, e.eval_every) for m, e in plan.jobs()]
[('spi', 0, 100, 50), ('spi', 1, 100, 50), ('walk', 0, 2000, 250), ('walk', 1, 2000, 250)]
>>> BenchmarkPlan(seeds=0)
Traceback (most recent call last):
...
ValueError: seeds=0 must be an integer in 1..1000
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass

from multiped_lite.config import KIT, PAPER, SIMULATORS, EnvConfig, Experiment
from multiped_lite.limits import check_int, check_ticks

__all__ = [
    "DEFAULT_METHODS",
    "MAX_BENCHMARK_SEEDS",
    "METHODS",
    "OPTIONAL_METHODS",
    "SPI_PRESETS",
    "BenchmarkPlan",
    "budget_of",
    "experiment_for",
]

METHODS = (
    "spi",
    "spi-paper",
    "q-independent",
    "q-joint",
    "evolution",
    "hillclimb",
    "random",
    "walk",
    "ppo",
)
"""The methods a benchmark runs: SPI (kit and paper presets) and the baselines ("ppo":
stable-baselines3's PPO, the optional extra ``pip install '.[rl]'``)."""

OPTIONAL_METHODS = ("ppo",)
"""The methods that need an optional extra (not in a plan's default methods)."""

DEFAULT_METHODS = tuple(m for m in METHODS if m not in OPTIONAL_METHODS)
"""A plan's methods when none are given: every method that needs no optional extra."""

SPI_PRESETS = {"spi": KIT, "spi-paper": PAPER}
"""The experiment each SPI method starts from; every other method (a baseline) uses the
env's defaults (the paper's reward) and ignores the learner part."""

MAX_BENCHMARK_SEEDS = 1000
"""A benchmark's most seeds per method and robot (seeds 0..N-1; 10 is the default)."""

MAX_JOINT_ACTIONS = 4096
"""Q-learning with one joint table runs only on robots with at most this many joint actions."""


def experiment_for(method: str, **fields) -> Experiment:
    """The experiment of one run of `method` (its preset, or the baselines' env) with
    `fields` (sim, pattern, ticks, seed, eval_every, faults...) set."""
    base = SPI_PRESETS.get(method) or Experiment(variant=method, env=EnvConfig())
    return base.replace(**fields)


def budget_of(method: str, ticks: int, baseline_factor: int, eval_every: int) -> tuple[int, int]:
    """``(ticks, eval_every)`` of `method`: SPI's as given; a baseline's `baseline_factor`
    times longer, measured 4x less densely relative to its budget."""
    if method in SPI_PRESETS:
        return ticks, eval_every
    return ticks * baseline_factor, max(eval_every * baseline_factor // 4, 1)


def _names(values, label: str, known: tuple[str, ...] | None = None) -> tuple[str, ...]:
    """`values` as a non-empty tuple of distinct names (of `known` if given), or an error."""
    if isinstance(values, str) or not isinstance(values, list | tuple):
        raise TypeError(f"{label}={values!r} must be a list or tuple of names")
    if not values:
        raise ValueError(f"{label}={values!r} is empty: give at least one")
    for v in values:
        if known is not None and (not isinstance(v, str) or v not in known):
            raise ValueError(f"{label}: unknown name {v!r}, use one of {', '.join(known)}")
    values = list(values)
    twice = sorted({str(v) for v in values if values.count(v) > 1})
    if twice:
        raise ValueError(f"{label}={values!r} names {', '.join(twice)} more than once")
    return tuple(values)


def _n_modules(patterns: tuple[str, ...], label: str) -> int:
    """The most modules of the robots `patterns`; a bad pattern is an error naming it."""
    from multiped_lite.robot import RobotSpec

    most = 0
    for p in patterns:
        try:
            most = max(most, RobotSpec(pattern=p).n_modules)
        except (TypeError, ValueError) as e:
            raise type(e)(f"{label} {p!r}: {e}") from None
    return most


def _skipped(methods, patterns) -> list[str]:
    """Why each (method, pattern) that cannot run is skipped."""
    return [
        f"q-joint on {p}: 3^{len(p)} joint actions is too many"
        for p in patterns
        if "q-joint" in methods and 3 ** len(p) > MAX_JOINT_ACTIONS
    ]


def _require_rl_extra() -> None:
    """An ImportError naming the extra if the PPO baseline's packages are not installed
    (found without importing them: a plan is checked before any run)."""
    from importlib.util import find_spec

    missing = [m for m in ("stable_baselines3", "torch") if find_spec(m) is None]
    if missing:
        from multiped_lite.baselines.ppo import RL_EXTRA

        raise ImportError(
            f"method 'ppo' needs stable-baselines3 and torch ({', '.join(missing)} not "
            f"installed): {RL_EXTRA}"
        )


def _checked(fields: dict, labels: Mapping[str, str]) -> dict:
    """The plan's `fields` checked and normalised; an error names a value by its label."""
    name = {k: labels.get(k, k) for k in fields}
    out = dict(fields)
    out["sims"] = _names(fields["sims"], name["sims"], SIMULATORS)
    out["methods"] = _names(fields["methods"], name["methods"], METHODS)
    out["patterns"] = _names(fields["patterns"], name["patterns"])
    longest = _n_modules(out["patterns"], name["patterns"])
    out["seeds"] = check_int(fields["seeds"], name["seeds"], 1, MAX_BENCHMARK_SEEDS)
    out["baseline_factor"] = check_int(fields["baseline_factor"], name["baseline_factor"], 1)
    out["ticks"] = ticks = check_ticks(fields["ticks"], longest, name["ticks"])
    if any(m not in SPI_PRESETS for m in out["methods"]):
        factor = out["baseline_factor"]
        budget = f"{name['ticks']} {ticks} x {name['baseline_factor']} {factor}"
        check_ticks(ticks * factor, longest, budget)
    out["eval_every"] = check_int(fields["eval_every"], name["eval_every"], 1)
    if "ppo" in out["methods"]:
        _require_rl_extra()
    skipped = _skipped(out["methods"], out["patterns"])
    if out["methods"] == ("q-joint",) and len(skipped) == len(out["patterns"]):
        raise ValueError(f"nothing to run: {'; '.join(skipped)}")
    return out


@dataclass(frozen=True)
class BenchmarkPlan:
    """Methods x seeds x robots x simulators under one tick budget (checked when made)."""

    sims: tuple[str, ...] = ("lite",)
    """The simulators (``"lite"``, ``"bullet"``)."""
    methods: tuple[str, ...] = DEFAULT_METHODS
    """The methods (of :data:`METHODS`; default :data:`DEFAULT_METHODS`, all but "ppo")."""
    patterns: tuple[str, ...] = ("SLSLSL",)
    """The robots, one pattern of S and L modules each."""
    seeds: int = 10
    """Seeds 0..seeds-1 of every method on every robot (1..:data:`MAX_BENCHMARK_SEEDS`)."""
    ticks: int = 1500
    """SPI's training ticks."""
    baseline_factor: int = 20
    """A baseline's budget is ``ticks * baseline_factor`` simulated ticks."""
    eval_every: int = 50
    """SPI's greedy checks every this many ticks (a baseline's: `budget_of`)."""

    def __post_init__(self) -> None:
        for k, v in _checked(dataclasses.asdict(self), {}).items():
            object.__setattr__(self, k, v)

    @classmethod
    def checked(cls, labels: Mapping[str, str], **fields) -> BenchmarkPlan:
        """The plan of `fields` (the rest: defaults), a bad value named by its label in
        `labels` (e.g. ``{"seeds": "--seeds"}``: the CLI's flags) instead of its field."""
        defaults = {f.name: f.default for f in dataclasses.fields(cls)}
        unknown = sorted(set(fields) - set(defaults))
        if unknown:
            raise TypeError(f"BenchmarkPlan has no field {', '.join(unknown)}")
        return cls(**_checked({**defaults, **fields}, labels))

    @property
    def skipped(self) -> list[str]:
        """The runs left out, each with why (q-joint on robots with too many joint actions)."""
        return _skipped(self.methods, self.patterns)

    def jobs(self) -> list[tuple[str, Experiment]]:
        """``(method, experiment)`` of every run: sim x method x pattern x seed."""
        jobs = []
        for sim in self.sims:
            for method in self.methods:
                ticks, every = budget_of(method, self.ticks, self.baseline_factor, self.eval_every)
                for p in self.patterns:
                    if method == "q-joint" and 3 ** len(p) > MAX_JOINT_ACTIONS:
                        continue
                    for seed in range(self.seeds):
                        fields = dict(sim=sim, pattern=p, seed=seed, ticks=ticks, eval_every=every)
                        jobs.append((method, experiment_for(method, **fields)))
        return jobs
