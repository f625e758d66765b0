"""Search, ship and report the oracles of the kit's robots on both models.

    python benchmarks/oracle_search.py search [--sims lite,bullet] [--only PATTERN,...]
        [--jobs 2] [--cached]
    python benchmarks/oracle_search.py report [--sims lite,bullet] [--only PATTERN,...]
        [--jobs 2]

``search`` finds every oracle of `REQUESTS` not shipped yet (``oracle()``: the 3D search is
resumable, so a killed run continues where it stopped when started again), copies it into
``multiped_lite/oracles/`` and records its wall time and evaluations in
``benchmarks/results/oracle_searches.json``. ``report`` writes
``benchmarks/results/oracles.{json,md}``: per robot and model the oracle, the best
type-shared gait (module 1 free, and module 1 in the S column), the hand-written walk and
each model's oracle gait played on the other model, every one with its gait table.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import shutil
import sys
import time
from pathlib import Path

import numpy as np

from multiped_lite import RobotSpec, make_env
from multiped_lite.baselines import class_search as cs
from multiped_lite.baselines import oracle as om
from multiped_lite.gaits import gait_table
from multiped_lite.policy import TablePolicy, evaluate

RESULTS = Path(__file__).parent / "results"
TIMES = RESULTS / "oracle_searches.json"
FAULTS = ("reverse:4", "stuck:4:0", "amplitude:4:0.5", "friction:0.3")  # the kit's commands'
PATTERNS = ("SLSLSL", "SL" * 4, "SL" * 6, "SL" * 12)
# (sim, pattern, faults, settings): the default robot healthy and with each fault on both
# models, the notebooks' quick lite search (cycles of up to 2 ticks), longer robots
REQUESTS = [
    *[(sim, "SLSLSL", f, {}) for sim in ("lite", "bullet") for f in ((), *((x,) for x in FAULTS))],
    ("lite", "SLSLSL", (), {"max_period": 2}),
    ("lite", "SLSLSL", ("reverse:4",), {"max_period": 2}),
    *[(sim, p, (), {}) for sim in ("lite", "bullet") for p in PATTERNS[1:]],
]


def _name(sim, pattern, faults, settings) -> str:
    full = om.full_settings(sim, settings)
    return om.oracle_file_name(sim, RobotSpec(pattern=pattern), full, list(faults))


def _valid(path: Path, sim: str, spec: RobotSpec, faults, settings) -> bool:
    """Whether `path` holds a good result of the request (then `oracle` reads it)."""
    want = om._stored_settings(sim, om.full_settings(sim, settings), list(faults))
    try:
        om._cached(path, sim, spec, want)
    except (OSError, ValueError, TypeError):
        return False
    return True


def search(sims: list[str], only: list[str] | None, jobs: int, cached_only: bool) -> None:
    """Every request not shipped yet: searched (or read from the cache) and shipped;
    `cached_only`: only those already in the user cache."""
    times = json.loads(TIMES.read_text()) if TIMES.exists() else {}
    for sim, pattern, faults, settings in REQUESTS:
        name = _name(sim, pattern, faults, settings)
        if sim not in sims or (only and pattern not in only) or (om.SHIPPED_DIR / name).exists():
            continue
        spec = RobotSpec(pattern=pattern)
        cached = _valid(om.cache_dir() / name, sim, spec, faults, settings)
        if cached_only and not cached:
            continue
        print(f"{sim} {pattern} {list(faults)} {settings}", flush=True)
        t0 = time.perf_counter()
        res = om.oracle(sim, spec, faults=list(faults), n_jobs=jobs, **settings)
        wall = time.perf_counter() - t0
        om.SHIPPED_DIR.mkdir(exist_ok=True)
        shutil.copyfile(om.cache_dir() / name, om.SHIPPED_DIR / name)
        if not cached:  # (a result found in the cache keeps the time of its search)
            times[name] = {
                "sim": sim, "pattern": pattern, "faults": list(faults), "settings": settings,
                "bl_per_s": res.bl_per_s, "evaluations": res.evaluations, "wall_s": wall,
                "n_jobs": jobs, "load_average": os.getloadavg()[0],
            }  # fmt: skip
            TIMES.write_text(json.dumps(times, indent=1, sort_keys=True) + "\n")
        print(f"  {res.bl_per_s:.4f} BL/s, {res.evaluations} evaluations, {wall:.0f} s")


def _speed(env, gait, s: dict) -> float:
    pi = TablePolicy.from_gait(np.asarray(gait), env.unwrapped.robot.n_levels)
    return evaluate(env, pi, warmup=s["warmup"], min_ticks=s["min_ticks"]).bl_per_s


def one_column_per_type(sim: str, spec: RobotSpec, jobs: int) -> dict:
    """The best gait with ONE column per type, module 1 included (module 1 in the S
    column): every module-1 cycle of the search x every L column; in 3D screened first
    (the search's screening length), the best 5 measured at full length."""
    s = om.full_settings(sim, {})
    full = (s["warmup"], s["min_ticks"])
    length = (s["screen_warmup"], s["screen_min_ticks"]) if sim == "bullet" else full
    types = np.array(spec.module_types)[None, :]
    gaits = []
    for cyc in om.module1_cycles(spec.n_levels, s["max_period"]):
        for lc in itertools.product(range(spec.n_levels), repeat=len(cyc)):
            gaits.append(np.where(types == "S", np.array(cyc)[:, None], np.array(lc)[:, None]))
    runner = cs.Runner(cs.Problem(sim, spec, (), None), jobs, progress=True)
    try:
        batches = [[g.tolist() for g in gaits[i : i + 16]] for i in range(0, len(gaits), 16)]
        found = [vg for r in runner.run([("eval", b, length) for b in batches]) for vg in r]
        if length != full:
            top = sorted(found, key=lambda vg: -vg[0])[:5]
            found = runner.run([("eval", [g for _, g in top], full)])[0]
    finally:
        runner.close()
    v, g = max(found, key=lambda vg: vg[0])
    return {"bl_per_s": float(v), "gait": g, "searched": len(gaits)}


def _row(sim: str, pattern: str, faults: tuple, jobs: int, old: dict | None) -> dict | None:
    """The report of one robot on one model (None: its oracle is not shipped yet); the
    module-1-in-S search of the `old` row is kept (it does not depend on the oracle)."""
    path = om.SHIPPED_DIR / _name(sim, pattern, faults, {})
    if not path.exists():
        return None
    o = json.loads(path.read_text())
    spec, s = RobotSpec(pattern=pattern), om.full_settings(sim, {})
    other = "lite" if sim == "bullet" else "bullet"
    env = make_env(sim, spec=spec, faults=list(faults))
    walk = gait_table("walk", spec).tolist()
    row = {
        "sim": sim, "pattern": pattern, "faults": list(faults),
        "oracle": {"bl_per_s": o["bl_per_s"], "gait": o["gait"], "evaluations": o["evaluations"]},
        "best_type_shared": o["candidates"][0],
        "walk": {"bl_per_s": _speed(env, walk, s), "gait": walk},
    }  # fmt: skip
    env.close()
    if not faults:
        key = "best_type_shared_module1_in_s"
        row[key] = (old or {}).get(key) or one_column_per_type(sim, spec, jobs)
    o2 = om.SHIPPED_DIR / _name(other, pattern, faults, {})
    if o2.exists():
        env = make_env(sim, spec=spec, faults=list(faults))
        g = json.loads(o2.read_text())["gait"]
        row[f"{other}_oracle_gait_here"] = {"bl_per_s": _speed(env, g, s), "gait": g}
        env.close()
    return row


def report(jobs: int, sims: list[str], only: list[str] | None) -> None:
    """Rows of the robots in `only` (None: all) on `sims` computed again; the other rows
    of an earlier report kept."""
    path = RESULTS / "oracles.json"
    old = json.loads(path.read_text())["rows"] if path.exists() else []
    keep = {(r["sim"], r["pattern"], tuple(r["faults"])): r for r in old}
    robots = [(p, ()) for p in PATTERNS] + [("SLSLSL", (f,)) for f in FAULTS]
    rows = []
    for (pattern, faults), sim in itertools.product(robots, ("lite", "bullet")):
        key = (sim, pattern, faults)
        if sim not in sims or (only and pattern not in only):
            if key in keep:
                rows.append(keep[key])
            continue
        print(sim, pattern, list(faults), flush=True)
        r = _row(sim, pattern, faults, jobs, keep.get(key))
        rows.append(r or {"sim": sim, "pattern": pattern, "faults": list(faults), "oracle": None})
    out = {"settings": {s: om.full_settings(s, {}) for s in ("lite", "bullet")}, "rows": rows}
    out["model_versions"] = {s: om.model_version(s) for s in ("lite", "bullet")}
    path.write_text(json.dumps(out, indent=1) + "\n")
    (RESULTS / "oracles.md").write_text(markdown(out))


def _table(gait) -> str:
    """A gait table in one cell: rows (phases) separated by ' / ', one digit per module."""
    return "`" + " / ".join("".join(str(v) for v in row) for row in gait) + "`"


def markdown(out: dict) -> str:
    times = json.loads(TIMES.read_text()) if TIMES.exists() else {}
    lines = [
        "| robot | faults | model | oracle BL/s | its gait | evaluations (search s) "
        "| best type-shared | module 1 in S column | walk | other model's oracle gait here |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in out["rows"]:
        head = f"| {r['pattern']} | {', '.join(r['faults']) or 'healthy'} | {r['sim']} "
        if r["oracle"] is None:
            lines.append(head + "| not searched yet | | | | | | |")
            continue
        name = _name(r["sim"], r["pattern"], tuple(r["faults"]), {})
        wall = times.get(name, {}).get("wall_s")
        evals = f"{r['oracle']['evaluations']}" + (f" ({wall:.0f})" if wall else "")
        cells = [
            f"{r['oracle']['bl_per_s']:.4f}",
            _table(r["oracle"]["gait"]),
            evals,
        ]
        for key in ("best_type_shared", "best_type_shared_module1_in_s", "walk"):
            x = r.get(key)
            cells.append(f"{x['bl_per_s']:.4f} {_table(x['gait'])}" if x else "—")
        x = next((v for k, v in r.items() if k.endswith("_oracle_gait_here")), None)
        cells.append(f"{x['bl_per_s']:.4f}" if x else "—")
        lines.append(head + "| " + " | ".join(cells) + " |")
    note = (
        "\nSpeeds: steady BL/s (`evaluate`: 12 ticks of warm-up, then whole periods over at "
        "least 24 ticks). Gait tables: one row per phase (row t is played at phase t), one "
        "digit per module (module 1 first; S: 0 up .. 2 down, L: 0 forward .. 2 back). "
        "Search settings: "
        + json.dumps(out["settings"])
        + ". Model versions: "
        + json.dumps(out["model_versions"])
        + ". `python benchmarks/oracle_search.py report`.\n"
    )
    return "\n".join(lines) + "\n" + note


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("command", choices=["search", "report"])
    ap.add_argument("--sims", default="lite,bullet")
    ap.add_argument("--only", default=None, help="patterns, comma-separated")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--cached", action="store_true", help="search: ship only cached results")
    a = ap.parse_args(argv)
    if a.command == "search":
        search(a.sims.split(","), a.only.split(",") if a.only else None, a.jobs, a.cached)
    else:
        report(a.jobs, a.sims.split(","), a.only.split(",") if a.only else None)


if __name__ == "__main__":
    sys.exit(main())
