"""Drawing the lite model with matplotlib: a top view and a schematic side view.

The top view is the plane the lite model simulates: the row of modules, S limbs (blue)
and L limbs (orange), a dot on every limb tip that carries weight (its size grows with
the load). The side view is the kinematic third dimension: the depth of every support
point below the body, the ground line the body rests on (pitched when it must) and which
points are loaded.

matplotlib is imported only when a function here runs, and only its Agg canvas (no
pyplot, no display): drawing works headless and importing the package stays cheap. The
lite model renders through `render_lite`; what is drawn is its `LiteSnapshot`
(`multiped_lite.sim.base`), so this module needs nothing from the model itself.

>>> from multiped_lite.robot import RobotSpec
>>> from multiped_lite.sim.lite import LiteSimulator
>>> frame = render_lite(LiteSimulator(RobotSpec()).snapshot(), RobotSpec(), 160, 120)
>>> frame.shape, frame.dtype.name
((120, 160, 3), 'uint8')
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from collections.abc import Collection

    from multiped_lite.robot import RobotSpec
    from multiped_lite.sim.base import LiteSnapshot

COLORS = {"body": "#b9bcc4", "S": "#3373d9", "L": "#e68026", "belly": "#7a7d85"}
LOADED = "#1a9e3a"  # loaded tips and points
FAULT = "#d62728"  # the limbs of a faulty module


def agg_figure(width: int, height: int, dpi: int = 100):
    """A matplotlib Figure of `width` x `height` pixels on the Agg canvas (no pyplot: a
    notebook does not show it by itself, nothing is kept open)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


def draw_top(
    ax,
    snap: LiteSnapshot,
    spec: RobotSpec,
    *,
    span_m: float | None = None,
    faulty: Collection[int] = (),
) -> None:
    """Top view of the robot (world frame, metres) on a matplotlib Axes; the limbs of the
    modules in `faulty` (0-based) are drawn red and dashed."""
    from matplotlib.patches import Polygon

    ax.add_patch(Polygon(snap.body_corners, closed=True, fc=COLORS["body"], ec="k", lw=0.8))
    n = spec.n_modules
    loads = snap.point_load[:n]
    scale = max(float(loads.max()), 1e-9)
    for i, t in enumerate(spec.pattern):
        for k in (0, 1):
            j = 2 * i + k
            (hx, hy), (tx, ty) = snap.hips_xy[j], snap.tips_xy[j]
            color, ls = (FAULT, (0, (2, 1))) if i in faulty else (COLORS[t], "-")
            ax.plot([hx, tx], [hy, ty], color=color, ls=ls, lw=2.5, solid_capstyle="round")
            if loads[i] > 1e-6:
                ax.plot(tx, ty, "o", color=LOADED, ms=3 + 5 * loads[i] / scale)
    p = snap.pose
    span = span_m or max(0.5, 1.4 * spec.body_length_m)
    ax.set_xlim(p.x - span / 2, p.x + span / 2)
    ax.set_ylim(p.y - span * 0.32, p.y + span * 0.32)
    ax.set_aspect("equal", adjustable="box")
    ax.axhline(0.0, color="0.85", lw=0.5, zorder=0)
    ax.set_title(f"top view  x = {p.x:+.3f} m  yaw = {np.degrees(p.yaw):+.1f} deg", fontsize=7)
    ax.tick_params(labelsize=6)


def draw_side(ax, snap: LiteSnapshot, spec: RobotSpec, *, faulty: Collection[int] = ()) -> None:
    """Schematic side view (body frame): support points, the ground line, loaded points;
    the support points of the modules in `faulty` (0-based) in red."""
    z = snap.pose.z
    hl, hh = spec.body_length_m / 2, spec.module_height_m / 2
    ax.fill_between([-hl, hl], [z - hh] * 2, [z + hh] * 2, color=COLORS["body"], ec="k", lw=0.8)
    # the ground line in the body frame, drawn with the body centre at height z
    g1 = -np.tan(snap.pitch)
    xs = np.array([-hl * 1.3, hl * 1.3])
    ax.plot(xs, g1 * xs, color="0.3", lw=1)
    n = spec.n_modules
    for k, (x, d, kind, load) in enumerate(
        zip(snap.point_x, snap.point_depth, snap.point_kind, snap.point_load, strict=True)
    ):
        if kind == "belly":
            continue
        color = FAULT if k < n and k in faulty else COLORS[kind]
        ax.plot([x, x], [z, z - d], color=color, lw=2.5, solid_capstyle="round")
        if load > 1e-6:
            ax.plot(x, z - d, "o", color=LOADED, ms=5)
    for x, d, kind, load in zip(
        snap.point_x, snap.point_depth, snap.point_kind, snap.point_load, strict=True
    ):
        if kind == "belly" and load > 1e-6:
            ax.plot(x, z - d, "s", color=LOADED, ms=4)
    ax.set_xlim(-hl * 1.3, hl * 1.3)
    ax.set_ylim(-0.02, max(0.14, z + 0.05))
    ax.set_title(f"side view  z = {z * 100:.1f} cm  (green: loaded)", fontsize=7)
    ax.tick_params(labelsize=6)


def render_lite(snap: LiteSnapshot, spec: RobotSpec, width: int = 320, height: int = 240):
    """An RGB frame (height, width, 3) uint8: the top view above the side view."""
    fig = agg_figure(width, height)
    top = fig.add_axes((0.08, 0.40, 0.9, 0.53))
    side = fig.add_axes((0.08, 0.07, 0.9, 0.22))
    draw_top(top, snap, spec)
    top.tick_params(labelbottom=False)  # the side view's title sits below
    draw_side(side, snap, spec)
    fig.canvas.draw()
    rgba = np.asarray(fig.canvas.buffer_rgba())
    return rgba[:height, :width, :3].copy()


def plot_lite(sim, *, figsize: tuple[float, float] = (7.0, 4.5)):
    """A matplotlib Figure (top and side views) of a `LiteSimulator`, for notebooks."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize)
    top = fig.add_subplot(2, 1, 1)
    side = fig.add_subplot(2, 1, 2)
    snap = sim.snapshot()
    draw_top(top, snap, sim.spec)
    draw_side(side, snap, sim.spec)
    fig.tight_layout()
    return fig
