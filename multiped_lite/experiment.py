"""The paper's experiment, end to end: `reproduce` trains logic neurons online on one robot
and writes the summary, learning curve, gait diagram, filmstrip, animation and rule table.

Two variants of the learner:

* ``"paper"`` — the literal reading: one output alphabet shared by S and L modules, every
  neuron explores on its own, cycles close when module 1 is back at level 0, the paper's
  divisor. DESIGN.md §3 measured that it learns nothing; it is kept for comparison.
* ``"kit"`` — the deviations that make it learn (each documented in the README):
  type-specific output symbols, exploration shared per module type plus whole-gait variants
  held for several cycles, and a step cycle that is one period of module 1's motion (it
  closes when module 1's (level, previous level) pair is back where the cycle began) with
  the reward S / ticks, so every tick of a steady gait earns that gait's speed.
"""

from __future__ import annotations

import json
import re
import time
from pathlib import Path

import numpy as np

from multiped_lite.files import atomic_write, check_out, write_text
from multiped_lite.limits import check_int, check_seed, check_ticks
from multiped_lite.robot import RobotSpec

VARIANTS: dict[str, dict] = {
    "paper": {
        "env": {"cycle_rule": "start", "reward_divisor": "paper"},
        "net": {"output_symbols": "shared", "exploration": "neuron"},
    },
    "kit": {
        "env": {"cycle_rule": "period", "reward_divisor": "ticks"},
        "net": {"output_symbols": "typed", "exploration": "gait", "separate_on": "mismatch"},
    },
}


ARTEFACTS = (
    "summary.json",
    "learning_curve.png",
    "gait.png",
    "filmstrip.png",
    "walk.gif",
    "rules.md",
    "rules.json",
    "history.npz",
)
"""The files `reproduce` writes to its `out` folder."""


def check_variant(variant) -> str:
    """`variant` if it names one of `VARIANTS`, else a ValueError listing them."""
    if not isinstance(variant, str) or variant not in VARIANTS:
        raise ValueError(f"unknown variant {variant!r}: use one of {', '.join(VARIANTS)}")
    return variant


def make_network(spec: RobotSpec, variant: str = "kit", seed: int = 0, **overrides):
    """A `LogicNetwork` for `spec` configured as `variant` (overrides win)."""
    from multiped_lite.logic.neuron import LogicNetwork

    check_variant(variant)
    params = {**VARIANTS[variant]["net"], **overrides}
    return LogicNetwork(spec.pattern, spec.n_levels, random_state=seed, **params)


def rule_counts(rules) -> dict:
    """Accepted rules by scope: general, per module type and per module."""
    acc = rules.accepted()
    general = [r for r in acc if r.scope == "general"]
    by_type: dict[str, int] = {}
    by_module: dict[str, int] = {}
    for r in acc:
        if r.module is not None:
            by_module[str(r.module)] = by_module.get(str(r.module), 0) + 1
        elif r.module_type is not None:
            by_type[r.module_type] = by_type.get(r.module_type, 0) + 1
    return {
        "general": len(general),
        "type": by_type,
        "module": dict(sorted(by_module.items(), key=lambda kv: int(kv[0]))),
    }


def rules_markdown(rules) -> str:
    """The accepted rules as a markdown table marked general/specific."""
    lines = [
        "| id | scope | rule | estimate r | support (cycles) | p-value | parent | maximal |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rules.accepted():
        p = "" if r.p_value is None else f"{r.p_value:.2g}"
        parent = "" if r.parent is None else f"#{r.parent}"
        lines.append(
            f"| #{r.id} | {r.scope} | `{r.formula}` | {r.estimate:.4g} | {r.support:.1f} | {p} "
            f"| {parent} | {'yes' if r.maximal else ''} |"
        )
    return "\n".join(lines) + "\n"


def reproduce(
    sim: str = "lite",
    pattern: str = "SLSLSL",
    ticks: int = 1500,
    seed: int = 0,
    *,
    variant: str = "kit",
    out: str | Path | None = "out/reproduce",
    eval_every: int = 50,
    animate: bool = True,
    progress: bool | None = None,
    oracle_settings: dict | None = None,
) -> dict:
    """Train on one robot, measure against the oracle, write the artefacts to `out`
    (`ARTEFACTS`; without `animate`, a ``walk.gif`` of an earlier run there is removed)."""
    from multiped_lite.baselines.oracle import oracle
    from multiped_lite.env import check_simulator, make_env
    from multiped_lite.policy import evaluate
    from multiped_lite.train import train

    check_simulator(sim)
    spec = RobotSpec(pattern=pattern)
    check_variant(variant)
    check_ticks(ticks, spec.n_modules)
    check_seed(seed)
    check_int(eval_every, "eval_every", 0)
    if out is not None:
        out = check_out(out, ARTEFACTS)
        if animate:
            from multiped_lite.animation import check_gif_path

            check_gif_path(out / "walk.gif")
    t0 = time.perf_counter()
    best = oracle(sim, spec, **(oracle_settings or {}))
    env_opts = VARIANTS[variant]["env"]
    env = make_env(sim, spec=spec, **env_opts)
    net = make_network(spec, variant, seed)
    res = train(env, net, ticks, seed=seed, eval_every=eval_every, progress=progress)
    eval_env = make_env(sim, spec=spec, **env_opts)
    final = evaluate(eval_env, net.greedy_action)
    frac = final.bl_per_s / best.bl_per_s if best.bl_per_s > 0 else None
    reached = res.ticks_to(0.85 * best.bl_per_s) if best.bl_per_s > 0 else None
    counts = rule_counts(net.rules_)
    summary = {
        "sim": sim,
        "pattern": spec.pattern,
        "seed": seed,
        "ticks": ticks,
        "variant": variant,
        "oracle_bl_per_s": best.bl_per_s,
        "oracle_gait": best.gait,
        "final_bl_per_s": final.bl_per_s,
        "fraction_of_oracle": frac,
        "ticks_to_85pct": reached,
        "rules_general": counts["general"],
        "rules_specific": {"type": counts["type"], "module": counts["module"]},
        "controller_ms_per_tick": res.controller_ms_per_tick,
        "sim_ms_per_tick": res.sim_ms_per_tick,
        "walked_bl_per_s_last_200": res.walked_bl_per_s(200),
        "cycles_closed": len(res.cycles),
        "greedy_curve": res.greedy,
        "wall_s": None,
    }
    if out is not None:
        _write_artefacts(out, summary, res, net, best, spec, sim, env_opts, final.period, animate)
    summary["wall_s"] = time.perf_counter() - t0
    if out is not None:
        write_text(out / "summary.json", json.dumps(summary, indent=2) + "\n")
    env.close()
    eval_env.close()
    return summary


def _write_artefacts(
    out: Path, summary, res, net, best, spec, sim, env_opts, period, animate
) -> None:
    from multiped_lite import plots
    from multiped_lite.env import make_env
    from multiped_lite.policy import rollout

    narrow = re.compile(r"(^|[\s(,])i=\d|type\(i\)")  # a neuron or type predicate
    general = [t for f, t in res.rules_first_seen.items() if not narrow.search(f)]
    specific = [t for f, t in res.rules_first_seen.items() if narrow.search(f)]
    fig = plots.learning_curve(
        res,
        best.bl_per_s,
        labels=[f"SPI ({summary['variant']})"],
        rule_ticks={"general": general, "specific": specific},
        title=f"{spec.pattern} on {sim}, seed {summary['seed']}",
    )
    plots.save(fig, out / "learning_curve.png")
    renv = make_env(sim, spec=spec, render_mode="rgb_array", **env_opts)
    period = max(1, period)
    show = 12 + 3 * period  # warm-up, then three learned cycles
    levels, _, frames = rollout(renv, net.greedy_action, show, record=True)
    fig = plots.gait_diagram(levels[-3 * period :], spec, title="learned gait (greedy), 3 cycles")
    plots.save(fig, out / "gait.png")
    names = [f"tick {k + 1}" for k in range(period)]
    fig = plots.filmstrip(frames[-period:], labels=names)
    plots.save(fig, out / "filmstrip.png")
    if animate:
        from multiped_lite.animation import save_gif

        save_gif(frames, out / "walk.gif", fps=1.0 / spec.tick_s)
    elif (out / "walk.gif").is_file():  # an earlier run's: not of this one
        (out / "walk.gif").unlink()
    renv.close()
    write_text(out / "rules.md", rules_markdown(net.rules_))
    write_text(out / "rules.json", json.dumps(net.rules_.to_records(), indent=1) + "\n")
    with atomic_write(out / "history.npz", "wb") as f:
        np.savez(
            f,
            obs=res.obs,
            actions=res.actions,
            progress_m=res.progress_m,
            forward_m=res.forward_m,
            greedy=np.array(res.greedy, dtype=float).reshape(-1, 2),
        )
