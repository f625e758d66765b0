"""Matplotlib figures of learning: learning curves, the paper's Fig. 3-style gait diagram,
filmstrips, and when rules appeared. Headless-safe: pyplot is imported only when a figure
is made, and the CLI saves with the Agg backend.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from multiped_lite.files import atomic_write
from multiped_lite.robot import RobotSpec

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
