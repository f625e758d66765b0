"""The oracle: best speed in the policy class, checked against brute force on a tiny robot."""

import json
import re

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


def _edit(key, value):
    return lambda d: d.__setitem__(key, value)


# hand-edited cache files: each is refused with a warning naming the file, then searched again
CACHE_EDITS = [
    ("speed-huge", _edit("bl_per_s", 1e9), "bl_per_s=1000000000.0 must be a finite speed"),
    ("speed-negative", _edit("bl_per_s", -0.5), "bl_per_s=-0.5"),
    ("level-high", lambda d: d["gait"][0].__setitem__(0, 9), "level 9; the robot has levels 0..1"),
    ("level-negative", lambda d: d["gait"][0].__setitem__(1, -1), "level -1"),
    ("level-bool", lambda d: d["gait"][0].__setitem__(1, True), "level True"),
    ("columns", lambda d: d.__setitem__("gait", [r[:1] for r in d["gait"]]), "rows of 2 levels"),
    ("rows-too-many", lambda d: d.__setitem__("gait", d["gait"] * 5), "1..2 rows"),
    ("pattern", _edit("pattern", "SLSL"), "pattern='SLSL', but the request is for 'SL'"),
    ("sim", _edit("sim", "bullet"), "sim='bullet', but the request is for 'lite'"),
    ("settings", lambda d: d["settings"].__setitem__("max_period", 4), "settings="),
    ("settings-faults", lambda d: d["settings"].__setitem__("faults", ["reverse:2"]), "settings="),
    ("evaluations", _edit("evaluations", -3), "evaluations=-3"),
    ("candidates-text", _edit("candidates", "x"), "candidates must be a list"),
    ("candidate-keys", lambda d: d["candidates"][0].pop("gait"), r"candidates\[0\]="),
    ("candidate-level", lambda d: d["candidates"][0]["gait"][0].__setitem__(0, 7), "level 7"),
    ("candidate-speed", lambda d: d["candidates"][0].__setitem__("bl_per_s", 1e300), "1e\\+300"),
]


@pytest.fixture(scope="module")
def tiny_cache(tmp_path_factory):
    """A good cached result of a tiny robot (2 modules, 2 levels, period <= 2) on lite."""
    root = tmp_path_factory.mktemp("cache")
    mp = pytest.MonkeyPatch()
    mp.setenv("XDG_CACHE_HOME", str(root))
    spec = RobotSpec(pattern="SL", n_levels=2)
    good = oracle("lite", spec, max_period=2)
    (path,) = (root / "multiped-lite").glob("oracle-lite-*.json")
    mp.undo()
    return root, spec, good, path.name, path.read_text()


@pytest.mark.parametrize(
    "edit, words", [c[1:] for c in CACHE_EDITS], ids=[c[0] for c in CACHE_EDITS]
)
def test_an_edited_cache_file_is_searched_again(tiny_cache, tmp_path, monkeypatch, edit, words):
    root, spec, good, name, text = tiny_cache
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    path = tmp_path / "multiped-lite" / name
    path.parent.mkdir()
    doc = json.loads(text)
    edit(doc)
    path.write_text(json.dumps(doc))
    with pytest.warns(UserWarning, match="broken oracle cache file") as w:
        again = oracle("lite", spec, max_period=2)
    message = str(w[0].message)
    assert str(path) in message and re.search(words, message), message
    assert again.to_dict() == good.to_dict(), "searched again"
    assert json.loads(path.read_text()) == json.loads(text), "and cached again"


def test_a_good_cache_file_is_read_without_a_search(tiny_cache, tmp_path, monkeypatch):
    root, spec, good, name, text = tiny_cache
    monkeypatch.setenv("XDG_CACHE_HOME", str(root))

    def no_search(*args, **kwargs):
        raise AssertionError("searched although the cache holds the result")

    monkeypatch.setattr("multiped_lite.baselines.oracle.search", no_search)
    assert oracle("lite", spec, max_period=2).to_dict() == good.to_dict()
