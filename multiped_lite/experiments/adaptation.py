"""Adaptation in real work: the robot breaks during a run and the network keeps learning.

`adapt` trains logic neurons online on a healthy robot; after tick `at` a fault (e.g.
``"reverse:4"``, module 4's motor reversed; see `multiped_lite.faults`) switches on in
the training robot and in the greedy-evaluation robot, and training simply continues. The
run is an :class:`~multiped_lite.config.Experiment` whose fault schedule is one entry,
e.g. ``adapt(KIT.replace(ticks=3000, faults={1500: ["reverse:4"]}))`` (:data:`DEFAULT`); it
returns a `core.RunResult`: the summary as a dict, with the trained ``.network``, the
training ``.run`` and the ``.experiment``. Besides the common summary (`core.Summary`) the
summary measures:

* ``fraction_before`` — greedy speed at the fault / the healthy robot's oracle;
* ``fraction_just_after`` — the first greedy speed after the fault / the faulty oracle;
* ``fraction_after`` — the final greedy speed / the faulty robot's oracle;
* ``recovery_ticks`` — ticks from the fault to the first greedy check from which the speed
  stays at or above 85% of the faulty oracle to the end of the run (None: never). A policy
  that is already good enough on the faulty robot "recovers" at the first check after it;
* ``recovery_ticks_to_before`` — the same with the bar at 85% of what the learner had before
  the fault (``fraction_before`` of the faulty oracle): a learner below the oracle can still
  show that it adapts;
* ``kept_apart`` — modules the network kept apart from their type after they stopped
  following their commands (``separate_on="mismatch"``), with the tick;
* the rules accepted after the fault (``rules_after_fault``): per module named by the
  premise (``i=j``), per type (``type(i)=T``) and general; ``specific_rules_for_fault_module``
  (premise names a faulty module) and ``specific_rules_elsewhere`` (names another module).

`run_method` runs the same protocol for the baselines: Q-learning simply continues
across the fault; the evolution strategy either continues from its last population on the
faulty robot (``"evolution"``) or starts again from random tables (``"evolution-restart"``);
every simulated tick counts as in `multiped_lite.experiments.benchmark`.
"""

from __future__ import annotations

import math
import numbers
import re
import time
from pathlib import Path

from multiped_lite.config import KIT, Experiment
from multiped_lite.faults import check_faults
from multiped_lite.limits import check_choice, check_int, check_ticks
from multiped_lite.train import ticks_to

from .artefacts import Artefacts
from .core import (
    RunResult,
    Summary,
    check_experiment,
    env_of,
    final_faults,
    greedy_speed,
    train_run,
)

__all__ = [
    "ARTEFACTS",
    "DEFAULT",
    "METHODS",
    "THRESHOLD",
    "adapt",
    "check_timing",
    "fault_of",
    "fault_rules",
    "kept_apart",
    "recovery_metrics",
    "rule_acceptances",
    "rule_scope",
    "run_method",
]

THRESHOLD = 0.85
METHODS = ("spi", "q-independent", "q-joint", "evolution", "evolution-restart")
ARTEFACTS = ("summary.json", "rules.md", "rules.json", "adaptation.png")
"""The files `adapt` writes to its `out` folder."""
DEFAULT_FAULT, DEFAULT_AT, DEFAULT_TICKS = "reverse:4", 1500, 3000
"""The default adaptation run's fault, its tick and the run's length (also the CLI's)."""
DEFAULT = KIT.replace(ticks=DEFAULT_TICKS, faults={DEFAULT_AT: [DEFAULT_FAULT]})
"""`adapt`'s default run: the kit, module 4's motor reversed after tick 1500 of 3000."""

_NEURON = re.compile(r"(?:\(|, )i=(\d+)(?=, | →)")
_TYPE = re.compile(r"type\(i\)=(\w+)")


def check_timing(at: int, ticks: int, n_modules: int) -> None:
    """`ticks` a run length for `n_modules` modules and `at` inside it: 0 <= at < ticks."""
    ticks = check_ticks(ticks, n_modules)
    at = check_int(at, "at")
    if not 0 <= at < ticks:
        raise ValueError(
            f"at={at}: the fault at tick {at} is not inside the run of {ticks} ticks "
            f"(0..{ticks - 1})"
        )


def _finite(v) -> bool:
    return not isinstance(v, bool) and isinstance(v, numbers.Real) and math.isfinite(v)


def recovery_metrics(
    greedy: list[tuple[int, float]],
    at: int,
    healthy_bl_per_s: float | None,
    faulty_bl_per_s: float | None,
    threshold: float = THRESHOLD,
) -> dict:
    """Recovery from a greedy-speed curve [(tick, BL/s), ...] with the fault after tick `at`."""
    before = [v for t, v in greedy if t <= at and v is not None]
    after = [(t, v) for t, v in greedy if t > at and v is not None]
    out = {
        "greedy_before_bl_per_s": before[-1] if before else None,
        "greedy_just_after_bl_per_s": after[0][1] if after else None,
        "final_bl_per_s": after[-1][1] if after else None,
        "fraction_before": None,
        "fraction_just_after": None,
        "fraction_after": None,
        "recovery_ticks": None,
        "recovery_ticks_to_before": None,
        "recovery_threshold": threshold,
    }
    if before and healthy_bl_per_s and healthy_bl_per_s > 0:
        out["fraction_before"] = before[-1] / healthy_bl_per_s
    if not after or not faulty_bl_per_s or faulty_bl_per_s <= 0:
        return out
    out["fraction_just_after"] = after[0][1] / faulty_bl_per_s
    out["fraction_after"] = after[-1][1] / faulty_bl_per_s
    hit = ticks_to(after, threshold * faulty_bl_per_s)
    out["recovery_ticks"] = None if hit is None else int(hit - at)
    if out["fraction_before"] is not None and out["fraction_before"] > 0:
        bar = threshold * min(out["fraction_before"], 1.0) * faulty_bl_per_s
        hit = ticks_to(after, bar)
        out["recovery_ticks_to_before"] = None if hit is None else int(hit - at)
    return out


def rule_scope(formula: str) -> tuple[int | None, str | None]:
    """(module named by ``i=j`` or None, type named by ``type(i)=T`` or None) of a formula."""
    m, t = _NEURON.search(formula), _TYPE.search(formula)
    return (int(m.group(1)) if m else None), (t.group(1) if t else None)


def rule_acceptances(rule_spans: dict[str, list[list]]) -> list[dict]:
    """Every acceptance of a rule (a formula entering the rule base), sorted by tick."""
    out = []
    for formula, spans in rule_spans.items():
        module, mtype = rule_scope(formula)
        for start, _ in spans:
            out.append({"tick": int(start), "formula": formula, "module": module, "type": mtype})
    return sorted(out, key=lambda a: (a["tick"], a["formula"]))


def fault_rules(rule_spans: dict[str, list[list]], at: int, fault_modules) -> dict:
    """Rules accepted after tick `at` (a formula counted once), by what their premise names."""
    fault_modules = set(fault_modules)
    new = {a["formula"]: a for a in rule_acceptances(rule_spans) if a["tick"] > at}
    by_module: dict[str, int] = {}
    by_type: dict[str, int] = {}
    general = 0
    for a in new.values():
        if a["module"] is not None:
            by_module[str(a["module"])] = by_module.get(str(a["module"]), 0) + 1
        elif a["type"] is not None:
            by_type[a["type"]] = by_type.get(a["type"], 0) + 1
        else:
            general += 1
    at_fault = {
        f for f, sp in rule_spans.items() if any(s <= at and (e is None or e > at) for s, e in sp)
    }
    kept = {f for f in at_fault if rule_spans[f][-1][1] is None}
    fault_formulas = sorted(f for f, a in new.items() if a["module"] in fault_modules)
    return {
        "specific_rules_for_fault_module": len(fault_formulas),
        "specific_rules_elsewhere": sum(
            1 for a in new.values() if a["module"] is not None and a["module"] not in fault_modules
        ),
        "rules_after_fault": {
            "general": general,
            "type": dict(sorted(by_type.items())),
            "module": dict(sorted(by_module.items(), key=lambda kv: int(kv[0]))),
        },
        "fault_module_rules": fault_formulas,
        "rules_at_fault": len(at_fault),
        "rules_at_fault_kept": len(kept),
    }


def kept_apart(net) -> list[dict]:
    """The modules (1-based) a network kept apart from their type: from which tick, and
    the tick from which it followed its commands again and rejoined (None: still apart)."""
    out = [{"module": j + 1, "tick": t, "rejoined": None} for j, t in net.separated_]
    out += [{"module": j + 1, "tick": a, "rejoined": t} for j, a, t in net.rejoined_]
    return sorted(out, key=lambda a: (a["tick"], a["module"]))


def fault_of(experiment: Experiment) -> tuple[int, list[str]]:
    """``(at, faults)`` of an adaptation run: its schedule is one entry, with a fault."""
    if len(experiment.faults) != 1 or not experiment.faults[0][1]:
        shown = experiment.to_dict()["faults"]
        raise ValueError(
            f"faults={shown}: an adaptation run has one fault entry {{at: [faults]}}, "
            "e.g. {'1500': ['reverse:4']}"
        )
    at, faults = experiment.faults[0]
    return at, list(faults)


def _oracles(sim, spec, faults, healthy, faulty, settings):
    from multiped_lite.baselines.oracle import oracle

    if healthy is None:
        healthy = oracle(sim, spec, **settings).bl_per_s
    if faulty is None:
        faulty = oracle(sim, spec, faults=faults, **settings).bl_per_s
    return float(healthy), float(faulty)


def _check_options(healthy, faulty, oracle_settings, checkpoint_path, checkpoint_every) -> None:
    from multiped_lite.files import check_target

    for name, v in (("healthy_bl_per_s", healthy), ("faulty_bl_per_s", faulty)):
        if v is not None and not _finite(v):
            raise ValueError(f"{name}={v!r} must be a finite number (BL/s) or None")
    if oracle_settings is not None and not isinstance(oracle_settings, dict):
        raise TypeError(f"oracle_settings={oracle_settings!r} must be a dict or None")
    check_int(checkpoint_every, "checkpoint_every", 1, none_ok=True)
    if checkpoint_every is not None:  # (train checks it too, but after the oracles' search)
        if checkpoint_path is None:
            raise ValueError(f"checkpoint_every={checkpoint_every} needs a checkpoint_path")
        check_target(checkpoint_path, "checkpoint_path")


def adapt(
    config: Experiment = DEFAULT,
    *,
    out: str | Path | None = "out/adapt",
    healthy_bl_per_s: float | None = None,
    faulty_bl_per_s: float | None = None,
    progress: bool | None = None,
    checkpoint_path=None,
    checkpoint_every: int | None = None,
    oracle_settings: dict | None = None,
) -> RunResult:
    """Learn on a healthy robot, break it after tick `at`, keep learning to the end.

    `config` is the run (default :data:`DEFAULT`: the kit, ``reverse:4`` after tick 1500
    of 3000); its fault schedule is one entry ``{at: [fault, ...]}``. The oracle speeds
    (healthy and faulty robot) come from `multiped_lite.baselines.oracle` (cached) unless
    given as `healthy_bl_per_s` / `faulty_bl_per_s`. Writes ``summary.json``,
    ``adaptation.png`` and the rules to `out` unless it is None. Returns a `RunResult`:
    the summary (read it as a dict), the trained network, the `TrainResult` and `config`.
    """
    from multiped_lite import plots

    exp = check_experiment(config)
    at, faults = fault_of(exp)
    check_int(exp.eval_every, "eval_every", 1)
    _check_options(
        healthy_bl_per_s, faulty_bl_per_s, oracle_settings, checkpoint_path, checkpoint_every
    )
    files = Artefacts(out, ARTEFACTS)
    t0 = time.perf_counter()
    healthy, faulty = _oracles(
        exp.sim, exp.spec, faults, healthy_bl_per_s, faulty_bl_per_s, oracle_settings or {}
    )
    net, res = train_run(
        exp, progress=progress, checkpoint_path=checkpoint_path, checkpoint_every=checkpoint_every
    )
    summary = _summary(exp, net, res, healthy, faulty)
    summary["wall_s"] = time.perf_counter() - t0
    files.json("summary.json", summary)
    files.rules(net.rules_)
    if files:
        files.figure("adaptation.png", plots.adaptation_curve(summary))
    return RunResult(summary, net, res, exp)


def _fault_modules(experiment: Experiment, faults) -> list[int]:
    return sorted({f.module for f in check_faults(faults, experiment.spec) if f.module is not None})


def _summary(exp: Experiment, net, res, healthy: float, faulty: float) -> dict:
    """The common summary, the fault, the recovery and the rules after the fault."""
    at, faults = fault_of(exp)
    modules = _fault_modules(exp, faults)
    metrics = recovery_metrics(res.greedy, at, healthy, faulty)
    final = metrics["final_bl_per_s"]
    env = env_of(exp, final_faults(exp))
    try:
        phases = greedy_speed(env, net)[1]  # the phases of the final greedy gait
    finally:
        env.close()
    common = Summary.of(
        exp, res.greedy, oracle=faulty, final=final, controller=net, result=res, phases=phases
    )
    return {
        **common.to_dict(),
        "net_overrides": exp.learner_changes(),
        "fault": ",".join(faults),
        "faults": faults,
        "fault_modules": modules,
        "at": at,
        "oracle_healthy_bl_per_s": healthy,
        "oracle_faulty_bl_per_s": faulty,
        **metrics,
        **fault_rules(net.rule_spans_, at, modules),
        "kept_apart": kept_apart(net),
        "rule_acceptances": rule_acceptances(net.rule_spans_),
    }


# --- the same protocol for the baselines --------------------------------------------------
def _marks(start: int, end: int, every: int) -> list[int]:
    return list(range(start + every, end + 1, every)) or [end]


def _evolution_curve(method: str, exp: Experiment, at: int, faults: list[str]) -> list:
    """The evolution strategy's best speed so far on the robot of that time, per check."""
    from multiped_lite.baselines.evolution import evolve

    from .benchmark import best_so_far

    env = env_of(exp)
    first = evolve(env, at, seed=exp.seed)
    env.close()
    curve = best_so_far(first.curve, _marks(0, at, exp.eval_every))
    env = env_of(exp, faults)
    parents = first.parents if method == "evolution" else None
    second = evolve(env, exp.ticks - at, seed=exp.seed + 1_000_003, parents=parents)
    env.close()
    after = best_so_far(second.curve, _marks(0, exp.ticks - at, exp.eval_every))
    return curve + [(at + t, v) for t, v in after]


def run_method(method: str, experiment: Experiment) -> dict:
    """One seeded run of `method` on `experiment`, whose schedule is one fault after `at`.

    Every simulated tick counts (`experiment.ticks` of them). Returns the common summary
    (`core.Summary`; its ``greedy_curve`` for the evolution strategy the best speed found
    so far *on the robot of that time*), the method, the fault and, for SPI, the rules
    after the fault. Baselines use the experiment's env (its reward, for Q-learning) and
    seed only. Build experiments with `multiped_lite.experiments.benchmark.experiment_for`.
    """
    check_choice(method, "method", METHODS)
    at, faults = fault_of(experiment)
    check_int(experiment.eval_every, "eval_every", 1)
    t0 = time.perf_counter()
    controller = res = None
    extra: dict = {}
    if method == "spi":
        controller, res = train_run(experiment)
        modules = _fault_modules(experiment, faults)
        extra = fault_rules(controller.rule_spans_, at, modules)
        extra["kept_apart"] = kept_apart(controller)
    elif method.startswith("q-"):
        from multiped_lite.baselines.qlearning import QLearning

        spec = experiment.spec
        q = QLearning(spec.pattern, spec.n_levels, mode=method[2:], random_state=experiment.seed)
        controller, res = train_run(experiment, q)
    curve = res.greedy if res is not None else _evolution_curve(method, experiment, at, faults)
    final = curve[-1][1] if curve else None
    row = Summary.of(experiment, curve, final=final, controller=controller, result=res)
    row.wall_s = time.perf_counter() - t0
    return {"method": method, **row.to_dict(), "fault": ",".join(faults), "at": at, **extra}
