"""The PPO baseline (issue 17): trains through the kit's loop, bitwise deterministic, the
greedy-check prefix `benchmarks/ppo.py` relies on, bad arguments, the missing extra."""

import builtins
import hashlib
import subprocess
import sys
from importlib import util as importlib_util

import numpy as np
import pytest

from multiped_lite import make_env
from multiped_lite.experiments.benchmark import run_one
from multiped_lite.experiments.plan import (
    DEFAULT_METHODS,
    METHODS,
    OPTIONAL_METHODS,
    BenchmarkPlan,
    experiment_for,
)
from multiped_lite.train import train

needs_rl = pytest.mark.skipif(
    importlib_util.find_spec("stable_baselines3") is None
    or importlib_util.find_spec("torch") is None,
    reason="the optional extra [rl] (stable-baselines3, torch) is not installed",
)

SMALL = {"n_steps": 64, "batch_size": 32, "n_epochs": 2}  # an update every 64 ticks


def _learner(**kw):
    from multiped_lite.baselines.ppo import PPOLearner

    return PPOLearner("SLSLSL", 3, **{**SMALL, **kw})


def _params(learner) -> list[np.ndarray]:
    return [p.detach().numpy().copy() for p in learner.model_.policy.parameters()]


def _fingerprint(res, learner) -> str:
    """A hash of everything a run did: actions, greedy curve, final network."""
    h = hashlib.sha256(res.actions.tobytes() + repr(res.greedy).encode())
    for p in _params(learner):
        h.update(p.tobytes())
    return h.hexdigest()


def _run(seed: int = 0, ticks: int = 300):
    learner = _learner(random_state=seed)
    res = train(make_env("lite"), learner, ticks, seed=seed, eval_every=150)
    return res, learner


@needs_rl
def test_ppo_trains_through_the_kit_loop_and_its_rollout_is_sb3s():
    learner = _learner(random_state=1)
    before = _params(learner)
    rollouts = []
    # the rollout the learner hands to SB3 just before its first update, checked against
    # SB3's own policy: the tabulated log-probabilities and values are the network's
    original = learner.model_.train

    def checked_train():
        import torch

        buf = learner.model_.rollout_buffer
        obs = torch.as_tensor(buf.observations[:, 0].astype(np.int64))
        act = torch.as_tensor(buf.actions[:, 0])
        with torch.no_grad():
            values, logp, _ = learner.model_.policy.evaluate_actions(obs, act)
        np.testing.assert_allclose(buf.log_probs[:, 0], logp.numpy(), rtol=1e-5, atol=1e-5)
        np.testing.assert_allclose(buf.values[:, 0], values.numpy().ravel(), rtol=1e-5, atol=1e-6)
        rollouts.append((buf.pos, buf.observations[:, 0].copy(), act.numpy().copy()))
        rollouts[-1] += (buf.rewards[:, 0].copy(), buf.episode_starts[:, 0].copy())
        original()

    learner.model_.train = checked_train
    res = train(make_env("lite"), learner, 200, seed=1, eval_every=100)
    n = SMALL["n_steps"]
    assert learner.n_updates_ == 200 // n == len(rollouts) == 3
    for k, (pos, obs, act, rew, starts) in enumerate(rollouts):  # tick by tick, in order
        ticks = slice(k * n, (k + 1) * n)
        assert pos == n and np.array_equal(obs, res.obs[ticks])
        assert np.array_equal(act, res.actions[ticks])
        np.testing.assert_allclose(rew, res.progress_m[ticks], rtol=1e-6)  # (float32)
        assert starts.tolist() == [float(k == 0)] + [0.0] * (n - 1)
    assert any(not np.array_equal(a, b) for a, b in zip(before, _params(learner), strict=True))
    assert [t for t, _ in res.greedy] == [100, 200]
    assert res.actions.shape == (200, 6) and set(np.unique(res.actions)) <= {0, 1, 2}
    # the greedy policy is SB3's deterministic prediction
    for obs in ([0, 0], [1, 2], [2, 1]):
        want, _ = learner.model_.predict(np.array(obs), deterministic=True)
        assert np.array_equal(learner.greedy_action(np.array(obs)), want)
    assert learner.get_params()["n_steps"] == 64 and "64" in repr(learner)


@needs_rl
def test_run_one_runs_ppo_as_a_baseline_and_the_cli_plan_leaves_it_out_by_default():
    exp = experiment_for("ppo", sim="lite", pattern="SLSLSL", seed=0, ticks=300, eval_every=150)
    row = run_one("ppo", exp, oracle_bl_per_s=0.15)
    assert row["method"] == "ppo" and [t for t, _ in row["greedy_curve"]] == [150, 300]
    assert row["controller_ms_per_tick"] > 0
    assert "ppo" in METHODS and OPTIONAL_METHODS == ("ppo",) and "ppo" not in DEFAULT_METHODS
    assert BenchmarkPlan().methods == DEFAULT_METHODS
    from multiped_lite.cli import _plan, build_parser

    assert "ppo" not in _plan(build_parser().parse_args(["benchmark"])).methods
    plan = _plan(build_parser().parse_args(["benchmark", "--methods", "ppo", "--seeds", "2"]))
    assert plan.methods == ("ppo",) and [e.ticks for _, e in plan.jobs()] == [30000, 30000]


@needs_rl
def test_the_same_seed_gives_the_same_run_bitwise_and_leaves_global_randomness_alone():
    import random

    import torch

    # (SB3 shuffles minibatches with numpy's legacy global generator: the learner runs it
    # on its own state and gives the caller's back)
    np.random.seed(123)  # noqa: NPY002
    random.seed(123)
    torch.manual_seed(123)
    saved = np.random.get_state()[1].copy(), random.getstate(), torch.get_rng_state().clone()  # noqa: NPY002
    a, la = _run(seed=4)
    after = np.random.get_state()[1], random.getstate(), torch.get_rng_state()  # noqa: NPY002
    assert np.array_equal(saved[0], after[0]) and saved[1] == after[1]
    assert torch.equal(saved[2], after[2])
    np.random.seed(7)  # noqa: NPY002 (another global state: the run does not depend on it)
    b, lb = _run(seed=4)
    assert _fingerprint(a, la) == _fingerprint(b, lb)
    c, lc = _run(seed=5)
    assert not np.array_equal(a.actions, c.actions)
    # ... and in a fresh process (the cyclic GC off: with torch loaded, it can free a lite
    # sim's old pymunk Space after its bodies and crash in pymunk's spacefree; the GC does
    # not touch the numbers)
    code = (
        "import gc; gc.disable(); import sys; sys.path.insert(0, 'tests'); import test_ppo as t; "
        "res, learner = t._run(seed=4); print(t._fingerprint(res, learner))"
    )
    root = __import__("pathlib").Path(__file__).resolve().parents[1]
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=root, capture_output=True, text=True, check=True
    )
    assert out.stdout.strip().splitlines()[-1] == _fingerprint(a, la)


@needs_rl
def test_a_greedy_check_is_what_a_shorter_run_reports():
    # benchmarks/ppo.py reads every mark off one run of the longest budget
    short = run_one("ppo", experiment_for("ppo", seed=2, ticks=300, eval_every=150))
    long = run_one("ppo", experiment_for("ppo", seed=2, ticks=600, eval_every=150))
    assert long["greedy_curve"][:2] == short["greedy_curve"]
    assert len(long["greedy_curve"]) == 4


@needs_rl
@pytest.mark.parametrize(
    "kw, exc, words",
    [
        ({"n_steps": 1}, ValueError, "n_steps=1 must be an integer in 2"),
        ({"n_steps": 64.0}, TypeError, "n_steps=64.0 must be an integer"),
        ({"batch_size": 65}, ValueError, "batch_size=65 must be an integer in 2..64"),
        ({"n_epochs": 0}, ValueError, "n_epochs=0"),
        ({"learning_rate": 0}, ValueError, "learning_rate=0 must be a finite number > 0"),
        ({"gamma": 1.5}, ValueError, r"gamma=1.5 must be a number in \[0, 1\]"),
        ({"gae_lambda": -0.1}, ValueError, "gae_lambda=-0.1"),
        ({"clip_range": float("inf")}, ValueError, "clip_range=inf"),
        ({"ent_coef": "0.01"}, ValueError, "ent_coef='0.01'"),
        ({"vf_coef": True}, ValueError, "vf_coef=True"),
        ({"reward_scale": -1}, ValueError, "reward_scale=-1"),
        ({"net_arch": []}, ValueError, r"net_arch=\[\] must be a non-empty list"),
        ({"net_arch": "64"}, ValueError, "net_arch='64'"),
        ({"net_arch": (64, 0)}, ValueError, "net_arch layer size=0"),
        ({"random_state": -1}, ValueError, "random_state=-1"),
    ],
)
def test_bad_arguments_are_refused_naming_them(kw, exc, words):
    with pytest.raises(exc, match=words):
        _learner(**kw)


@needs_rl
def test_a_bad_robot_is_refused():
    from multiped_lite.baselines.ppo import PPOLearner

    with pytest.raises(ValueError, match="pattern"):
        PPOLearner("SXL")
    with pytest.raises(ValueError, match="cannot drive the env's robot"):
        train(make_env("lite"), PPOLearner("SLSL", **SMALL), 10)


def _hide_rl(monkeypatch):
    """As if stable-baselines3 and torch were not installed."""
    real_import, real_find = builtins.__import__, importlib_util.find_spec

    def fake_import(name, *args, **kwargs):
        if name.split(".")[0] in ("stable_baselines3", "torch"):
            raise ImportError(f"No module named {name.split('.')[0]!r}")
        return real_import(name, *args, **kwargs)

    def fake_find(name, *args, **kwargs):
        return None if name.split(".")[0] in ("stable_baselines3", "torch") else real_find(name)

    monkeypatch.setattr(builtins, "__import__", fake_import)
    monkeypatch.setattr(importlib_util, "find_spec", fake_find)


def test_without_the_extra_the_learner_names_it(monkeypatch):
    from multiped_lite.baselines.ppo import PPOLearner, require_rl

    _hide_rl(monkeypatch)
    with pytest.raises(ImportError, match=r"stable-baselines3 and torch.*\.\[rl\]"):
        require_rl()
    with pytest.raises(ImportError, match=r"the PPO baseline needs .*pip install '\.\[rl\]'"):
        PPOLearner(random_state=0)


def test_without_the_extra_a_plan_with_ppo_is_refused_naming_it(monkeypatch):
    _hide_rl(monkeypatch)
    with pytest.raises(ImportError, match=r"method 'ppo' needs .*multiped-lite\[rl\]"):
        BenchmarkPlan(methods=("walk", "ppo"))
    assert BenchmarkPlan().methods == DEFAULT_METHODS  # the default needs no extra
    from multiped_lite.cli import main

    assert main(["benchmark", "--methods", "ppo", "--seeds", "1"]) == 2
