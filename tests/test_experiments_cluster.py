"""Fanning runs out (`multiped_lite.experiments.fanout`): in this process, local processes
and a Dask cluster (a `distributed.LocalCluster` here) give the same results."""

import json
import sys
import time

import pytest

from multiped_lite.cli import main
from multiped_lite.experiments import BenchmarkPlan, run_benchmark, run_method
from multiped_lite.experiments.benchmark import experiment_for
from multiped_lite.experiments.core import TIMINGS
from multiped_lite.experiments.fanout import InProcess, executor

distributed = pytest.importorskip("distributed")

BENCH = BenchmarkPlan(
    sims=("lite",),
    methods=("spi", "q-independent", "evolution", "walk"),
    patterns=("SL",),
    seeds=2,
    ticks=40,
    baseline_factor=2,
    eval_every=20,
)


@pytest.fixture(autouse=True)
def _fast_oracle(tmp_path_factory, monkeypatch):
    """A cache of this session's own, and the 2-tick oracle search (the runs do not
    depend on it; it is searched in this process, before the runs)."""
    import multiped_lite.baselines.oracle as oracle_module

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path_factory.getbasetemp() / "cache"))
    real = oracle_module.oracle
    monkeypatch.setattr(oracle_module, "oracle", lambda *a, **k: real(*a, **k, max_period=2))


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as c:
        yield c


def _runs(result: dict) -> list[dict]:
    return [{k: v for k, v in r.items() if k not in TIMINGS} for r in result["runs"]]


def test_a_benchmark_on_a_cluster_is_the_local_one(cluster, tmp_path):
    t0 = time.perf_counter()
    here = run_benchmark(BENCH, workers=1)
    t1 = time.perf_counter()
    there = run_benchmark(BENCH, cluster=cluster.scheduler_address, out=tmp_path)
    t2 = time.perf_counter()
    print(f"in this process {t1 - t0:.1f} s, on the LocalCluster {t2 - t1:.1f} s")
    assert _runs(here) == _runs(there) and here["summary"] == there["summary"]
    assert len(here["runs"]) == 8 and all(r["greedy_curve"] for r in here["runs"])
    assert json.loads((tmp_path / "benchmark.json").read_text())["summary"] == there["summary"]


def test_adaptation_runs_on_a_cluster_are_the_local_ones(cluster):
    jobs = [
        (
            m,
            experiment_for(
                m, pattern="SL", ticks=60, seed=s, eval_every=20, faults={30: "reverse:2"}
            ),
        )
        for m in ("spi", "evolution-restart")
        for s in (0, 1)
    ]
    with executor(cluster=cluster.scheduler_address) as ex:
        there = list(ex.map(run_method, *zip(*jobs, strict=True)))
    here = [run_method(m, e) for m, e in jobs]
    strip = [{k: v for k, v in r.items() if k not in TIMINGS} for r in here]
    assert strip == [{k: v for k, v in r.items() if k not in TIMINGS} for r in there]


def test_the_benchmark_command_takes_a_cluster(cluster, tmp_path, capsys):
    argv = ["benchmark", "--methods", "walk,random", "--patterns", "SL", "--seeds", "2"]
    argv += ["--ticks", "40", "--baseline-factor", "2", "--out", str(tmp_path / "c")]
    assert main([*argv, "--cluster", cluster.scheduler_address]) == 0
    argv[-1] = str(tmp_path / "w")
    assert main([*argv, "--workers", "2"]) == 0
    a, b = (json.loads((tmp_path / d / "benchmark.json").read_text()) for d in ("c", "w"))
    assert _runs(a) == _runs(b)
    assert "wrote" in capsys.readouterr().out


def test_executors_in_this_process_and_in_processes_agree():
    jobs = [
        (m, experiment_for(m, pattern="SL", ticks=40, seed=1)) for m in ("q-joint", "hillclimb")
    ]
    from multiped_lite.experiments import run_one

    with executor(workers=1) as one, executor(workers=2, jobs=2) as two:
        assert isinstance(one, InProcess)
        a = list(one.map(run_one, *zip(*jobs, strict=True)))
        b = list(two.map(run_one, *zip(*jobs, strict=True)))
    assert [{k: v for k, v in r.items() if k not in TIMINGS} for r in a] == [
        {k: v for k, v in r.items() if k not in TIMINGS} for r in b
    ]
    failed = InProcess().submit(int, "x")
    with pytest.raises(ValueError):
        failed.result()


def test_without_dask_the_error_names_the_extra(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed fails
    with pytest.raises(ImportError, match=r"multiped-lite\[cluster\]"):
        with executor(cluster="tcp://127.0.0.1:8786"):
            pass
    assert main(["benchmark", "--methods", "walk", "--cluster", "tcp://127.0.0.1:8786"]) == 2
    err = capsys.readouterr().err
    assert "multiped-lite[cluster]" in err and err.count("\n") == 1


def test_an_unreachable_scheduler_is_a_user_error(tmp_path, monkeypatch, capsys):
    import multiped_lite.experiments.fanout as fanout

    argv = ["benchmark", "--methods", "walk", "--patterns", "SL", "--seeds", "1"]
    argv += ["--out", str(tmp_path), "--cluster", "tcp://127.0.0.1:9"]
    monkeypatch.setattr(fanout, "CONNECT_TIMEOUT_S", 2)
    t0 = time.perf_counter()
    assert main(argv) == 2
    assert time.perf_counter() - t0 < 60
    assert "multiped-lite: error:" in capsys.readouterr().err
    with pytest.raises(ValueError, match="give one"):
        with executor(workers=2, cluster="tcp://127.0.0.1:9"):
            pass
