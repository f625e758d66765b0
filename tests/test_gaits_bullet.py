"""Hand-written gaits on the PyBullet reference model (the walking mechanism of DESIGN §1)."""

import math

import numpy as np
import pytest

from multiped_lite import RobotSpec, make_env
from multiped_lite.gaits import GAITS, Gait, gait_table, get_gait, play


@pytest.fixture(scope="module")
def env():
    e = make_env("bullet")
    yield e
    e.close()


@pytest.fixture(scope="module")
def runs(env):
    return {name: play(env, name, 10, seed=0) for name in GAITS}


def test_walk_moves_forward(runs):
    assert runs["walk"].bl_per_cycle >= 0.05


@pytest.mark.parametrize("name", ["sweep-no-lift", "stand"])
def test_no_lift_no_motion(runs, name):
    assert abs(runs[name].bl_per_cycle) < 0.01


def test_reversed_walks_backward(runs):
    assert runs["reversed"].bl_per_cycle < -0.03


def test_walk_keeps_its_heading_for_20_cycles(env):
    run = play(env, "walk", 20, seed=0)
    assert abs(run.yaw_deg) < 2.0
    assert run.bl_per_cycle >= 0.05


def test_summary_fields(runs):
    s = runs["walk"].summary()
    assert set(s) >= {"cycles", "ticks", "forward_m", "body_length_m", "bl_per_cycle", "bl_per_s"}
    assert s["ticks"] == 40 and s["cycles"] == 10
    seconds = s["ticks"] * RobotSpec().tick_s
    assert s["bl_per_s"] == pytest.approx(s["forward_m"] / s["body_length_m"] / seconds)
    assert s["bl_per_cycle"] == pytest.approx(s["forward_m"] / s["body_length_m"] / 10)


def test_walk_generalizes_to_any_pattern():
    spec = RobotSpec(pattern="SSLLS")
    t = gait_table("walk", spec)
    g = get_gait("walk")
    assert t.shape == (4, 5)
    assert t[:, 0].tolist() == [round(v * 2) for v in g.s]
    assert t[:, 2].tolist() == [round(v * 2) for v in g.l]
    assert (t[:, [0, 1, 4]] == t[:, [0, 0, 0]]).all() and (t[:, 2] == t[:, 3]).all()
    t5 = gait_table("walk", RobotSpec(n_levels=5))
    assert t5.max() == 4 and t5.min() == 0


@pytest.mark.parametrize(
    "pattern, forward",
    [("SL", None), ("SLSLSLSLSLSL", True), ("SSLLSSLL", True), ("SL" * 12, True)],
)
def test_other_robots_build_step_and_walk(pattern, forward):
    spec = RobotSpec(pattern=pattern)
    env = make_env("bullet", spec=spec)
    run = play(env, "walk", 4, seed=0)
    env.close()
    assert run.ticks == 16
    vals = [run.forward_m, run.yaw_deg, run.bl_per_cycle, run.bl_per_s]
    assert all(math.isfinite(v) for v in vals)
    assert abs(run.forward_m) < 0.2 * run.cycles, "no explosion: at most 0.2 m per cycle"
    if forward:
        assert run.bl_per_cycle > 0.02
        assert abs(run.yaw_deg) < 1.0


def test_play_rejects_bad_tables(env):
    with pytest.raises(ValueError, match="shape"):
        play(env, np.zeros((4, 5), dtype=int), 1)
    with pytest.raises(ValueError, match="cycles"):
        play(env, "walk", 0)
    with pytest.raises(ValueError, match="unknown gait"):
        play(env, "moonwalk", 1)
    with pytest.raises(ValueError, match="outside"):
        Gait("bad", s=(0, 2), l=(0, 0))
    with pytest.raises(ValueError, match="same"):
        Gait("bad", s=(0, 1), l=(0,))
