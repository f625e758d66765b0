"""Simulator speed: milliseconds per control tick and real-time factor, written as JSON.

    python benchmarks/sim_speed.py [--ticks 400] [--out benchmarks/results/sim_speed.json]

Each robot plays the `walk` gait; the time counts `env.step` only (physics, motor commands
and the reward bookkeeping), not the reset. Real-time factor = simulated seconds per
wall-clock second.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

from multiped_lite.env import make_env
from multiped_lite.gaits import gait_table
from multiped_lite.robot import RobotSpec

ROBOTS = {"default": "SLSLSL", "24 modules": "SL" * 12}


def measure(sim: str, pattern: str, ticks: int, repeats: int = 3) -> dict:
    """Best-of-`repeats` ms per tick of `sim` on `pattern` over `ticks` walk ticks."""
    spec = RobotSpec(pattern=pattern)
    env = make_env(sim, spec=spec)
    table = gait_table("walk", spec)
    best = float("inf")
    for _ in range(repeats):
        env.reset(seed=0)
        t = time.perf_counter()
        for k in range(ticks):
            env.step(table[k % len(table)])
        best = min(best, (time.perf_counter() - t) / ticks)
    env.close()
    ms = best * 1000.0
    return {
        "sim": sim,
        "pattern": pattern,
        "modules": spec.n_modules,
        "ticks": ticks,
        "ms_per_tick": ms,
        "real_time_factor": spec.tick_s / best,
    }


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ticks", type=int, default=400)
    ap.add_argument("--sims", default="bullet", help="comma-separated simulators")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "sim_speed.json"))
    args = ap.parse_args(argv)
    rows = []
    for label, pattern in ROBOTS.items():
        for sim in args.sims.split(","):
            row = measure(sim, pattern, args.ticks)
            row["robot"] = label
            rows.append(row)
            print(
                f"{sim:7s} {label:11s} {row['ms_per_tick']:7.2f} ms/tick  "
                f"real-time x{row['real_time_factor']:.0f}"
            )
    result = {"python": platform.python_version(), "machine": platform.machine(), "rows": rows}
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {out}")
    return result


if __name__ == "__main__":
    main()
