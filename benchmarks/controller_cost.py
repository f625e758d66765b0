"""Controller compute per tick of the kit learner on the lite robot (issue 5), as JSON.

    python benchmarks/controller_cost.py [--seeds 3] [--ticks 1500] [--sizes 6,12,24]
        [--paths incremental,from_scratch] [--out benchmarks/results/controller_cost.json]

Trains the kit learner (``build(KIT.replace(pattern=..., seed=...))``) online on the lite simulator
for 6, 12 and 24 modules (patterns ``"SLSLSL"``, ``"SL" * 6``, ``"SL" * 12``) and reports,
per size, the median over seeds of the controller's milliseconds per tick (decisions and
rule updates, as `train` measures them; the simulator not counted), of the SPI search per
call and of the decisions (``act``) per tick, the fraction of a tick's simulated duration
(``RobotSpec.tick_s``) and the real-time target: at most 5% of a tick.

Two paths of the SPI search are timed side by side in the same run (interleaved per seed):
``incremental`` (the default: statistics updated as cycles close, logic/statistics.py) and
``from_scratch`` (``SPISearch.incremental = False``: an EvidenceTable rebuilt from all
records at every fit). Both must send the same actions at every tick (checked, reported as
``same_actions``); ``speedup`` is from_scratch / incremental ms per tick.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from pathlib import Path

import numpy as np
import scipy

from multiped_lite.config import KIT
from multiped_lite.experiments import build
from multiped_lite.robot import RobotSpec
from multiped_lite.train import train

PATTERNS = {6: "SLSLSL", 12: "SL" * 6, 24: "SL" * 12}
TARGET_FRACTION = 0.05
PATHS = ("incremental", "from_scratch")


def run(pattern: str, seed: int, ticks: int, path: str) -> dict:
    """One training run; controller, search and decision times."""
    env, net = build(KIT.replace(pattern=pattern, seed=seed))
    net.search_.incremental = path == "incremental"
    spent = {"fit": 0.0, "fits": 0, "act": 0.0}
    fit, act = net.search_.fit, net.act

    def timed_fit(experience, **options):
        t = time.perf_counter()
        out = fit(experience, **options)
        spent["fit"] += time.perf_counter() - t
        spent["fits"] += 1
        return out

    def timed_act(obs, tick):
        t = time.perf_counter()
        out = act(obs, tick)
        spent["act"] += time.perf_counter() - t
        return out

    net.search_.fit, net.act = timed_fit, timed_act
    res = train(env, net, ticks, seed=seed, eval_every=10**9)
    env.close()
    return {
        "seed": seed,
        "ms_per_tick": res.controller_ms_per_tick,
        "fit_ms_per_call": 1e3 * spent["fit"] / max(spent["fits"], 1),
        "fits": spent["fits"],
        "act_ms_per_tick": 1e3 * spent["act"] / ticks,
        "rules": len(net.rules_.accepted()),
        "_actions": res.actions,
    }


def summarize(runs: list[dict], tick_s: float) -> dict:
    med = {k: statistics.median(r[k] for r in runs) for k in ("ms_per_tick", "fit_ms_per_call")}
    med["act_ms_per_tick"] = statistics.median(r["act_ms_per_tick"] for r in runs)
    med["fraction_of_tick"] = med["ms_per_tick"] / (1e3 * tick_s)
    med["meets_target"] = med["fraction_of_tick"] <= TARGET_FRACTION
    med["per_seed"] = [{k: v for k, v in r.items() if not k.startswith("_")} for r in runs]
    return med


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3, help="seeds 0..N-1")
    ap.add_argument("--ticks", type=int, default=1500)
    ap.add_argument("--sizes", default="6,12,24", help="comma-separated module counts")
    ap.add_argument("--paths", default=",".join(PATHS), help="incremental,from_scratch")
    default_out = Path(__file__).parent / "results" / "controller_cost.json"
    ap.add_argument("--out", default=str(default_out))
    args = ap.parse_args(argv)
    paths = [p for p in args.paths.split(",") if p]
    if not paths or any(p not in PATHS for p in paths):
        ap.error(f"--paths: choose from {', '.join(PATHS)}")
    sizes = [int(s) for s in args.sizes.split(",")]
    if any(s not in PATTERNS for s in sizes):
        ap.error(f"--sizes: choose from {', '.join(map(str, PATTERNS))}")
    rows = []
    for n in sizes:
        spec = RobotSpec(pattern=PATTERNS[n])
        runs: dict[str, list[dict]] = {p: [] for p in paths}
        for seed in range(args.seeds):
            for p in paths:  # interleaved: both paths see the same machine load
                runs[p].append(run(spec.pattern, seed, args.ticks, p))
                r = runs[p][-1]
                print(
                    f"{n:2d} modules seed {seed} {p:12s} {r['ms_per_tick']:6.2f} ms/tick "
                    f"(search {r['fit_ms_per_call']:6.2f} ms x {r['fits']}, "
                    f"act {r['act_ms_per_tick']:.2f} ms/tick)",
                    flush=True,
                )
        row = {
            "modules": n,
            "pattern": spec.pattern,
            "tick_s": spec.tick_s,
            "target_ms_per_tick": 1e3 * spec.tick_s * TARGET_FRACTION,
            **{p: summarize(runs[p], spec.tick_s) for p in paths},
        }
        if len(paths) == 2:
            a, b = runs["incremental"], runs["from_scratch"]
            row["same_actions"] = all(
                np.array_equal(x["_actions"], y["_actions"]) for x, y in zip(a, b, strict=True)
            )
            row["speedup"] = row["from_scratch"]["ms_per_tick"] / row["incremental"]["ms_per_tick"]
        rows.append(row)
        best = row[paths[0]]
        print(
            f"{n:2d} modules: {best['ms_per_tick']:.2f} ms/tick = "
            f"{100 * best['fraction_of_tick']:.2f}% of a tick ({paths[0]}; target 5%)"
            + (f", speedup x{row['speedup']:.1f}" if "speedup" in row else ""),
            flush=True,
        )
    result = {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "machine": platform.machine(),
        "sim": "lite",
        "learner": "kit",
        "ticks": args.ticks,
        "seeds": list(range(args.seeds)),
        "target_fraction_of_tick": TARGET_FRACTION,
        "sizes": rows,
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2) + "\n")
    return result


if __name__ == "__main__":
    main()
