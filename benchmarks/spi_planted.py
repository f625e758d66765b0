"""The SPI search on planted data whose truth is known: base depth and false discoveries
(issue 17).

Data: :func:`multiped_lite.logic.planted.exception_data`: 8 units, a phase input of 4
values, 4 output levels; in phase p the general best output is level p, the exception unit
(3) earns with level p + 1 instead (amplitudes 1.6, 1.3, 0.8, 0.6 by phase: in the last two
phases both one-predicate sub-rules of the exception are below their root). Every tick is
one cycle whose reward its 8 records share.

(a) Exceptions: how many of the 4 planted exceptions are accepted rules, at 3 000 and
    30 000 records.
(b) False discoveries: the same data with a second input of pure noise (drawn per tick,
    shared by its 8 records), 30 000 records: accepted rules naming the noise input.
(c) Acting on them: in how many of the 4 phases the exception unit's greedy output (most
    specific rule first, as a logic neuron decides) is its exception's level, and how many
    of its 4 *lowering* exceptions (``exceptions=True``: the general level earns it
    nothing) are exception rules.

For the search as the paper has it (``base_depth=1, fdr="none"``), with
``base_depth=2``, with ``fdr="bh"``, with both, and with exception rules; with the time of a
fit from scratch (statistics built from all records) and of a refit (statistics kept, the
online case).
Writes ``benchmarks/results/spi_planted.json`` and ``.md``.

    python benchmarks/spi_planted.py [--seeds N] [--out PATH.json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import scipy

from multiped_lite.logic import SPISearch
from multiped_lite.logic.planted import (
    exception_acted,
    exception_data,
    exceptions_found,
    lowerings_found,
    noise_rules,
)

SETTINGS = {
    "paper's scheme": {},
    "base_depth=2": {"base_depth": 2},
    'fdr="bh"': {"fdr": "bh"},
    'base_depth=2, fdr="bh"': {"base_depth": 2, "fdr": "bh"},
    "exceptions": {"exceptions": True},
    'exceptions, fdr="bh"': {"exceptions": True, "fdr": "bh"},
    'exceptions, base_depth=2, fdr="bh"': {"exceptions": True, "base_depth": 2, "fdr": "bh"},
}
SIZES = (3000, 30000)
NOISE_SIZE = 30000


def run(n_records: int, seed: int, noise_input: bool, options: dict) -> dict:
    """One search on one data seed: what it found and how long it took."""
    voc, exp, truth = exception_data(n_records, noise_input=noise_input, random_state=seed)
    search = SPISearch(voc, **options)
    t0 = time.perf_counter()
    search.fit(exp)
    scratch = time.perf_counter() - t0
    refits = []
    for _ in range(3):  # statistics kept: the search alone, as in online learning
        t0 = time.perf_counter()
        search.fit(exp)
        refits.append(time.perf_counter() - t0)
    refit = statistics.median(refits)
    rules = search.rules_
    return {
        "n_records": n_records,
        "seed": seed,
        "noise_input": noise_input,
        "exceptions_found": exceptions_found(rules, truth),
        "lowerings_found": lowerings_found(rules, truth),
        "phases_acted": exception_acted(rules, voc, truth),
        "exception_rules": sum(r.exception for r in rules),
        "noise_rules": noise_rules(rules, truth) if noise_input else None,
        "accepted": len(rules.accepted()),
        "candidates": search.n_candidates_,
        "tests": search.n_tests_,
        "fit_s": scratch,
        "refit_s": refit,
    }


def _median(rows: list[dict], key: str) -> float:
    return statistics.median(r[key] for r in rows)


def summarize(rows: list[dict]) -> dict:
    """Per setting and data size: the distribution over the data seeds."""
    out = {}
    for name in SETTINGS:
        mine = [r for r in rows if r["setting"] == name]
        part = {}
        for n in SIZES:
            a = [r for r in mine if r["n_records"] == n and not r["noise_input"]]
            part[f"exceptions_{n}"] = [r["exceptions_found"] for r in a]
            part[f"acted_{n}"] = [r["phases_acted"] for r in a]
            part[f"lowerings_{n}"] = [r["lowerings_found"] for r in a]
            part[f"exception_rules_{n}"] = [r["exception_rules"] for r in a]
        b = [r for r in mine if r["noise_input"]]
        part["noise_rules"] = [r["noise_rules"] for r in b]
        part["accepted_noise_data"] = [r["accepted"] for r in b]
        part["exceptions_noise_data"] = [r["exceptions_found"] for r in b]
        for n in SIZES:
            a = [r for r in mine if r["n_records"] == n and not r["noise_input"]]
            part[f"fit_ms_median_{n}"] = 1e3 * _median(a, "fit_s")
            part[f"refit_ms_median_{n}"] = 1e3 * _median(a, "refit_s")
        out[name] = part
    return out


def _dist(values: list[int]) -> str:
    return f"{statistics.median(values):g} [{min(values)}, {max(values)}]"


def markdown(summary: dict, n_seeds: int) -> str:
    """The result tables."""
    lines = [
        f"Planted data (`multiped_lite.logic.planted.exception_data`), {n_seeds} data seeds "
        f"(0–{n_seeds - 1}); median [min, max] over the seeds.",
        "",
        "| search | exceptions found of 4, 3 000 records | of 4, 30 000 records | "
        "rules naming the noise input, 30 000 | seeds with ≤ 1 noise rule | accepted rules "
        "(noise data) | fit ms, 30 000 (refit) |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, s in summary.items():
        ok = sum(v <= 1 for v in s["noise_rules"])
        lines.append(
            f"| {name} | {_dist(s['exceptions_3000'])} | {_dist(s['exceptions_30000'])} | "
            f"{_dist(s['noise_rules'])} | {ok}/{len(s['noise_rules'])} | "
            f"{_dist(s['accepted_noise_data'])} | {s['fit_ms_median_30000']:.0f} "
            f"({s['refit_ms_median_30000']:.0f}) |"
        )
    lines += [
        "",
        "| search | phases the exception unit acts on its exception, of 4, 3 000 records "
        "| of 4, 30 000 records | lowering exceptions found of 4, 30 000 | exception rules, "
        "30 000 |",
        "|---|---|---|---|---|",
    ]
    for name, s in summary.items():
        lines.append(
            f"| {name} | {_dist(s['acted_3000'])} | {_dist(s['acted_30000'])} | "
            f"{_dist(s['lowerings_30000'])} | {_dist(s['exception_rules_30000'])} |"
        )
    lines += [
        "",
        "An exception is found when `∀i (i=3, input_1(i)=p, output(i)=y(p+1) → r)` is an "
        "accepted rule; the unit *acts* on it in phase p when its greedy output there is "
        "y(p+1) (a rule that only raises y(p+1) may still predict less than the general "
        "rule for y(p); a lowering exception `∀i (i=3, input_1(i)=p, output(i)=y(p) → r)` "
        "is an exception rule of `exceptions=True`). Fit: a fresh search (statistics built "
        "from all records); refit: the same search again with its statistics kept (the "
        "search alone, as in online learning; median of 3). Medians over the seeds, on a "
        "shared 2-core machine.",
    ]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--seeds", type=int, default=10, help="data seeds 0..N-1 (default 10)")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "spi_planted.json"))
    args = ap.parse_args(argv)
    if args.seeds < 1:
        ap.error(f"--seeds {args.seeds}: give at least 1")
    jobs = [(n, False) for n in SIZES] + [(NOISE_SIZE, True)]
    run(SIZES[0], 0, True, {})  # warm-up (imports, caches), not timed
    rows = []
    for n, noise in jobs:
        for seed in range(args.seeds):
            for name, options in SETTINGS.items():
                rows.append({"setting": name, **run(n, seed, noise, options)})
                r = rows[-1]
                print(
                    f"{n:>6} {'noise' if noise else 'plain'} seed {seed} {name:<24} "
                    f"exceptions {r['exceptions_found']} noise {r['noise_rules']} "
                    f"accepted {r['accepted']} fit {r['fit_s']:.2f}s",
                    flush=True,
                )
    summary = summarize(rows)
    result = {
        "benchmark": "spi_planted",
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "machine": platform.machine(),
        "cpu_count": os.cpu_count(),
        "settings": SETTINGS,
        "seeds": list(range(args.seeds)),
        "summary": summary,
        "runs": rows,
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1) + "\n")
    out.with_suffix(".md").write_text(markdown(summary, args.seeds))
    print(f"wrote {out} and {out.with_suffix('.md')}")
    return result


if __name__ == "__main__":
    main()
