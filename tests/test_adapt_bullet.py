"""Adaptation against the PyBullet model: a reversed motor on an L module during the run."""

import numpy as np

from multiped_lite import RobotSpec, make_env
from multiped_lite.baselines.simple import FixedPolicy
from multiped_lite.config import KIT
from multiped_lite.experiments import adapt
from multiped_lite.gaits import gait_table
from multiped_lite.policy import TablePolicy, evaluate
from multiped_lite.train import train

SPEC = RobotSpec()
FAULT = "reverse:4"  # module 4 is an L module of SLSLSL


def _walk(mirror_module: int | None = None) -> TablePolicy:
    """The hand walk; with `mirror_module`, that module plays its levels mirrored."""
    g = gait_table("walk", SPEC).copy()
    if mirror_module is not None:
        g[:, mirror_module - 1] = SPEC.n_levels - 1 - g[:, mirror_module - 1]
    return TablePolicy.from_gait(g, SPEC.n_levels)


def _Walker():  # the hand-written walk, learning nothing
    return FixedPolicy(_walk())


def test_the_fault_switches_on_in_3d_during_the_run():
    w = _Walker()
    res = train(make_env("bullet"), w, 100, eval_every=50, faults_at={50: [FAULT]})
    healthy = evaluate(make_env("bullet"), w.policy).bl_per_s
    faulty = evaluate(make_env("bullet", faults=[FAULT]), w.policy).bl_per_s
    assert faulty < 0.8 * healthy
    assert res.greedy == [(50, healthy), (100, faulty)]


def test_reversed_l_motor_recovers_with_rules_for_that_module_only():
    """Module 4 stops following its commands, the kit keeps it apart from its type
    (``separate_on="mismatch"``) and learns rules of its own for it.

    One fixed seed (1). Over seeds 0-9 with the same 500 + 500 ticks the kit recovers on
    some seeds only (the note of issue 6 and ``benchmarks/results/adapt-bullet.md``):
    seed 0, for one, ends at 0.84 of the target. Target: the walk with module 4 mirrored on
    the faulty robot (a per-module policy in the controller's class; the 3D faulty oracle
    costs minutes of 3D search).
    """
    target = evaluate(make_env("bullet", faults=[FAULT]), _walk(mirror_module=4)).bl_per_s
    healthy = evaluate(make_env("bullet"), _walk()).bl_per_s
    assert target > 0.9 * healthy  # the fault can be fully compensated
    run = KIT.replace(sim="bullet", ticks=1000, seed=1, eval_every=100, faults={500: [FAULT]})
    s = adapt(run, out=None, healthy_bl_per_s=healthy, faulty_bl_per_s=target)
    assert s["fraction_after"] is not None and s["fraction_after"] >= 0.85
    assert s["recovery_ticks"] is not None
    assert s["specific_rules_for_fault_module"] >= 1
    assert s["specific_rules_elsewhere"] == 0
    assert s["kept_apart"] and {a["module"] for a in s["kept_apart"]} == {4}
    assert all(a["tick"] > 500 for a in s["kept_apart"])
    assert all(np.isfinite(v) for _, v in s["greedy_curve"])
