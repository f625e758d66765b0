"""MultipedEnv.twin: a new env of the same settings."""

import numpy as np
import pytest

from multiped_lite.config import KIT
from multiped_lite.env import make_env
from multiped_lite.robot import RobotSpec


def test_twin_has_the_settings_and_the_reset_faults():
    spec = RobotSpec(pattern="SLSL")
    env = make_env(
        "lite", spec=spec, render_mode="rgb_array", faults=["reverse:2"], **KIT.env.options()
    )
    env.set_faults(["stuck:3:1"])  # a switch since reset: not a setting
    twin = env.twin()
    assert twin is not env and twin.robot == spec and twin.sim_name == "lite"
    assert twin.options == env.options and twin.options["faults"] == ["reverse:2"]
    assert twin.render_mode == "rgb_array" and twin.render_size == env.render_size
    assert [str(f) for f in twin.faults] == ["reverse:2"]
    a, b = make_env("lite", spec=spec, faults=["reverse:2"]), twin
    for _ in range(8):
        action = np.array([2, 0, 1, 2])
        assert a.step(action)[4]["forward_m"] == b.step(action)[4]["forward_m"]


def test_twin_with_changes():
    env = make_env("lite", **KIT.env.options())
    healthy = env.twin(faults=["reverse:4"], render_mode=None)
    assert healthy.options == {**env.options, "faults": ["reverse:4"]}
    assert env.twin(sim="lite", max_ticks=5).max_ticks == 5
    with pytest.raises(TypeError, match=r"unknown settings \['colour'\]"):
        env.twin(colour="red")
    with pytest.raises(ValueError, match="cycle_rule"):
        env.twin(cycle_rule="sometimes")
