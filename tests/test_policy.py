"""The controller's policy class (input -> output maps) and its speed measurement."""

import numpy as np
import pytest

from multiped_lite import RobotSpec, make_env
from multiped_lite.gaits import gait_table, play
from multiped_lite.policy import TablePolicy, evaluate


@pytest.fixture(scope="module")
def env():
    e = make_env("bullet")
    yield e
    e.close()


def test_from_gait_maps_each_phase_input_to_its_row():
    spec = RobotSpec()
    g = gait_table("walk", spec)  # module 1 (S): 0, 2, 2, 0
    pi = TablePolicy.from_gait(g, 3)
    # before row t module 1 is at g[t-1] and was at g[t-2]
    for t in range(4):
        obs = (g[(t - 1) % 4, 0], g[(t - 2) % 4, 0])
        assert pi.act(obs).tolist() == g[t].tolist()


def test_unused_inputs_lead_into_the_cycle():
    spec = RobotSpec()
    g = gait_table("walk", spec)
    pi = TablePolicy.from_gait(g, 3)
    cycle_states = {(int(g[(t - 1) % 4, 0]), int(g[(t - 2) % 4, 0])) for t in range(4)}
    for now in range(3):
        for prev in range(3):
            state = (now, prev)
            for _ in range(3):  # at most two ticks to reach the cycle
                if state in cycle_states:
                    break
                state = (int(pi.act(state)[0]), state[0])
            assert state in cycle_states


def test_gait_whose_input_cannot_tell_phases_apart_is_rejected():
    spec = RobotSpec()
    with pytest.raises(ValueError, match="repeats"):
        TablePolicy.from_gait(gait_table("sweep-no-lift", spec), 3)


def test_bad_tables():
    with pytest.raises(ValueError, match="shape"):
        TablePolicy(np.zeros((3, 2, 6), dtype=int))
    with pytest.raises(ValueError, match="levels"):
        TablePolicy(np.full((3, 3, 6), 3))
    with pytest.raises(ValueError, match="levels"):
        TablePolicy.from_gait(np.array([[0, 5]]), 3)


def test_closed_loop_speed_matches_open_loop_play(env):
    spec = env.unwrapped.robot
    pi = TablePolicy.from_gait(gait_table("walk", spec), 3)
    speed = evaluate(env, pi)
    assert speed.period == 4 and speed.ticks % 4 == 0 and speed.ticks >= 24
    open_loop = play(env, "walk", 10)
    assert speed.bl_per_s == pytest.approx(open_loop.bl_per_s, rel=0.05)
    stand = TablePolicy(np.zeros((3, 3, 6), dtype=np.int64))
    assert evaluate(env, stand).bl_per_s == pytest.approx(0.0, abs=1e-4)
    assert evaluate(env, stand).period == 1
