"""Whole runs pinned bitwise: a refactoring of the learner, the runners or the simulators
must give the same numbers (issue 14's "behaviour is kept").

The pinned values are in ``tests/data/pinned_runs.json``, written by the code before the
refactoring (issue 14); the runs are built from the presets through
`multiped_lite.experiments` (``train_run``, ``adapt(config=...)``), and every pinned field
must come out equal (a summary may gain fields). A deliberate change of behaviour
regenerates them:

    MULTIPED_REPIN=1 .venv/bin/python -m pytest tests/test_pinned_runs.py

and says so in its commit.

Integers (cycles, rule counts, the digest of the inputs and actions of every tick) must be
equal; floats (speeds, the forward distance every 100 ticks) equal up to the last bits
(`conftest.REL_TOL`): on another processor numpy's and the simulators' vectorised
arithmetic may round differently, which a digest of the floats would call a change.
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
    from multiped_lite.config import preset
    from multiped_lite.experiments.core import Summary, env_of, train_run
    from multiped_lite.policy import evaluate

    exp = preset(variant).replace(sim=sim, seed=seed)
    assert (exp.pattern, exp.ticks, exp.eval_every, exp.faults) == ("SLSLSL", 1500, 50, ())
    net, res = train_run(exp, progress=False)
    final = evaluate(env_of(exp), net.greedy_action)
    s = Summary.of(exp, res.greedy, final=final.bl_per_s, controller=net, result=res)
    return {
        "final_bl_per_s": s.final_bl_per_s,
        "walked_bl_per_s_last_200": res.walked_bl_per_s(200),
        "cycles_closed": s.cycles_closed,
        "rules": [s.rules_general, s.rules_specific["type"], s.rules_specific["module"]],
        "greedy_curve": [list(g) for g in s.greedy_curve],
        "history": _digest(res.obs, res.actions),
        "forward_m": [float(x) for x in res.forward_m[99::100]],
    }


def _adapt_run() -> dict:
    from multiped_lite.config import KIT
    from multiped_lite.experiments import adapt

    exp = KIT.replace(ticks=3000, faults={1500: ["reverse:4"]})
    s = adapt(config=exp, out=None, healthy_bl_per_s=0.15, faulty_bl_per_s=0.15, progress=False)
    assert s["config"] == exp.to_dict()
    drop = {"wall_s", "controller_ms_per_tick", "sim_ms_per_tick"}
    return json.loads(json.dumps({k: v for k, v in s.items() if k not in drop}))


def _check(key: str, got: dict, same_numbers) -> None:
    pins = json.loads(PINS.read_text()) if PINS.exists() else {}
    if REPIN:
        pins[key] = got
        PINS.parent.mkdir(exist_ok=True)
        PINS.write_text(json.dumps(pins, indent=1, sort_keys=True) + "\n")
        return
    assert key in pins, f"no pinned values for {key}: run with MULTIPED_REPIN=1"
    got = json.loads(json.dumps(got))
    missing = sorted(set(pins[key]) - set(got))
    assert not missing, f"{key}: the run no longer gives {missing}"
    same_numbers({k: got[k] for k in pins[key]}, pins[key])  # (a summary may gain fields)


@pytest.mark.parametrize("key, sim, seed, variant", RUNS, ids=[r[0] for r in RUNS])
def test_training_run_is_pinned(key, sim, seed, variant, same_numbers):
    _check(key, _train_run(sim, seed, variant), same_numbers)


def test_adapt_run_is_pinned(same_numbers):
    _check("adapt-lite-reverse4-0", _adapt_run(), same_numbers)
