"""Every run saves its configuration, and that configuration runs it again: the API, the
`--config` flag of reproduce and adapt, and the `config` command (tiny lite runs)."""

import json

import pytest

from multiped_lite.cli import main
from multiped_lite.config import KIT, PAPER, Experiment, read_config
from multiped_lite.experiments import adapt, reproduce, run_one
from multiped_lite.experiments.benchmark import experiment_for
from multiped_lite.experiments.core import TIMINGS, RunResult

ORACLE = {"max_period": 2}


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path_factory.getbasetemp() / "cache"))


def _numbers(summary: dict) -> dict:
    """A summary as stored (JSON), without its timings."""
    return {k: v for k, v in json.loads(json.dumps(summary)).items() if k not in TIMINGS}


def test_the_runners_take_an_experiment_only():
    for run in (reproduce, adapt):
        with pytest.raises(TypeError, match=r"config=\{'seed': 1\} must be a multiped_lite"):
            run({"seed": 1}, out=None)
        with pytest.raises(TypeError, match="seed"):
            run(seed=1, out=None)  # (the fields of a run live in its Experiment)


def test_a_reproduce_summary_reproduces_itself(tmp_path):
    run = KIT.replace(pattern="SL", ticks=40, seed=3)
    first = reproduce(run, out=tmp_path, animate=False, oracle_settings=ORACLE)
    exp = read_config(tmp_path / "summary.json")
    assert exp == KIT.replace(pattern="SL", ticks=40, seed=3)
    again = reproduce(config=exp, out=None, oracle_settings=ORACLE)
    saved = json.loads((tmp_path / "summary.json").read_text())
    assert _numbers(saved) == _numbers(first) == _numbers(again)
    assert len(again["greedy_curve"]) == 1 and again["rules_general"] is not None
    assert isinstance(again, RunResult) and again.experiment == exp
    assert again.run.greedy == [tuple(g) for g in again["greedy_curve"]]
    assert again.network.rules_.to_records() == json.loads((tmp_path / "rules.json").read_text())


def test_an_adapt_summary_reproduces_itself(tmp_path):
    kw = dict(healthy_bl_per_s=0.1, faulty_bl_per_s=0.09)
    run = PAPER.replace(pattern="SL", ticks=40, seed=1, eval_every=10, faults={20: "reverse:2"})
    first = adapt(run, out=tmp_path, **kw)
    exp = read_config(tmp_path / "summary.json")
    assert exp == run == first.experiment
    again = adapt(config=exp, out=None, **kw)
    assert _numbers(first) == _numbers(again) and again["fault"] == "reverse:2"
    assert dict(again) == again.summary and again.run.ticks == 40
    assert again.network.rule_spans_ == first.network.rule_spans_
    changed = adapt(exp.replace(faults={30: "reverse:2"}, learner={"alpha": 0.2}), out=None, **kw)
    assert changed["at"] == 30 and changed["net_overrides"] == {"alpha": 0.2}
    assert changed["config"]["learner"]["search"]["alpha"] == 0.2


@pytest.mark.parametrize("method", ["spi", "q-independent", "evolution", "random", "walk"])
def test_a_benchmark_row_reproduces_itself(method):
    exp = experiment_for(method, pattern="SL", ticks=40, seed=2, eval_every=20)
    row = run_one(method, exp, 0.1)
    assert row["config"] == exp.to_dict() and row["method"] == method
    assert _numbers(run_one(method, Experiment.from_dict(row["config"]), 0.1)) == _numbers(row)


def test_the_config_command_writes_what_reproduce_runs(tmp_path, monkeypatch, capsys):
    import multiped_lite.baselines.oracle as oracle_module

    real = oracle_module.oracle  # the 2-tick search: fast
    monkeypatch.setattr(oracle_module, "oracle", lambda *a, **k: real(*a, **k, **ORACLE))
    path = tmp_path / "c.json"
    argv = ["config", "kit", "--pattern", "SL", "--ticks", "30", "--seed", "2"]
    assert main([*argv, "--set", "alpha=0.1", "--set", "exploration=type", "--out", str(path)]) == 0
    want = KIT.replace(
        pattern="SL", ticks=30, seed=2, learner={"alpha": 0.1, "exploration": "type"}
    )
    assert read_config(path) == want
    out = tmp_path / "run"
    assert main(["reproduce", "--config", str(path), "--out", str(out), "--no-gif"]) == 0
    assert "reproducing on lite (SL, 30 ticks, seed 2)" in capsys.readouterr().out
    assert read_config(out / "summary.json") == want
    # a run's summary as --config, with a flag changing it
    again = tmp_path / "again"
    argv = ["reproduce", "--config", str(out / "summary.json"), "--seed", "5", "--out", str(again)]
    assert main([*argv, "--no-gif"]) == 0
    assert read_config(again / "summary.json") == want.replace(seed=5)


def test_the_config_command_prints_a_preset_or_a_file(tmp_path, capsys):
    assert main(["config", "paper"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc.pop("format") == "multiped-lite-experiment" and doc.pop("version") == 1
    assert Experiment.from_dict(doc) == PAPER
    path = tmp_path / "p.json"
    path.write_text(json.dumps(doc))
    argv = ["config", str(path), "--set", "cycle_rule=return", "--fault", "stuck:1:0"]
    assert main([*argv, "--at", "10"]) == 0
    e = Experiment.from_dict(
        {
            k: v
            for k, v in json.loads(capsys.readouterr().out).items()
            if k not in ("format", "version")
        }
    )
    assert e == PAPER.replace(env={"cycle_rule": "return"}, faults={10: ["stuck:1:0"]})


def test_adapt_runs_a_config_file(tmp_path, monkeypatch, capsys):
    import multiped_lite.experiments.adaptation as adaptation

    monkeypatch.setattr(adaptation, "_oracles", lambda *a: (0.12, 0.1))  # no oracle search
    path = tmp_path / "c.json"
    argv = ["config", "--pattern", "SL", "--ticks", "60", "--fault", "reverse:2", "--at", "30"]
    assert main([*argv, "--out", str(path)]) == 0
    out = tmp_path / "run"
    assert main(["adapt", "--config", str(path), "--out", str(out)]) == 0
    assert "fault reverse:2 after tick 30 of 60" in capsys.readouterr().out
    s = json.loads((out / "summary.json").read_text())
    assert (s["fault"], s["at"], s["ticks"]) == ("reverse:2", 30, 60)
    assert Experiment.from_dict(s["config"]) == read_config(path)
    # --fault alone replaces the config's fault, at the config's tick
    assert main(["adapt", "--config", str(path), "--fault", "stuck:1:0", "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert (s["fault"], s["at"]) == ("stuck:1:0", 30)
