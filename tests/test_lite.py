"""The lite (pymunk 2.5D) model: protocol, loading model, determinism, any pattern, drawing."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from multiped_lite import RobotSpec, make_env
from multiped_lite.gaits import gait_table, play
from multiped_lite.sim.lite import LiteSimulator, servo_error

TRACE_SCRIPT = """
import json
import numpy as np
from multiped_lite import make_env
env = make_env("lite")
rng = np.random.default_rng(11)
obs, info = env.reset(seed=5)
out = []
for _ in range(60):
    obs, r, term, trunc, info = env.step(rng.integers(0, 3, size=6))
    out.append([obs.tolist(), r.hex(), info["forward_m"].hex(), info["yaw_deg"].hex()])
print(json.dumps(out))
"""


def _random_trace(env, seed: int = 11, ticks: int = 60) -> list:
    rng = np.random.default_rng(seed)
    env.reset(seed=5)
    out = []
    for _ in range(ticks):
        obs, r, _, _, info = env.step(rng.integers(0, 3, size=env.unwrapped.robot.n_modules))
        out.append([obs.tolist(), r.hex(), info["forward_m"].hex(), info["yaw_deg"].hex()])
    return out


@pytest.fixture(scope="module")
def env():
    e = make_env("lite")
    yield e
    e.close()


def test_check_env(env):
    check_env(env.unwrapped, skip_render_check=True)
    assert env.unwrapped.sim.name == "lite"


def test_same_spaces_and_info_as_bullet(env):
    ref = make_env("bullet")
    try:
        assert env.action_space == ref.action_space
        assert env.observation_space == ref.observation_space
        _, info_l = env.reset(seed=0)
        _, info_b = ref.reset(seed=0)
        assert info_l.keys() == info_b.keys()
        a = np.array([0, 2, 0, 2, 0, 2])
        obs_l, _, _, _, step_l = env.step(a)
        obs_b, _, _, _, step_b = ref.step(a)
        assert step_l.keys() == step_b.keys()
        assert obs_l.tolist() == obs_b.tolist() == [0, 0]
        assert step_l["levels"].tolist() == step_b["levels"].tolist() == a.tolist()
    finally:
        ref.close()


def test_rest_pose_matches_the_3d_model():
    sim = LiteSimulator(RobotSpec())
    spec = sim.spec
    pose = sim.body_pose()
    assert (pose.x, pose.y, pose.yaw) == (0.0, 0.0, 0.0)
    assert pose.z == pytest.approx(spec.l_shank_length_m + spec.l_foot_radius_m)
    np.testing.assert_allclose(sim.limb_angles(), spec.target_angles(np.zeros(6, dtype=int)))
    loads = sim.loads()
    assert loads.sum() == pytest.approx(1.44 * 9.81)
    # L forward: the feet are ahead of their hips, the front foot pair carries most
    assert loads[[0, 2, 4]].max() == 0 and loads[1] > loads[3] > loads[5] > 0


def test_servo_profile_is_the_reference_controller():
    # PyBullet POSITION_CONTROL at 240 Hz: 8 rad/s until 1/3 rad from the target, then 10%
    e, out = 1.0, []
    for _ in range(60):
        e -= min(0.1 * e, 8.0 / 240)
        out.append(e)
    got = servo_error(np.array(1.0), np.arange(1, 61), 8.0 / 240)
    np.testing.assert_allclose(got, out, rtol=1e-12, atol=1e-15)


def test_which_feet_carry_the_weight():
    spec = RobotSpec()
    s_idx, l_idx = [0, 2, 4], [1, 3, 5]
    sim = LiteSimulator(spec)
    sim.step(np.array([1, 0, 1, 0, 1, 0]))  # S mid: the tips stay above the ground
    assert sim.loads()[s_idx].sum() == 0 and sim.body_pose().z == pytest.approx(0.06)
    for _ in range(2):
        sim.step(np.array([2, 0, 2, 0, 2, 0]))  # S down: the body rises onto the S tips
    assert sim.loads()[l_idx].sum() == 0
    assert sim.loads()[s_idx].sum() == pytest.approx(1.44 * 9.81, rel=1e-3)
    lift = sim.body_pose().z - 0.06
    assert 0.020 < lift < 0.026  # about 2.4 cm, as in 3D
    sim.step(np.array([0, 0, 0, 0, 0, 0]))  # S up again: back on the L feet
    assert sim.loads()[s_idx].sum() == 0 and sim.body_pose().z == pytest.approx(0.06)


def test_one_s_module_down_pitches_the_body():
    sim = LiteSimulator(RobotSpec())
    for _ in range(2):
        sim.step(np.array([2, 0, 0, 0, 0, 0]))  # only the front S module down
    snap = sim.snapshot()
    assert snap.pitch > 0.05  # nose up
    assert snap.point_load[0] > 0  # the front tips carry weight
    assert snap.point_load[5] > 0  # and so do the rear L feet
    assert snap.point_load.sum() == pytest.approx(1.44 * 9.81, rel=1e-3)


def test_limb_angles_reach_their_levels(env):
    spec = env.unwrapped.robot
    env.reset(seed=0)
    for levels in ([2, 2, 2, 2, 2, 2], [1, 0, 1, 0, 1, 0], [0, 1, 2, 1, 0, 2]):
        _, _, _, _, info = env.step(np.array(levels))
        assert info["levels"].tolist() == levels
        np.testing.assert_allclose(
            env.unwrapped.sim.limb_angles(), spec.target_angles(np.array(levels)), atol=0.02
        )


def test_walk_goes_forward_and_reversed_backward(env):
    spec = env.unwrapped.robot
    walk = play(env, "walk", 10)
    assert 0.07 < walk.bl_per_cycle < 0.11  # 3D: 0.087
    assert walk.yaw_deg == 0.0
    assert play(env, "reversed", 10).bl_per_cycle < -0.06
    assert abs(play(env, "sweep-no-lift", 10).forward_m) < 0.002
    assert play(env, "stand", 10).forward_m == 0.0
    assert walk.cycle_rewards and all(c["r"] >= 0 for c in walk.cycle_rewards)
    assert spec.body_length_m == pytest.approx(0.6)


def test_same_seed_same_run_bitwise(env):
    a = _random_trace(env)
    b = _random_trace(env)
    assert a == b
    fresh = make_env("lite")
    assert _random_trace(fresh) == a  # a new simulator (empty plan cache) agrees too


def test_bitwise_identical_across_processes(env):
    res = subprocess.run(
        [sys.executable, "-c", TRACE_SCRIPT], capture_output=True, text=True, check=True
    )
    assert json.loads(res.stdout) == _random_trace(env)


def test_reset_rebuilds_the_space(env):
    env.reset(seed=0)
    space = env.unwrapped.sim.space
    env.step(np.array([0, 2, 0, 2, 0, 2]))
    env.reset(seed=0)
    assert env.unwrapped.sim.space is not space
    assert env.unwrapped.sim.body_pose().x == 0.0


@pytest.mark.parametrize(
    "pattern", ["S", "L", "SL", "LS", "SS", "LL", "SSL", "LLLS", "SLLSLS", "SL" * 12, "LS" * 16]
)
def test_any_pattern_builds_and_steps(pattern):
    spec = RobotSpec(pattern=pattern)
    sim = LiteSimulator(spec)
    rng = np.random.default_rng(0)
    for levels in gait_table("walk", spec).tolist() * 2:
        sim.step(np.array(levels))
    for _ in range(8):
        sim.step(rng.integers(0, spec.n_levels, size=spec.n_modules))
    pose = sim.body_pose()
    assert all(math.isfinite(v) for v in (pose.x, pose.y, pose.z, pose.yaw))
    assert 0.0 < pose.z < 0.2
    assert sim.limb_angles().shape == (spec.n_modules,)
    assert sim.loads().sum() >= 0


def test_walk_speed_per_module_does_not_depend_on_length():
    per_cycle = []
    for pattern in ("SLSLSL", "SL" * 6, "SL" * 12):
        spec = RobotSpec(pattern=pattern)
        sim = LiteSimulator(spec)
        for levels in gait_table("walk", spec).tolist() * 6:
            sim.step(np.array(levels))
        per_cycle.append(sim.body_pose().x / 6)
    assert max(per_cycle) - min(per_cycle) < 0.1 * per_cycle[0]  # metres per cycle


def test_two_levels_and_five_levels():
    for k in (2, 5):
        spec = RobotSpec(n_levels=k)
        env = make_env("lite", spec=spec)
        assert play(env, "walk", 4).bl_per_cycle > 0.05
        env.close()


def test_free_plane_option_steps():
    spec = RobotSpec()
    free = LiteSimulator(spec, mirror=False)
    rail = LiteSimulator(spec)
    for levels in gait_table("walk", spec).tolist() * 5:
        free.step(np.array(levels))
        rail.step(np.array(levels))
    assert free.body_pose().x == pytest.approx(rail.body_pose().x, rel=0.05)
    assert abs(math.degrees(free.body_pose().yaw)) < 1.0


def test_bad_options():
    with pytest.raises(ValueError, match="substeps"):
        LiteSimulator(RobotSpec(), substeps=0)
    with pytest.raises(ValueError, match="iterations"):
        LiteSimulator(RobotSpec(), iterations=1.5)


def test_render_rgb_array_headless():
    env = make_env("lite", render_mode="rgb_array", render_size=(200, 150))
    env.reset(seed=0)
    first = env.render()
    env.step(np.array([2, 2, 2, 2, 2, 2]))
    env.step(np.array([2, 0, 2, 0, 2, 0]))
    frame = env.render()
    assert frame.shape == (150, 200, 3) and frame.dtype == np.uint8
    assert frame.std() > 5  # something is drawn
    assert not np.array_equal(first, frame)
    env.close()
    assert make_env("lite").render() is None


def test_plot_lite_figure():
    from multiped_lite.viz import plot_lite

    fig = plot_lite(LiteSimulator(RobotSpec()))
    assert len(fig.axes) == 2


def test_cli_walk_lite_gif(tmp_path):
    from multiped_lite.cli import main

    out = tmp_path / "walk.gif"
    assert main(["walk", "--sim", "lite", "--cycles", "1", "--gif", str(out), "--json"]) == 0
    assert out.stat().st_size > 1000
