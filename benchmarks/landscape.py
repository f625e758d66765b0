"""The landscape around a gait: every one-move change of its policy table, and its speed.

    python benchmarks/landscape.py [--sims lite,bullet] [--gaits walk,000000/222222/202020,...]
                                   [--top 8] [--out benchmarks/results/landscape]

A gait (a hand-written name, or a table `row/row/...`, one digit per module, row t played at
phase t) and its one-move neighbours (`multiped_lite.landscape`: its output changed in one
visited input for one module, one type, or module 1's type without module 1), each move's
steady speed as a fraction of the model's shipped oracle. This says which gaits are local
optima for a learner that changes one type (or one module) at a time, and which move leaves
them. Writes OUT.json and OUT.md.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from multiped_lite import RobotSpec, make_env
from multiped_lite.baselines.oracle import oracle
from multiped_lite.files import write_text
from multiped_lite.landscape import neighbours, parse_gait
from multiped_lite.policy import TablePolicy, evaluate

RESULTS = Path(__file__).parent / "results"


def landscape(sim: str, text: str, top: int) -> dict:
    """The speed of the gait `text` and of its `top` best moves on `sim` (and a count)."""
    spec = RobotSpec()
    env = make_env(sim, spec=spec)
    try:
        best = oracle(sim, spec).bl_per_s
        gait = parse_gait(text, spec)
        base = evaluate(env, TablePolicy.from_gait(gait, spec.n_levels)).bl_per_s / best
        found = neighbours(env, gait)
    finally:
        env.close()
    return {
        "sim": sim,
        "gait": text,
        "oracle_bl_per_s": best,
        "fraction": base,
        "moves": len(found),
        "better": sum(m.bl_per_s / best > base + 1e-3 for m in found),
        "best": [{"move": str(m), "fraction": m.bl_per_s / best} for m in found[:top]],
    }


def markdown(results: list[dict]) -> str:
    lines = [
        "One-move neighbours of a gait (SLSLSL): speed as a fraction of the model's oracle. "
        "A move changes one visited input's output for one module, one type, or module 1's "
        "type without module 1. `python benchmarks/landscape.py`.",
        "",
        "| model | gait | its fraction | moves (better) | best moves: fraction |",
        "|---|---|---|---|---|",
    ]
    for r in results:
        best = "; ".join(f"{b['move']}: {b['fraction']:.3f}" for b in r["best"])
        lines.append(
            f"| {r['sim']} | `{r['gait']}` | {r['fraction']:.3f} | {r['moves']} ({r['better']}) "
            f"| {best} |"
        )
    return "\n".join(lines) + "\n"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sims", default="lite,bullet")
    ap.add_argument("--gaits", default="walk,000000/222222/202020,000000/221212/202020")
    ap.add_argument("--top", type=int, default=4)
    ap.add_argument("--out", type=Path, default=RESULTS / "landscape")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    results = [
        landscape(sim, g, args.top) for sim in args.sims.split(",") for g in args.gaits.split(",")
    ]
    doc = {"results": results, "wall_s": time.perf_counter() - t0}
    write_text(args.out.with_suffix(".json"), json.dumps(doc, indent=1) + "\n")
    write_text(args.out.with_suffix(".md"), markdown(results))
    print(markdown(results))


if __name__ == "__main__":
    main()
