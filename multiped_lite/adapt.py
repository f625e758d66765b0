"""Adaptation in real work: the robot breaks during a run and the network keeps learning.

`adapt` trains logic neurons online on a healthy robot; after tick `at` a fault (e.g.
``"reverse:4"``, module 4's motor reversed; see `multiped_lite.faults`) switches on in
the training robot and in the greedy-evaluation robot, and training simply continues.
It measures:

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
  following their commands (``LogicNetwork(separate_on="mismatch")``), with the tick;
* the rules accepted after the fault (``rules_after_fault``): per module named by the
  premise (``i=j``), per type (``type(i)=T``) and general; ``specific_rules_for_fault_module``
  (premise names a faulty module) and ``specific_rules_elsewhere`` (names another module).

`run_method` runs the same protocol for the baselines: Q-learning simply continues
across the fault; the evolution strategy either continues from its last population on the
faulty robot (``"evolution"``) or starts again from random tables (``"evolution-restart"``);
every simulated tick counts as in `multiped_lite.benchmark`.
"""

from __future__ import annotations

import json
import math
import numbers
import re
import time
from pathlib import Path

import numpy as np

from multiped_lite.faults import FaultsLike, check_faults
from multiped_lite.limits import check_int, check_seed, check_ticks
from multiped_lite.robot import RobotSpec
from multiped_lite.train import ticks_to

THRESHOLD = 0.85
METHODS = ("spi", "q-independent", "q-joint", "evolution", "evolution-restart")
ARTEFACTS = ("summary.json", "rules.md", "adaptation.png")
"""The files `adapt` writes to its `out` folder."""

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


def _oracles(sim, spec, faults, healthy, faulty, settings):
    from multiped_lite.baselines.oracle import oracle

    if healthy is None:
        healthy = oracle(sim, spec, **settings).bl_per_s
    if faulty is None:
        faulty = oracle(sim, spec, faults=faults, **settings).bl_per_s
    return float(healthy), float(faulty)


def adapt(
    sim: str = "lite",
    pattern: str = "SLSLSL",
    fault: FaultsLike = "reverse:4",
    at: int = 1500,
    ticks: int = 3000,
    seed: int = 0,
    *,
    variant: str = "kit",
    out: str | Path | None = "out/adapt",
    eval_every: int = 50,
    healthy_bl_per_s: float | None = None,
    faulty_bl_per_s: float | None = None,
    progress: bool | None = None,
    checkpoint_path=None,
    checkpoint_every: int | None = None,
    oracle_settings: dict | None = None,
    net_overrides: dict | None = None,
) -> dict:
    """Learn on a healthy robot, break it after tick `at`, keep learning to `ticks`.

    The oracle speeds (healthy and faulty robot) come from `multiped_lite.baselines.oracle`
    (cached) unless given as `healthy_bl_per_s` / `faulty_bl_per_s`. `net_overrides`:
    `LogicNetwork` parameters changed from the variant's. Writes ``summary.json``
    and ``adaptation.png`` (plus ``rules.md``) to `out` unless it is None.
    """
    from multiped_lite import plots
    from multiped_lite.env import check_simulator, make_env
    from multiped_lite.experiment import VARIANTS, check_variant, make_network, rules_markdown
    from multiped_lite.files import check_out, check_target, write_text
    from multiped_lite.train import train

    check_simulator(sim)
    check_variant(variant)
    spec = RobotSpec(pattern=pattern)
    faults = [str(f) for f in check_faults(fault, spec)]
    if not faults:
        raise ValueError(f"fault={fault!r}: adapt needs at least one fault, e.g. 'reverse:4'")
    check_timing(at, ticks, spec.n_modules)
    check_seed(seed)
    check_int(eval_every, "eval_every", 1)
    for name, v in (("healthy_bl_per_s", healthy_bl_per_s), ("faulty_bl_per_s", faulty_bl_per_s)):
        if v is not None and not _finite(v):
            raise ValueError(f"{name}={v!r} must be a finite number (BL/s) or None")
    for name, v in (("oracle_settings", oracle_settings), ("net_overrides", net_overrides)):
        if v is not None and not isinstance(v, dict):
            raise TypeError(f"{name}={v!r} must be a dict or None")
    check_int(checkpoint_every, "checkpoint_every", 1, none_ok=True)
    if checkpoint_every is not None:  # (train checks it too, but after the oracles' search)
        if checkpoint_path is None:
            raise ValueError(f"checkpoint_every={checkpoint_every} needs a checkpoint_path")
        check_target(checkpoint_path, "checkpoint_path")
    if out is not None:
        out = check_out(out, ARTEFACTS)
    t0 = time.perf_counter()
    healthy, faulty = _oracles(
        sim, spec, faults, healthy_bl_per_s, faulty_bl_per_s, oracle_settings or {}
    )
    env = make_env(sim, spec=spec, **VARIANTS[variant]["env"])
    net = make_network(spec, variant, seed, **(net_overrides or {}))
    res = train(
        env,
        net,
        ticks,
        seed=seed,
        eval_every=eval_every,
        progress=progress,
        faults_at={at: faults},
        checkpoint_path=checkpoint_path,
        checkpoint_every=checkpoint_every,
    )
    env.close()
    modules = sorted({f.module for f in check_faults(faults, spec) if f.module is not None})
    summary = {
        "sim": sim,
        "pattern": spec.pattern,
        "seed": seed,
        "ticks": ticks,
        "variant": variant,
        "net_overrides": net_overrides or {},
        "fault": ",".join(faults),
        "faults": faults,
        "fault_modules": modules,
        "at": at,
        "oracle_healthy_bl_per_s": healthy,
        "oracle_faulty_bl_per_s": faulty,
    }
    summary.update(recovery_metrics(res.greedy, at, healthy, faulty))
    summary.update(fault_rules(net.rule_spans_, at, modules))
    summary["kept_apart"] = kept_apart(net)
    summary.update(
        {
            "rule_acceptances": rule_acceptances(net.rule_spans_),
            "controller_ms_per_tick": res.controller_ms_per_tick,
            "greedy_curve": res.greedy,
            "wall_s": time.perf_counter() - t0,
        }
    )
    if out is not None:
        write_text(out / "summary.json", json.dumps(summary, indent=2) + "\n")
        write_text(out / "rules.md", rules_markdown(net.rules_))
        plots.save(plot_adaptation(summary), out / "adaptation.png")
    return summary


def plot_adaptation(summary: dict, ax=None):
    """Greedy speed over time, the fault marked, the oracles before and after it, and every
    rule acceptance drawn along the bottom (rules naming a faulty module highlighted)."""
    import matplotlib.pyplot as plt

    if ax is None:
        fig, ax = plt.subplots(figsize=(8, 3.8))
    else:
        fig = ax.figure
    at, ticks = summary["at"], summary["ticks"]
    curve = np.array(summary["greedy_curve"], dtype=float).reshape(-1, 2)
    if len(curve):
        ax.plot(curve[:, 0], curve[:, 1], lw=1.6, color="C0", label="greedy speed")
    h, f = summary["oracle_healthy_bl_per_s"], summary["oracle_faulty_bl_per_s"]
    ax.hlines(h, 0, at, color="k", lw=1, ls="--", label="oracle (healthy / faulty)")
    ax.hlines(f, at, ticks, color="k", lw=1, ls="--")
    ax.hlines(THRESHOLD * f, at, ticks, color="0.5", lw=0.8, ls=":", label="85% of faulty oracle")
    ax.axvline(at, color="C3", lw=1.2, label=f"fault {summary['fault']}")
    if summary.get("recovery_ticks") is not None:
        ax.axvline(at + summary["recovery_ticks"], color="C2", lw=1, ls="-.", label="recovered")
    for k, a in enumerate(summary.get("kept_apart", [])):
        label = "kept apart: " + ", ".join(f"module {b['module']}" for b in summary["kept_apart"])
        ax.axvline(a["tick"], color="C1", lw=1, ls=":", label=label if k == 0 else None)
    lo = min(0.0, float(np.nanmin(curve[:, 1])) if len(curve) else 0.0)
    ax.set_ylim(lo - 0.02, max(h, f) * 1.15)
    modules = set(summary.get("fault_modules", []))
    groups = {"general rule": [], "type rule": [], "other-module rule": [], "fault-module rule": []}
    for a in summary.get("rule_acceptances", []):
        if a["tick"] < 0:
            continue
        if a["module"] in modules:
            groups["fault-module rule"].append(a["tick"])
        elif a["module"] is not None:
            groups["other-module rule"].append(a["tick"])
        elif a["type"] is not None:
            groups["type rule"].append(a["tick"])
        else:
            groups["general rule"].append(a["tick"])
    y = lo - 0.01
    styles = {
        "general rule": ("|", "0.4", 8),
        "type rule": ("|", "C4", 8),
        "other-module rule": ("x", "C1", 7),
        "fault-module rule": ("v", "C3", 10),
    }
    for name, ts in groups.items():
        if ts:
            m, c, s = styles[name]
            label = f"{name}s accepted"
            if name == "fault-module rule":
                label = "rules naming module " + ", ".join(map(str, sorted(modules)))
            ax.plot(ts, np.full(len(ts), y), m, color=c, ms=s, ls="", label=label)
    ax.set_xlim(0, ticks)
    ax.set_xlabel("training tick")
    ax.set_ylabel("greedy speed (body lengths / s)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=4)
    ax.set_title(
        f"{summary['pattern']} on {summary['sim']}, seed {summary['seed']}: "
        f"fault {summary['fault']} after tick {at}"
    )
    return fig


# --- the same protocol for the baselines --------------------------------------------------
def _marks(start: int, end: int, every: int) -> list[int]:
    return list(range(start + every, end + 1, every)) or [end]


def run_method(
    method: str,
    sim: str,
    pattern: str,
    fault: FaultsLike,
    at: int,
    ticks: int,
    seed: int,
    eval_every: int = 50,
    net_overrides: dict | None = None,
) -> dict:
    """One seeded run of `method` with the fault after `at` of `ticks` simulated ticks.

    `net_overrides`: SPI's `LogicNetwork` parameters changed from the kit's.
    Returns the greedy-speed curve [(ticks used, BL/s)] (for the evolution strategy the best
    speed found so far *on the robot of that time*), the rules' counts for SPI, and timing.
    """
    from multiped_lite.env import check_simulator, make_env
    from multiped_lite.experiment import VARIANTS, make_network
    from multiped_lite.train import train

    if not isinstance(method, str) or method not in METHODS:
        raise ValueError(f"unknown method {method!r}: use one of {', '.join(METHODS)}")
    check_simulator(sim)
    spec = RobotSpec(pattern=pattern)
    faults = [str(f) for f in check_faults(fault, spec)]
    check_timing(at, ticks, spec.n_modules)
    check_seed(seed)
    check_int(eval_every, "eval_every", 1)
    row = {"method": method, "sim": sim, "pattern": pattern, "fault": ",".join(faults)}
    row.update({"at": at, "ticks": ticks, "seed": seed})
    t0 = time.perf_counter()
    schedule = {at: faults}
    if method == "spi":
        env = make_env(sim, spec=spec, **VARIANTS["kit"]["env"])
        net = make_network(spec, "kit", seed, **(net_overrides or {}))
        res = train(env, net, ticks, seed=seed, eval_every=eval_every, faults_at=schedule)
        modules = sorted({f.module for f in check_faults(faults, spec) if f.module is not None})
        row.update(fault_rules(net.rule_spans_, at, modules))
        row["kept_apart"] = kept_apart(net)
        row["curve"] = res.greedy
    elif method.startswith("q-"):
        from multiped_lite.baselines.qlearning import QLearning

        env = make_env(sim, spec=spec)
        q = QLearning(pattern, spec.n_levels, mode=method[2:], random_state=seed)
        res = train(env, q, ticks, seed=seed, eval_every=eval_every, faults_at=schedule)
        row["curve"] = res.greedy
    else:  # "evolution", "evolution-restart"
        from multiped_lite.baselines.evolution import evolve
        from multiped_lite.benchmark import _curve_at

        env = make_env(sim, spec=spec)
        first = evolve(env, at, seed=seed)
        curve = _curve_at(first.curve, _marks(0, at, eval_every))
        env.close()
        env = make_env(sim, spec=spec, faults=faults)
        parents = first.parents if method == "evolution" else None
        second = evolve(env, ticks - at, seed=seed + 1_000_003, parents=parents)
        curve += [
            (at + t, v) for t, v in _curve_at(second.curve, _marks(0, ticks - at, eval_every))
        ]
        row["curve"] = curve
    env.close()
    row["curve"] = [(int(t), None if v is None else float(v)) for t, v in row["curve"]]
    row["wall_s"] = time.perf_counter() - t0
    return row
