import math

import numpy as np
import pytest

from multiped_lite.robot import RobotSpec


def test_default_robot_is_the_papers():
    spec = RobotSpec()
    assert spec.pattern == "SLSLSL"
    assert spec.module_types == ("S", "L", "S", "L", "S", "L")
    assert spec.n_levels == 3
    assert spec.body_length_m == pytest.approx(6 * spec.module_length_m)


def test_level_semantics():
    spec = RobotSpec(n_levels=5)
    s, lv = spec.level_angles("S"), spec.level_angles("L")
    assert s[0] == spec.s_angle_up_rad and s[-1] == spec.s_angle_down_rad
    assert np.all(np.diff(s) > 0), "S: higher level = limb further down"
    assert lv[0] == spec.l_angle_forward_rad and lv[-1] == spec.l_angle_back_rad
    assert np.all(np.diff(lv) < 0), "L: higher level = foot further back"
    assert spec.level_names("S")[0] == "up" and spec.level_names("L")[-1] == "back"
    assert len(spec.level_names("S")) == 5


def test_target_angles_and_quantize_round_trip():
    spec = RobotSpec(pattern="SLLS")
    levels = np.array([2, 0, 1, 1])
    angles = spec.target_angles(levels)
    assert [spec.quantize(i, a) for i, a in enumerate(angles)] == levels.tolist()
    assert spec.quantize(0, spec.s_angle_up_rad - 0.2) == 0


def test_any_pattern_builds():
    for p in ["S", "L", "SL", "SSLLSSLL", "SL" * 12, "L" * 24]:
        assert RobotSpec(pattern=p).n_modules == len(p)


def test_round_trip_dict():
    spec = RobotSpec(pattern="SLL", n_levels=4)
    assert RobotSpec.from_dict(spec.to_dict()) == spec
    with pytest.raises(ValueError, match="no field"):
        RobotSpec.from_dict({"pattern": "SL", "wings": 2})


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"pattern": ""}, "pattern"),
        ({"pattern": "SXL"}, "pattern"),
        ({"pattern": "sl"}, "pattern"),
        ({"pattern": 5}, "pattern"),
        ({"pattern": "SL" * 40}, "pattern"),
        ({"n_levels": 1}, "n_levels"),
        ({"n_levels": 2.5}, "n_levels"),
        ({"n_levels": True}, "n_levels"),
        ({"module_length_m": math.nan}, "module_length_m"),
        ({"module_width_m": -0.1}, "module_width_m"),
        ({"tick_s": 0}, "tick_s"),
        ({"motor_torque_nm": math.inf}, "motor_torque_nm"),
        ({"foot_friction": "high"}, "foot_friction"),
        ({"s_angle_down_rad": -0.5}, "s_angle_down_rad"),
        ({"l_angle_back_rad": 0.6}, "l_angle_back_rad"),
        ({"l_angle_forward_rad": 2.0}, "l_angle_forward_rad"),
        ({"l_shank_length_m": 0.01}, "l_shank_length_m"),
        ({"module_gap_m": -0.01}, "module_gap_m"),
        ({"module_length_m": 1e9}, r"module_length_m=1000000000.0 must be in 0.001..10 m"),
        ({"module_gap_m": 20.0}, "module_gap_m=20.0 must be in 0..10 m"),
        ({"s_limb_radius_m": 1e-6}, "s_limb_radius_m=1e-06"),
        ({"limb_mass_kg": 1e6}, "limb_mass_kg=1000000.0 must be in 0.0001..100 kg"),
        ({"tick_s": 3600.0}, "tick_s=3600.0 must be in 0.001..10 s"),
        ({"motor_torque_nm": 1e9}, "motor_torque_nm=1000000000.0"),
        ({"motor_speed_rad_s": 1e12}, "motor_speed_rad_s=1000000000000.0"),
        ({"foot_friction": 1e6}, "foot_friction=1000000.0"),
    ],
)
def test_bad_spec_names_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        RobotSpec(**kwargs)


def test_spec_is_frozen():
    spec = RobotSpec()
    with pytest.raises(AttributeError):
        spec.pattern = "SL"  # type: ignore[misc]


def test_level_angle_table_matches_quantize():
    spec = RobotSpec(pattern="SLLSL", n_levels=4)
    table = spec.level_angle_table()
    assert table.shape == (5, 4)
    rng = np.random.default_rng(0)
    angles = rng.uniform(-1.5, 1.5, 5)
    fast = np.abs(table - angles[:, None]).argmin(axis=1)
    assert fast.tolist() == [spec.quantize(i, a) for i, a in enumerate(angles)]
