"""Faults of the robot (`multiped_lite.faults`): parsing, validation, and what each fault does
to the `walk` gait on the 3D reference (PyBullet) and on the lite model; switching faults
mid-run (next tick, deterministic); lite and bullet agree in sign for every fault."""

from __future__ import annotations

import math

import numpy as np
import pytest

from multiped_lite import RobotSpec, make_env
from multiped_lite.baselines import oracle as oracle_mod
from multiped_lite.faults import Fault, check_faults, fault_table, friction_factor, parse_faults
from multiped_lite.gaits import gait_table, play

SIMS = ("bullet", "lite")
CYCLES = 10
STILL_BL = 0.005  # |bl per cycle| below this is standing still
ALL_L = ["reverse:2", "reverse:4", "reverse:6"]
HALF_L = ["amplitude:2:0.5", "amplitude:4:0.5", "amplitude:6:0.5"]
CASES = {
    "healthy": [],
    "reverse:2": ["reverse:2"],
    "reverse:4": ["reverse:4"],
    "reverse L": ALL_L,
    "amplitude:4:0.5": ["amplitude:4:0.5"],
    "amplitude L 0.5": HALF_L,
    "stuck:4:0": ["stuck:4:0"],
    "stuck:3:2": ["stuck:3:2"],
    "friction:0.3": ["friction:0.3"],
    "friction:0.2": ["friction:0.2"],
}


# --- parsing and validation -------------------------------------------------------------
@pytest.mark.parametrize(
    "text, fault",
    [
        ("reverse:4", Fault("reverse", 4)),
        ("amplitude:2:0.5", Fault("amplitude", 2, 0.5)),
        ("stuck:3:2", Fault("stuck", 3, 2)),
        ("friction:0.3", Fault("friction", None, 0.3)),
        ("amplitude:1:1", Fault("amplitude", 1, 1.0)),
        (" Reverse : 1 ", Fault("reverse", 1)),
    ],
)
def test_parse_and_str_round_trip(text, fault):
    f = Fault.parse(text)
    assert f == fault
    assert Fault.parse(str(f)) == f
    assert str(f) == text.replace(" ", "").lower()


def test_values_are_normalized():
    assert Fault("amplitude", np.int64(4), 1).value == 1.0
    assert isinstance(Fault("amplitude", 4, 1).value, float)
    assert Fault("stuck", 2, 1.0).value == 1 and isinstance(Fault("stuck", 2, 1.0).value, int)
    assert str(Fault("friction", value=1e-3)) == "friction:0.001"


@pytest.mark.parametrize(
    "text, match",
    [
        ("wobble:3", "unknown kind 'wobble'"),
        ("reverse", "form reverse:MODULE"),
        ("reverse:4:1", "form reverse:MODULE"),
        ("reverse:x", "module must be an integer"),
        ("reverse:0", "must be >= 1"),
        ("reverse:-2", "must be >= 1"),
        ("amplitude:4", "form amplitude:MODULE:FACTOR"),
        ("amplitude:4:0", r"must be in \(0, 1\]"),
        ("amplitude:4:1.5", r"must be in \(0, 1\]"),
        ("amplitude:4:nan", "not a finite number"),
        ("amplitude:4:big", "factor must be a number"),
        ("stuck:4:1.5", "level must be an integer"),
        ("stuck:4:-1", "must be >= 0"),
        ("friction:0", "must be positive"),
        ("friction:-1", "must be positive"),
        ("friction:inf", "not a finite number"),
        ("friction:NaN", "not a finite number"),
        ("friction:3:0.5", "form friction:FACTOR"),
        ("friction:1e308", r"factor 1e\+308 must be positive and at most 100"),
        ("friction:100.5", "factor 100.5 must be positive and at most 100"),
    ],
)
def test_parse_errors(text, match):
    with pytest.raises(ValueError, match=match):
        Fault.parse(text)


def test_constructor_errors():
    with pytest.raises(ValueError, match="needs a module"):
        Fault("reverse")
    with pytest.raises(ValueError, match="takes no module"):
        Fault("friction", 2, 0.5)
    with pytest.raises(ValueError, match="takes no value"):
        Fault("reverse", 2, 1)
    with pytest.raises(ValueError, match="module must be an integer"):
        Fault("reverse", True)
    with pytest.raises(ValueError, match="not a finite number"):
        Fault("friction", value=math.nan)
    with pytest.raises(ValueError, match="must be a number"):
        Fault("amplitude", 2, "0.5")
    with pytest.raises(ValueError, match="a fault is a string"):
        Fault.parse(4)


def test_check_against_the_robot():
    spec = RobotSpec()
    with pytest.raises(ValueError, match=r"module 7 is out of range.*'SLSLSL' has modules 1\.\.6"):
        Fault.parse("reverse:7").check(spec)
    with pytest.raises(ValueError, match=r"level 3 is out of range.*levels 0\.\.2"):
        Fault.parse("stuck:1:3").check(spec)
    assert Fault.parse("stuck:1:3").check(RobotSpec(n_levels=4)).value == 3
    with pytest.raises(ValueError, match="two 'reverse' faults on module 2"):
        check_faults(["reverse:2", "reverse:2"], spec)
    with pytest.raises(ValueError, match="two 'friction' faults on the robot"):
        check_faults("friction:0.5,friction:0.4", spec)
    assert check_faults(["reverse:2", "amplitude:2:0.5"], spec)  # different kinds: fine
    with pytest.raises(ValueError, match="module 9 is out of range"):
        make_env("lite", faults=["reverse:9"])
    with pytest.raises(ValueError, match="module 3 is out of range"):
        make_env("lite", spec=RobotSpec(pattern="SL")).unwrapped.set_faults(["reverse:3"])


def test_parse_faults_forms():
    assert parse_faults(None) == () and parse_faults([]) == () and parse_faults("") == ()
    two = (Fault("reverse", 4), Fault("friction", value=0.3))
    assert parse_faults("reverse:4, friction:0.3") == two
    assert parse_faults([Fault("reverse", 4), "friction:0.3"]) == two
    assert parse_faults(Fault("reverse", 4)) == two[:1]
    assert friction_factor(two) == 0.3 and friction_factor([]) == 1.0
    assert Fault.parse("stuck:3:2").describe(RobotSpec()) == "module 3 (S): stuck at level down"


def test_fault_table():
    spec = RobotSpec()
    nominal = spec.level_angle_table()
    assert np.array_equal(fault_table(spec, []), nominal)
    t = fault_table(spec, ["reverse:2", "amplitude:3:0.5", "stuck:4:0"])
    assert np.array_equal(t[1], nominal[1, ::-1])
    mid = (spec.s_angle_up_rad + spec.s_angle_down_rad) / 2
    assert np.allclose(t[2], mid + 0.5 * (nominal[2] - mid))
    assert np.array_equal(t[3], np.full(3, spec.l_angle_forward_rad))
    assert np.array_equal(t[[0, 4, 5]], nominal[[0, 4, 5]])
    assert np.allclose(fault_table(spec, ["amplitude:2:0.5"])[1], [0.25, 0.0, -0.25])


# --- what the faults do to the walk -------------------------------------------------------
@pytest.fixture(scope="module")
def walks():
    """bl per cycle of `walk` on both models for every case, and the resting body height."""
    out = {}
    for sim in SIMS:
        for name, faults in CASES.items():
            env = make_env(sim, faults=faults)
            z0 = env.unwrapped.sim.body_pose().z
            out[sim, name] = (play(env, "walk", CYCLES, seed=0).bl_per_cycle, z0)
            env.close()
    return out


@pytest.mark.parametrize("sim", SIMS)
def test_fault_effects_on_walk(walks, sim):
    v = {name: walks[sim, name][0] for name in CASES}
    h = v["healthy"]
    assert h > 0.07
    # every L module reversed: the walk's exact mirror in phase, backward as fast
    assert v["reverse L"] == pytest.approx(-h, rel=0.05)
    # one reversed L module fights the others: slower, still forward
    for name in ("reverse:2", "reverse:4", "stuck:4:0"):
        assert 0.1 * h < v[name] < 0.8 * h, name
    # half the sweep on every L module: about half the stride (servo lag costs a little more)
    assert 0.3 * h < v["amplitude L 0.5"] < 0.65 * h
    assert 0.9 * h < v["amplitude:4:0.5"] < h
    # less grip, less speed (the stroke slips)
    assert 0.2 * h < v["friction:0.2"] < v["friction:0.3"] < 0.8 * h
    # an S module stuck down lifts its part of the body: L feet there never push
    assert abs(v["stuck:3:2"]) < STILL_BL
    assert walks[sim, "stuck:3:2"][1] > walks[sim, "healthy"][1] + 0.015


def test_lite_and_bullet_agree_in_sign(walks):
    for name in CASES:
        b, li = walks["bullet", name][0], walks["lite", name][0]
        if abs(b) < STILL_BL or abs(li) < STILL_BL:
            assert abs(b) < STILL_BL and abs(li) < STILL_BL, (name, b, li)
        else:
            assert np.sign(b) == np.sign(li), (name, b, li)


@pytest.mark.parametrize("sim", SIMS)
def test_mirrored_column_undoes_a_reversed_motor(sim):
    """reverse:4 with module 4's column mirrored drives the limbs as healthy once in phase
    (the first cycle differs: at reset module 4 rests at its commanded level 0, "back")."""
    env = make_env(sim, faults=["reverse:4"])
    table = gait_table("walk", env.unwrapped.robot)
    mirrored = table.copy()
    mirrored[:, 3] = 2 - mirrored[:, 3]
    steady = []
    for e, t in ((make_env(sim), table), (env, mirrored)):
        trace = play(e, t, 6, seed=0).forward_trace_m
        steady.append(trace[-1] - trace[len(t) - 1])  # cycles 2..6
    assert steady[1] == pytest.approx(steady[0], rel=0.01)


def test_observation_is_quantized_by_the_nominal_table():
    env = make_env("lite", faults=["reverse:1"])
    obs, info = env.reset(seed=0)
    assert obs.tolist() == [2, 2]  # commanded level 0, measured "down"
    assert info["levels"].tolist() == [2, 0, 0, 0, 0, 0]
    assert info["faults"] == ["reverse:1"]
    obs, *_, info = env.step(np.full(6, 2))
    assert obs.tolist() == [0, 2] and info["faults"] == ["reverse:1"]


# --- switching mid-run --------------------------------------------------------------------
def _run(sim, schedule, faults=None, cycles=5):
    """Play `walk`, switching faults before the ticks in `schedule`: per tick (forward, angles)."""
    env = make_env(sim, faults=faults)
    env.reset(seed=0)
    base = env.unwrapped
    table = gait_table("walk", base.robot)
    out, infos, t = [], [], 0
    for _ in range(cycles):
        for levels in table:
            if t in schedule:
                base.set_faults(schedule[t])
            _, _, _, _, info = env.step(levels)
            t += 1
            out.append((info["forward_m"], *base.sim.limb_angles().tolist()))
            infos.append(info["faults"])
    env.close()
    return out, infos


@pytest.mark.parametrize("sim", SIMS)
def test_switch_takes_effect_at_the_next_tick_and_is_deterministic(sim):
    healthy, _ = _run(sim, {})
    sched = {12: ALL_L, 16: ["friction:0.3"]}
    a, infos = _run(sim, sched)
    b, _ = _run(sim, sched)
    assert a == b, "same seed, actions and fault schedule: bitwise the same run"
    assert a[:12] == healthy[:12]
    assert a[12] != healthy[12]  # the tick right after the switch
    assert infos[11] == [] and infos[12] == ALL_L and infos[16] == ["friction:0.3"]
    c, _ = _run(sim, {12: ALL_L})
    assert c[:16] == a[:16] and c[16] != a[16]  # the friction switch, at its next tick
    # backward after the reversal: each cycle 12..16 (reversed, full grip) loses ground
    assert c[-1][0] < c[11][0] - 0.03


@pytest.mark.parametrize("sim", SIMS)
def test_friction_switch_back_restores_the_healthy_robot(sim):
    """Switching friction away and back before a tick changes nothing (bullet: the feet keep
    their roller friction, only the lateral coefficient is set)."""
    healthy, _ = _run(sim, {}, cycles=3)
    toggled, _ = _run(sim, {0: ["friction:0.5"]}, cycles=3)
    assert toggled != healthy
    env = make_env(sim)
    env.reset(seed=0)
    env.unwrapped.set_faults(["friction:0.5"])
    env.unwrapped.set_faults([])
    out = []
    for _ in range(3):
        for levels in gait_table("walk", env.unwrapped.robot):
            _, _, _, _, info = env.step(levels)
            out.append((info["forward_m"], *env.unwrapped.sim.limb_angles().tolist()))
    assert out == healthy


def test_reset_restores_the_constructor_faults_unless_persisted():
    env = make_env("lite", faults="stuck:4:0")
    base = env.unwrapped
    assert base.options["faults"] == ["stuck:4:0"]
    base.set_faults(["reverse:2"])
    assert [str(f) for f in base.faults] == ["reverse:2"]
    _, info = env.reset(seed=0)
    assert info["faults"] == ["stuck:4:0"] and base.options["faults"] == ["stuck:4:0"]
    base.set_faults(["friction:0.5"], persist=True)
    _, info = env.reset(seed=0)
    assert info["faults"] == ["friction:0.5"] and base.options["faults"] == ["friction:0.5"]
    # an env rebuilt from its options (as a checkpoint does) is the same robot
    rebuilt = make_env("lite", spec=base.robot, **base.options)
    r1 = play(env, "walk", 3, seed=0).forward_m
    r2 = play(rebuilt, "walk", 3, seed=0).forward_m
    assert r1 == r2 and rebuilt.unwrapped.options == base.options
    assert make_env("lite").unwrapped.options["faults"] == []


def test_oracle_cache_key_includes_faults(tmp_path, monkeypatch):
    spec = RobotSpec()
    settings = {"max_period": 4}
    healthy = oracle_mod._cache_path("lite", spec, settings)
    assert oracle_mod._cache_path("lite", spec, settings, []) == healthy
    rev = oracle_mod._cache_path("lite", spec, settings, ["reverse:4"])
    assert rev != healthy
    assert rev != oracle_mod._cache_path("lite", spec, settings, ["reverse:2"])
    # oracle(faults=...) builds the faulty env and caches under that key
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    seen = []

    def fake_search(env, extra_starts=None, **kw):
        seen.append(env.unwrapped.options["faults"])
        return oracle_mod.OracleResult("lite", spec.pattern, 1.0, [[0] * 6], 1, 1, dict(kw))

    monkeypatch.setattr(oracle_mod, "search", fake_search)
    r = oracle_mod.oracle("lite", spec, faults=["reverse:4"], max_period=1)
    # the healthy robot is searched first (its gait seeds the faulty search), then the faulty
    assert seen == [[], ["reverse:4"]] and r.settings["faults"] == ["reverse:4"]
    assert oracle_mod.oracle("lite", spec, faults="reverse:4", max_period=1).bl_per_s == 1.0
    oracle_mod.oracle("lite", spec, max_period=1)
    assert len(seen) == 2, "later calls are read from the cache, each robot its own entry"
    assert len(list((tmp_path / "multiped-lite").glob("oracle-lite-*.json"))) == 2
    with pytest.raises(ValueError, match="out of range"):
        oracle_mod.oracle("lite", spec, faults=["reverse:8"])
