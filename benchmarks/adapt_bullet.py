"""A reversed L motor in 3D, over seeds: the protocol of `tests/test_adapt_bullet.py`.

    python benchmarks/adapt_bullet.py [--seeds 10] [--at 500] [--after 500] [--fault reverse:4]
                                      [--workers 1 | --cluster ADDRESS]
                                      [--out benchmarks/results/adapt-bullet]

Every seed learns on the healthy PyBullet robot for `at` ticks, module 4's motor is reversed
and learning continues for `after` ticks, once with the kit (a module that stops following
its commands is kept apart, ``separate_on="mismatch"``) and once without
(``separate_on="never"``). The speeds are fractions of the hand walk (healthy) and of the
walk with the faulty modules mirrored (faulty robot) — the 3D faulty oracle would cost
minutes of 3D search per fault. Writes OUT.json (every run) and OUT.md (the table).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from multiped_lite import RobotSpec, make_env
from multiped_lite.config import KIT, Experiment
from multiped_lite.experiments import adapt, executor
from multiped_lite.faults import check_faults
from multiped_lite.gaits import gait_table
from multiped_lite.policy import TablePolicy, evaluate

CONFIGS = {"kit": {}, "kit, separate_on=never": {"separate_on": "never"}}


def targets(spec: RobotSpec, fault: str) -> tuple[float, float]:
    """(hand walk on the healthy robot, walk with the faulty modules mirrored on the faulty
    robot), BL/s in PyBullet."""
    walk = gait_table("walk", spec)
    mirrored = walk.copy()
    for f in check_faults(fault, spec):
        if f.kind != "reverse":
            raise ValueError(f"{f}: only reversed motors have a mirrored-walk target")
        mirrored[:, f.module - 1] = spec.n_levels - 1 - mirrored[:, f.module - 1]
    healthy = evaluate(make_env("bullet", spec=spec), TablePolicy.from_gait(walk, spec.n_levels))
    faulty = evaluate(
        make_env("bullet", spec=spec, faults=[fault]),
        TablePolicy.from_gait(mirrored, spec.n_levels),
    )
    return healthy.bl_per_s, faulty.bl_per_s


KEEP = (
    "seed", "fraction_before", "fraction_after", "recovery_ticks", "recovery_ticks_to_before",
    "specific_rules_for_fault_module", "specific_rules_elsewhere", "kept_apart", "greedy_curve",
)  # fmt: skip


def run(name: str, experiment: Experiment, healthy: float, faulty: float) -> dict:
    """One adaptation run of config `name`, the fields of the table."""
    s = adapt(experiment, out=None, healthy_bl_per_s=healthy, faulty_bl_per_s=faulty)
    return {"config": name, **{k: s[k] for k in KEEP}}


def table(runs: list[dict]) -> list[str]:
    """One markdown row per config: medians over its seeds, seeds recovered, rules."""
    rows = []
    for name in CONFIGS:
        rs = [r for r in runs if r["config"] == name]
        after = np.array([r["fraction_after"] for r in rs])
        rec = [r["recovery_ticks"] for r in rs if r["recovery_ticks"] is not None]
        rows.append(
            f"| {name} | {len(rs)} | {np.median([r['fraction_before'] for r in rs]):.2f} "
            f"| {np.median(after):.2f} [{np.percentile(after, 25):.2f}, "
            f"{np.percentile(after, 75):.2f}] | {len(rec)}/{len(rs)} "
            f"| {'—' if not rec else f'{np.median(rec):.0f}'} "
            f"| {sum(r['specific_rules_for_fault_module'] > 0 for r in rs)}/{len(rs)} "
            f"| {sum(r['specific_rules_elsewhere'] > 0 for r in rs)}/{len(rs)} |"
        )
    return rows


def _arguments(argv) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--at", type=int, default=500)
    ap.add_argument("--after", type=int, default=500)
    ap.add_argument("--fault", default="reverse:4")
    ap.add_argument("--workers", type=int, default=1, help="local processes (3D runs are slow)")
    ap.add_argument("--cluster", metavar="ADDRESS", help="a Dask scheduler, tcp://host:8786")
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results/adapt-bullet"))
    return ap.parse_args(argv)


def _run(jobs: list[tuple], args, t0: float) -> list[dict]:
    """Every job fanned out (`experiments.executor`), printed as it ends."""
    runs = []
    workers = None if args.cluster else args.workers
    with executor(workers, args.cluster, len(jobs)) as pool:
        for r in pool.map(run, *zip(*jobs, strict=True)):
            runs.append(r)
            print(
                f"[{time.perf_counter() - t0:.0f}s] {r['config']} seed {r['seed']}: after "
                f"{r['fraction_after']:.2f}, recovery {r['recovery_ticks']}, rules for the "
                f"faulty module {r['specific_rules_for_fault_module']}, elsewhere "
                f"{r['specific_rules_elsewhere']}",
                flush=True,
            )
    return runs


def main(argv=None) -> None:
    args = _arguments(argv)
    spec = RobotSpec()
    healthy, faulty = targets(spec, args.fault)
    t0 = time.perf_counter()
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    base = KIT.replace(sim="bullet", ticks=args.at + args.after, eval_every=100)
    base = base.replace(faults={args.at: [args.fault]})
    jobs = [
        (name, base.replace(seed=seed, learner=overrides), healthy, faulty)
        for name, overrides in CONFIGS.items()
        for seed in seeds
    ]
    runs = _run(jobs, args, t0)
    md = (
        f"PyBullet, SLSLSL, fault {args.fault} after {args.at} ticks, then {args.after} more, "
        f"seeds {seeds[0]}–{seeds[-1]}. Before: of the hand walk ({healthy:.4f} BL/s); after: "
        f"of the walk with module 4 mirrored on the faulty robot ({faulty:.4f} BL/s). "
        "Recovered: greedy speed back and staying at >= 85% of that.\n\n"
        "| learner | seeds | before (median) | final: median [q25, q75] | seeds recovered "
        "| median recovery ticks | seeds with rules naming the faulty module "
        "| seeds with rules naming others |\n|---|---|---|---|---|---|---|---|\n"
        + "\n".join(table(runs))
        + "\n"
    )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    result = {
        "fault": args.fault,
        "at": args.at,
        "after": args.after,
        "seeds": list(seeds),
        "healthy_walk_bl_per_s": healthy,
        "faulty_target_bl_per_s": faulty,
        "configs": CONFIGS,
        "wall_s": time.perf_counter() - t0,
        "runs": runs,
    }
    args.out.with_suffix(".json").write_text(json.dumps(result, indent=1) + "\n")
    args.out.with_suffix(".md").write_text(md)
    print(md, end="")


if __name__ == "__main__":
    main()
