"""Recovery from a fault during the run: SPI vs the baselines, seeds × fault kinds (lite model).

    python benchmarks/adapt.py [--seeds 10] [--first-seed 0] [--faults reverse:4,...]
                               [--methods spi,q-independent,evolution,evolution-restart]
                               [--at 1500] [--after 1500] [--baseline-factor 10]
                               [--spi-config NAME=JSON ...] [--workers 2 | --cluster ADDRESS]
                               [--out benchmarks/results/adapt]

Every run learns on the healthy robot, the fault switches on after `at` ticks and learning
continues for `after` ticks (`multiped_lite.experiments.adaptation.run_method`, one
`Experiment` per run from `experiments.benchmark.experiment_for`). SPI gets `at` + `after`
ticks; the baselines `baseline-factor` times both (every simulated tick counts, as in
`multiped_lite.experiments.benchmark`; they are measured `baseline-factor`/4 times less
densely). The runs go to local processes or, with ``--cluster``, to a Dask scheduler
(`experiments.fanout`). Recovery (`recovery_metrics`): the ticks from the fault until the
greedy speed is back and stays at >= 85% of the faulty robot's oracle. Writes OUT.json
(every run) and OUT.md (the table); ``--rescore`` re-measures the stored runs of OUT.json
against the current oracles without re-running them. ``--spi-config name='{"window": 3000}'``
adds an SPI row with those learner options changed from the kit's.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from concurrent.futures import as_completed
from pathlib import Path

import numpy as np

from multiped_lite.baselines.oracle import oracle
from multiped_lite.config import KIT
from multiped_lite.experiments.adaptation import METHODS, recovery_metrics, run_method
from multiped_lite.experiments.fanout import executor
from multiped_lite.experiments.plan import budget_of, experiment_for
from multiped_lite.robot import RobotSpec

FAULTS = ("reverse:4", "stuck:4:0", "amplitude:4:0.5", "friction:0.3")
WITHIN = 1000  # the target: recovered within this many ticks of the fault


def _job(name: str, method: str, experiment) -> dict:
    row = run_method(method, experiment)
    row["method"] = name
    return row


def _curve(run: dict) -> list:
    return run["greedy_curve"] if "greedy_curve" in run else run["curve"]  # (older files)


def summarize(rows: list[dict]) -> list[dict]:
    """Per (fault, method): medians over seeds and how many seeds recover."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault((r["fault"], r["method"]), []).append(r)
    out = []
    for (fault, method), rs in sorted(groups.items()):
        rs = sorted(rs, key=lambda r: r["seed"])

        def med(key, rs=rs):
            v = np.array([np.nan if r[key] is None else r[key] for r in rs], dtype=float)
            return None if np.all(np.isnan(v)) else float(np.nanmedian(v))

        rec = [r["recovery_ticks"] for r in rs if r["recovery_ticks"] is not None]
        back = [r.get("recovery_ticks_to_before") for r in rs]
        back = [t for t in back if t is not None and t <= WITHIN]
        s = {
            "fault": fault,
            "method": method,
            "seeds": len(rs),
            "at": rs[0]["at"],
            "after": rs[0]["ticks"] - rs[0]["at"],
            "fraction_before_median": med("fraction_before"),
            "fraction_just_after_median": med("fraction_just_after"),
            "fraction_after_median": med("fraction_after"),
            "seeds_recovered": len(rec),
            "seeds_recovered_within_1000": sum(1 for t in rec if t <= WITHIN),
            "recovery_ticks_median": float(np.median(rec)) if rec else None,
            "seeds_back_to_before_within_1000": len(back),
            "back_to_before_ticks_median": float(np.median(back)) if back else None,
        }
        if "specific_rules_for_fault_module" in rs[0]:
            s["fault_module_rules_median"] = med("specific_rules_for_fault_module")
            s["elsewhere_rules_median"] = med("specific_rules_elsewhere")
            s["seeds_with_fault_module_rules"] = sum(
                1 for r in rs if r["specific_rules_for_fault_module"] > 0
            )
        out.append(s)
    return out


def markdown_table(summary: list[dict]) -> str:
    def f(x, fmt="{:.2f}"):
        return "—" if x is None else fmt.format(x)

    lines = [
        "| fault | method | seeds | ticks before / after the fault | before (of healthy oracle) "
        "| just after | final (of faulty oracle) | seeds recovered | within 1000 ticks "
        "| median recovery ticks | back to 85% of its own level within 1000 (median ticks) "
        "| new rules naming the faulty module / others (median) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for s in summary:
        rules = "—"
        if "fault_module_rules_median" in s:
            rules = (
                f"{f(s['fault_module_rules_median'], '{:.0f}')} / "
                f"{f(s['elsewhere_rules_median'], '{:.0f}')} "
                f"({s['seeds_with_fault_module_rules']}/{s['seeds']} seeds with any)"
            )
        lines.append(
            f"| {s['fault']} | {s['method']} | {s['seeds']} | {s['at']} / {s['after']} "
            f"| {f(s['fraction_before_median'])} | {f(s['fraction_just_after_median'])} "
            f"| {f(s['fraction_after_median'])} | {s['seeds_recovered']}/{s['seeds']} "
            f"| {s['seeds_recovered_within_1000']}/{s['seeds']} "
            f"| {f(s['recovery_ticks_median'], '{:.0f}')} "
            f"| {s.get('seeds_back_to_before_within_1000', 0)}/{s['seeds']} "
            f"({f(s.get('back_to_before_ticks_median'), '{:.0f}')}) | {rules} |"
        )
    return "\n".join(lines) + "\n"


def _jobs(args, faults: list[str], configs: list[tuple]) -> list[tuple]:
    """(name, method, experiment) of every run: each fault x config x seed."""
    jobs = []
    for fault in faults:
        for name, method, overrides in configs:
            ticks, every = budget_of(method, args.at + args.after, args.baseline_factor,
                                     args.eval_every)  # fmt: skip
            at = args.at * (ticks // (args.at + args.after))  # (the baselines': scaled)
            for seed in range(args.first_seed, args.first_seed + args.seeds):
                exp = experiment_for(
                    method, sim=args.sim, pattern=args.pattern, ticks=ticks, seed=seed,
                    eval_every=every, faults={at: [fault]},
                )  # fmt: skip
                jobs.append((name, method, exp.replace(learner=overrides or {})))
    return jobs


def _arguments(argv) -> argparse.Namespace:
    """The options; ``configs``: (row name, method, SPI learner options) of every row."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sim", default="lite")
    ap.add_argument("--pattern", default="SLSLSL")
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--faults", default=",".join(FAULTS))
    ap.add_argument("--methods", default="spi,q-independent,evolution,evolution-restart")
    ap.add_argument("--spi-config", action="append", default=[], metavar="NAME=JSON")
    ap.add_argument("--at", type=int, default=1500)
    ap.add_argument("--after", type=int, default=1500)
    ap.add_argument("--baseline-factor", type=int, default=10)
    ap.add_argument("--eval-every", type=int, default=50)
    ap.add_argument("--workers", type=int, default=None, help="default: min(2, CPUs)")
    ap.add_argument("--cluster", metavar="ADDRESS", help="a Dask scheduler, tcp://host:8786")
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results/adapt"))
    ap.add_argument("--rescore", action="store_true", help="re-measure OUT.json's runs only")
    args = ap.parse_args(argv)
    args.fault_list = [f for f in args.faults.split(",") if f]
    methods = [m for m in args.methods.split(",") if m]
    for m in methods:
        if m not in METHODS:
            ap.error(f"unknown method {m!r}: use one of {', '.join(METHODS)}")
    args.configs = [(m, m, None) for m in methods]
    for item in args.spi_config:
        name, _, text = item.partition("=")
        try:
            args.configs.append((name, "spi", json.loads(text)))
        except ValueError as e:
            ap.error(f"--spi-config {item!r}: not JSON: {e}")
    return args


def _run(jobs: list[tuple], args, healthy: float, faulty: dict) -> list[dict]:
    """Every job fanned out (`experiments.executor`), with its recovery measured."""
    t0, rows = time.perf_counter(), []
    workers = args.workers or (None if args.cluster else min(2, os.cpu_count() or 1))
    with executor(workers, args.cluster, len(jobs)) as pool:
        futures = [pool.submit(_job, *j) for j in jobs]
        for k, fut in enumerate(as_completed(futures), 1):
            r = fut.result()
            r.update(recovery_metrics(_curve(r), r["at"], healthy, faulty[r["fault"]]))
            rows.append(r)
            print(
                f"[{k}/{len(jobs)} {time.perf_counter() - t0:.0f}s] {r['fault']} {r['method']} "
                f"seed {r['seed']}: before {r['fraction_before']}, after "
                f"{r['fraction_after']}, recovery {r['recovery_ticks']}",
                flush=True,
            )
    return sorted(rows, key=lambda r: (r["fault"], r["method"], r["seed"]))


def main(argv=None) -> None:
    args = _arguments(argv)
    if args.rescore:
        return rescore(args.out)
    spec = RobotSpec(pattern=args.pattern)
    healthy = oracle(args.sim, spec).bl_per_s
    faulty = {f: oracle(args.sim, spec, faults=[f]).bl_per_s for f in args.fault_list}
    t0 = time.perf_counter()
    rows = _run(_jobs(args, args.fault_list, args.configs), args, healthy, faulty)
    result = {
        "sim": args.sim,
        "pattern": args.pattern,
        "seeds": list(range(args.first_seed, args.first_seed + args.seeds)),
        "at": args.at,
        "after": args.after,
        "baseline_factor": args.baseline_factor,
        "threshold": 0.85,
        "oracle_healthy_bl_per_s": healthy,
        "oracle_faulty_bl_per_s": faulty,
        "spi_configs": {n: o for n, m, o in args.configs if m == "spi"},
        "kit": KIT.to_dict(),
        "wall_s": time.perf_counter() - t0,
        "summary": summarize(rows),
        "runs": rows,
    }
    write(result, args.out)


def write(result: dict, out: Path) -> None:
    """OUT.json (one run per line) and OUT.md (the table), and print the table."""
    out.parent.mkdir(parents=True, exist_ok=True)
    result = dict(result)
    runs = ",\n".join(json.dumps(r) for r in result.pop("runs"))
    head_json = json.dumps(result, indent=1)[:-2]
    out.with_suffix(".json").write_text(f'{head_json},\n "runs": [\n{runs}\n]}}\n')
    seeds, faulty = result["seeds"], result["oracle_faulty_bl_per_s"]
    head = (
        f"Fault after {result['at']} ticks of learning on the healthy robot, then "
        f"{result['after']} more ({result['sim']}, {result['pattern']}, seeds {seeds[0]}–"
        f"{seeds[-1]}; baselines {result['baseline_factor']}x both budgets). Oracle healthy "
        f"{result['oracle_healthy_bl_per_s']:.4f} BL/s; "
        + ", ".join(f"{f} {v:.4f}" for f, v in faulty.items())
        + ". Recovered: greedy speed back and staying at >= 85% of the faulty oracle. Back to "
        "its own level: staying at >= 85% of the fraction of the oracle it had before the "
        "fault.\n\n"
    )
    md = head + markdown_table(result["summary"])
    out.with_suffix(".md").write_text(md)
    print(md, end="")
    print(f"wrote {out.with_suffix('.json')} and .md")


def rescore(path: Path) -> None:
    """Re-measure stored runs against today's oracles (the learners' runs do not depend on
    the oracle): recomputes every run's metrics and the table; keeps the old oracles."""
    result = json.loads(path.with_suffix(".json").read_text())
    spec = RobotSpec(pattern=result["pattern"])
    healthy = oracle(result["sim"], spec).bl_per_s
    faulty = {
        f: oracle(result["sim"], spec, faults=[f]).bl_per_s
        for f in result["oracle_faulty_bl_per_s"]
    }
    result.setdefault("rescored_from", []).append(
        {k: result[k] for k in ("oracle_healthy_bl_per_s", "oracle_faulty_bl_per_s")}
    )
    result["oracle_healthy_bl_per_s"], result["oracle_faulty_bl_per_s"] = healthy, faulty
    for r in result["runs"]:
        r.update(recovery_metrics(_curve(r), r["at"], healthy, faulty[r["fault"]]))
    result["summary"] = summarize(result["runs"])
    write(result, path)


if __name__ == "__main__":
    main()
