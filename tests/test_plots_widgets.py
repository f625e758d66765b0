"""The widgets' figures in plots.py: the gait player's frame and the dashboard's curves."""

import numpy as np

from multiped_lite import plots
from multiped_lite.robot import RobotSpec
from multiped_lite.sim.lite import LiteSimulator


def test_gait_frame_marks_the_faulty_modules_and_the_fault_span():
    spec = RobotSpec()
    snap = LiteSimulator(spec).snapshot()
    fig = plots.gait_frame(
        spec, [0, 1, 2, 1, 0, 1], 30, snap=snap, faults=["reverse:4"],
        switches=[(20, ["reverse:4"]), (40, [])], n_ticks=50,
    )  # fmt: skip
    assert fig.canvas.get_default_filetype() == "png" and not hasattr(fig, "number")  # no pyplot
    top, side, bars, timeline = fig.axes
    hatched = [k for k, p in enumerate(bars.patches) if p.get_hatch()]
    assert hatched == [3]  # module 4
    assert "fault: reverse:4" in bars.get_title()
    red = [line for line in top.lines if line.get_color() == plots.FAULT]
    assert len(red) == 2  # module 4's two limbs
    spans = [p for p in timeline.patches]
    assert len(spans) == 1 and spans[0].get_x() == 20.5  # faulty from tick 21 to 40
    healthy = plots.gait_frame(spec, [0] * 6, 1)
    assert len(healthy.axes) == 1 and not any(p.get_hatch() for p in healthy.axes[0].patches)


def test_training_progress_counts_rules_by_scope_and_marks_switches():
    spec = RobotSpec()
    fig = plots.training_progress(
        spec,
        greedy=[(50, 0.02), (100, 0.05)],
        forward_m=np.linspace(0.0, 1.0, 100),
        counts=[(10, 1, 0, 0), (60, 2, 1, 1), (100, 2, 1, 2)],
        window=50,
        target=0.1,
        switches=[(70, ["reverse:4"]), (150, [])],
    )
    speed, rules = fig.axes
    assert [line.get_label() for line in rules.lines[:3]] == [
        "general rules", "type rules", "module rules",
    ]  # fmt: skip
    assert list(rules.lines[2].get_ydata()) == [0, 0, 1, 2]
    labels = [line.get_label() for line in speed.lines]
    assert "fault reverse:4" in labels and "repaired" not in labels  # (after the last tick)
