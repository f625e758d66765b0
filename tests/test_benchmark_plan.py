"""`BenchmarkPlan`: one checked, frozen plan of a benchmark's runs."""

import dataclasses

import pytest

from multiped_lite.config import KIT, PAPER
from multiped_lite.experiments import BenchmarkPlan, run_benchmark
from multiped_lite.experiments.plan import MAX_BENCHMARK_SEEDS, budget_of, experiment_for


def test_a_plan_is_frozen_and_its_lists_are_tuples():
    plan = BenchmarkPlan(sims=["lite"], methods=["walk", "spi"], patterns=["SL"], seeds=2)
    assert (plan.sims, plan.methods, plan.patterns) == (("lite",), ("walk", "spi"), ("SL",))
    assert plan == BenchmarkPlan(("lite",), ("walk", "spi"), ("SL",), 2)
    with pytest.raises(dataclasses.FrozenInstanceError):
        plan.seeds = 3


def test_the_jobs_are_every_sim_method_pattern_and_seed_with_its_budget():
    plan = BenchmarkPlan(methods=("spi-paper", "q-independent"), patterns=("SL", "SLS"), seeds=2)
    jobs = plan.jobs()
    assert [(m, e.pattern, e.seed) for m, e in jobs] == [
        (m, p, s) for m in plan.methods for p in plan.patterns for s in range(2)
    ]
    spi = [e for m, e in jobs if m == "spi-paper"]
    assert all(e == PAPER.replace(pattern=e.pattern, seed=e.seed) for e in spi)
    q = [e for m, e in jobs if m == "q-independent"]
    assert {(e.ticks, e.eval_every) for e in q} == {(1500 * 20, 50 * 20 // 4)}
    assert budget_of("spi", 100, 20, 50) == (100, 50) and budget_of("walk", 100, 3, 1) == (300, 1)
    assert experiment_for("spi", seed=5) == KIT.replace(seed=5)


def test_q_joint_on_a_long_robot_is_skipped_and_alone_is_nothing_to_run():
    plan = BenchmarkPlan(methods=("q-joint", "walk"), patterns=("SL", "SLSLSLSL"), seeds=1)
    assert plan.skipped == ["q-joint on SLSLSLSL: 3^8 joint actions is too many"]
    assert ("q-joint", "SLSLSLSL") not in {(m, e.pattern) for m, e in plan.jobs()}
    with pytest.raises(ValueError, match="nothing to run: q-joint on SLSLSLSL"):
        BenchmarkPlan(methods=("q-joint",), patterns=("SLSLSLSL",))


@pytest.mark.parametrize(
    "fields, exc, words",
    [
        ({"seeds": 0}, ValueError, "seeds=0 must be an integer in 1..1000"),
        ({"seeds": MAX_BENCHMARK_SEEDS + 1}, ValueError, "seeds=1001"),
        ({"methods": ("walk", "walk")}, ValueError, "names walk more than once"),
        ({"sims": ("ode",)}, ValueError, "unknown name 'ode'"),
        ({"patterns": ("SX",)}, ValueError, "patterns 'SX'"),
        ({"patterns": "SL"}, TypeError, "patterns='SL' must be a list or tuple"),
        ({"ticks": 10**6, "baseline_factor": 100}, ValueError, "x baseline_factor 100"),
        ({"eval_every": 0}, ValueError, "eval_every=0"),
    ],
)
def test_a_bad_plan_is_refused_naming_the_field(fields, exc, words):
    with pytest.raises(exc, match=words):
        BenchmarkPlan(**fields)


def test_checked_names_a_bad_value_by_its_label():
    labels = {"ticks": "--ticks", "baseline_factor": "--baseline-factor"}
    with pytest.raises(ValueError, match="--ticks 1500 x --baseline-factor 100000=150000000"):
        BenchmarkPlan.checked(labels, methods=("walk",), baseline_factor=100000)
    with pytest.raises(TypeError, match="no field seed"):
        BenchmarkPlan.checked(labels, seed=1)
    assert BenchmarkPlan.checked(labels, seeds=2) == BenchmarkPlan(seeds=2)


def test_run_benchmark_takes_a_plan():
    with pytest.raises(TypeError, match="must be a BenchmarkPlan"):
        run_benchmark({"seeds": 2})
