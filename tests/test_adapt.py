"""Adaptation: fault schedules in training, recovery metrics, checkpoints across a fault, CLI."""

import json

import numpy as np
import pytest

from multiped_lite import RobotSpec, make_env
from multiped_lite.baselines.evolution import evolve
from multiped_lite.baselines.qlearning import QLearning
from multiped_lite.baselines.simple import FixedPolicy, hand_policy
from multiped_lite.checkpoint import CheckpointError, read_checkpoint, resume
from multiped_lite.cli import main
from multiped_lite.config import KIT, EnvConfig
from multiped_lite.experiments import build
from multiped_lite.experiments.adaptation import (
    adapt,
    check_timing,
    fault_rules,
    recovery_metrics,
    rule_acceptances,
    rule_scope,
    run_method,
)
from multiped_lite.experiments.benchmark import experiment_for
from multiped_lite.logic.predicates import (
    InputPredicate,
    NeuronPredicate,
    OutputPredicate,
    TypePredicate,
)
from multiped_lite.logic.rules import Rule
from multiped_lite.policy import evaluate
from multiped_lite.train import check_schedule, train

SPEC = RobotSpec()


def WalkController(spec):  # the hand-written walk, learning nothing
    return FixedPolicy(hand_policy("walk", spec))


def test_schedule_switches_the_training_and_the_evaluation_robot():
    env = make_env("lite")
    res = train(env, WalkController(SPEC), 200, eval_every=50, faults_at={100: ["reverse:4"]})
    healthy = evaluate(make_env("lite"), WalkController(SPEC).policy).bl_per_s
    faulty = evaluate(make_env("lite", faults=["reverse:4"]), WalkController(SPEC).policy).bl_per_s
    assert faulty < 0.8 * healthy  # the fault matters for this gait
    assert res.greedy == [(50, healthy), (100, healthy), (150, faulty), (200, faulty)]
    assert res.faults_at == {100: ["reverse:4"]}
    # the training robot changed after tick 100 (and the switch is not kept for a reset)
    plain = train(make_env("lite"), WalkController(SPEC), 200, eval_every=0)
    assert np.array_equal(res.forward_m[:100], plain.forward_m[:100])
    assert not np.allclose(res.forward_m[100:], plain.forward_m[100:])
    assert [str(f) for f in env.unwrapped.faults] == ["reverse:4"]
    assert env.unwrapped.options["faults"] == []
    # a repair later in the run: the walk gets its healthy speed back
    fixed = train(make_env("lite"), WalkController(SPEC), 150, faults_at={0: "reverse:4", 99: []})
    assert [v for _, v in fixed.greedy] == [faulty, healthy, healthy]


@pytest.mark.parametrize(
    "schedule, words",
    [
        ({200: ["reverse:4"]}, "outside the run"),
        ({-1: ["reverse:4"]}, "outside the run"),
        ({1.5: ["reverse:4"]}, "must be an integer"),
        ({10: ["reverse:9"]}, "module 9 is out of range"),
        ({10: ["bogus:1"]}, "unknown kind"),
        ([(10, "reverse:4")], "must be a dict"),
    ],
)
def test_bad_schedules_name_the_problem(schedule, words):
    with pytest.raises(ValueError, match=words):
        check_schedule(schedule, SPEC, 200)
    with pytest.raises(ValueError, match=words):
        train(make_env("lite"), WalkController(SPEC), 200, faults_at=schedule)


def test_check_timing():
    check_timing(0, 1, 6)
    for at, ticks, words in [(5, 5, "not inside"), (-1, 5, "not inside"), (True, 5, "integer")]:
        with pytest.raises((ValueError, TypeError), match=words):
            check_timing(at, ticks, 6)


def test_recovery_metrics_on_constructed_curves():
    def curve(values, every=50):
        return [(every * (k + 1), v) for k, v in enumerate(values)]

    # before: 0.08 at tick 100 (the fault acts after it); dip, back at 250, stays
    m = recovery_metrics(curve([0.05, 0.08, 0.02, 0.07, 0.09, 0.095]), 100, 0.1, 0.1)
    assert m["fraction_before"] == pytest.approx(0.8)
    assert m["fraction_just_after"] == pytest.approx(0.2)
    assert m["fraction_after"] == pytest.approx(0.95)
    assert m["recovery_ticks"] == 250 - 100
    # back at 200 but drops again at 250: only the final stretch counts
    assert (
        recovery_metrics(curve([0.1, 0.1, 0.09, 0.05, 0.09]), 100, 0.1, 0.1)["recovery_ticks"]
        == 150
    )
    # never back, or back only before the fault
    assert recovery_metrics(curve([0.1, 0.1, 0.0, 0.08]), 100, 0.1, 0.1)["recovery_ticks"] is None
    # good enough on the faulty robot right away: recovered at the first check
    m = recovery_metrics(curve([0.1, 0.1, 0.06, 0.06]), 100, 0.1, 0.07)
    assert m["recovery_ticks"] == 50 and m["fraction_after"] == pytest.approx(0.06 / 0.07)
    # fault from the start: nothing before it; missing (None) points are skipped
    m = recovery_metrics([(50, None), (100, 0.09)], 0, 0.1, 0.1)
    assert m["fraction_before"] is None and m["recovery_ticks"] == 100
    assert recovery_metrics([], 10, 0.1, 0.1)["fraction_after"] is None


def _rule(premise, symbol="back"):
    return Rule(tuple(premise), OutputPredicate(symbol), 0.1, 10, 4.0)


def test_rule_scope_agrees_with_the_rules():
    x = InputPredicate(1, 2)
    for premise in [
        (),
        (x,),
        (NeuronPredicate(4), x),
        (NeuronPredicate(12),),
        (TypePredicate("L"), x),
    ]:
        r = _rule(premise)
        assert rule_scope(r.formula) == (r.module, r.module_type), r.formula


def test_fault_rules_count_what_the_premise_names():
    x = InputPredicate(1, 2)
    f = {
        "g_old": _rule((x,)).formula,
        "m4_new": _rule((NeuronPredicate(4), x)).formula,
        "m4_new2": _rule((NeuronPredicate(4),), "forward").formula,
        "m2_new": _rule((NeuronPredicate(2), x)).formula,
        "type_new": _rule((TypePredicate("L"),)).formula,
        "g_back": _rule((x,), "mid").formula,
        "m4_old": _rule((NeuronPredicate(4), InputPredicate(2, 0))).formula,
        "g_gone": _rule((InputPredicate(2, 1),)).formula,
    }
    spans = {
        f["g_old"]: [[10, None]],  # accepted before the fault, kept
        f["m4_old"]: [[20, 90]],  # accepted and dropped before the fault
        f["m4_new"]: [[150, 300], [400, None]],  # accepted twice after: counted once
        f["m4_new2"]: [[101, None]],
        f["m2_new"]: [[250, None]],
        f["type_new"]: [[120, None]],
        f["g_back"]: [[30, 140], [200, None]],  # dropped after the fault, back later
        f["g_gone"]: [[50, 160]],  # in the rule base at the fault, dropped after it
    }
    r = fault_rules(spans, 100, [4])
    assert r["specific_rules_for_fault_module"] == 2
    assert r["specific_rules_elsewhere"] == 1
    assert r["rules_after_fault"] == {"general": 1, "type": {"L": 1}, "module": {"2": 1, "4": 2}}
    assert r["fault_module_rules"] == sorted([f["m4_new"], f["m4_new2"]])
    assert r["rules_at_fault"] == 3 and r["rules_at_fault_kept"] == 2  # at the end still
    assert len(rule_acceptances(spans)) == 10
    none = fault_rules(spans, 100, [])  # a friction fault names no module
    assert none["specific_rules_for_fault_module"] == 0 and none["specific_rules_elsewhere"] == 3


def _same(a, b):
    for k in ("obs", "actions", "forward_m", "progress_m"):
        assert np.array_equal(getattr(a, k), getattr(b, k)), k
    assert a.cycles == b.cycles and a.greedy == b.greedy and a.faults_at == b.faults_at


@pytest.mark.parametrize("at", [70, 150])  # the checkpoint (tick 130) after / before the fault
def test_resume_across_a_fault_is_bitwise(tmp_path, at):
    path = tmp_path / "run.npz"
    schedule = {at: ["reverse:4", "friction:0.5"]}

    def run(**kw):
        env, net = build(KIT.replace(seed=3, env=EnvConfig(cycle_rule="return")))
        return train(env, net, 200, seed=1, eval_every=40, faults_at=schedule, **kw)

    whole = run()
    run(checkpoint_path=path, checkpoint_every=130)
    header, arrays = read_checkpoint(path)
    assert header["tick"] == 130
    assert header["faults_at"] == {str(at): ["reverse:4", "friction:0.5"]}
    assert header["env_options"]["faults"] == []  # the robot as it was at the start
    _same(resume(path), whole)
    # without its schedule the run cannot be replayed past the fault: detected
    if at < 130:
        bad = tmp_path / "no-schedule.npz"
        np.savez(bad, header=np.array(json.dumps({**header, "faults_at": {}})), **arrays)
        with pytest.raises(CheckpointError, match="does not reproduce"):
            resume(bad)


def test_qlearning_resume_with_a_fault_from_the_start(tmp_path):
    path = tmp_path / "q.npz"
    kw = dict(seed=2, eval_every=30, faults_at={0: "stuck:1:2"})
    whole = train(make_env("lite"), QLearning(random_state=5), 90, **kw)
    train(
        make_env("lite"),
        QLearning(random_state=5),
        90,
        checkpoint_path=path,
        checkpoint_every=50,
        **kw,
    )
    _same(resume(path), whole)
    assert set(whole.obs[2:, 0].tolist()) == {2}  # module 1 stuck down: the input shows it


def test_evolution_continues_from_a_population():
    env = make_env("lite")
    first = evolve(env, 300, seed=1)
    assert len(first.parents) == 4 and first.parents[0].shape == (4, SPEC.n_modules)
    env.unwrapped.set_faults(["reverse:4"], persist=True)
    again = evolve(env, 200, seed=2, parents=first.parents)
    assert again.ticks_used >= 200 and again.curve[0][0] == 12  # re-evaluated from tick 0
    with pytest.raises(ValueError, match="parents must be tables"):
        evolve(env, 100, parents=[np.zeros((3, 6), dtype=int)])


@pytest.mark.parametrize("method", ["q-independent", "evolution", "evolution-restart"])
def test_baselines_under_a_fault_count_every_tick(method):
    exp = experiment_for(method, ticks=400, faults={200: ["reverse:4"]})
    row = run_method(method, exp)
    ticks = [t for t, _ in row["greedy_curve"]]
    assert ticks == list(range(50, 401, 50))
    assert (row["method"], row["fault"], row["at"], row["config"]) == (
        method, "reverse:4", 200, exp.to_dict()
    )  # fmt: skip
    m = recovery_metrics(row["greedy_curve"], 200, 0.12, 0.12)
    assert m["fraction_before"] is not None and m["fraction_after"] is not None


def test_adapt_writes_summary_and_plot(tmp_path):
    run = KIT.replace(ticks=300, faults={150: ["reverse:4"]})
    s = adapt(run, out=tmp_path, healthy_bl_per_s=0.12, faulty_bl_per_s=0.11)
    saved = json.loads((tmp_path / "summary.json").read_text())
    for key in (
        "sim", "pattern", "seed", "ticks", "fault", "at", "fraction_before", "fraction_after",
        "recovery_ticks", "specific_rules_for_fault_module", "specific_rules_elsewhere",
        "oracle_healthy_bl_per_s", "oracle_faulty_bl_per_s", "rules_after_fault", "greedy_curve",
    ):  # fmt: skip
        assert key in saved, key
    assert saved["oracle_faulty_bl_per_s"] == 0.11 and saved["at"] == 150
    assert saved["fraction_after"] == pytest.approx(saved["greedy_curve"][-1][1] / 0.11)
    assert s["fault_modules"] == [4]
    assert (tmp_path / "adaptation.png").stat().st_size > 10_000
    assert (tmp_path / "rules.md").exists() and (tmp_path / "rules.json").exists()
    # besides the summary: the trained network and its run, on the faulty robot
    assert s.experiment == run and s.run.faults_at == {150: ["reverse:4"]}
    assert s.network.rules_.to_records() == json.loads((tmp_path / "rules.json").read_text())
    assert [list(g) for g in s.run.greedy] == saved["greedy_curve"]
    assert json.loads(json.dumps(s)) == saved | {"wall_s": s["wall_s"]} and dict(s) == s.summary


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--fault", "reverse:9"], "module 9 is out of range"),
        (["--fault", "bogus:1"], "unknown kind"),
        (["--fault", "reverse"], "expected the form reverse:MODULE"),
        (["--fault", "stuck:2:7"], "level 7 is out of range"),
        (["--at", "3000"], "--at=3000 must be an integer in 0..2999"),
        (["--at", "500", "--ticks", "400"], "--at=500 must be an integer in 0..399"),
        (["--at", "-5"], "--at=-5 must be an integer in 0..2999"),
        (["--sim", "mujoco"], "unknown simulator"),
        (["--pattern", "SLX"], "pattern"),
        (["--fault", ","], "--fault ',' is empty"),
    ],
)
def test_adapt_cli_errors_are_one_line_with_status_2(argv, words, capsys):
    assert main(["adapt", *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and words in err


def test_adapt_cli_runs(tmp_path, monkeypatch, capsys):
    import multiped_lite.experiments.adaptation as adapt_mod

    monkeypatch.setattr(adapt_mod, "_oracles", lambda *a: (0.12, 0.1))  # no oracle search
    out = tmp_path / "run"
    argv = ["adapt", "--fault", "stuck:4:0", "--at", "100", "--ticks", "200", "--out", str(out)]
    assert main(argv) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["fault"] == "stuck:4:0" and s["ticks"] == 200 and s["oracle_faulty_bl_per_s"] == 0.1
    assert "wrote" in capsys.readouterr().out


def test_benchmark_table_counts_recovered_seeds():
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "adapt.py"
    spec = importlib.util.spec_from_file_location("adapt_benchmark", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    rows = []
    for seed, (rec, after, m4) in enumerate([(300, 0.9, 2), (1500, 0.88, 0), (None, 0.4, 1)]):
        rows.append(
            {"fault": "reverse:4", "method": "spi", "seed": seed, "at": 1500, "ticks": 3000}
            | {"fraction_before": 0.5, "fraction_just_after": 0.3, "fraction_after": after}
            | {"recovery_ticks": rec, "specific_rules_for_fault_module": m4}
            | {"specific_rules_elsewhere": 0}
        )
    (s,) = bench.summarize(rows)
    assert (s["seeds_recovered"], s["seeds_recovered_within_1000"]) == (2, 1)
    assert s["recovery_ticks_median"] == 900 and s["fraction_after_median"] == 0.88
    assert s["seeds_with_fault_module_rules"] == 2 and s["after"] == 1500
    assert "| reverse:4 | spi | 3 | 1500 / 1500 |" in bench.markdown_table([s])
