"""The environment on the PyBullet reference model: API, encoding, determinism, bad input."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from multiped_lite import RobotSpec, make_env

TRACE_SCRIPT = """
import json, sys
import numpy as np
from multiped_lite import make_env
env = make_env("bullet")
rng = np.random.default_rng(7)
obs, info = env.reset(seed=3)
out = [obs.tolist(), info["forward_m"].hex()]
for _ in range(30):
    obs, r, term, trunc, info = env.step(rng.integers(0, 3, size=6))
    out.append([obs.tolist(), r.hex(), info["forward_m"].hex(), info["yaw_deg"].hex(),
                info["levels"].tolist(), info["cycle"] and info["cycle"]["r"].hex()])
print(json.dumps(out))
"""


@pytest.fixture(scope="module")
def env():
    e = make_env("bullet")
    yield e
    e.close()


def _trace() -> list:
    res = subprocess.run(
        [sys.executable, "-c", TRACE_SCRIPT], capture_output=True, text=True, check=True
    )
    return json.loads(res.stdout)


def test_check_env(env):
    check_env(env.unwrapped, skip_render_check=True)


def test_spaces_and_spec(env):
    assert env.unwrapped.robot == RobotSpec()
    assert env.action_space.nvec.tolist() == [3] * 6
    assert env.observation_space.nvec.tolist() == [3, 3]


def test_observation_is_module_1_level_now_and_before(env):
    obs, info = env.reset(seed=0)
    assert obs.tolist() == [0, 0]
    assert info["cycle"] is None and info["tick"] == 0
    obs, *_ = env.step(np.array([2, 0, 2, 0, 2, 0]))
    assert obs.tolist() == [2, 0]
    obs, *_ = env.step(np.array([1, 0, 1, 0, 1, 0]))
    assert obs.tolist() == [1, 2]
    obs, *_, info = env.step(np.array([0, 0, 0, 0, 0, 0]))
    assert obs.tolist() == [0, 1]
    assert info["cycle"]["first_tick"] == 1 and info["cycle"]["last_tick"] == 3


def test_info_carries_progress_and_the_closed_cycle(env):
    env.reset(seed=0)
    walk = [[0, 2] * 3, [2, 2] * 3, [2, 0] * 3, [0, 0] * 3]
    total, cycles = 0.0, []
    for k in range(12):
        _, r, term, trunc, info = env.step(np.array(walk[k % 4]))
        total += r
        assert not term and not trunc
        assert r == pytest.approx(info["progress_m"])
        if info["cycle"]:
            cycles.append(info["cycle"])
    assert total == pytest.approx(info["forward_m"])
    assert info["forward_m"] > 0.1
    assert abs(info["yaw_deg"]) < 0.5
    # the walk's push tick holds module 1 at its start: an empty step, then a 3-tick cycle
    assert [(c["first_tick"], c["last_tick"]) for c in cycles[:2]] == [(1, 1), (2, 4)]
    assert cycles[0]["r"] == 0.0 and cycles[0]["empty"]
    push = cycles[0]["distance_m"]
    assert push > 0.03, "the push tick carries the forward motion"


def test_same_seed_same_run_bitwise_within_and_across_processes():
    here = []
    env = make_env("bullet")
    for _ in range(2):
        rng = np.random.default_rng(7)
        obs, info = env.reset(seed=3)
        out = [obs.tolist(), info["forward_m"].hex()]
        for _ in range(30):
            obs, r, term, trunc, info = env.step(rng.integers(0, 3, size=6))
            cycle_r = info["cycle"] and info["cycle"]["r"].hex()
            out.append(
                [
                    obs.tolist(),
                    r.hex(),
                    info["forward_m"].hex(),
                    info["yaw_deg"].hex(),
                    info["levels"].tolist(),
                    cycle_r,
                ]
            )
        here.append(json.loads(json.dumps(out)))
    env.close()
    assert here[0] == here[1], "reset must rebuild the world"
    assert _trace() == here[0], "a fresh process must give the same run"


def test_max_ticks_truncates():
    env = make_env("bullet", max_ticks=3)
    env.reset(seed=0)
    flags = [env.step(np.zeros(6, dtype=int))[3] for _ in range(3)]
    assert flags == [False, False, True]
    env.close()


def test_rgb_array_render_headless():
    env = make_env("bullet", render_mode="rgb_array", render_size=(160, 120))
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8
    assert frame.std() > 5, "the picture shows something"
    env.close()
    assert make_env("bullet").render() is None


@pytest.mark.parametrize(
    "action, words",
    [
        ([0, 1, 2, 0, 1, 3], "outside 0..2"),
        ([0, 1, 2, 0, 1, -1], "outside 0..2"),
        ([0, 1, 2], "shape"),
        ([[0, 1, 2, 0, 1, 2]], "shape"),
        ([0.0, 1.0, 2.0, 0.0, 1.0, 2.0], "integers"),
        ([0, 1, math.nan, 0, 1, 2], "integers"),
        (["a", "b", "c", "d", "e", "f"], "integers"),
        ([True, False, True, False, True, False], "integers"),
        (None, "integers"),
    ],
)
def test_bad_action_raises(env, action, words):
    env.reset(seed=0)
    with pytest.raises(ValueError, match=words):
        env.step(action)


def test_bad_construction():
    with pytest.raises(ValueError, match="unknown simulator 'mujoco'"):
        make_env("mujoco")
    with pytest.raises(ValueError, match="RobotSpec"):
        make_env("bullet", spec="SLSL")
    with pytest.raises(ValueError, match="render_mode"):
        make_env("bullet", render_mode="human")
    with pytest.raises(ValueError, match="cycle_rule"):
        make_env("bullet", cycle_rule="often")
    with pytest.raises(ValueError, match="max_ticks"):
        make_env("bullet", max_ticks=0)


def test_reset_rejects_unknown_options(env):
    with pytest.raises(ValueError, match="options"):
        env.reset(seed=0, options={"terrain": "sand"})
