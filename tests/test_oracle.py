"""The oracle: best speed in the policy class, checked against brute force on a tiny robot."""

import json

import numpy as np
import pytest

from multiped_lite import RobotSpec, make_env
from multiped_lite.baselines.oracle import brute_force, module1_cycles, oracle, search
from multiped_lite.policy import TablePolicy, evaluate


def test_module1_cycles_never_repeat_an_input():
    cycles = module1_cycles(3, 4)
    assert len(cycles) == 26
    for c in cycles:
        p = len(c)
        assert len({(c[(t - 1) % p], c[(t - 2) % p]) for t in range(p)}) == p
    assert len(module1_cycles(2, 9)) == len(module1_cycles(2, 4)), "B(2,2) has 4 states"


def test_search_equals_brute_force_on_a_tiny_robot():
    env = make_env("bullet", spec=RobotSpec(pattern="SL", n_levels=2))
    found = search(env)
    best, table = brute_force(env)
    env.close()
    assert found.bl_per_s == pytest.approx(best, rel=0.02, abs=1e-4)
    assert found.bl_per_s > 0.1, "the tiny robot can walk"
    assert found.evaluations < 256, "the structured search is cheaper than brute force"


def test_oracle_gait_replays_to_its_speed():
    spec = RobotSpec(pattern="SL", n_levels=2)
    env = make_env("bullet", spec=spec)
    found = search(env, max_period=3)
    again = evaluate(env, found.policy(2)).bl_per_s
    env.close()
    assert again == pytest.approx(found.bl_per_s, rel=1e-9)
    assert np.array(found.gait).shape == (found.period, 2)


def test_oracle_is_cached_as_json(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    spec = RobotSpec(pattern="SL", n_levels=2)
    first = oracle("bullet", spec, max_period=2)
    files = list((tmp_path / "multiped-lite").glob("oracle-bullet-*.json"))
    assert len(files) == 1
    assert json.loads(files[0].read_text())["bl_per_s"] == first.bl_per_s
    files[0].write_text(json.dumps({**first.to_dict(), "bl_per_s": 123.0}))
    assert oracle("bullet", spec, max_period=2).bl_per_s == 123.0, "read from the cache"
    files[0].write_text("{not json")
    with pytest.warns(UserWarning, match="broken oracle cache"):
        again = oracle("bullet", spec, max_period=2)
    assert again.bl_per_s == first.bl_per_s
    with pytest.raises(ValueError, match="unknown oracle setting"):
        oracle("bullet", spec, depth=3)


def test_faulty_oracle_refines_the_healthy_gait_mirrored(tmp_path, monkeypatch):
    """A reversed motor is undone by a per-module policy that mirrors that module's column:
    the faulty robot's oracle is then at least the healthy speed, and its gait plays it."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    spec = RobotSpec(pattern="SLSL")
    healthy = oracle("lite", spec, max_period=2)
    faulty = oracle("lite", spec, max_period=2, faults=["reverse:2"])
    assert faulty.bl_per_s >= healthy.bl_per_s - 1e-9
    mirrored = np.array(healthy.gait)
    mirrored[:, 1] = spec.n_levels - 1 - mirrored[:, 1]
    env = make_env("lite", spec=spec, faults=["reverse:2"])
    v = evaluate(env, TablePolicy.from_gait(mirrored, spec.n_levels)).bl_per_s
    assert v == pytest.approx(healthy.bl_per_s, rel=1e-6)
    assert evaluate(env, faulty.policy(spec.n_levels)).bl_per_s == pytest.approx(faulty.bl_per_s)
