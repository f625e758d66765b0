"""Matplotlib figures of learning: learning curves, the paper's Fig. 3-style gait diagram,
filmstrips, when rules appeared, adaptation to a fault, benchmark curves and the figures of
the widgets (`gait_frame`, `training_progress`): every figure of the kit is drawn here; the
runners only save them, the widgets only show them. The widgets' figures are Agg figures
without pyplot (`viz.agg_figure`), so a notebook shows them only inside their widget.
Headless-safe: pyplot is imported only when a figure is made, and the CLI saves with the
Agg backend.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from multiped_lite.files import atomic_write
from multiped_lite.robot import RobotSpec
from multiped_lite.viz import FAULT  # (a fault's switch and its modules: red)

TYPE_COLORS = {"S": "#3373d9", "L": "#e6801f"}


def _axes(ax, figsize):
    import matplotlib.pyplot as plt

    if ax is not None:
        return ax.figure, ax
    fig, ax = plt.subplots(figsize=figsize)
    return fig, ax


def learning_curve(
    results,
    oracle_bl_per_s: float | None = None,
    *,
    labels: Sequence[str] | None = None,
    rule_ticks: dict[str, Sequence[int]] | None = None,
    ax=None,
    title: str | None = None,
):
    """Greedy speed (BL/s) against training ticks, with the oracle and its 85% line.

    `results` is one `TrainResult` or several; `rule_ticks` maps a label (e.g. "general",
    "specific") to the ticks at which such rules were first accepted, drawn as ticks on
    the bottom axis.
    """
    if not isinstance(results, list | tuple):
        results = [results]
    fig, ax = _axes(ax, (7, 3.6))
    for k, res in enumerate(results):
        if not res.greedy:
            continue
        t, v = np.array(res.greedy).T
        label = labels[k] if labels else None
        ax.plot(t, v, lw=1.6 if len(results) == 1 else 1.0, label=label)
    if oracle_bl_per_s is not None:
        ax.axhline(oracle_bl_per_s, color="k", lw=1, ls="--", label="oracle")
        ax.axhline(0.85 * oracle_bl_per_s, color="0.5", lw=0.8, ls=":", label="85% of oracle")
    if rule_ticks:
        lo = ax.get_ylim()[0]
        for (name, ticks), marker in zip(rule_ticks.items(), "|x+", strict=False):
            if len(ticks):
                ax.plot(ticks, np.full(len(ticks), lo), marker, ms=9, ls="", label=f"{name} rules")
    ax.set_xlabel("training tick")
    ax.set_ylabel("greedy speed (body lengths / s)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    if title:
        ax.set_title(title)
    return fig


def gait_diagram(levels: np.ndarray, spec: RobotSpec, *, ax=None, title: str | None = None):
    """Each module's commanded level over ticks (rows: modules, front at the top)."""
    levels = np.asarray(levels)
    ticks, n = levels.shape
    fig, ax = _axes(ax, (7, 0.55 * n + 1.2))
    top = spec.n_levels - 1
    for i, typ in enumerate(spec.pattern):
        base = (n - 1 - i) * 1.6
        y = base + levels[:, i] / max(top, 1)
        ax.step(np.arange(ticks + 1), np.append(y, y[-1]), where="post", color=TYPE_COLORS[typ])
        names = spec.level_names(typ)
        ax.text(-0.3, base + 0.5, f"{i + 1} {typ}", ha="right", va="center", fontsize=9)
        ax.text(ticks + 0.2, base, names[0], fontsize=6, va="center", color="0.4")
        ax.text(ticks + 0.2, base + 1, names[-1], fontsize=6, va="center", color="0.4")
    ax.set_xlim(-0.1, ticks + 1.5)
    ax.set_yticks([])
    ax.set_xlabel("tick")
    ax.set_title(title or "gait: each module's output level")
    for s in ("left", "right", "top"):
        ax.spines[s].set_visible(False)
    return fig


def filmstrip(frames: Sequence[np.ndarray], *, labels: Sequence[str] | None = None, fig=None):
    """Frames side by side (e.g. one learned cycle), optionally labelled."""
    import matplotlib.pyplot as plt

    k = len(frames)
    if fig is None:
        fig = plt.figure(figsize=(2.2 * k, 1.9))
    for j, f in enumerate(frames):
        ax = fig.add_subplot(1, k, j + 1)
        ax.imshow(f)
        ax.set_axis_off()
        if labels:
            ax.set_title(labels[j], fontsize=8)
    return fig


def adaptation_curve(summary: dict, ax=None):
    """An adaptation run (`adapt`'s summary): greedy speed over time, the fault marked, the
    oracles before and after it, and every rule acceptance drawn along the bottom (rules
    naming a faulty module highlighted)."""
    fig, ax = _axes(ax, (8, 3.8))
    at, ticks = summary["at"], summary["ticks"]
    curve = np.array(summary["greedy_curve"], dtype=float).reshape(-1, 2)
    if len(curve):
        ax.plot(curve[:, 0], curve[:, 1], lw=1.6, color="C0", label="greedy speed")
    h, f = summary["oracle_healthy_bl_per_s"], summary["oracle_faulty_bl_per_s"]
    ax.hlines(h, 0, at, color="k", lw=1, ls="--", label="oracle (healthy / faulty)")
    ax.hlines(f, at, ticks, color="k", lw=1, ls="--")
    bar = summary.get("recovery_threshold", 0.85)
    ax.hlines(bar * f, at, ticks, color="0.5", lw=0.8, ls=":", label=f"{bar:.0%} of faulty oracle")
    ax.axvline(at, color="C3", lw=1.2, label=f"fault {summary['fault']}")
    if summary.get("recovery_ticks") is not None:
        ax.axvline(at + summary["recovery_ticks"], color="C2", lw=1, ls="-.", label="recovered")
    apart = summary.get("kept_apart", [])
    label = "kept apart: " + ", ".join(f"module {b['module']}" for b in apart)
    for k, a in enumerate(apart):
        ax.axvline(a["tick"], color="C1", lw=1, ls=":", label=label if k == 0 else None)
    lo = min(0.0, float(np.nanmin(curve[:, 1])) if len(curve) else 0.0)
    ax.set_ylim(lo - 0.02, max(h, f) * 1.15)
    _rule_marks(ax, summary, lo - 0.01)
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


_RULE_STYLES = {
    "general rule": ("|", "0.4", 8),
    "type rule": ("|", "C4", 8),
    "other-module rule": ("x", "C1", 7),
    "fault-module rule": ("v", "C3", 10),
}


def _rule_marks(ax, summary: dict, y: float) -> None:
    """The ticks of the rule acceptances at height `y`, by what the rules name."""
    modules = set(summary.get("fault_modules", []))
    groups: dict[str, list[int]] = {name: [] for name in _RULE_STYLES}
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
    for name, ts in groups.items():
        if ts:
            m, c, s = _RULE_STYLES[name]
            label = f"{name}s accepted"
            if name == "fault-module rule":
                label = "rules naming module " + ", ".join(map(str, sorted(modules)))
            ax.plot(ts, np.full(len(ts), y), m, color=c, ms=s, ls="", label=label)


def _fault_text(faults) -> str:
    return ", ".join(str(f) for f in faults) if faults else "repaired"


def _fault_lines(ax, switches, label: bool) -> None:
    """A vertical line at every fault switch ``(tick, faults)`` of a run (after tick 0)."""
    for k, (t, faults) in enumerate(s for s in switches if s[0] > 0):
        text = f"fault {_fault_text(faults)}" if faults else "repaired"
        ax.axvline(t, color=FAULT, lw=1.1, ls="-" if faults else ":", label=text if label else None)
        if not label and k == 0:
            ax.text(t, ax.get_ylim()[1], " fault", color=FAULT, fontsize=6, va="top")


def gait_frame(
    spec: RobotSpec,
    levels: Sequence[int],
    tick: int,
    *,
    snap=None,
    faults: Sequence = (),
    switches: Sequence[tuple[int, Sequence]] = (),
    n_ticks: int | None = None,
):
    """The gait player's figure at `tick`: the robot (the lite snapshot `snap`, if given),
    the level every module sends and, for a run with fault `switches` ``[(tick, faults)]``,
    a timeline of the run's `n_ticks` with the switches and this tick. The modules of the
    `faults` in force are drawn red (robot) and hatched (levels)."""
    from multiped_lite.faults import parse_faults
    from multiped_lite.viz import COLORS, agg_figure, draw_side, draw_top

    faulty = {f.module - 1 for f in parse_faults(list(faults)) if f.module is not None}
    timeline = bool(switches) and n_ticks is not None
    fig = agg_figure(720, 340 if timeline else 300)
    low = 0.2 if timeline else 0.0
    if snap is not None:
        draw_top(
            fig.add_axes((0.05, 0.45 + low / 2, 0.5, 0.45 - low / 2)), snap, spec, faulty=faulty
        )
        draw_side(fig.add_axes((0.05, 0.08 + low, 0.5, 0.25 - low / 2)), snap, spec, faulty=faulty)
        ax = fig.add_axes((0.63, 0.12 + low, 0.35, 0.75 - low))
    else:
        ax = fig.add_axes((0.1, 0.12 + low, 0.85, 0.75 - low))
    n = spec.n_modules
    bars = ax.bar(
        np.arange(1, n + 1),
        np.asarray(levels) + 0.15,
        bottom=-0.15,
        color=[COLORS[t] for t in spec.pattern],
    )
    for i in sorted(faulty):
        bars[i].set_edgecolor(FAULT)
        bars[i].set_hatch("///")
        bars[i].set_linewidth(1.5)
    ax.set_ylim(-0.3, spec.n_levels - 0.5)
    ax.set_yticks(range(spec.n_levels))
    ax.set_xticks(range(1, n + 1))
    ax.set_xlabel("module" + (" (hatched: faulty)" if faulty else ""), fontsize=7)
    title = f"tick {tick}: level sent per module"
    if faults:
        title += f"\nfault: {_fault_text(faults)}"
    ax.set_title(title, fontsize=8, color=FAULT if faults else "k")
    ax.tick_params(labelsize=6)
    if timeline:
        _timeline(fig.add_axes((0.05, 0.07, 0.93, 0.06)), tick, switches, n_ticks)
    return fig


def _timeline(ax, tick: int, switches, n_ticks: int) -> None:
    """The run's ticks, the spans with a fault shaded, and `tick` marked."""
    edges = [*(t for t, _ in switches), n_ticks]
    for (t0, faults), t1 in zip(switches, edges[1:], strict=True):
        if faults:
            ax.axvspan(t0 + 0.5, t1 + 0.5, color=FAULT, alpha=0.3, lw=0)
    ax.axvline(tick, color="k", lw=1.5)
    ax.set_xlim(0.5, n_ticks + 0.5)
    ax.set_yticks([])
    ax.tick_params(labelsize=6)
    ax.set_title("run (red: faulty robot), this tick in black", fontsize=7, loc="left")


def training_progress(
    spec: RobotSpec,
    *,
    greedy: Sequence[tuple[int, float]],
    forward_m: np.ndarray,
    counts: Sequence[tuple[int, int, int, int]],
    window: int,
    target: float | None = None,
    switches: Sequence[tuple[int, Sequence]] = (),
):
    """The training dashboard's figure: greedy speed, the speed walked over the last
    `window` ticks and the accepted rules ``(tick, general, type, module)`` over the run's
    ticks, with its fault `switches` ``[(tick, faults)]`` as vertical lines."""
    from multiped_lite.viz import agg_figure

    ticks = len(forward_m)
    fig = agg_figure(720, 280)
    ax = fig.add_axes((0.08, 0.17, 0.4, 0.7))
    if len(greedy):
        g = np.array(greedy)
        ax.plot(g[:, 0], g[:, 1], "o-", ms=3, label="greedy")
    if target is not None:
        ax.axhline(target, color="0.4", ls="--", lw=1, label="target")
    if ticks:
        k = max(1, min(window, ticks))
        f = np.concatenate([[0.0], forward_m])
        walked = (f[k:] - f[:-k]) / spec.body_length_m / (k * spec.tick_s)
        ax.plot(np.arange(k, ticks + 1), walked, lw=1, label=f"walked ({k} ticks)")
    _fault_lines(ax, [s for s in switches if s[0] < ticks], label=True)
    ax.set_xlabel("tick", fontsize=7)
    ax.set_ylabel("BL/s", fontsize=7)
    ax.set_title("speed", fontsize=8)
    ax.tick_params(labelsize=6)
    if ticks:
        ax.legend(fontsize=6)
    bx = fig.add_axes((0.58, 0.17, 0.4, 0.7))
    if ticks:
        c = np.array([(0, 0, 0, 0), *counts])
        for col, name in enumerate(("general", "type", "module"), start=1):
            bx.step(c[:, 0], c[:, col], where="post", label=f"{name} rules")
        bx.legend(fontsize=6)
        _fault_lines(bx, [s for s in switches if s[0] < ticks], label=False)
    bx.set_xlabel("tick", fontsize=7)
    bx.set_title("accepted rules", fontsize=8)
    bx.tick_params(labelsize=6)
    return fig


def benchmark_curves(result: dict):
    """A benchmark's result (`run_benchmark`): per robot, each method's median and
    inter-quartile band of the fraction of the oracle against the ticks it used."""
    import matplotlib.pyplot as plt

    keys = sorted({(r["sim"], r["pattern"]) for r in result["runs"]})
    fig, axes = plt.subplots(1, len(keys), figsize=(6 * len(keys), 3.8), squeeze=False)
    for ax, (sim, pattern) in zip(axes[0], keys, strict=True):
        for method in result["methods"]:
            runs = [
                r
                for r in result["runs"]
                if (r["method"], r["sim"], r["pattern"]) == (method, sim, pattern)
            ]
            _band(ax, runs, method)
        ax.axhline(0.85, color="0.5", ls=":", lw=0.8)
        ax.set_xscale("log")
        ax.set_xlabel("simulated ticks used (log)")
        ax.set_ylabel("greedy speed / oracle")
        ax.set_title(f"{pattern} on {sim}")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    return fig


def _band(ax, runs: list[dict], label: str) -> None:
    """The median and inter-quartile band over `runs` of their curves / their oracle."""
    if not runs or not runs[0]["greedy_curve"]:
        return
    t = np.array([p[0] for p in runs[0]["greedy_curve"]])
    o = runs[0]["oracle_bl_per_s"]
    v = np.array(
        [[np.nan if x is None else x / o for _, x in r["greedy_curve"]] for r in runs], dtype=float
    )
    with warnings.catch_warnings():  # ticks before a method's first measurement
        warnings.simplefilter("ignore", RuntimeWarning)
        med = np.nanmedian(v, axis=0)
        lo, hi = np.nanpercentile(v, 25, axis=0), np.nanpercentile(v, 75, axis=0)
    ax.plot(t, med, label=label)
    ax.fill_between(t, lo, hi, alpha=0.2)


def save(fig, path) -> None:
    """Save a figure atomically in the format its suffix names (``.png``, ``.pdf``, ...)
    and close it; a failed save leaves an older file whole."""
    import matplotlib.pyplot as plt

    if not isinstance(path, str | os.PathLike):  # a file object: matplotlib writes to it
        try:
            fig.savefig(path, dpi=110, bbox_inches="tight")
        finally:
            plt.close(fig)
        return
    try:
        path = Path(path)
        fmt = path.suffix[1:].lower()
        formats = fig.canvas.get_supported_filetypes()
        if fmt not in formats:
            raise ValueError(
                f"cannot save a figure as {str(path)!r}: the suffix names no image format, "
                f"use one of {', '.join('.' + f for f in sorted(formats))}"
            )
        with atomic_write(path, "wb") as f:
            fig.savefig(f, format=fmt, dpi=110, bbox_inches="tight")
    finally:
        plt.close(fig)
