"""The paper's experiment, end to end: `reproduce` trains logic neurons online on one robot
and writes the summary, learning curve, gait diagram, filmstrip, animation and rule table.

What it runs is one :class:`~multiped_lite.config.Experiment` (a preset, ``KIT``: the
deviations from the paper that make it learn, or ``PAPER``: the literal reading, kept for
comparison, with fields changed by ``.replace``; see `multiped_lite.config`). The summary
saves it (``"config"``): ``reproduce(read_config("out/reproduce/summary.json"))`` runs the
same run again.

>>> from multiped_lite.config import PAPER
>>> run = PAPER.replace(pattern="SL", ticks=40)
>>> r = reproduce(run, out=None, oracle_settings={"max_period": 2})
>>> r["variant"], r["ticks"], r.run.ticks, r.network.pattern
('paper', 40, 40, 'SL')
"""

from __future__ import annotations

import re
import time
from pathlib import Path

import numpy as np

from multiped_lite.config import KIT, Experiment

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

__all__ = ["ARTEFACTS", "reproduce"]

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

_NARROW = re.compile(r"(^|[\s(,])i=\d|type\(i\)")  # a neuron or type predicate


def reproduce(
    config: Experiment = KIT,
    *,
    out: str | Path | None = "out/reproduce",
    animate: bool = True,
    progress: bool | None = None,
    oracle_settings: dict | None = None,
) -> RunResult:
    """Train the run `config` (default :data:`~multiped_lite.config.KIT`: lite, SLSLSL,
    1500 ticks, seed 0, greedy checks every 50 ticks), measure it against the oracle and
    write the artefacts to `out` (`ARTEFACTS`; without `animate`, a ``walk.gif`` of an
    earlier run there is removed; ``out=None``: no files).

    Returns a `RunResult`: the summary (read it as a dict), the network, the `TrainResult`
    and the experiment. `oracle_settings`: of `multiped_lite.baselines.oracle.oracle`.
    """
    from multiped_lite.baselines.oracle import oracle

    exp = check_experiment(config)
    files = Artefacts(out, ARTEFACTS)
    if files and animate:
        from multiped_lite.animation import check_gif_path

        check_gif_path(files.folder / "walk.gif")
    t0 = time.perf_counter()
    faults = final_faults(exp)
    best = oracle(exp.sim, exp.spec, faults=faults or None, **(oracle_settings or {}))
    net, res = train_run(exp, progress=progress)
    eval_env = env_of(exp, faults)
    final, phases = greedy_speed(eval_env, net)
    eval_env.close()
    summary = Summary.of(
        exp,
        res.greedy,
        oracle=best.bl_per_s,
        final=final.bl_per_s,
        controller=net,
        result=res,
        phases=phases,
    ).to_dict()
    summary["oracle_gait"] = best.gait
    summary["walked_bl_per_s_last_200"] = res.walked_bl_per_s(200)
    if files:
        _write(files, exp, summary, res, net, max(1, final.period), animate)
    summary["wall_s"] = time.perf_counter() - t0
    files.json("summary.json", summary)
    return RunResult(summary, net, res, exp)


def _write(files: Artefacts, exp: Experiment, summary: dict, res, net, period, animate) -> None:
    """Every artefact but the summary: pictures, animation, rules, history."""
    from multiped_lite import plots
    from multiped_lite.policy import rollout

    first = res.rules_first_seen.items()
    fig = plots.learning_curve(
        res,
        summary["oracle_bl_per_s"],
        labels=[f"SPI ({exp.variant})"],
        rule_ticks={
            "general": [t for f, t in first if not _NARROW.search(f)],
            "specific": [t for f, t in first if _NARROW.search(f)],
        },
        title=f"{exp.pattern} on {exp.sim}, seed {exp.seed}",
    )
    files.figure("learning_curve.png", fig)
    renv = env_of(exp, final_faults(exp), render_mode="rgb_array")
    levels, _, frames = rollout(renv, net.greedy_action, 12 + 3 * period, record=True)
    renv.close()  # (warm-up, then three learned cycles)
    title = "learned gait (greedy), 3 cycles"
    files.figure("gait.png", plots.gait_diagram(levels[-3 * period :], exp.spec, title=title))
    names = [f"tick {k + 1}" for k in range(period)]
    files.figure("filmstrip.png", plots.filmstrip(frames[-period:], labels=names))
    if animate:
        from multiped_lite.animation import save_gif

        save_gif(frames, files.folder / "walk.gif", fps=1.0 / exp.spec.tick_s)
    else:
        files.remove("walk.gif")  # an earlier run's: not of this one
    files.rules(net.rules_)
    greedy = np.array(res.greedy, dtype=float).reshape(-1, 2)
    files.arrays(
        "history.npz",
        obs=res.obs,
        actions=res.actions,
        progress_m=res.progress_m,
        forward_m=res.forward_m,
        greedy=greedy,
    )
