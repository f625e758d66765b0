"""The reproduction pipeline and the benchmark runner, on small budgets (lite model)."""

import json
from pathlib import Path

import pytest

from multiped_lite.cli import main
from multiped_lite.config import KIT, preset
from multiped_lite.experiments import build, reproduce
from multiped_lite.experiments.artefacts import rules_markdown
from multiped_lite.experiments.benchmark import (
    BenchmarkPlan,
    markdown_table,
    rescore,
    run_benchmark,
)
from multiped_lite.experiments.core import TIMINGS, rule_counts


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path_factory.getbasetemp() / "cache"))


def test_reproduce_writes_every_artefact(tmp_path):
    run = KIT.replace(pattern="SLSL", ticks=150, seed=1)
    s = reproduce(run, out=tmp_path, oracle_settings={"max_period": 2})
    for f in [
        "summary.json",
        "learning_curve.png",
        "gait.png",
        "filmstrip.png",
        "walk.gif",
        "rules.md",
        "rules.json",
        "history.npz",
    ]:
        assert (tmp_path / f).stat().st_size > 0, f
    saved = json.loads((tmp_path / "summary.json").read_text())
    for key in [
        "sim",
        "pattern",
        "seed",
        "ticks",
        "oracle_bl_per_s",
        "final_bl_per_s",
        "fraction_of_oracle",
        "ticks_to_85pct",
        "rules_general",
        "rules_specific",
        "rules_deciding",
        "controller_ms_per_tick",
    ]:
        assert key in saved
    assert set(saved["rules_deciding"]) == {"general", "type", "module"}
    assert saved["fraction_of_oracle"] == pytest.approx(
        saved["final_bl_per_s"] / saved["oracle_bl_per_s"]
    )
    assert s["oracle_bl_per_s"] > 0 and saved["ticks"] == 150
    assert [t for t, _ in saved["greedy_curve"]] == [50, 100, 150]


def test_deciding_rules_are_those_module_view_marks(toy_net):
    """On the phase toy module rules decide; `deciding_rules` names each with the cells it
    decides, exactly the cells `ModuleView` marks by that rule."""
    from multiped_lite.experiments.core import deciding_rules
    from multiped_lite.widgets import ModuleView

    net = toy_net
    got = deciding_rules(net, [(0,), (1,)])
    assert got["module"], "the toy's module rules decide"
    cells = ModuleView(net).cells()
    by_id = {r.id: r for r in net.rules_}
    for kind in ("type", "module"):
        for entry in got[kind]:
            assert entry["scope"] == by_id[entry["id"]].scope
            for phase, module in entry["cells"]:
                cell = cells[(tuple(phase), module)]
                assert cell["rule"] == entry["id"] and cell["scope"] == kind
    marked = {k for k, c in cells.items() if c["scope"] == "module"}
    assert marked == {(tuple(p), m) for e in got["module"] for p, m in e["cells"]}
    general = {c["rule"] for c in cells.values() if c["scope"] == "general"}
    assert got["general"] == len(general)


def test_greedy_speed_gives_the_phases_of_the_measured_gait():
    from multiped_lite.experiments.core import env_of, greedy_speed
    from multiped_lite.gaits import gait_table
    from multiped_lite.policy import TablePolicy, evaluate

    exp = KIT.replace(pattern="SLSL")
    pi = TablePolicy.from_gait(gait_table("walk", exp.spec), exp.spec.n_levels)

    class Net:  # a network stand-in: only its greedy policy is used
        greedy_action = staticmethod(pi.act)

    env = env_of(exp)
    speed, phases = greedy_speed(env, Net)
    assert speed == evaluate(env, pi.act)
    env.close()
    assert len(phases) == speed.period == 4
    assert phases == sorted({(int(a), int(b)) for a, b in phases})


def test_reproduce_without_animation_removes_an_earlier_runs_gif(tmp_path):
    (tmp_path / "walk.gif").write_bytes(b"GIF89a of an earlier run")
    (tmp_path / "notes.txt").write_text("mine")
    run = KIT.replace(pattern="SL", ticks=30)
    reproduce(run, out=tmp_path, animate=False, oracle_settings={"max_period": 2})
    assert not (tmp_path / "walk.gif").exists(), "no stale animation beside this run's files"
    assert (tmp_path / "notes.txt").read_text() == "mine" and (tmp_path / "gait.png").exists()


def test_rule_table_and_counts():
    _, net = build(KIT.replace(pattern="SLSL"))
    assert rule_counts(net.rules_) == {"general": 0, "type": {}, "module": {}}
    assert rules_markdown(net.rules_).startswith("| id | scope |")
    with pytest.raises(ValueError, match="unknown variant"):
        reproduce(preset("magic"), out=None)


def test_benchmark_is_independent_of_parallelism(tmp_path):
    kw = dict(
        sims=("lite",),
        methods=("q-independent", "evolution", "random", "walk"),
        patterns=("SL",),
        seeds=2,
        ticks=40,
        baseline_factor=2,
        eval_every=20,
    )
    plan = BenchmarkPlan(**kw)
    one = run_benchmark(plan, workers=1)
    two = run_benchmark(plan, workers=2, out=tmp_path)

    def strip(rows):  # timings differ from run to run, nothing else may
        return [{k: v for k, v in r.items() if k not in TIMINGS} for r in rows]

    assert strip(one["runs"]) == strip(two["runs"])
    assert {(r["method"], r["seed"]) for r in one["runs"]} == {
        (m, s) for m in kw["methods"] for s in range(2)
    }
    for f in ["benchmark.json", "benchmark.md", "benchmark.png"]:
        assert (tmp_path / f).exists()
    table = markdown_table(two["summary"])
    assert "evolution" in table and table.count("\n") == 2 + 4
    evo = [r for r in one["runs"] if r["method"] == "evolution"]
    assert all(r["ticks"] == 80 for r in evo), "baselines get baseline_factor x the budget"


def test_benchmark_merge_adds_methods_and_replaces_reruns(tmp_path):
    kw = dict(sims=("lite",), patterns=("SL",), seeds=2, ticks=40, baseline_factor=2)
    first = run_benchmark(BenchmarkPlan(methods=("random", "walk"), **kw), workers=1, out=tmp_path)
    plan = BenchmarkPlan(methods=("walk", "hillclimb"), **kw)
    merged = run_benchmark(plan, workers=1, out=tmp_path, merge=True)
    assert merged["methods"] == ["random", "walk", "hillclimb"]
    keys = sorted((r["method"], r["seed"]) for r in merged["runs"])
    assert keys == sorted((m, s) for m in ("random", "walk", "hillclimb") for s in range(2))

    def runs_of(result, method):  # (as stored: JSON has lists where a run has tuples)
        return json.loads(json.dumps([r for r in result["runs"] if r["method"] == method]))

    assert runs_of(first, "random") == runs_of(merged, "random"), "kept as they were"
    assert {s["method"] for s in merged["summary"]} == {"random", "walk", "hillclimb"}
    on_disk = json.loads((tmp_path / "benchmark.json").read_text())
    assert len(on_disk["runs"]) == 6
    with pytest.raises(ValueError, match="ticks=40"):
        run_benchmark(
            BenchmarkPlan(methods=("walk",), **{**kw, "ticks": 60}), out=tmp_path, merge=True
        )
    (tmp_path / "benchmark.json").write_text("{}")
    assert main(["benchmark", "--methods", "walk", "--out", str(tmp_path), "--merge"]) == 2


def test_benchmark_rescore_measures_the_stored_runs_against_new_oracles(tmp_path, capsys):
    """The runs stay; their fractions and ticks to 85% follow the oracle they are measured
    against, and the old oracles are kept."""
    kw = dict(sims=("lite",), patterns=("SL",), seeds=2, ticks=40, baseline_factor=2)
    first = run_benchmark(BenchmarkPlan(methods=("walk",), **kw), workers=1, out=tmp_path)
    first = json.loads(json.dumps(first))
    (old,) = first["oracles"].values()
    again = rescore(tmp_path, oracles={"lite/SL": 2 * old})
    assert again["rescored_from"] == [first["oracles"]] and again["oracles"] == {"lite/SL": 2 * old}
    for a, b in zip(first["runs"], again["runs"], strict=True):
        assert a["greedy_curve"] == b["greedy_curve"] and a["final_bl_per_s"] == b["final_bl_per_s"]
        assert b["fraction_of_oracle"] == pytest.approx(a["fraction_of_oracle"] / 2)
        assert b["ticks_to_85pct"] is None  # the walk is not at 85% of twice its oracle
    on_disk = json.loads((tmp_path / "benchmark.json").read_text())
    assert on_disk["summary"] == json.loads(json.dumps(again["summary"]))
    assert (tmp_path / "benchmark.md").read_text() == markdown_table(again["summary"])
    # the command: today's (shipped or cached) oracle, which is the first one here
    assert main(["benchmark", "--rescore", "--out", str(tmp_path)]) == 0
    assert json.loads((tmp_path / "benchmark.json").read_text())["oracles"] == first["oracles"]
    assert "rescored" in capsys.readouterr().out
    with pytest.raises(ValueError, match="no benchmark.json to rescore"):
        rescore(tmp_path / "nothing")
    with pytest.raises(ValueError, match="oracle lite/SL"):
        rescore(tmp_path, oracles={"lite/SL": float("nan")})
    assert main(["benchmark", "--rescore", "--merge", "--out", str(tmp_path)]) == 2


def test_cli_errors(capsys):
    assert main(["reproduce", "--sim", "ode"]) == 2
    assert main(["reproduce", "--variant", "magic"]) == 2
    assert main(["benchmark", "--methods", "spi,telepathy"]) == 2
    assert main(["benchmark", "--patterns", "SLX"]) == 2
    err = capsys.readouterr().err
    assert "unknown simulator 'ode'" in err and "telepathy" in err and "magic" in err


def test_an_ablation_result_is_rescored_against_a_new_oracle(tmp_path):
    import importlib.util

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "ablation.py"
    spec = importlib.util.spec_from_file_location("ablation_benchmark", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    runs = [
        {"variant": "kit", "seed": s, "fraction": f, "ticks_to_85pct": t}
        | {"controller_ms_per_tick": 1.0}
        for s, f, t in [(0, 0.9, 700), (1, 0.5, None), (2, 0.8, None)]
    ]
    result = {"sim": "lite", "pattern": "SLSLSL", "ticks": 1500, "seeds": [0, 1, 2]}
    result |= {"oracle_bl_per_s": 0.1, "walk_fraction": 0.8, "runs": runs}
    result["table"] = [bench.table_row("kit", runs, 0.8)]
    f = tmp_path / "r.json"
    f.write_text(json.dumps(result))
    out = bench.rescore(f, 0.12)
    assert [round(r["fraction"], 6) for r in out["runs"]] == [0.75, round(0.5 / 1.2, 6), 0.666667]
    assert out["walk_fraction"] == pytest.approx(0.8 / 1.2) and out["oracle_bl_per_s"] == 0.12
    (row,) = out["table"]
    assert row["seeds_at_85pct"] == 0 and row["seeds_at_walk"] == 2
    assert json.loads(f.read_text()) == out and "0.67 [" in f.with_suffix(".md").read_text()
    with pytest.raises(SystemExit, match="seed 0 ends at 85% of the new oracle"):
        f.write_text(json.dumps(result))
        bench.rescore(f, 0.101)


def test_a_ppo_result_is_rescored_from_its_greedy_curves(tmp_path):
    import importlib.util

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "ppo.py"
    spec = importlib.util.spec_from_file_location("ppo_benchmark", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    curves = [[[250, 0.0], [500, 0.09], [750, 0.1]], [[250, 0.02], [500, 0.04], [750, 0.05]]]
    runs = [
        {"seed": s, "wall_s": 1.0, "ticks_to_85pct": None, "greedy_curve": c}
        for s, c in enumerate(curves)
    ]
    for run in runs:
        run["fraction_at"] = {"500": 0.0, "750": 0.0}  # (stale: recomputed from the curves)
    entry = {"pattern": "SLSLSL", "seeds": [0, 1], "budget": 750, "oracle_bl_per_s": 0.2}
    entry |= {"marks": {"500": {}, "750": {}}, "runs": runs}
    f = tmp_path / "ppo.json"
    f.write_text(json.dumps({"sims": {"bullet": entry}}))
    out = bench.rescore(f, "bullet", 0.1)["sims"]["bullet"]
    assert out["runs"][0]["fraction_at"] == {"500": pytest.approx(0.9), "750": pytest.approx(1)}
    assert [r["ticks_to_85pct"] for r in out["runs"]] == [500, None]
    assert out["marks"]["750"]["seeds_at_85pct"] == 1 and out["oracle_bl_per_s"] == 0.1
    assert out["rescored_from_oracle_bl_per_s"] == [0.2]
    assert "| bullet | SLSLSL | 750 | 2 |" in f.with_suffix(".md").read_text()
