"""The environment is registered with gymnasium on both models."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import multiped_lite
from multiped_lite import RobotSpec, make_env


@pytest.mark.parametrize("sim", ["lite", "bullet"])
def test_gymnasium_make_gives_the_kit_env(sim):
    env = gymnasium.make(multiped_lite.ENV_IDS[sim], spec=RobotSpec(pattern="SLSL"))
    try:
        assert env.unwrapped.sim_name == sim and env.unwrapped.robot.pattern == "SLSL"
        check_env(env.unwrapped, skip_render_check=True)
        obs, _ = env.reset(seed=3)
        same = make_env(sim, spec=RobotSpec(pattern="SLSL"))
        obs2, _ = same.reset(seed=3)
        for a in ([0, 2, 1, 2], [2, 0, 2, 0], [1, 1, 0, 2]):
            o1, r1, *_ = env.step(np.array(a))
            o2, r2, *_ = same.step(np.array(a))
            assert np.array_equal(o1, o2) and r1 == r2  # bitwise the same env
        same.close()
    finally:
        env.close()


def test_make_with_the_module_prefix_and_options():
    env = gymnasium.make("multiped_lite:MultipedLite-v0", cycle_rule="period", max_ticks=2)
    env.reset(seed=0)
    env.step(np.zeros(6, dtype=np.int64))
    *_, truncated, _ = env.step(np.zeros(6, dtype=np.int64))
    assert truncated and env.unwrapped.options["cycle_rule"] == "period"
    env.close()


def test_a_bad_option_through_make_names_it():
    with pytest.raises(ValueError, match="cycle_rule"):
        gymnasium.make("MultipedLite-v0", cycle_rule="sometimes")
