"""Issue 17's deep-RL baseline: PPO (stable-baselines3) on the benchmark's env and budgets.

    python benchmarks/ppo.py --sim lite --seeds 10 --budget 30000 [--marks 1500,3000,30000]
    python benchmarks/ppo.py --sim bullet --seeds 3 --budget 3000 [--marks 1500,3000]
    python benchmarks/ppo.py --sim bullet --rescore   # the stored runs against today's oracle

Seeds ``--first-seed`` (default 500, the seeds the kit keeps for final claims) onwards.

Each run is the benchmark's own (``experiments.benchmark.run_one`` on the jobs of a
``BenchmarkPlan(methods=("ppo",))``: the baselines' env, ``ticks * baseline_factor`` ticks,
greedy checks every 250 ticks), against the robot's oracle. PPO does not know its budget
(constant learning rate, an update every 256 ticks), so its greedy check at tick ``m`` of
one run is what a run of ``m`` ticks reports (``tests/test_ppo.py`` checks the prefix):
one run of the longest budget gives the fraction of the oracle at every mark. The results
go to OUT.json (one entry per sim, merged with what is there; written after every run)
and the table to OUT.md. Run one process at a time (``nice -n 5``).
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np

from multiped_lite.experiments.benchmark import value_at
from multiped_lite.experiments.plan import BenchmarkPlan

FACTOR = BenchmarkPlan.baseline_factor  # the plan's default: PPO's budget is plan ticks x it
OUT = Path(__file__).resolve().parent / "results" / "ppo"


def stats(values: list[float]) -> dict:
    a = np.array(values, dtype=float)
    return {
        "median": float(np.median(a)),
        "q25": float(np.percentile(a, 25)),
        "q75": float(np.percentile(a, 75)),
        "min": float(a.min()),
        "max": float(a.max()),
        "seeds_at_85pct": int((a >= 0.85).sum()),
        "seeds": len(a),
    }


def table(result: dict) -> str:
    lines = [
        "| sim | robot | budget (ticks) | seeds | fraction of oracle: median [q25, q75] "
        "| min – max | seeds ≥ 85% | wall s per run (median) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for sim, r in result["sims"].items():
        wall = float(np.median([run["wall_s"] for run in r["runs"]]))
        for m, s in r["marks"].items():
            lines.append(
                f"| {sim} | {r['pattern']} | {m} | {s['seeds']} | {s['median']:.2f} "
                f"[{s['q25']:.2f}, {s['q75']:.2f}] | {s['min']:.2f} – {s['max']:.2f} "
                f"| {s['seeds_at_85pct']}/{s['seeds']} | {wall:.0f} (to {r['budget']}) |"
            )
    return "\n".join(lines) + "\n"


def rescore(path: Path, sim: str, oracle_v: float | None = None) -> dict:
    """The stored runs of `sim` in `path` measured against `oracle_v` (None: today's oracle)
    from their greedy curves; JSON and table written back."""
    from multiped_lite.baselines.oracle import oracle
    from multiped_lite.robot import RobotSpec
    from multiped_lite.train import ticks_to

    result = json.loads(path.read_text())
    r = result["sims"][sim]
    new = oracle_v or oracle(sim, RobotSpec(pattern=r["pattern"])).bl_per_s
    for run in r["runs"]:
        curve = run["greedy_curve"]
        run["fraction_at"] = {m: value_at(curve, int(m)) / new for m in run["fraction_at"]}
        run["ticks_to_85pct"] = ticks_to(curve, 0.85 * new)
    r["marks"] = {m: stats([run["fraction_at"][m] for run in r["runs"]]) for m in r["marks"]}
    r.setdefault("rescored_from_oracle_bl_per_s", []).append(r["oracle_bl_per_s"])
    r["oracle_bl_per_s"] = new
    path.write_text(json.dumps(result, indent=1) + "\n")
    path.with_suffix(".md").write_text(table(result))
    return result


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sim", default="lite", choices=("lite", "bullet"))
    ap.add_argument("--pattern", default="SLSLSL")
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument(
        "--first-seed", type=int, default=500, help="seeds FIRST.. (500..: never used to tune)"
    )
    ap.add_argument("--budget", type=int, default=30000, help="PPO's ticks (a multiple of 20)")
    ap.add_argument("--marks", default=None, help="ticks to report (default 1500,3000,budget)")
    ap.add_argument("--out", type=Path, default=OUT, help="OUT.json and OUT.md")
    ap.add_argument("--rescore", action="store_true", help="stored runs, today's oracle")
    args = ap.parse_args(argv)
    if args.rescore:
        print(table(rescore(args.out.with_suffix(".json"), args.sim)))
        return 0
    if args.budget % FACTOR:
        ap.error(f"--budget {args.budget} must be a multiple of {FACTOR}")
    marks = [1500, 3000, args.budget] if args.marks is None else args.marks.split(",")
    marks = sorted({int(m) for m in marks if int(m) <= args.budget})

    from multiped_lite.baselines.oracle import oracle
    from multiped_lite.experiments.benchmark import run_one
    from multiped_lite.robot import RobotSpec

    plan = BenchmarkPlan(
        sims=(args.sim,),
        methods=("ppo",),
        patterns=(args.pattern,),
        seeds=args.seeds,
        ticks=args.budget // FACTOR,
        baseline_factor=FACTOR,
    )
    ref = oracle(args.sim, RobotSpec(pattern=args.pattern)).bl_per_s
    path = args.out.with_suffix(".json")
    result = json.loads(path.read_text()) if path.exists() else {"sims": {}}
    result["python"], result["machine"] = platform.python_version(), platform.machine()
    runs = []
    for method, exp in plan.jobs():
        exp = exp.replace(seed=exp.seed + args.first_seed)
        t0 = time.perf_counter()
        row = run_one(method, exp, ref)
        curve = row["greedy_curve"]
        runs.append(
            {
                "seed": exp.seed,
                "wall_s": time.perf_counter() - t0,
                "controller_ms_per_tick": row["controller_ms_per_tick"],
                "sim_ms_per_tick": row["sim_ms_per_tick"],
                "ticks_to_85pct": row["ticks_to_85pct"],
                "fraction_at": {str(m): value_at(curve, m) / ref for m in marks},
                "greedy_curve": curve,
            }
        )
        print(
            f"{args.sim} seed {exp.seed}: "
            + ", ".join(f"{m}: {f:.2f}" for m, f in runs[-1]["fraction_at"].items())
            + f" ({runs[-1]['wall_s']:.0f} s)",
            flush=True,
        )
        result["sims"][args.sim] = {
            "pattern": args.pattern,
            "seeds": [r["seed"] for r in runs],
            "budget": args.budget,
            "eval_every": exp.eval_every,
            "oracle_bl_per_s": ref,
            "settings": "PPOLearner defaults: MlpPolicy 64x64, n_steps=256, ent_coef=0.01",
            "marks": {str(m): stats([r["fraction_at"][str(m)] for r in runs]) for m in marks},
            "runs": runs,
        }
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(result, indent=1) + "\n")
        args.out.with_suffix(".md").write_text(table(result))
    print(table(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
