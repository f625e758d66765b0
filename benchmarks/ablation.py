"""Ablation of the learner's design choices: each variant × seeds, fraction of the oracle.

    python benchmarks/ablation.py [--sim lite] [--seeds 10] [--ticks 1500] [--only 'a|b']
                                  [--oracle BL_PER_S] [--workers N | --cluster ADDRESS]
                                  [--out benchmarks/results/ablation.json]
    python benchmarks/ablation.py --rescore benchmarks/results/learner-500-bullet.json

Every variant is the kit's experiment with one or more choices changed (the environment's
cycle rule / reward, the network's exploration, output symbols, type predicates, the
test, ...): one :class:`~multiped_lite.config.Experiment` per run (`experiment_of`), trained
by `multiped_lite.experiments.train_run` and fanned out by `experiments.executor` (local
processes, or a Dask scheduler with ``--cluster``). For each seed it records the greedy
speed as a fraction of the oracle at the end, and the first tick from which it stays at or
above 85% of the oracle. ``--rescore FILE`` measures a stored result again against today's
oracle (the fractions are speeds over the oracle; a run whose end is at 85% of the new
oracle would need its curve, and is refused: run it again).

The rows of options that lost every measurement and were removed from the learner
(whole-cycle variants, a sweep of variants, crediting only a variant's outputs, deciding on
recent records, module 1 exploring alone) are gone; their measured results are in
docs/learner.md, "Options that were removed".
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from multiped_lite.config import KIT, PAPER, Experiment
from multiped_lite.env import make_env
from multiped_lite.experiments import executor, train_run
from multiped_lite.files import write_text
from multiped_lite.gaits import gait_table
from multiped_lite.policy import TablePolicy, evaluate
from multiped_lite.robot import RobotSpec

REMOVED_ROWS = (
    "rows of options removed in issue 14 are recorded in docs/learner.md (Options that were "
    "removed)"
)
ABLATIONS: dict[str, tuple[dict, dict]] = {
    "kit": ({}, {}),
    "paper (literal)": (
        PAPER.env.options(),
        {"output_symbols": "shared", "exploration": "neuron"},  # (over the kit, as measured)
    ),
    "kit until 2026-12 (cycle: back at its first level; S / (ticks - 1))": (
        {"cycle_rule": "return", "reward_divisor": "paper"},
        {},
    ),
    "cycle rule: module 1 back at the cycle's first level": ({"cycle_rule": "return"}, {}),
    "paper cycle rule (start level)": ({"cycle_rule": "start"}, {}),
    "shared output symbols": ({}, {"output_symbols": "shared"}),
    "exploration per neuron": ({}, {"exploration": "neuron"}),
    "exploration per type, no gait variants": ({}, {"exploration": "type"}),
    "type predicates": ({}, {"type_predicates": True}),
    "welch t-test": ({}, {"test": "welch"}),
    "record-level evidence (naive)": ({}, {"evidence": "record"}),
    "paper divisor S / (ticks - 1)": ({"reward_divisor": "paper"}, {}),
    "capped cycles get 0": ({"capped_reward": "zero"}, {}),
    "greedy rests where no rule applies": ({}, {"greedy_fallback": "level0"}),
    "roots decide too": ({}, {"use_roots": True}),
    "epsilon 0.02": ({}, {"epsilon": 0.02}),
    "gait variants twice as often": ({}, {"gait_prob": 0.4}),
    "gait hold 2 cycles": ({}, {"gait_hold": 2}),
    "gait hold 8 cycles": ({}, {"gait_hold": 8}),
    "gait hold 12 cycles": ({}, {"gait_hold": 12}),
    "window 200 ticks": ({}, {"window": 1200}),
    "window 800 ticks": ({}, {"window": 4800}),
    "variants by type or module": ({}, {"variant_scope": "both"}),
    "variants by module only": ({}, {"variant_scope": "module"}),
    "variants by type or module + hold 8": ({}, {"variant_scope": "both", "gait_hold": 8}),
    "rewards above the recent mean (reward_baseline 0.1)": ({}, {"reward_baseline": 0.1}),
    "reward_baseline 0.1 + variants by type or module": (
        {},
        {"reward_baseline": 0.1, "variant_scope": "both"},
    ),
}


def experiment_of(name: str, sim: str, pattern: str, seed: int, ticks: int) -> Experiment:
    """The run of ablation `name`: the kit with its env and learner options changed."""
    env_kw, net_kw = ABLATIONS[name]
    fields = dict(sim=sim, pattern=pattern, seed=seed, ticks=ticks)
    return KIT.replace(**fields, env=env_kw, learner=net_kw)


def run(name: str, experiment: Experiment, oracle_v: float) -> dict:
    """One seeded run of ablation `name` (`experiments.train_run`): its row."""
    _, res = train_run(experiment)
    final = res.greedy[-1][1]
    return {
        "variant": name,
        "seed": experiment.seed,
        "fraction": final / oracle_v,
        "ticks_to_85pct": res.ticks_to(0.85 * oracle_v),
        "controller_ms_per_tick": res.controller_ms_per_tick,
    }


def walk_fraction(sim: str, pattern: str, oracle_v: float) -> float:
    """The hand-written walk's steady speed (`policy.evaluate`) as a fraction of the oracle."""
    spec = RobotSpec(pattern=pattern)
    env = make_env(sim, spec=spec)
    try:
        walk = TablePolicy.from_gait(gait_table("walk", spec), spec.n_levels)
        return evaluate(env, walk).bl_per_s / oracle_v
    finally:
        env.close()


def table_row(name: str, rows: list[dict], walk: float) -> dict:
    """The medians and spread of ablation `name` over its seeds; the seeds at the walk
    (within 1% of its fraction `walk`: the greedy check measures a gait slightly
    differently) and below half of it."""
    rs = [r for r in rows if r["variant"] == name]
    f = np.array([r["fraction"] for r in rs])
    reach = [r["ticks_to_85pct"] for r in rs if r["ticks_to_85pct"] is not None]
    return {
        "variant": name,
        "median_fraction": float(np.median(f)),
        "q25": float(np.percentile(f, 25)),
        "q75": float(np.percentile(f, 75)),
        "seeds_at_walk": int(np.sum(f >= 0.99 * walk)),
        "seeds_below_half_walk": int(np.sum(f < 0.5 * walk)),
        "seeds_at_85pct": len(reach),
        "seeds": len(rs),
        "median_ticks_to_85pct": float(np.median(reach)) if reach else None,
        "controller_ms_per_tick": float(np.median([r["controller_ms_per_tick"] for r in rs])),
    }


def _arguments(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sim", default="lite")
    ap.add_argument("--pattern", default="SLSLSL")
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--first-seed", type=int, default=100, help="seeds not used while tuning")
    ap.add_argument("--ticks", type=int, default=1500)
    ap.add_argument("--only", default="", help="variant names separated by |")
    ap.add_argument("--oracle", type=float, help="the oracle's BL/s (default: searched, cached)")
    ap.add_argument("--workers", type=int, default=None, help="local processes (default: CPUs)")
    ap.add_argument("--cluster", metavar="ADDRESS", help="a Dask scheduler, tcp://host:8786")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "ablation.json"))
    ap.add_argument("--rescore", metavar="FILE", help="a stored result, against today's oracle")
    args = ap.parse_args(argv)
    args.names = [n for n in args.only.split("|") if n] or list(ABLATIONS)
    for n in args.names:
        if n not in ABLATIONS:
            ap.error(f"unknown variant {n!r}: {', '.join(ABLATIONS)}")
    return args


def rescore(path: Path, oracle_v: float | None = None) -> dict:
    """The stored ablation result at `path` against the oracle `oracle_v` (None: today's),
    written back (JSON and markdown)."""
    from multiped_lite.baselines.oracle import oracle

    result = json.loads(Path(path).read_text())
    old = result["oracle_bl_per_s"]
    new = oracle_v or oracle(result["sim"], RobotSpec(pattern=result["pattern"])).bl_per_s
    for r in result["runs"]:
        r["fraction"] *= old / new
        if r["ticks_to_85pct"] is not None and r["fraction"] >= 0.85:
            raise SystemExit(f"{path}: seed {r['seed']} ends at 85% of the new oracle: run again")
        r["ticks_to_85pct"] = None  # it does not stay at 85% of the new oracle
    result["walk_fraction"] *= old / new
    names = list(dict.fromkeys(t["variant"] for t in result["table"]))
    result["table"] = [table_row(n, result["runs"], result["walk_fraction"]) for n in names]
    result["oracle_bl_per_s"] = new
    result.setdefault("rescored_from_oracle_bl_per_s", []).append(old)
    write_text(Path(path), json.dumps(result, indent=1) + "\n")
    write_text(Path(path).with_suffix(".md"), markdown(result))
    print(f"rescored {path}: oracle {old:.4f} -> {new:.4f} BL/s")
    return result


def main(argv: list[str] | None = None) -> dict:
    from multiped_lite.baselines.oracle import oracle

    args = _arguments(argv)
    if args.rescore:
        return rescore(Path(args.rescore), args.oracle)
    o = args.oracle or oracle(args.sim, RobotSpec(pattern=args.pattern)).bl_per_s
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    jobs = [
        (n, experiment_of(n, args.sim, args.pattern, s, args.ticks), o)
        for n in args.names
        for s in seeds
    ]
    t0 = time.perf_counter()
    with executor(args.workers, args.cluster, len(jobs)) as pool:
        rows = list(pool.map(run, *zip(*jobs, strict=True)))
    walk = walk_fraction(args.sim, args.pattern, o)
    table = [table_row(n, rows, walk) for n in args.names]
    for t in table:
        print(
            f"{t['variant']:42s} median {t['median_fraction']:.2f} [{t['q25']:.2f}, "
            f"{t['q75']:.2f}]  ≥85%: {t['seeds_at_85pct']}/{t['seeds']}  "
            f"ticks {t['median_ticks_to_85pct']}"
        )
    result = {
        "sim": args.sim,
        "pattern": args.pattern,
        "ticks": args.ticks,
        "seeds": list(seeds),
        "oracle_bl_per_s": o,
        "walk_fraction": walk,
        "wall_s": time.perf_counter() - t0,
        "kit": KIT.to_dict(),
        "removed_rows": REMOVED_ROWS,
        "table": table,
        "runs": rows,
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_text(out, json.dumps(result, indent=1) + "\n")
    write_text(out.with_suffix(".md"), markdown(result))
    print(f"wrote {out} and {out.with_suffix('.md')}")
    return result


def markdown(result: dict) -> str:
    """The ablation table in markdown."""
    lines = [
        f"{result['pattern']} on {result['sim']}, {result['ticks']} ticks, "
        f"{len(result['seeds'])} seeds ({result['seeds'][0]}–{result['seeds'][-1]}); greedy "
        "speed from rest as a fraction of the oracle"
        + (
            f"; the hand walk W is {result['walk_fraction']:.3f} of it"
            if "walk_fraction" in result
            else ""
        ),
        "",
        "| variant | median [q25, q75] | seeds at ≥ W | below W/2 | seeds ≥ 85% | median ticks "
        "to 85% | controller ms/tick |",
        "|---|---|---|---|---|---|---|",
    ]
    for t in result["table"]:
        tt = "—" if t["median_ticks_to_85pct"] is None else f"{t['median_ticks_to_85pct']:.0f}"
        n = t["seeds"]
        at_w = f"{t['seeds_at_walk']}/{n}" if "seeds_at_walk" in t else "—"
        low = f"{t['seeds_below_half_walk']}/{n}" if "seeds_below_half_walk" in t else "—"
        lines.append(
            f"| {t['variant']} | {t['median_fraction']:.2f} [{t['q25']:.2f}, {t['q75']:.2f}] "
            f"| {at_w} | {low} | {t['seeds_at_85pct']}/{n} | {tt} | "
            f"{t['controller_ms_per_tick']:.1f} |"
        )
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
