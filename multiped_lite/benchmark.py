"""Methods × seeds × robots under one tick-budget accounting, run in parallel processes.

Every simulated control tick a learner uses counts: the online learners (SPI, Q-learning,
hill climbing, random) use one per training tick; the evolution strategy uses every tick of every
evaluation of every population member. The greedy speed of each learner is measured on
a separate copy of the robot every `eval_every` ticks (measuring is free for all of them).
Each run is seeded and independent of the others and of the order they run in.
"""

from __future__ import annotations

import json
import os
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from multiped_lite.limits import MAX_SEED, check_int, check_ticks
from multiped_lite.train import ticks_to

METHODS = (
    "spi",
    "spi-paper",
    "q-independent",
    "q-joint",
    "evolution",
    "hillclimb",
    "random",
    "walk",
)


ARTEFACTS = ("benchmark.json", "benchmark.md", "benchmark.png")
"""The files `run_benchmark` writes to its `out` folder."""


def _names(values, name: str, known: tuple[str, ...] | None = None) -> list[str]:
    """`values` as a non-empty list of distinct names (of `known` if given), or an error."""
    if isinstance(values, str) or not isinstance(values, list | tuple):
        raise TypeError(f"{name}={values!r} must be a list or tuple of names")
    if not values:
        raise ValueError(f"{name}={values!r} is empty: give at least one")
    for v in values:
        if known is not None and (not isinstance(v, str) or v not in known):
            raise ValueError(f"{name}: unknown name {v!r}, use one of {', '.join(known)}")
    twice = sorted({str(v) for v in values if values.count(v) > 1})
    if twice:
        raise ValueError(f"{name}={list(values)!r} names {', '.join(twice)} more than once")
    return list(values)


def _curve_at(points: list[tuple[int, float]], ticks: list[int]) -> list[tuple[int, float]]:
    """Best-so-far value of a (ticks used, value) sequence sampled at `ticks` (None before
    the first value)."""
    out, k, best = [], 0, None
    for t in ticks:
        while k < len(points) and points[k][0] <= t:
            best = points[k][1]
            k += 1
        out.append((t, best))
    return out


def run_one(
    method: str, sim: str, pattern: str, seed: int, ticks: int, eval_every: int = 50
) -> dict:
    """One seeded run of one method; returns its greedy-speed curve and final speed."""
    from multiped_lite.env import make_env
    from multiped_lite.experiment import VARIANTS, make_network
    from multiped_lite.robot import RobotSpec
    from multiped_lite.train import train

    spec = RobotSpec(pattern=pattern)
    row = {"method": method, "sim": sim, "pattern": pattern, "seed": seed, "ticks": ticks}
    if method in ("spi", "spi-paper"):
        variant = "kit" if method == "spi" else "paper"
        env = make_env(sim, spec=spec, **VARIANTS[variant]["env"])
        res = train(env, make_network(spec, variant, seed), ticks, seed=seed, eval_every=eval_every)
        row["curve"] = res.greedy
        row["controller_ms_per_tick"] = res.controller_ms_per_tick
    elif method.startswith("q-"):
        from multiped_lite.baselines.qlearning import QLearning

        env = make_env(sim, spec=spec)
        q = QLearning(pattern, spec.n_levels, mode=method[2:], random_state=seed)
        res = train(env, q, ticks, seed=seed, eval_every=eval_every)
        row["curve"] = res.greedy
        row["controller_ms_per_tick"] = res.controller_ms_per_tick
    elif method == "evolution":
        from multiped_lite.baselines.evolution import evolve

        env = make_env(sim, spec=spec)
        evo = evolve(env, ticks, seed=seed)
        marks = list(range(eval_every, ticks + 1, eval_every)) or [ticks]
        row["curve"] = _curve_at(evo.curve, marks)
    elif method == "hillclimb":
        from multiped_lite.baselines.hillclimb import HillClimb

        env = make_env(sim, spec=spec)
        hc = HillClimb(pattern, spec.n_levels, random_state=seed)
        res = train(env, hc, ticks, seed=seed, eval_every=eval_every)
        row["curve"] = res.greedy
        row["controller_ms_per_tick"] = res.controller_ms_per_tick
    elif method == "random":
        from multiped_lite.baselines.simple import RandomPolicy

        env = make_env(sim, spec=spec)
        res = train(env, RandomPolicy(pattern, spec.n_levels, random_state=seed), ticks, seed=seed)
        f = np.concatenate([[0.0], res.forward_m])
        marks = list(range(eval_every, ticks + 1, eval_every)) or [ticks]
        row["curve"] = [
            (t, float((f[t] - f[t - eval_every]) / spec.body_length_m / (eval_every * spec.tick_s)))
            for t in marks
        ]
    elif method == "walk":
        from multiped_lite.baselines.simple import hand_policy
        from multiped_lite.policy import evaluate

        env = make_env(sim, spec=spec)
        v = evaluate(env, hand_policy("walk", spec)).bl_per_s
        row["curve"] = [(t, v) for t in range(eval_every, ticks + 1, eval_every)] or [(ticks, v)]
    else:
        raise ValueError(f"unknown method {method!r}: use one of {', '.join(METHODS)}")
    env.close()
    row["curve"] = [(int(t), None if v is None else float(v)) for t, v in row["curve"]]
    row["final_bl_per_s"] = row["curve"][-1][1] if row["curve"] else None
    return row


def plan_jobs(sims, methods, patterns, seeds, ticks, baseline_factor, eval_every=50):
    """The runs (method, sim, pattern, seed, budget, eval_every) of a benchmark and the
    skipped ones (q-joint on robots with too many joint actions); a ValueError if nothing
    is left to run."""
    jobs, skipped = [], []
    for sim in sims:
        for method in methods:
            budget = ticks if method.startswith("spi") else ticks * baseline_factor
            # the baselines' longer curves are measured 4x less densely (relative to budget)
            every = eval_every if method.startswith("spi") else eval_every * baseline_factor // 4
            for p in patterns:
                if method == "q-joint" and 3 ** len(p) > 4096:
                    skipped.append(f"q-joint on {p}: 3^{len(p)} joint actions is too many")
                    continue
                for seed in range(seeds):
                    jobs.append((method, sim, p, seed, budget, max(every, 1)))
    if not jobs:
        raise ValueError(f"nothing to run: {'; '.join(skipped)}")
    return jobs, skipped


def run_benchmark(
    sims=("lite",),
    methods=METHODS,
    patterns=("SLSLSL",),
    seeds: int = 10,
    ticks: int = 1500,
    baseline_factor: int = 20,
    eval_every: int = 50,
    workers: int | None = None,
    out: str | Path | None = None,
    merge: bool = False,
) -> dict:
    """Run every (sim, method, pattern, seed); summarize medians and spreads per method.

    `merge`: add these runs to the ``benchmark.json`` already in `out` (same ticks and
    baseline factor), replacing the runs of the same (method, sim, pattern, seed).
    """
    from multiped_lite.baselines.oracle import oracle
    from multiped_lite.env import SIMULATORS
    from multiped_lite.files import check_out
    from multiped_lite.robot import RobotSpec

    sims = _names(sims, "sims", SIMULATORS)
    methods = _names(methods, "methods", METHODS)
    patterns = _names(patterns, "patterns")
    specs = [RobotSpec(pattern=p) for p in patterns]
    seeds = check_int(seeds, "seeds", 1, MAX_SEED + 1)
    baseline_factor = check_int(baseline_factor, "baseline_factor", 1)
    longest = max(s.n_modules for s in specs)
    ticks = check_ticks(ticks, longest)
    if any(not m.startswith("spi") for m in methods):
        check_ticks(ticks * baseline_factor, longest, "ticks x baseline_factor")
    eval_every = check_int(eval_every, "eval_every", 1)
    workers = check_int(workers, "workers", 1, none_ok=True)
    jobs, skipped = plan_jobs(sims, methods, patterns, seeds, ticks, baseline_factor, eval_every)
    if out is not None:
        out = check_out(out, ARTEFACTS)
    old = previous_result(out, ticks, baseline_factor) if merge and out is not None else None
    oracles = {(s, p): oracle(s, RobotSpec(pattern=p)).bl_per_s for s in sims for p in patterns}
    workers = min(workers or os.cpu_count() or 1, len(jobs))
    if workers > 1:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            rows = list(pool.map(run_one, *zip(*jobs, strict=True)))
    else:
        rows = [run_one(*j) for j in jobs]
    for r in rows:
        o = oracles[(r["sim"], r["pattern"])]
        r["oracle_bl_per_s"] = o
        final = r["final_bl_per_s"]
        r["fraction_of_oracle"] = final / o if o > 0 and final is not None else None
        r["ticks_to_85pct"] = ticks_to(r["curve"], 0.85 * o)
    if old is not None:
        new = {(r["method"], r["sim"], r["pattern"], r["seed"]) for r in rows}
        kept = [
            r for r in old["runs"] if (r["method"], r["sim"], r["pattern"], r["seed"]) not in new
        ]
        rows = kept + rows
        methods = list(dict.fromkeys([*old["methods"], *methods]))
        sims = list(dict.fromkeys([*old["sims"], *sims]))
        patterns = list(dict.fromkeys([*old["patterns"], *patterns]))
        oracles = {**{tuple(k.split("/", 1)): v for k, v in old["oracles"].items()}, **oracles}
        skipped = [*old["skipped"], *skipped]
        seeds = max(seeds, old["seeds"])
    summary = summarize(rows, spi_ticks=ticks)
    result = {
        "sims": list(sims),
        "methods": list(methods),
        "patterns": list(patterns),
        "seeds": seeds,
        "ticks": ticks,
        "baseline_factor": baseline_factor,
        "oracles": {f"{s}/{p}": v for (s, p), v in oracles.items()},
        "summary": summary,
        "skipped": sorted(set(skipped)),
        "runs": rows,
    }
    if out is not None:
        _write(out, result)
    return result


# the fields of a result that a merge reads
_MERGED = (
    "sims",
    "methods",
    "patterns",
    "seeds",
    "ticks",
    "baseline_factor",
    "oracles",
    "skipped",
    "runs",
)


_MERGED_TYPES = {"seeds": int, "ticks": int, "baseline_factor": int, "oracles": dict}


def previous_result(out: Path, ticks: int, baseline_factor: int) -> dict | None:
    """The benchmark already written to `out` (None if there is none), checked to match."""
    path = out / "benchmark.json"
    if not path.exists():
        return None
    from multiped_lite.logic.formats import parse_json

    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, ValueError) as e:
        raise ValueError(f"cannot merge into {path}: not a benchmark result ({e})") from None
    old = parse_json(text, f"cannot merge into {path}: not a benchmark result")  # no NaN
    try:
        missing = sorted(set(_MERGED) - set(old))
    except TypeError as e:
        raise ValueError(f"cannot merge into {path}: not a benchmark result ({e})") from None
    if missing:
        raise ValueError(f"cannot merge into {path}: not a benchmark result (no {missing})")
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
    if have != (ticks, baseline_factor):
        raise ValueError(
            f"cannot merge into {path}: it has ticks={have[0]}, baseline factor={have[1]}; "
            f"this run has ticks={ticks}, baseline factor={baseline_factor}"
        )
    return old


def summarize(rows: list[dict], spi_ticks: int) -> list[dict]:
    """Per (sim, pattern, method): median and quartiles of the fraction of the oracle at the
    end and at `spi_ticks`, seeds reaching 85%, and the median ticks to 85%."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault((r["sim"], r["pattern"], r["method"]), []).append(r)
    out = []
    for (sim, pattern, method), rs in sorted(groups.items()):
        o = rs[0]["oracle_bl_per_s"]
        final = np.array([r["fraction_of_oracle"] for r in rs], dtype=float)
        at = np.array([_value_at(r["curve"], spi_ticks) / o for r in rs], dtype=float)
        reach = [r["ticks_to_85pct"] for r in rs if r["ticks_to_85pct"] is not None]
        out.append(
            {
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
        )
    return out


def _value_at(curve, tick) -> float:
    v = float("nan")
    for t, x in curve:
        if t <= tick:
            v = float("nan") if x is None else x
    return v


def markdown_table(summary: list[dict]) -> str:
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


def _write(out: Path, result: dict) -> None:
    from multiped_lite.files import write_text

    text = json.dumps(_finite(result), indent=1, allow_nan=False)  # JSON has no NaN
    write_text(out / "benchmark.json", text + "\n")
    write_text(out / "benchmark.md", markdown_table(result["summary"]))
    plot_benchmark(result, out / "benchmark.png")


def _finite(x):
    """`x` with every NaN or infinite float replaced by None (JSON's null)."""
    if isinstance(x, float):
        return x if np.isfinite(x) else None
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_finite(v) for v in x]
    return x


def plot_benchmark(result: dict, path) -> None:
    """Median and inter-quartile band of the fraction of the oracle against ticks."""
    import matplotlib.pyplot as plt

    from multiped_lite import plots

    keys = sorted({(r["sim"], r["pattern"]) for r in result["runs"]})
    fig, axes = plt.subplots(1, len(keys), figsize=(6 * len(keys), 3.8), squeeze=False)
    for ax, (sim, pattern) in zip(axes[0], keys, strict=True):
        for method in result["methods"]:
            rs = [
                r
                for r in result["runs"]
                if r["method"] == method and r["sim"] == sim and r["pattern"] == pattern
            ]
            if not rs or not rs[0]["curve"]:
                continue
            t = np.array([p[0] for p in rs[0]["curve"]])
            o = rs[0]["oracle_bl_per_s"]
            v = np.array(
                [[np.nan if x is None else x / o for _, x in r["curve"]] for r in rs], dtype=float
            )
            with warnings.catch_warnings():  # ticks before a method's first measurement
                warnings.simplefilter("ignore", RuntimeWarning)
                med = np.nanmedian(v, axis=0)
                lo, hi = np.nanpercentile(v, 25, axis=0), np.nanpercentile(v, 75, axis=0)
            ax.plot(t, med, label=method)
            ax.fill_between(t, lo, hi, alpha=0.2)
        ax.axhline(0.85, color="0.5", ls=":", lw=0.8)
        ax.set_xscale("log")
        ax.set_xlabel("simulated ticks used (log)")
        ax.set_ylabel("greedy speed / oracle")
        ax.set_title(f"{pattern} on {sim}")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    plots.save(fig, path)
