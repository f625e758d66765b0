"""Whole runs pinned bitwise: a refactoring of the learner, the runners or the simulators
must give the same numbers (issue 14's "behaviour is kept").

The pinned values are in ``tests/data/pinned_runs.json``, written by the code before the
refactoring. A deliberate change of behaviour regenerates them:

    MULTIPED_REPIN=1 .venv/bin/python -m pytest tests/test_pinned_runs.py

and says so in its commit.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np
import pytest

PINS = Path(__file__).parent / "data" / "pinned_runs.json"
REPIN = os.environ.get("MULTIPED_REPIN") == "1"

# (id, sim, seed, variant): training runs of `reproduce`'s learner, 1500 ticks, SLSLSL
RUNS = [
    ("lite-kit-0", "lite", 0, "kit"),
    ("lite-kit-1", "lite", 1, "kit"),
    ("lite-kit-2", "lite", 2, "kit"),
    ("lite-paper-0", "lite", 0, "paper"),
    ("lite-paper-1", "lite", 1, "paper"),
    ("lite-paper-2", "lite", 2, "paper"),
    ("bullet-kit-0", "bullet", 0, "kit"),
    ("bullet-paper-0", "bullet", 0, "paper"),
]


def _digest(*arrays: np.ndarray) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:16]


def _train_run(sim: str, seed: int, variant: str) -> dict:
    from multiped_lite import make_env
    from multiped_lite.experiment import VARIANTS, make_network, rule_counts
    from multiped_lite.policy import evaluate
    from multiped_lite.robot import RobotSpec
    from multiped_lite.train import train

    spec = RobotSpec(pattern="SLSLSL")
    env_opts = VARIANTS[variant]["env"]
    env = make_env(sim, spec=spec, **env_opts)
    net = make_network(spec, variant, seed)
    res = train(env, net, 1500, seed=seed, eval_every=50, progress=False)
    final = evaluate(make_env(sim, spec=spec, **env_opts), net.greedy_action)
    counts = rule_counts(net.rules_)
    return {
        "final_bl_per_s": final.bl_per_s,
        "walked_bl_per_s_last_200": res.walked_bl_per_s(200),
        "cycles_closed": len(res.cycles),
        "rules": [counts["general"], counts["type"], counts["module"]],
        "greedy_curve": [list(g) for g in res.greedy],
        "history": _digest(res.obs, res.actions, res.forward_m),
    }


def _adapt_run() -> dict:
    from multiped_lite.adapt import adapt

    s = adapt(
        "lite",
        "SLSLSL",
        "reverse:4",
        1500,
        3000,
        0,
        out=None,
        healthy_bl_per_s=0.15,
        faulty_bl_per_s=0.15,
        progress=False,
    )
    drop = {"wall_s", "controller_ms_per_tick", "sim_ms_per_tick"}
    return json.loads(json.dumps({k: v for k, v in s.items() if k not in drop}))


def _check(key: str, got: dict) -> None:
    pins = json.loads(PINS.read_text()) if PINS.exists() else {}
    if REPIN:
        pins[key] = got
        PINS.parent.mkdir(exist_ok=True)
        PINS.write_text(json.dumps(pins, indent=1, sort_keys=True) + "\n")
        return
    assert key in pins, f"no pinned values for {key}: run with MULTIPED_REPIN=1"
    assert json.loads(json.dumps(got)) == pins[key]


@pytest.mark.parametrize("key, sim, seed, variant", RUNS, ids=[r[0] for r in RUNS])
def test_training_run_is_pinned(key, sim, seed, variant):
    _check(key, _train_run(sim, seed, variant))


def test_adapt_run_is_pinned():
    _check("adapt-lite-reverse4-0", _adapt_run())
