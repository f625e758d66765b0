"""What every run shares: the env and the learner of an :class:`~multiped_lite.config.Experiment`
(:func:`build`, the only place that makes them), one training run (:func:`train_run`) and
the common part of every summary (:class:`Summary`); `reproduce` and `adapt` return it
with their network and run (:class:`RunResult`).

>>> from multiped_lite.config import KIT
>>> env, net = build(KIT.replace(pattern="SL"))
>>> env.unwrapped.options["cycle_rule"], net.pattern
('period', 'SL')
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from multiped_lite.config import Experiment
from multiped_lite.controller import RuleLearner

__all__ = [
    "RunResult",
    "Summary",
    "TIMINGS",
    "build",
    "check_experiment",
    "deciding_rules",
    "env_of",
    "greedy_speed",
    "rule_counts",
    "train_run",
]

TIMINGS = ("controller_ms_per_tick", "sim_ms_per_tick", "wall_s")
"""The fields of a summary that are timings (they differ from run to run; nothing else may)."""


def check_experiment(config) -> Experiment:
    """`config` if it is an :class:`~multiped_lite.config.Experiment`, else a TypeError."""
    if not isinstance(config, Experiment):
        raise TypeError(
            f"config={config!r} must be a multiped_lite.config.Experiment (e.g. "
            "KIT.replace(seed=1), or read_config(path))"
        )
    return config


def final_faults(experiment: Experiment) -> list[str]:
    """The robot's faults at the end of the run (the last entry of the schedule)."""
    return list(experiment.faults[-1][1]) if experiment.faults else []


def env_of(experiment: Experiment, faults=(), **options):
    """A fresh env of the experiment (its sim, robot and reward) with `faults` from the start."""
    from multiped_lite.env import make_env

    if faults:
        options["faults"] = list(faults)
    return make_env(experiment.sim, spec=experiment.spec, **experiment.env.options(), **options)


def build(experiment: Experiment):
    """``(env, network)``: the training env and the `LogicNetwork` of `experiment`, both seeded
    by it (the env at ``train(seed=experiment.seed)``, the network now)."""
    from multiped_lite.logic import LogicNetwork

    spec = experiment.spec
    net = LogicNetwork(
        spec.pattern, spec.n_levels, config=experiment.learner, random_state=experiment.seed
    )
    return env_of(experiment), net


def train_run(experiment: Experiment, controller=None, **train_options):
    """``(controller, TrainResult)``: `experiment` trained online (its ticks, seed, greedy
    checks and fault schedule); `controller` defaults to its network (:func:`build`).
    `train_options`: ``progress``, ``checkpoint_path``, ``checkpoint_every`` of `train`."""
    from multiped_lite.train import train

    if controller is None:
        env, controller = build(experiment)
    else:
        env = env_of(experiment)
    try:
        res = train(
            env,
            controller,
            experiment.ticks,
            seed=experiment.seed,
            eval_every=experiment.eval_every,
            faults_at=experiment.faults_at,
            config=experiment,
            **train_options,
        )
    finally:
        env.close()
    return controller, res


def rule_counts(rules) -> dict:
    """Accepted rules by scope: general, per module type and per module."""
    by_type: dict[str, int] = {}
    by_module: dict[str, int] = {}
    general = 0
    for r in rules.accepted():
        if r.module is not None:
            by_module[str(r.module)] = by_module.get(str(r.module), 0) + 1
        elif r.module_type is not None:
            by_type[r.module_type] = by_type.get(r.module_type, 0) + 1
        general += r.scope == "general"
    return {
        "general": general,
        "type": by_type,
        "module": dict(sorted(by_module.items(), key=lambda kv: int(kv[0]))),
    }


def greedy_speed(env, network):
    """``(PolicySpeed, phases)``: the steady speed of the network's greedy policy on `env`
    (`policy.evaluate`) and the inputs (phases) it meets while measured, sorted."""
    from multiped_lite.policy import evaluate

    seen: list[tuple[int, ...]] = []

    def policy(obs):
        seen.append(tuple(int(v) for v in obs))
        return network.greedy_action(obs)

    speed = evaluate(env, policy)
    return speed, sorted(set(seen[-speed.ticks :]))


def deciding_rules(network, phases) -> dict:
    """Which accepted rules decide the greedy outputs in `phases` (the inputs of a greedy
    gait, `greedy_speed`): ``{"general": n, "type": [...], "module": [...]}`` — the number
    of general rules that decide, and each deciding type or module rule with its ``id``,
    ``scope``, ``rule`` (its text) and the ``cells`` it decides, ``[[phase, module], ...]``
    (modules 1-based). An exception (``SearchConfig.exceptions``) decides a cell when the
    shared rule it lowers would have won there (its entry has ``"exception": True``)."""
    found: dict[int, dict] = {}
    general = set()

    def add(rule, x, n) -> None:
        entry = found.setdefault(
            rule.id,
            {"id": rule.id, "scope": rule.scope, "rule": str(rule), "cells": []},
        )
        if rule.exception:
            entry["exception"] = True
        entry["cells"].append([list(x), n.index + 1])

    for x in phases:
        x = network._obs(x)
        for n in network.neurons_:
            d = n.greedy(x, -1)
            if d.rule is None:
                continue
            _, rules = n._index.values(n.index, x)
            for r in rules:
                if r is not None and r.exception and r is not d.rule:
                    if network.rules_[r.parent].estimate > d.values[d.level]:
                        add(r, x, n)
            if d.rule.scope == "general":
                general.add(d.rule.id)
                continue
            add(d.rule, x, n)
    out = {"general": len(general), "type": [], "module": []}
    for rid in sorted(found):
        kind = "module" if found[rid]["scope"].startswith("module") else "type"
        out[kind].append(found[rid])
    return out


def _plain_curve(curve) -> list[tuple[int, float | None]]:
    return [(int(t), None if v is None else float(v)) for t, v in curve]


@dataclass
class Summary:
    """The part every run's summary shares (reproduce, adapt, every benchmark run); the
    runners add their own fields to :meth:`to_dict`. ``config`` reproduces the run."""

    sim: str
    pattern: str
    seed: int
    ticks: int
    variant: str
    oracle_bl_per_s: float | None = None
    """The reference: the oracle of the robot at the end of the run (None: not measured)."""
    final_bl_per_s: float | None = None
    """The greedy speed at the end (BL/s)."""
    fraction_of_oracle: float | None = None
    ticks_to_85pct: int | None = None
    """First greedy check from which the speed stays at or above 85% of the oracle."""
    rules_general: int | None = None
    """Accepted general rules at the end (None: the controller has no rules)."""
    rules_specific: dict | None = None
    """Accepted specific rules at the end: ``{"type": {T: n}, "module": {j: n}}``."""
    rules_deciding: dict | None = None
    """The rules that decide the final greedy gait (`deciding_rules`; None: not measured)."""
    controller_ms_per_tick: float | None = None
    sim_ms_per_tick: float | None = None
    cycles_closed: int | None = None
    greedy_curve: list = field(default_factory=list)
    """``[(tick, BL/s), ...]``: the greedy checks (for the evolution strategy: the best so far)."""
    wall_s: float | None = None
    config: dict = field(default_factory=dict)
    """``experiment.to_dict()``: ``Experiment.from_dict(config)`` runs it again."""

    @classmethod
    def of(
        cls,
        experiment: Experiment,
        curve,
        *,
        oracle: float | None = None,
        final: float | None = None,
        controller: Any = None,
        result: Any = None,
        wall_s: float | None = None,
        phases=None,
    ) -> Summary:
        """The summary of a run of `experiment` with greedy-speed `curve` and `final`
        speed; `controller` gives the rule counts (and, with the final greedy gait's
        `phases`, the rules that decide it), `result` (a `TrainResult`) the timings and
        cycles."""
        from multiped_lite.train import ticks_to

        curve = _plain_curve(curve)
        out = cls(**_run_fields(experiment), greedy_curve=curve, wall_s=wall_s)
        out.config = experiment.to_dict()
        out.final_bl_per_s = final
        out.oracle_bl_per_s = None if oracle is None else float(oracle)
        if oracle is not None and oracle > 0:
            out.fraction_of_oracle = None if final is None else final / oracle
            out.ticks_to_85pct = ticks_to(curve, 0.85 * oracle)
        if isinstance(controller, RuleLearner):
            counts = rule_counts(controller.rules_)
            out.rules_general = counts["general"]
            out.rules_specific = {"type": counts["type"], "module": counts["module"]}
            if phases is not None:
                out.rules_deciding = deciding_rules(controller, phases)
        if result is not None:
            out.controller_ms_per_tick = result.controller_ms_per_tick
            out.sim_ms_per_tick = result.sim_ms_per_tick
            out.cycles_closed = len(result.cycles)
        return out

    def to_dict(self) -> dict:
        """Plain data (JSON-able)."""
        return dataclasses.asdict(self)


def _run_fields(e: Experiment) -> dict:
    return {
        "sim": e.sim,
        "pattern": e.pattern,
        "seed": e.seed,
        "ticks": e.ticks,
        "variant": e.variant,
    }


class RunResult(dict):
    """What `reproduce` and `adapt` return: the run's summary as a dict (as written to
    ``summary.json``: ``result["fraction_after"]``, ``json.dumps(result)``) that also
    holds the trained :attr:`network`, the training :attr:`run` and the :attr:`experiment`
    it ran, e.g. to open the rule inspector or the gait player on the robot of the run."""

    def __init__(self, summary: dict, network: Any, run: Any, experiment: Experiment):
        super().__init__(summary)
        self.network = network
        """The trained `LogicNetwork` (its rules, rule history, modules kept apart)."""
        self.run = run
        """The `TrainResult` of the training run (history, greedy curve, cycles, faults)."""
        self.experiment = experiment
        """The configuration that ran (``result["config"]`` is its ``to_dict()``)."""

    @property
    def summary(self) -> dict:
        """The summary alone, a plain dict."""
        return dict(self)
