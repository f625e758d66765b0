"""Methods × seeds × robots under one tick-budget accounting, fanned out to an executor.

Every simulated control tick a learner uses counts: the online learners (SPI, Q-learning,
hill climbing, random, PPO) use one per training tick; the evolution strategy uses every tick of
every evaluation of every population member. The greedy speed of each learner is measured
on a separate copy of the robot every `eval_every` ticks (measuring is free for all of
them). The runs are a :class:`~multiped_lite.experiments.plan.BenchmarkPlan`, checked when
it is made; each is one :class:`~multiped_lite.config.Experiment` (`BenchmarkPlan.jobs`),
seeded and independent of the others and of where and in which order it runs (local
processes or a Dask cluster: `multiped_lite.experiments.fanout`); each row of the result is
its summary (`core.Summary`) with its method::

    plan = BenchmarkPlan(methods=("spi", "q-independent"), seeds=3, ticks=600)
    result = run_benchmark(plan, workers=2, out="out/benchmark")
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from multiped_lite.config import Experiment
from multiped_lite.limits import check_int, check_real

from .artefacts import Artefacts
from .core import Summary, env_of, train_run
from .fanout import executor
from .plan import METHODS, SPI_PRESETS, BenchmarkPlan, experiment_for

__all__ = [
    "ARTEFACTS",
    "METHODS",
    "BenchmarkPlan",
    "best_so_far",
    "experiment_for",
    "markdown_table",
    "previous_result",
    "run_benchmark",
    "run_one",
    "summarize",
    "value_at",
]

ARTEFACTS = ("benchmark.json", "benchmark.md", "benchmark.png")
"""The files `run_benchmark` writes to its `out` folder."""


def best_so_far(points: list[tuple[int, float]], ticks: list[int]) -> list[tuple[int, float]]:
    """Best-so-far value of a (ticks used, value) sequence sampled at `ticks` (None before
    the first value)."""
    out, k, best = [], 0, None
    for t in ticks:
        while k < len(points) and points[k][0] <= t:
            best = points[k][1]
            k += 1
        out.append((t, best))
    return out


def _marks(exp: Experiment) -> list[int]:
    return list(range(exp.eval_every, exp.ticks + 1, exp.eval_every)) or [exp.ticks]


def _random_curve(exp: Experiment, res) -> list[tuple[int, float]]:
    """The random policy's own walked speed over each `eval_every` ticks."""
    spec, every = exp.spec, exp.eval_every
    f = np.concatenate([[0.0], res.forward_m])
    scale = spec.body_length_m * every * spec.tick_s
    return [(t, float((f[t] - f[t - every]) / scale)) for t in _marks(exp)]


_ONLINE = ("q-independent", "q-joint", "hillclimb", "random", "ppo")
"""The baselines that learn online through `train` (a controller of `_learner`)."""


def _learner(method: str, exp: Experiment):
    """The baseline controller of `method` (None for SPI: the experiment's own network)."""
    spec, seed = exp.spec, exp.seed
    if method.startswith("q-"):
        from multiped_lite.baselines.qlearning import QLearning

        return QLearning(spec.pattern, spec.n_levels, mode=method[2:], random_state=seed)
    if method == "hillclimb":
        from multiped_lite.baselines.hillclimb import HillClimb

        return HillClimb(spec.pattern, spec.n_levels, random_state=seed)
    if method == "ppo":
        from multiped_lite.baselines.ppo import PPOLearner

        return PPOLearner(spec.pattern, spec.n_levels, random_state=seed)
    if method == "random":
        from multiped_lite.baselines.simple import RandomPolicy

        return RandomPolicy(spec.pattern, spec.n_levels, random_state=seed)
    return None


def _played(method: str, exp: Experiment) -> list:
    """The curve of a method that does not train online: evolution, the hand walk."""
    env = env_of(exp)
    try:
        if method == "evolution":
            from multiped_lite.baselines.evolution import evolve

            return best_so_far(evolve(env, exp.ticks, seed=exp.seed).curve, _marks(exp))
        from multiped_lite.baselines.simple import hand_policy
        from multiped_lite.policy import evaluate

        v = evaluate(env, hand_policy("walk", exp.spec)).bl_per_s
        return [(t, v) for t in range(exp.eval_every, exp.ticks + 1, exp.eval_every)] or [
            (exp.ticks, v)
        ]
    finally:
        env.close()


def run_one(method: str, experiment: Experiment, oracle_bl_per_s: float | None = None) -> dict:
    """One seeded run of one method: its summary (`core.Summary`, measured against
    `oracle_bl_per_s` if given) with the method."""
    if not isinstance(method, str) or method not in METHODS:
        raise ValueError(f"unknown method {method!r}: use one of {', '.join(METHODS)}")
    t0 = time.perf_counter()
    controller = res = None
    if method in SPI_PRESETS or method in _ONLINE:
        controller, res = train_run(experiment, _learner(method, experiment))
        curve = _random_curve(experiment, res) if method == "random" else res.greedy
    else:
        curve = _played(method, experiment)
    final = curve[-1][1] if curve else None
    row = Summary.of(
        experiment, curve, oracle=oracle_bl_per_s, final=final, controller=controller, result=res
    )
    row.wall_s = time.perf_counter() - t0
    return {"method": method, **row.to_dict()}


def run_benchmark(
    plan: BenchmarkPlan | None = None,
    *,
    workers: int | None = None,
    out: str | Path | None = None,
    merge: bool = False,
    cluster: str | None = None,
) -> dict:
    """Run every (sim, method, pattern, seed) of `plan` (default: `BenchmarkPlan()`);
    summarize medians and spreads per method.

    The runs go to `workers` local processes (default: one per CPU; 1: in this process)
    or to the Dask scheduler at `cluster` (`fanout.executor`). `merge`: add these runs to
    the ``benchmark.json`` already in `out` (same ticks and baseline factor), replacing
    the runs of the same (method, sim, pattern, seed).
    """
    plan = BenchmarkPlan() if plan is None else plan
    if not isinstance(plan, BenchmarkPlan):
        raise TypeError(f"plan={plan!r} must be a BenchmarkPlan")
    check_int(workers, "workers", 1, none_ok=True)
    jobs = plan.jobs()
    files = Artefacts(out, ARTEFACTS)
    old = (
        previous_result(files.folder, plan.ticks, plan.baseline_factor) if merge and files else None
    )
    with executor(workers, cluster, len(jobs)) as ex:
        oracles = _oracles(plan)
        refs = [oracles[(e.sim, e.pattern)] for _, e in jobs]
        rows = list(ex.map(run_one, *zip(*jobs, strict=True), refs))
    result = {
        "sims": list(plan.sims),
        "methods": list(plan.methods),
        "patterns": list(plan.patterns),
        "seeds": plan.seeds,
        "ticks": plan.ticks,
        "baseline_factor": plan.baseline_factor,
        "oracles": {f"{s}/{p}": v for (s, p), v in oracles.items()},
        "skipped": sorted(set(plan.skipped)),
        "runs": rows,
    }
    if old is not None:
        result = _merged(old, result)
    result["summary"] = summarize(result["runs"], spi_ticks=plan.ticks)
    _write(files, result)
    return result


def rescore(out: str | Path, oracles: dict[str, float] | None = None) -> dict:
    """The benchmark in folder `out` measured again against today's oracles (its runs do not
    depend on them): every run's ``oracle_bl_per_s``, ``fraction_of_oracle`` and
    ``ticks_to_85pct``, the summary and the files; the oracles it had are kept in
    ``rescored_from``. `oracles` (``{"sim/pattern": BL/s}``): use these instead of
    ``oracle()`` (which searches a robot whose oracle is not shipped or cached)."""
    from multiped_lite.baselines.oracle import oracle
    from multiped_lite.robot import RobotSpec
    from multiped_lite.train import ticks_to

    files = Artefacts(out, ARTEFACTS)
    result = previous_result(files.folder) if files else None
    if result is None:
        raise ValueError(f"no benchmark.json to rescore in {out}")
    given = dict(oracles or {})
    now = {}
    for key in result["oracles"]:
        sim, _, pattern = key.partition("/")
        v = given[key] if key in given else oracle(sim, RobotSpec(pattern=pattern)).bl_per_s
        now[key] = check_real(v, f"oracle {key}", 0, open_lo=True)
    result.setdefault("rescored_from", []).append(result["oracles"])
    result["oracles"] = now
    for r in result["runs"]:
        o = now.get(f"{r['sim']}/{r['pattern']}")
        if o is None:
            raise ValueError(f"run {_key(r)} has no oracle in {sorted(now)}")
        final = r.get("final_bl_per_s")
        r["oracle_bl_per_s"] = o
        r["fraction_of_oracle"] = None if final is None else final / o
        r["ticks_to_85pct"] = ticks_to(r["greedy_curve"], 0.85 * o)
    result["summary"] = summarize(result["runs"], spi_ticks=result["ticks"])
    _write(files, result)
    return result


def _oracles(plan: BenchmarkPlan) -> dict[tuple[str, str], float]:
    """The oracle speed of every (sim, pattern) of `plan` (searched here, cached)."""
    from multiped_lite.baselines.oracle import oracle
    from multiped_lite.robot import RobotSpec

    return {
        (s, p): oracle(s, RobotSpec(pattern=p)).bl_per_s for s in plan.sims for p in plan.patterns
    }


def _write(files: Artefacts, result: dict) -> None:
    """benchmark.json, benchmark.md and benchmark.png (nothing without a folder)."""
    if files:
        from multiped_lite import plots

        files.json("benchmark.json", result)
        files.text("benchmark.md", markdown_table(result["summary"]))
        files.figure("benchmark.png", plots.benchmark_curves(result))


def _key(run: dict) -> tuple:
    return run["method"], run["sim"], run["pattern"], run["seed"]


def _merged(old: dict, new: dict) -> dict:
    """`new`'s runs added to `old`'s, replacing the runs of the same key."""
    keys = {_key(r) for r in new["runs"]}
    out = dict(new)
    out["runs"] = [r for r in old["runs"] if _key(r) not in keys] + new["runs"]
    for name in ("methods", "sims", "patterns"):
        out[name] = list(dict.fromkeys([*old[name], *new[name]]))
    out["oracles"] = {**old["oracles"], **new["oracles"]}
    out["skipped"] = sorted({*old["skipped"], *new["skipped"]})
    out["seeds"] = max(new["seeds"], old["seeds"])
    return out


# the fields of a result that a merge reads, and the types of those that are not lists
_MERGED = ("sims", "methods", "patterns", "seeds", "ticks", "baseline_factor", "oracles")
_MERGED += ("skipped", "runs")
_MERGED_TYPES = {"seeds": int, "ticks": int, "baseline_factor": int, "oracles": dict}


def _upgraded(run: dict) -> dict:
    """A run of an older benchmark.json: its ``curve`` is today's ``greedy_curve``."""
    if "curve" in run and "greedy_curve" not in run:
        run = {("greedy_curve" if k == "curve" else k): v for k, v in run.items()}
    return run


def previous_result(
    out: Path, ticks: int | None = None, baseline_factor: int | None = None
) -> dict | None:
    """The benchmark already written to `out` (None if there is none), checked to match
    `ticks` and `baseline_factor` (when given)."""
    from multiped_lite.logic.formats import parse_json

    path = Path(out) / "benchmark.json"
    if not path.exists():
        return None
    bad = f"cannot merge into {path}: not a benchmark result"
    try:
        old = parse_json(path.read_text(encoding="utf-8"), bad)  # (no NaN)
        missing = sorted(set(_MERGED) - set(old))
    except (OSError, TypeError, UnicodeDecodeError) as e:
        raise ValueError(f"{bad} ({e})") from None
    if missing:
        raise ValueError(f"{bad} (no {missing})")
    for key in _MERGED:
        kind = _MERGED_TYPES.get(key, list)
        if isinstance(old[key], bool) or not isinstance(old[key], kind):
            raise ValueError(
                f"cannot merge into {path}: {key}={old[key]!r} is not a {kind.__name__}"
            )
    for r in old["runs"]:
        if not isinstance(r, dict) or not {"method", "sim", "pattern", "seed"} <= set(r):
            raise ValueError(f"cannot merge into {path}: run {r!r} is not a benchmark run")
    have = (old["ticks"], old["baseline_factor"])
    if ticks is not None and have != (ticks, baseline_factor):
        raise ValueError(
            f"cannot merge into {path}: it has ticks={have[0]}, baseline factor={have[1]}; "
            f"this run has ticks={ticks}, baseline factor={baseline_factor}"
        )
    old["runs"] = [_upgraded(r) for r in old["runs"]]
    return old


def summarize(rows: list[dict], spi_ticks: int) -> list[dict]:
    """Per (sim, pattern, method): median and quartiles of the fraction of the oracle at the
    end and at `spi_ticks`, seeds reaching 85%, and the median ticks to 85%."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault((r["sim"], r["pattern"], r["method"]), []).append(r)
    return [_group_summary(key, rs, spi_ticks) for key, rs in sorted(groups.items())]


def _group_summary(key: tuple, rs: list[dict], spi_ticks: int) -> dict:
    sim, pattern, method = key
    o = rs[0]["oracle_bl_per_s"]
    final = np.array([r["fraction_of_oracle"] for r in rs], dtype=float)
    at = np.array([value_at(r["greedy_curve"], spi_ticks) / o for r in rs], dtype=float)
    reach = [r["ticks_to_85pct"] for r in rs if r["ticks_to_85pct"] is not None]
    return {
        "sim": sim,
        "pattern": pattern,
        "method": method,
        "seeds": len(rs),
        "budget_ticks": rs[0]["ticks"],
        "fraction_final_median": float(np.nanmedian(final)),
        "fraction_final_q25": float(np.nanpercentile(final, 25)),
        "fraction_final_q75": float(np.nanpercentile(final, 75)),
        "fraction_at_spi_budget_median": float(np.nanmedian(at)),
        "seeds_reaching_85pct": len(reach),
        "ticks_to_85pct_median": float(np.median(reach)) if reach else None,
    }


def value_at(curve, tick: int) -> float:
    """The greedy speed measured at the last check <= `tick` of `curve` (nan before the
    first, or where that check has no speed)."""
    v = float("nan")
    for t, x in curve:
        if t <= tick:
            v = float("nan") if x is None else x
    return v


def markdown_table(summary: list[dict]) -> str:
    """The per-method summary as a markdown table."""
    lines = [
        "| sim | robot | method | seeds | budget (ticks) | fraction of oracle: median [q25, q75] "
        "| at SPI budget | seeds ≥ 85% | median ticks to 85% |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for s in summary:
        tt = "—" if s["ticks_to_85pct_median"] is None else f"{s['ticks_to_85pct_median']:.0f}"
        lines.append(
            f"| {s['sim']} | {s['pattern']} | {s['method']} | {s['seeds']} | {s['budget_ticks']} "
            f"| {s['fraction_final_median']:.2f} [{s['fraction_final_q25']:.2f}, "
            f"{s['fraction_final_q75']:.2f}] | {s['fraction_at_spi_budget_median']:.2f} "
            f"| {s['seeds_reaching_85pct']}/{s['seeds']} | {tt} |"
        )
    return "\n".join(lines) + "\n"
