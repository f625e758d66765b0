"""Checkpoints: resume is bitwise the uninterrupted run; broken files give clear errors."""

import json
import re

import numpy as np
import pytest

from multiped_lite import RobotSpec, make_env
from multiped_lite.baselines.qlearning import QLearning
from multiped_lite.checkpoint import CheckpointError, checkpoint_config, read_checkpoint, resume
from multiped_lite.config import EnvConfig, Experiment
from multiped_lite.train import train

SPEC = RobotSpec(pattern="SLSL")
CONFIG = Experiment(
    sim="bullet", pattern="SLSL", ticks=130, seed=2, eval_every=40, env=EnvConfig("return")
)


def _same(a, b):
    assert np.array_equal(a.obs, b.obs) and np.array_equal(a.actions, b.actions)
    assert np.array_equal(a.forward_m, b.forward_m)
    assert np.array_equal(a.progress_m, b.progress_m)
    assert a.cycles == b.cycles and a.greedy == b.greedy


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    path = tmp_path_factory.mktemp("ckpt") / "run.npz"
    env = make_env("bullet", spec=SPEC, cycle_rule="return")
    whole = train(env, QLearning("SLSL", random_state=4), 130, seed=2, eval_every=40)
    env2 = make_env("bullet", spec=SPEC, cycle_rule="return")
    train(
        env2,
        QLearning("SLSL", random_state=4),
        130,
        seed=2,
        eval_every=40,
        checkpoint_path=path,
        checkpoint_every=60,
        config=CONFIG,
    )
    return whole, path


def test_resume_is_bitwise_the_uninterrupted_run(runs):
    whole, path = runs
    header, _ = read_checkpoint(path)
    assert header["tick"] == 120 and header["env_options"]["cycle_rule"] == "return"
    _same(resume(path), whole)


def test_a_resumed_run_keeps_writing_checkpoints(runs, tmp_path):
    whole, path = runs
    assert read_checkpoint(path)[0]["checkpoint_every"] == 60
    again = tmp_path / "again.npz"
    _same(resume(path, checkpoint_path=again, checkpoint_every=5), whole)
    assert read_checkpoint(again)[0]["tick"] == 125
    _same(resume(again), whole)  # and that one resumes bitwise too


# bad arguments of resume: refused before the replay (the file is good)
RESUME_ARGS = [
    (dict(checkpoint_every=0), ValueError, "checkpoint_every=0 must be an integer >= 1"),
    (dict(checkpoint_every="5"), TypeError, "checkpoint_every='5' must be an integer"),
    (dict(checkpoint_every=2.5), TypeError, "checkpoint_every=2.5"),
    (
        dict(checkpoint_path="{tmp}/no/c.npz", checkpoint_every=5),
        ValueError,
        "checkpoint_path='.*/no/c.npz': folder '.*/no' does not exist",
    ),
    (dict(checkpoint_path="{tmp}", checkpoint_every=5), ValueError, "is a folder"),
    (dict(checkpoint_path="{tmp}/no/c.npz"), ValueError, "does not exist"),  # the file's interval
]


@pytest.mark.parametrize("kwargs, error, words", RESUME_ARGS)
def test_bad_resume_arguments_are_refused_before_the_replay(
    runs, tmp_path, monkeypatch, kwargs, error, words
):
    def no_replay(*args, **kw):
        raise AssertionError("the replay started before the arguments were checked")

    monkeypatch.setattr("multiped_lite.env.make_env", no_replay)
    kwargs = {
        k: v.replace("{tmp}", str(tmp_path)) if isinstance(v, str) else v for k, v in kwargs.items()
    }
    with pytest.raises(error, match=words) as e:
        resume(runs[1], **kwargs)
    assert not isinstance(e.value, CheckpointError), "the file is not to blame"
    assert list(tmp_path.iterdir()) == []


# a history edited in the file: the replay finds the tick where it differs
EDITED_HISTORY = [
    ("obs", 5, lambda a: (a + 1) % 3, "different input at tick 6"),
    ("forward_m", 7, lambda a: a + 1e-9, "differently at tick 8 .forward_m"),
    ("progress_m", 0, lambda a: a + 1.0, "differently at tick 1 .progress_m"),
    ("progress_m", 50, lambda a: a + 1e-12, "differently at tick 51 .progress_m"),
]


@pytest.mark.parametrize("name, tick, change, words", EDITED_HISTORY)
def test_an_edited_history_is_found_by_the_replay(runs, tmp_path, name, tick, change, words):
    header, arrays = read_checkpoint(runs[1])
    forged = dict(arrays)
    forged[name] = arrays[name].copy()
    forged[name][tick] = change(forged[name][tick])
    bad = tmp_path / "forged.npz"
    np.savez(bad, header=np.array(json.dumps(header)), **forged)
    with pytest.raises(CheckpointError, match="does not reproduce") as e:
        resume(bad, checkpoint_path=tmp_path / "next.npz")
    assert re.search(words, str(e.value)), str(e.value)


def test_broken_checkpoints(runs, tmp_path):
    _, path = runs
    with pytest.raises(CheckpointError, match="no checkpoint"):
        read_checkpoint(tmp_path / "missing.npz")
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip file at all")
    with pytest.raises(CheckpointError, match="not a readable checkpoint"):
        read_checkpoint(junk)
    header, arrays = read_checkpoint(path)
    for change, words in [
        ({"version": 99}, "version 99"),
        ({"kind": "something-else"}, "not a multiped-lite checkpoint"),
        ({"tick": 7}, "not 7 ticks long"),
    ]:
        bad = tmp_path / "bad.npz"
        np.savez(bad, header=np.array(json.dumps({**header, **change})), **arrays)
        with pytest.raises(CheckpointError, match=words):
            read_checkpoint(bad)
    # a history the simulator does not reproduce is detected, not continued
    forged = dict(arrays)
    forged["obs"] = arrays["obs"].copy()
    forged["obs"][5] = (forged["obs"][5] + 1) % 3
    bad = tmp_path / "forged.npz"
    np.savez(bad, header=np.array(json.dumps(header)), **forged)
    with pytest.raises(CheckpointError, match="does not reproduce"):
        resume(bad)


def _rewrite(src, dst, change):
    """`src` with its header changed by `change(header)`, written to `dst`."""
    header, arrays = read_checkpoint(src)
    change(header)
    np.savez(dst, header=np.array(json.dumps(header)), **arrays)
    return dst


def test_the_config_is_kept_and_given_back(runs, tmp_path):
    _, path = runs
    assert read_checkpoint(path)[0]["config"] == CONFIG.to_dict()
    assert checkpoint_config(path) == CONFIG
    res = resume(path, checkpoint_path=tmp_path / "next.npz", checkpoint_every=5)
    assert res.config == CONFIG
    assert checkpoint_config(tmp_path / "next.npz") == CONFIG, "a resumed run keeps it"


def test_a_version_1_checkpoint_still_loads_and_resumes(runs, tmp_path):
    """Version 1: the controller named by its class name, no config."""
    whole, path = runs

    def v1(h):
        h.update(version=1)
        h["controller"]["class"] = "QLearning"
        del h["config"]

    old = _rewrite(path, tmp_path / "v1.npz", v1)
    assert checkpoint_config(old) is None
    res = resume(old, checkpoint_path=tmp_path / "next.npz", checkpoint_every=5)
    _same(res, whole)
    assert res.config is None
    header, _ = read_checkpoint(tmp_path / "next.npz")
    assert header["version"] == 2 and header["controller"]["class"].endswith(":QLearning")


BAD_HEADERS = [
    ("config-field", lambda h: h["config"].update(speed=3), "'config'.*speed"),
    ("config-value", lambda h: h["config"].update(sim="mujoco"), "'config'.*mujoco"),
    ("config-seed", lambda h: h["config"].update(seed=7), "'config'.*seed=7 is not the run's"),
    ("config-ticks", lambda h: h["config"].update(ticks=99), "'config'.*ticks=99"),
    ("config-type", lambda h: h.update(config=[1]), "'config'.*mapping"),
    ("class-outside", lambda h: h["controller"].update({"class": "os:system"}), "not in the"),
    ("class-missing", lambda h: h["controller"].update({"class": "multiped_lite.no:X"}), "no mod"),
    (
        "class-not-one",
        lambda h: h["controller"].update({"class": "multiped_lite.files:Path"}),
        "no controller",
    ),
    (
        "class-v1",
        lambda h: h.update(version=1),
        "unknown class 'multiped_lite.*version 1.*QLearning",
    ),
]


@pytest.mark.parametrize(
    "change, words", [c[1:] for c in BAD_HEADERS], ids=[c[0] for c in BAD_HEADERS]
)
def test_a_bad_config_or_class_is_refused_naming_the_file(runs, tmp_path, change, words):
    bad = _rewrite(runs[1], tmp_path / "bad.npz", change)
    with pytest.raises(CheckpointError, match=words) as e:
        read_checkpoint(bad)
    assert str(bad) in str(e.value)
    with pytest.raises(CheckpointError):
        checkpoint_config(bad)


def test_a_config_of_another_run_is_refused_before_training():
    env = make_env("bullet", spec=SPEC, cycle_rule="return")
    q = QLearning("SLSL", random_state=4)
    for config, words in [
        (CONFIG.replace(seed=3), "config seed=3 is not the run's seed 2"),
        (CONFIG.replace(ticks=50), "config ticks=50"),
        (CONFIG.replace(sim="lite"), "config sim='lite'"),
        (CONFIG.replace(pattern="SL"), "config pattern='SL'"),
        (CONFIG.replace(env={"cycle_rule": "start"}), "config env cycle_rule='start'"),
    ]:
        with pytest.raises(ValueError, match=words):
            train(env, q, 130, seed=2, config=config)
    with pytest.raises(TypeError, match="config must be"):
        train(env, q, 130, seed=2, config=CONFIG.to_dict())
    assert env.unwrapped.tick == 0, "refused before the first tick"


def test_a_controller_that_cannot_be_checkpointed_is_refused_before_the_run(tmp_path):
    class Mine(QLearning):  # not the package's: a checkpoint could not load it back
        pass

    env = make_env("lite", spec=SPEC)
    with pytest.raises(
        TypeError, match="Mine cannot be checkpointed.*only the multiped_lite package"
    ):
        train(env, Mine("SLSL"), 20, checkpoint_path=tmp_path / "c.npz", checkpoint_every=5)
    assert env.unwrapped.tick == 0 and list(tmp_path.iterdir()) == []
    assert train(env, Mine("SLSL"), 20, eval_every=0).ticks == 20  # without checkpoints: fine
