"""The oracle: best speed in the policy class, checked against brute force on a tiny robot."""

import json
import re
from pathlib import Path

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
    with pytest.warns(UserWarning, match="refusing the cached oracle file"):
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
    ("model-version", _edit("model_version", 7), "model_version=7: made by another version"),
    ("model-version-none", _edit("model_version", None), "no model_version"),
    ("spec", lambda d: d["spec"].__setitem__("tick_s", 0.5), "spec=.*another robot"),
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
    with pytest.warns(UserWarning, match="refusing the cached oracle file") as w:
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


# the 3D search (class_search): parallel = serial, resumable, journal of another search
TINY = RobotSpec(pattern="SL", n_levels=2)


def _tiny_problem(sim: str, journal=None):
    from multiped_lite.baselines import class_search as cs

    return cs.Problem(sim, TINY, (), None if journal is None else str(journal))


def _as_plain(found) -> dict:
    return {
        "bl_per_s": found.bl_per_s,
        "gait": found.gait.tolist(),
        "evaluations": found.evaluations,
        "typed": found.typed,
        "refined": found.refined,
    }


def test_the_3d_search_over_two_processes_equals_the_serial_search():
    from multiped_lite.baselines import class_search as cs
    from multiped_lite.baselines.oracle import full_settings

    settings = full_settings("bullet", {"max_period": 2})
    extra = [np.array([[1, 0], [0, 1]])]
    one = cs.search_class(_tiny_problem("bullet"), settings, extra_starts=extra, n_jobs=1)
    two = cs.search_class(_tiny_problem("bullet"), settings, extra_starts=extra, n_jobs=2)
    assert _as_plain(one) == _as_plain(two)
    assert one.bl_per_s > 0.1 and one.evaluations > 10


def test_an_interrupted_search_continues_from_its_journal(tmp_path, monkeypatch):
    from multiped_lite.baselines import class_search as cs
    from multiped_lite.baselines.oracle import full_settings

    settings = full_settings("bullet", {"max_period": 2})
    real = cs.evaluate
    calls = []

    def counted(env, pi, **kw):
        calls.append(1)
        if stop_after is not None and len(calls) > stop_after:
            raise KeyboardInterrupt
        return real(env, pi, **kw)

    monkeypatch.setattr(cs, "evaluate", counted)
    stop_after = None
    fresh = cs.search_class(_tiny_problem("lite"), settings, progress=False, n_jobs=1)
    total, calls[:] = len(calls), []
    journal = tmp_path / "journal.jsonl"
    cs.open_journal(journal, {"search": "tiny"})
    stop_after = 5
    with pytest.raises(KeyboardInterrupt):
        cs.search_class(_tiny_problem("lite", journal), settings, progress=False, n_jobs=1)
    assert len(journal.read_text().splitlines()) == 1 + 5, "a header and 5 evaluations kept"
    stop_after, calls[:] = None, []
    cs.open_journal(journal, {"search": "tiny"})  # the same search: the journal is kept
    again = cs.search_class(_tiny_problem("lite", journal), settings, progress=False, n_jobs=1)
    assert _as_plain(again) == _as_plain(fresh)
    assert len(calls) == total - 5, "only what the journal lacked was evaluated"


def test_a_journal_of_another_search_is_replaced_with_a_warning(tmp_path):
    from multiped_lite.baselines import class_search as cs

    journal = tmp_path / "journal.jsonl"
    cs.open_journal(journal, {"search": "one"})
    with journal.open("a") as f:
        f.write('{"k": "0.1/1.0@12,24", "v": 0.5}\n')
    with pytest.warns(UserWarning, match="journal .* is of another search"):
        cs.open_journal(journal, {"search": "two"})
    assert len(journal.read_text().splitlines()) == 1
    assert cs.parse_lines(b'{"k": "a", "v": 0.25}\n{"k": "b", "v"\n{"k": "c", "v": NaN}\n') == {
        "a": 0.25
    }, "damaged and non-finite lines are skipped"


def test_the_3d_oracle_starts_from_the_lite_oracle(tmp_path, monkeypatch):
    """oracle("bullet") searches in 3D with the lite oracle's gaits among its starts, and
    the result carries the 3D settings, model version and robot."""
    from multiped_lite.baselines import class_search as cs
    from multiped_lite.baselines import oracle as om

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    seen = {}
    real = cs.search_class

    def spy(problem, settings, *, extra_starts=None, **kw):
        seen["extra"] = [g.tolist() for g in extra_starts]
        seen["journal"] = problem.journal
        return real(problem, settings, extra_starts=extra_starts, **kw)

    monkeypatch.setattr(cs, "search_class", spy)
    got = oracle("bullet", TINY, max_period=2, n_jobs=1, progress=False)
    lite = oracle("lite", TINY, max_period=2)
    assert lite.gait in seen["extra"]
    assert got.settings["method"] == om.BULLET_METHOD and got.settings["screen_keep"] == 2
    assert got.model_version == om.model_version("bullet") and got.spec == TINY.to_dict()
    lines = Path(seen["journal"]).read_text().splitlines()
    assert len(lines) == 1 + got.evaluations, "a header and every evaluation, kept"


def test_oracle_settings_must_be_integers():
    from multiped_lite.baselines import oracle as om

    for bad, words in (
        ({"refine_top": 2.5}, "refine_top=2.5 must be an integer"),
        ({"max_period": True}, "max_period=True must be an integer"),
        ({"seed": "0"}, "seed='0' must be an integer"),
    ):
        with pytest.raises(ValueError, match=words):
            om.full_settings("bullet", bad)
    assert om.full_settings("lite", {"max_period": np.int64(2)})["max_period"] == 2
    assert type(om.full_settings("lite", {"max_period": np.int64(2)})["max_period"]) is int
