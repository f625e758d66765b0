"""A fault and its repair during one run: does the kept-apart module rejoin its type?

    python benchmarks/repair.py [--fault reverse:4] [--at 1500] [--repair 2500]
                                [--ticks 4000] [--seeds 10] [--workers 2 | --cluster ADDRESS]
                                [--out benchmarks/results/repair]

The kit learner (lite) learns on the healthy robot, the fault switches on after `at`, the
robot is repaired after `repair` (the kit's experiment with the schedule
``{at: [fault], repair: []}``) and learning goes on to `ticks`. Reports per seed the greedy
speed (fraction of the healthy oracle) at the fault, at the repair and at the end, when the
module was kept apart and when it rejoined. Writes OUT.json.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np

from multiped_lite import RobotSpec
from multiped_lite.baselines.oracle import oracle
from multiped_lite.config import KIT
from multiped_lite.experiments import executor, train_run
from multiped_lite.experiments.adaptation import kept_apart


def run(fault: str, at: int, repair: int, ticks: int, seed: int) -> dict:
    faults = {at: [fault], repair: []}
    exp = KIT.replace(ticks=ticks, seed=seed, eval_every=100, faults=faults)
    net, res = train_run(exp)
    g = dict(res.greedy)
    return {"seed": seed, "at_fault": g[at], "at_repair": g[repair], "final": g[ticks],
            "kept_apart": kept_apart(net), "curve": res.greedy}  # fmt: skip


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fault", default="reverse:4")
    ap.add_argument("--at", type=int, default=1500)
    ap.add_argument("--repair", type=int, default=2500)
    ap.add_argument("--ticks", type=int, default=4000)
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--workers", type=int, default=None, help="default: min(2, CPUs)")
    ap.add_argument("--cluster", metavar="ADDRESS", help="a Dask scheduler, tcp://host:8786")
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results/repair"))
    args = ap.parse_args(argv)
    if not 0 < args.at < args.repair < args.ticks:
        ap.error("need 0 < --at < --repair < --ticks")
    healthy = oracle("lite", RobotSpec()).bl_per_s
    t0 = time.perf_counter()
    jobs = [(args.fault, args.at, args.repair, args.ticks, s) for s in range(args.seeds)]
    workers = args.workers or (None if args.cluster else min(2, os.cpu_count() or 1))
    with executor(workers, args.cluster, len(jobs)) as pool:
        runs = list(pool.map(run, *zip(*jobs, strict=True)))
    keys = ("at_fault", "at_repair", "final")
    med = {k: float(np.median([r[k] for r in runs]) / healthy) for k in keys}
    rejoined = sum(1 for r in runs if any(a["rejoined"] is not None for a in r["kept_apart"]))
    result = {**vars(args), "out": str(args.out), "oracle_bl_per_s": healthy, "kit": KIT.to_dict(),
              "median_fraction_of_oracle": med, "seeds_rejoined": rejoined,
              "wall_s": time.perf_counter() - t0, "runs": runs}  # fmt: skip
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.with_suffix(".json").write_text(json.dumps(result, indent=1) + "\n")
    for r in runs:
        print(r["seed"], {k: round(r[k] / healthy, 2) for k in ("at_fault", "at_repair", "final")},
              r["kept_apart"])  # fmt: skip
    print(f"median fraction of the oracle {med}; rejoined on {rejoined}/{len(runs)} seeds")


if __name__ == "__main__":
    main()
