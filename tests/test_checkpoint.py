"""Checkpoints: resume is bitwise the uninterrupted run; broken files give clear errors."""

import json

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
    with pytest.raises(CheckpointError, match="interval"):
        resume(path, checkpoint_every=0)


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
