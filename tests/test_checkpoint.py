"""Checkpoints: resume is bitwise the uninterrupted run; broken files give clear errors."""

import json
import re

import numpy as np
import pytest

from multiped_lite import RobotSpec, make_env
from multiped_lite.baselines.qlearning import QLearning
from multiped_lite.checkpoint import CheckpointError, read_checkpoint, resume
from multiped_lite.train import train

SPEC = RobotSpec(pattern="SLSL")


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
