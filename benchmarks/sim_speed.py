"""Simulator speed: milliseconds per control tick and real-time factor, written as JSON.

    python benchmarks/sim_speed.py [--ticks 400] [--sims lite,bullet]
                                   [--out benchmarks/results/sim_speed.json]

Each robot plays the `walk` gait; the time counts `env.step` only (physics, motor commands
and the reward bookkeeping), not the reset. Real-time factor = simulated seconds per
wall-clock second. With both simulators, the same run also times the physics alone
(`Simulator.step`, without the environment's bookkeeping), the lite model on random
actions (its tick plans are cached, and a walk reuses a few of them; random actions
mostly do not), and reports the bullet / lite ratios per robot.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np

from multiped_lite.env import make_env, make_simulator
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


def measure_physics(
    sim: str, pattern: str, ticks: int, actions: str = "walk", repeats: int = 3
) -> dict:
    """Best-of-`repeats` ms per `Simulator.step` (physics only) on walk or random actions."""
    spec = RobotSpec(pattern=pattern)
    model = make_simulator(sim, spec)
    if actions == "walk":
        table = gait_table("walk", spec)
        levels = [table[k % len(table)] for k in range(ticks)]
    else:
        rng = np.random.default_rng(0)
        levels = list(rng.integers(0, spec.n_levels, size=(ticks, spec.n_modules)))
    best = float("inf")
    for _ in range(repeats):
        model = make_simulator(sim, spec) if actions != "walk" else model  # no warm cache
        model.reset(seed=0)
        t = time.perf_counter()
        for lv in levels:
            model.step(lv)
        best = min(best, (time.perf_counter() - t) / ticks)
    model.close()
    return {
        "sim": sim,
        "pattern": pattern,
        "modules": spec.n_modules,
        "ticks": ticks,
        "actions": actions,
        "physics_ms_per_tick": best * 1000.0,
    }


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ticks", type=int, default=400)
    ap.add_argument("--sims", default="lite,bullet", help="comma-separated simulators")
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
    sims = args.sims.split(",")
    if "lite" in sims and "bullet" in sims:
        physics, ratios = [], []
        for label, pattern in ROBOTS.items():
            env_ms = {r["sim"]: r["ms_per_tick"] for r in rows if r["robot"] == label}
            phys = {}
            for sim, actions in (("bullet", "walk"), ("lite", "walk"), ("lite", "random")):
                n = max(40, args.ticks // 4) if sim == "bullet" else args.ticks
                row = measure_physics(sim, pattern, n, actions)
                row["robot"] = label
                physics.append(row)
                phys[(sim, actions)] = row["physics_ms_per_tick"]
            ratio = {
                "robot": label,
                "pattern": pattern,
                "env_step_bullet_over_lite": env_ms["bullet"] / env_ms["lite"],
                "physics_bullet_over_lite": phys[("bullet", "walk")] / phys[("lite", "walk")],
                "physics_bullet_over_lite_random_actions": phys[("bullet", "walk")]
                / phys[("lite", "random")],
            }
            ratios.append(ratio)
            print(
                f"{label:11s} bullet/lite: env.step x{ratio['env_step_bullet_over_lite']:.1f}, "
                f"physics x{ratio['physics_bullet_over_lite']:.1f} (walk), "
                f"x{ratio['physics_bullet_over_lite_random_actions']:.1f} (lite on random actions)"
            )
        result["physics_rows"] = physics
        result["ratios"] = ratios
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {out}")
    return result


if __name__ == "__main__":
    main()
