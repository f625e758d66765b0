"""Issue 5's scaling target on the lite model: SPI (the kit learner) on 6, 12 and 24 modules.

    python benchmarks/scaling.py [--run] [--oracles | --fresh-oracles] [--seeds 10] [--ticks 3000]
                                 [--seeds-for PATTERN=N ...] [--out benchmarks/results/scaling]

Target: "on 12 and 24 modules SPI reaches the same fractions of the oracle as at 6, in at
most 2x the ticks needed at 6". ``--run`` runs ``multiped-lite benchmark`` (methods spi and
walk, one worker; one command per seed count, so ``--seeds-for`` writes extra folders
OUT/seedsN) and times it; ``--oracles`` gets the oracles (``--fresh-oracles``: searched
anew, timed), the best gait with one column per type (module 1 included: what the kit's
greedy tables are) and plays the 6-module gaits repeated along the longer bodies, into
OUT/oracles.json. Then it reads every OUT/**/benchmark.json and writes the table as
OUT/scaling.md and OUT/scaling.json.
"""

from __future__ import annotations

import argparse
import itertools
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

PATTERNS = ("SLSLSL", "SL" * 6, "SL" * 12)
CHECKS = (1500, 3000)  # ticks at which the greedy fraction of the oracle is reported


def ticks_to(curve, target: float) -> int | None:
    """First tick from which the curve stays >= target (None: never)."""
    from multiped_lite.train import ticks_to as _ticks_to

    return _ticks_to(curve, target)


def value_at(curve, tick: int) -> float:
    """Greedy speed measured at the last check <= tick (nan before the first)."""
    v = float("nan")
    for t, x in curve:
        if t <= tick:
            v = float("nan") if x is None else x
    return v


def run(out: Path, seeds: int, ticks: int, seeds_for: dict[str, int]) -> dict:
    """Run the benchmark command(s); their wall times."""
    exe = Path(sys.executable).with_name("multiped-lite")
    groups: dict[int, list[str]] = {}
    for p in PATTERNS:
        groups.setdefault(seeds_for.get(p, seeds), []).append(p)
    times = {}
    for n, pats in sorted(groups.items(), reverse=True):
        folder = out if n == seeds else out / f"seeds{n}"
        cmd = [
            str(exe), "benchmark", "--sims", "lite", "--methods", "spi,walk",
            "--patterns", ",".join(pats), "--seeds", str(n), "--ticks", str(ticks),
            "--workers", "1", "--out", str(folder),
        ]  # fmt: skip
        print(" ".join(cmd), flush=True)
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True)
        times[str(folder)] = {"command": " ".join(cmd), "wall_s": time.perf_counter() - t0}
    return times


def oracles(fresh: bool = False, old: dict | None = None) -> dict:
    """Oracle per robot (search time when searched: `fresh` ignores the cache; else the
    time kept in `old`), its best type-shared gait, the best gait with one column per type,
    and the 6-module oracle and best type-shared gaits repeated along each body."""
    from multiped_lite.baselines.oracle import _cache_path, oracle
    from multiped_lite.env import make_env
    from multiped_lite.policy import TablePolicy, evaluate
    from multiped_lite.robot import RobotSpec

    defaults = dict(
        max_period=4, exhaustive_limit=729, starts=2, refine_top=3, warmup=12, min_ticks=24, seed=0
    )
    rows, gaits = {}, {}  # PATTERNS[0] is the 6-module robot
    for p in PATTERNS:
        spec = RobotSpec(pattern=p)
        cached = not fresh and _cache_path("lite", spec, defaults).exists()
        t0 = time.perf_counter()
        o = oracle("lite", spec, cache=not fresh)
        searched = time.perf_counter() - t0
        if cached:
            searched = (old or {}).get(p, {}).get("search_s")
        mm = 1000 * spec.body_length_m * spec.tick_s  # BL/s -> mm per tick
        typed = o.candidates[0]
        rows[p] = {
            "bl_per_s": o.bl_per_s,
            "mm_per_tick": o.bl_per_s * mm,
            "gait": o.gait,
            "period": o.period,
            "evaluations": o.evaluations,
            "search_s": searched,
            "best_typed": {**typed, "mm_per_tick": typed["bl_per_s"] * mm},
        }
        v, g = _best_one_column_per_type(spec)
        rows[p]["best_one_column_per_type"] = {
            "bl_per_s": v, "gait": g.tolist(), "mm_per_tick": v * mm, "fraction": v / o.bl_per_s
        }  # fmt: skip
        if len(p) == 6:
            gaits = {"6-module oracle": np.array(o.gait), "6-module best typed": typed["gait"]}
    for p in PATTERNS:
        spec = RobotSpec(pattern=p)
        env = make_env("lite", spec=spec)
        rep = {}
        j = np.arange(len(p))
        for (name, g), how in itertools.product(gaits.items(), ("periodic", "module 1 once")):
            cols = j % 6
            if how == "module 1 once":  # copies of module 1 (S) play module 3's column
                cols[(cols == 0) & (j > 0)] = 2
            v = evaluate(env, TablePolicy.from_gait(np.array(g)[:, cols], spec.n_levels)).bl_per_s
            mm = 1000 * v * spec.body_length_m * spec.tick_s
            rep[f"{name}, {how}"] = {"fraction": v / rows[p]["bl_per_s"], "mm_per_tick": mm}
        env.close()
        rows[p]["repeated"] = rep
    return rows


def _best_one_column_per_type(spec) -> tuple[float, np.ndarray]:
    """Best gait with ONE column per type, module 1 included (the greedy tables the kit
    learner ends with): every module-1 cycle up to 4 ticks x every L column."""
    from multiped_lite.baselines.oracle import module1_cycles
    from multiped_lite.env import make_env
    from multiped_lite.policy import TablePolicy, evaluate

    env = make_env("lite", spec=spec)
    types = np.array(spec.module_types)[None, :]
    best = (-np.inf, None)
    for cyc in module1_cycles(spec.n_levels, 4):
        for lc in itertools.product(range(spec.n_levels), repeat=len(cyc)):
            g = np.where(types == "S", np.array(cyc)[:, None], np.array(lc)[:, None])
            v = evaluate(env, TablePolicy.from_gait(g, spec.n_levels)).bl_per_s
            best = max(best, (v, g), key=lambda vg: vg[0])
    env.close()
    return float(best[0]), best[1]


def load_runs(out: Path) -> tuple[list[dict], dict]:
    """Every run of every benchmark.json under `out`, and the oracles."""
    runs, orc = [], {}
    for f in sorted(out.rglob("benchmark.json")):
        b = json.loads(f.read_text())
        runs += [{"curve": r.get("greedy_curve"), **r} for r in b["runs"]]  # (older: "curve")
        orc.update(b["oracles"])
    return runs, orc


def table(runs: list[dict]) -> list[dict]:
    """Per robot: fractions at the checks, ticks to 85% / 50%, controller cost, walk."""
    out = []
    for p in sorted({r["pattern"] for r in runs}, key=len):
        rs = [r for r in runs if r["pattern"] == p and r["method"] == "spi"]
        walk = [r for r in runs if r["pattern"] == p and r["method"] == "walk"]
        if not rs:
            continue
        o = rs[0]["oracle_bl_per_s"]
        row = {"pattern": p, "modules": len(p), "seeds": len(rs), "oracle_bl_per_s": o}
        for c in CHECKS:
            f = np.array([value_at(r["curve"], c) / o for r in rs])
            row[f"fraction_at_{c}"] = [float(np.nanpercentile(f, q)) for q in (50, 25, 75)]
            cut = [ticks_to([pt for pt in r["curve"] if pt[0] <= c], 0.85 * o) for r in rs]
            row[f"seeds_85pct_by_{c}"] = sum(t is not None for t in cut)
        for pct in (85, 50):
            tt = [ticks_to(r["curve"], pct / 100 * o) for r in rs]
            hit = [t for t in tt if t is not None]
            row[f"ticks_to_{pct}pct"] = tt
            row[f"seeds_{pct}pct"] = len(hit)
            row[f"ticks_to_{pct}pct_median_reached"] = float(np.median(hit)) if hit else None
            # never reached counts as infinitely late
            all_t = np.median([np.inf if t is None else t for t in tt])
            row[f"ticks_to_{pct}pct_median_all"] = None if np.isinf(all_t) else float(all_t)
        ms = [r["controller_ms_per_tick"] for r in rs]
        row["controller_ms_per_tick"] = [float(np.median(ms)), float(min(ms)), float(max(ms))]
        row["walk_fraction"] = walk[0]["fraction_of_oracle"] if walk else None
        out.append(row)
    return out


def target(rows: list[dict]) -> list[dict]:
    """The target per longer robot: "yes" / "no" / "vacuous" (nothing to match at 6).

    Fraction: its median [q25, q75] by 3000 ticks >= 6 modules' by 1500. Ticks to X%: at
    least as many seeds reach X% by 3000 as at 6, in a median (over those seeds) <= 2x
    that at 6.
    """
    base = next((r for r in rows if r["modules"] == 6), None)
    out = []
    for r in rows if base else []:
        if r["modules"] == 6:
            continue
        t = {"pattern": r["pattern"], "modules": r["modules"]}
        pairs = zip(r["fraction_at_3000"], base["fraction_at_1500"], strict=True)
        ok = all(x >= b for x, b in pairs)
        t["fraction"] = "yes" if ok else "no"
        for pct in (85, 50):
            nb, nx = base[f"seeds_{pct}pct"], r[f"seeds_{pct}pct"]
            b, x = base[f"ticks_to_{pct}pct_median_reached"], r[f"ticks_to_{pct}pct_median_reached"]
            if nb == 0:
                t[f"ticks_to_{pct}pct"] = "vacuous"
            else:
                t[f"ticks_to_{pct}pct"] = "yes" if nx >= nb and x <= 2 * b else "no"
        t["holds"] = "no" if "no" in t.values() else "yes"
        out.append(t)
    return out


def same_per_tick(runs: list[dict]) -> dict:
    """Per longer robot: seeds whose greedy curve in mm/tick equals the 6-module one (0.1%)."""
    from multiped_lite.robot import RobotSpec

    curves = {}
    for r in runs:
        if r["method"] == "spi":
            s = RobotSpec(pattern=r["pattern"])
            k = 1000 * s.body_length_m * s.tick_s
            curves[(r["pattern"], r["seed"])] = np.array([v * k for _, v in r["curve"]])
    out = {}
    for (p, seed), c in curves.items():
        b = curves.get(("SLSLSL", seed))
        if p != "SLSLSL" and b is not None:
            same = b.shape == c.shape and np.allclose(c, b, rtol=1e-3, atol=1e-3)
            out[p] = out.get(p, 0) + int(same)
    return out


def _q(v) -> str:
    return f"{v[0]:.2f} [{v[1]:.2f}, {v[2]:.2f}]"


def _t(v) -> str:
    return "—" if v is None else f"{v:.0f}"


def markdown(rows: list[dict], checks: list[dict], same: dict, orc: dict, times: dict) -> str:
    """The scaling page: results, the target, the oracles and the runs' wall times."""
    lines = _results_table(rows, orc) + _target_table(checks, same, rows)
    if orc:
        lines += _oracle_tables(orc)
    if times:
        lines += ["", "## Runs", ""]
        lines += [f"- `{v['command']}`: {v['wall_s'] / 60:.1f} min" for v in times.values()]
    return "\n".join(lines) + "\n"


def _results_table(rows: list[dict], orc: dict) -> list[str]:
    lines = [
        "# Scaling: SPI (kit) on 6, 12, 24 modules (lite)",
        "",
        "| modules | seeds | oracle BL/s | mm/tick | frac. @1500 median [q25, q75] "
        "| frac. @3000 | ≥85% by 1500 | ≥85% by 3000 | ticks to 85% (reached / all) "
        "| ≥50% | ticks to 50% (reached / all) | controller ms/tick (min–max) | walk |",
        "|" + "---|" * 13,
    ]
    for r in rows:
        o = orc.get(r["pattern"], {})
        mm = f"{o['mm_per_tick']:.1f}" if o else "—"
        ms = r["controller_ms_per_tick"]
        walk = "—" if r["walk_fraction"] is None else f"{r['walk_fraction']:.2f}"
        lines.append(
            f"| {r['modules']} | {r['seeds']} | {r['oracle_bl_per_s']:.4f} | {mm} "
            f"| {_q(r['fraction_at_1500'])} | {_q(r['fraction_at_3000'])} "
            f"| {r['seeds_85pct_by_1500']}/{r['seeds']} | {r['seeds_85pct_by_3000']}/{r['seeds']} "
            f"| {_t(r['ticks_to_85pct_median_reached'])} / {_t(r['ticks_to_85pct_median_all'])} "
            f"| {r['seeds_50pct']}/{r['seeds']} "
            f"| {_t(r['ticks_to_50pct_median_reached'])} / {_t(r['ticks_to_50pct_median_all'])} "
            f"| {ms[0]:.1f} ({ms[1]:.1f}–{ms[2]:.1f}) | {walk} |"
        )
    return lines


def _target_table(checks: list[dict], same: dict, rows: list[dict]) -> list[str]:
    lines = [
        "",
        "Fractions: greedy speed / oracle at that tick. Ticks to X%: first check from which the "
        "greedy speed stays >= X% up to 3000; median over the seeds that reach it / over all "
        "seeds (never = ∞, — if the median is never). Walk: the hand gait's fraction.",
        "",
        "## Target (see `target`; vacuous: no seed reaches it at 6)",
        "",
        "| modules | fraction [q25, q75] by 3000 >= 6's by 1500 | 85%: seeds, ticks <= 2x "
        "| 50%: seeds, ticks <= 2x | holds | seeds with the same mm/tick curve as at 6 |",
        "|---|---|---|---|---|---|",
    ]
    for t in checks:
        lines.append(
            f"| {t['modules']} | {t['fraction']} | {t['ticks_to_85pct']} | {t['ticks_to_50pct']} "
            f"| {t['holds']} | {same.get(t['pattern'], 0)}/{rows[0]['seeds']} |"
        )
    return lines


def _oracle_tables(orc: dict) -> list[str]:
    lines = [
        "",
        "## Oracles",
        "",
        "| modules | BL/s | mm/tick | period | gait (rows = phases) | evaluations | search s "
        "| best type-shared gait: mm/tick | one column per type, module 1 included: "
        "mm/tick (fraction) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for p, o in orc.items():
        s = "?" if o["search_s"] is None else f"{o['search_s']:.0f}"
        g = " / ".join("".join(map(str, row)) for row in o["gait"])
        c = o["best_one_column_per_type"]
        lines.append(
            f"| {len(p)} | {o['bl_per_s']:.4f} | {o['mm_per_tick']:.1f} | {o['period']} "
            f"| `{g}` | {o['evaluations']} | {s} | {o['best_typed']['mm_per_tick']:.1f} "
            f"| {c['mm_per_tick']:.1f} ({c['fraction']:.3f}) |"
        )
    names = list(next(iter(orc.values()))["repeated"])
    lines += [
        "",
        "6-module gaits on each robot: module j plays column j mod 6 (periodic) or, for "
        "the copies of module 1, module 3's column (module 1 once): fraction of this "
        "robot's oracle (mm/tick)",
        "",
        "| modules | " + " | ".join(names) + " |",
        "|---|" + "---|" * len(names),
    ]
    for p, o in orc.items():
        cells = [f"{o['repeated'][k]['fraction']:.3f} ({o['repeated'][k]['mm_per_tick']:.1f})"
                 for k in names]  # fmt: skip
        lines.append(f"| {len(p)} | " + " | ".join(cells) + " |")
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", action="store_true", help="run the benchmark first")
    ap.add_argument("--oracles", action="store_true", help="find / check the oracles")
    ap.add_argument("--fresh-oracles", action="store_true", help="--oracles, searched anew")
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--ticks", type=int, default=3000)
    ap.add_argument("--seeds-for", nargs="*", default=[], help="PATTERN=N: fewer seeds there")
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results/scaling"))
    a = ap.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)
    tpath, opath = a.out / "run_times.json", a.out / "oracles.json"
    if a.oracles or a.fresh_oracles:
        old = json.loads(opath.read_text()) if opath.exists() else {}
        opath.write_text(json.dumps(oracles(a.fresh_oracles, old), indent=1) + "\n")
    if a.run:
        seeds_for = {k: int(v) for k, v in (s.split("=") for s in a.seeds_for)}
        tpath.write_text(json.dumps(run(a.out, a.seeds, a.ticks, seeds_for), indent=1) + "\n")
    orc = json.loads(opath.read_text()) if opath.exists() else {}
    times = json.loads(tpath.read_text()) if tpath.exists() else {}
    runs, _ = load_runs(a.out)
    rows = table(runs)
    checks, same = target(rows), same_per_tick(runs)
    result = {
        "table": rows,
        "target": checks,
        "same_mm_per_tick_curve_as_6": same,
        "oracles": orc,
        "run_times": times,
    }
    (a.out / "scaling.json").write_text(json.dumps(result, indent=1) + "\n")
    (a.out / "scaling.md").write_text(markdown(rows, checks, same, orc, times))
    print((a.out / "scaling.md").read_text(), end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
