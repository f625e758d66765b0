"""The landscape around a gait: every one-move change of its policy table, and its speed.

    python benchmarks/landscape.py [--sims lite,bullet] [--gaits walk,000000/222222/202020,...]
                                   [--top 8] [--out benchmarks/results/landscape]

A gait (a hand-written name, or a table `row/row/...`, one digit per module, row t played at
phase t) is played as the `TablePolicy` of the policy class. A *move* changes its output in
one visited input (module 1's ``(level_now, level_prev)``) for one module, for every module of
one type, or for every module of module 1's type except module 1 (the module whose motion is
every neuron's input); each move's steady speed (`evaluate`) is measured as a fraction of the
model's shipped oracle. This says which gaits are local optima for a learner that changes one
type (or one module) at a time, and which move leaves them. Writes OUT.json and OUT.md.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from multiped_lite import RobotSpec, make_env
from multiped_lite.baselines.oracle import oracle
from multiped_lite.files import write_text
from multiped_lite.gaits import GAITS, gait_table
from multiped_lite.policy import TablePolicy, evaluate

RESULTS = Path(__file__).parent / "results"


def parse_gait(text: str, spec: RobotSpec) -> np.ndarray:
    """A gait name or a table ``row/row/...`` (one digit per module) as levels (ticks, n)."""
    if text in GAITS:
        return gait_table(text, spec)
    rows = text.split("/")
    if not all(len(r) == spec.n_modules and r.isdigit() for r in rows):
        raise ValueError(
            f"gait {text!r}: give a name ({', '.join(GAITS)}) or rows of "
            f"{spec.n_modules} digits separated by '/'"
        )
    g = np.array([[int(c) for c in r] for r in rows], dtype=np.int64)
    if g.max() >= spec.n_levels:
        raise ValueError(f"gait {text!r}: levels must be in 0..{spec.n_levels - 1}")
    return g


def visited(gait: np.ndarray) -> list[tuple[int, int]]:
    """The inputs ``(level_now, level_prev)`` of module 1 before each row is played."""
    m1, p = gait[:, 0], len(gait)
    return [(int(m1[(t - 1) % p]), int(m1[(t - 2) % p])) for t in range(p)]


def moves(policy: TablePolicy, inputs, spec: RobotSpec):
    """``(label, table)`` for every one-move change of `policy` in the visited `inputs`."""
    n, levels, seen = spec.n_modules, spec.n_levels, set()
    groups = [(f"module {j + 1}", [j]) for j in range(n)]
    for t in dict.fromkeys(spec.pattern):
        members = [j for j in range(n) if spec.pattern[j] == t]
        groups.append((f"type {t}", members))
        if 0 in members and len(members) > 2:
            groups.append((f"type {t} without module 1", members[1:]))
    for x in inputs:
        for label, members in groups:
            for level in range(levels):
                table = policy.table.copy()
                table[x[0], x[1], members] = level
                key = table.tobytes()
                if key in seen or np.array_equal(table, policy.table):
                    continue
                seen.add(key)
                yield f"{label} at {x} -> {level}", table


def landscape(sim: str, text: str, top: int) -> dict:
    """The speed of the gait `text` and of its `top` best moves on `sim` (and a count)."""
    spec = RobotSpec()
    env = make_env(sim, spec=spec)
    try:
        best = oracle(sim, spec).bl_per_s
        gait = parse_gait(text, spec)
        policy = TablePolicy.from_gait(gait, spec.n_levels)
        inputs = visited(gait)
        base = evaluate(env, policy).bl_per_s / best
        rows = [
            (evaluate(env, TablePolicy(table)).bl_per_s / best, label)
            for label, table in moves(policy, inputs, spec)
        ]
    finally:
        env.close()
    rows.sort(key=lambda r: -r[0])
    return {
        "sim": sim,
        "gait": text,
        "oracle_bl_per_s": best,
        "fraction": base,
        "moves": len(rows),
        "better": sum(f > base + 1e-3 for f, _ in rows),
        "best": [{"move": label, "fraction": f} for f, label in rows[:top]],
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
