"""The oracles shipped in multiped_lite/oracles/: each answers its own request without a
search, still plays at its stored speed on the current models, and a cheap one is found
again by its search; a damaged or stale shipped file is refused and searched again."""

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from multiped_lite import RobotSpec, make_env
from multiped_lite.baselines import oracle as om
from multiped_lite.policy import TablePolicy, evaluate

SHIPPED = sorted(om.SHIPPED_DIR.glob("oracle-*.json"))


def _request(path: Path) -> tuple[str, RobotSpec, list[str], dict]:
    """(sim, spec, faults, settings) of the request a shipped file answers."""
    doc = json.loads(path.read_text())
    settings = {k: v for k, v in doc["settings"].items() if k not in ("method", "faults")}
    return doc["sim"], RobotSpec.from_dict(doc["spec"]), doc["settings"].get("faults", []), settings


def _no_search(*args, **kwargs):
    raise AssertionError("searched although a shipped oracle answers the request")


# healthy and the kit's faults: `adapt` (reverse:4 its default), notebook 09, benchmarks/adapt.py
KIT_FAULTS = [[], ["reverse:4"], ["stuck:4:0"], ["amplitude:4:0.5"], ["friction:0.3"]]
# the robots `reproduce`, `adapt` and the notebooks use at once: (sim, faults, settings)
KIT_ROBOTS = [
    *[(sim, faults, {}) for faults in KIT_FAULTS for sim in ("lite", "bullet")],
    ("lite", [], {"max_period": 2}),
    ("lite", ["reverse:4"], {"max_period": 2}),
]


@pytest.mark.parametrize("sim, faults, settings", KIT_ROBOTS)
def test_the_kit_robots_are_shipped(sim, faults, settings):
    name = om.oracle_file_name(sim, RobotSpec(), om.full_settings(sim, settings), faults)
    assert name in {p.name for p in SHIPPED}, f"no shipped {sim} oracle of SLSLSL {faults}"


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_a_shipped_file_answers_its_request_without_a_search(path, tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.setattr(om, "search", _no_search)
    monkeypatch.setattr(om, "_search_bullet", _no_search)
    sim, spec, faults, settings = _request(path)
    assert om.oracle_file_name(sim, spec, om.full_settings(sim, settings), faults) == path.name
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        got = om.oracle(sim, spec, faults=faults, **settings)
    assert got.to_dict() == json.loads(path.read_text())
    assert not (tmp_path / "multiped-lite").exists(), "nothing written to the user cache"


@pytest.mark.parametrize("sim", ["lite", "bullet"])
def test_a_shipped_oracle_still_plays_at_its_stored_speed(sim):
    """One evaluation: a change of the model that changes this speed needs a new
    MODEL_VERSION and the oracles searched again (benchmarks/oracle_search.py)."""
    s = om.full_settings(sim, {})
    path = om.SHIPPED_DIR / om.oracle_file_name(sim, RobotSpec(), s, [])
    doc = json.loads(path.read_text())
    env = make_env(sim, spec=RobotSpec())
    pi = TablePolicy.from_gait(np.array(doc["gait"]), 3)
    v = evaluate(env, pi, warmup=s["warmup"], min_ticks=s["min_ticks"]).bl_per_s
    env.close()
    assert v == pytest.approx(doc["bl_per_s"], rel=1e-9, abs=1e-12), path.name


def test_a_cheap_shipped_search_is_found_again(tmp_path, monkeypatch, same_numbers):
    """The notebooks' lite oracle (module-1 cycles of up to 2 ticks), searched afresh: the
    same gaits, speeds equal up to the last bits (another processor may round them)."""
    path = om.SHIPPED_DIR / om.oracle_file_name(
        "lite", RobotSpec(), om.full_settings("lite", {"max_period": 2}), []
    )
    again = om.oracle("lite", RobotSpec(), cache=False, progress=False, max_period=2)
    again.settings = om._stored_settings("lite", again.settings, [])
    same_numbers(again.to_dict(), json.loads(path.read_text()))


TINY = RobotSpec(pattern="SL", n_levels=2)


@pytest.fixture
def tiny_shipped(tmp_path, monkeypatch):
    """A tiny robot's lite oracle shipped in a folder of its own; an empty user cache."""
    good = om.oracle("lite", TINY, cache=False, progress=False, max_period=2)
    good.settings = om._stored_settings("lite", good.settings, [])
    folder = tmp_path / "shipped"
    monkeypatch.setattr(om, "SHIPPED_DIR", folder)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    path = folder / om.oracle_file_name("lite", TINY, om.full_settings("lite", {"max_period": 2}))
    om.write_result(path, good)
    return path, good


def test_a_good_tiny_shipped_file_is_used(tiny_shipped, monkeypatch):
    path, good = tiny_shipped
    monkeypatch.setattr(om, "search", _no_search)
    assert om.oracle("lite", TINY, max_period=2).to_dict() == good.to_dict()


def _spoil_version(path: Path) -> str:
    doc = json.loads(path.read_text())
    path.write_text(json.dumps({**doc, "model_version": 0}))
    return "model_version=0: made by another version of the lite model"


def _spoil_text(path: Path) -> str:
    path.write_text(path.read_text()[:-20])
    return "column"  # the JSON error names where the text breaks


def _spoil_settings(path: Path) -> str:
    doc = json.loads(path.read_text())
    path.write_text(json.dumps({**doc, "settings": {**doc["settings"], "min_ticks": 12}}))
    return "settings="


@pytest.mark.parametrize("spoil", [_spoil_version, _spoil_text, _spoil_settings])
def test_a_bad_shipped_file_is_refused_and_searched_again(tiny_shipped, spoil):
    path, good = tiny_shipped
    words = spoil(path)
    with pytest.warns(UserWarning, match="refusing the shipped oracle file") as w:
        again = om.oracle("lite", TINY, max_period=2, progress=False)
    message = str(w[0].message)
    assert str(path) in message and any(x in message for x in words.split("|")), message
    assert again.to_dict() == good.to_dict(), "searched again"
    assert (Path(om.cache_dir()) / path.name).exists(), "and cached for the user"


def test_a_new_model_version_refuses_the_old_shipped_file(tiny_shipped, monkeypatch):
    path, good = tiny_shipped
    monkeypatch.setattr(om, "model_version", lambda sim: 2)
    words = r"another version of the lite model than the current one \(2\)"
    with pytest.warns(UserWarning, match=words):
        again = om.oracle("lite", TINY, max_period=2, progress=False)
    assert again.model_version == 2 and again.bl_per_s == good.bl_per_s
