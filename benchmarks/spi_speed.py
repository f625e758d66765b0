"""Speed of the SPI search and of a network decision (issue 4).

Measures a full SPI search over 10^3 .. 10^6 records (6 neurons "SLSLSL", 3 levels, the
default predicate set: 2 inputs of 3 values, typed outputs, neuron predicates) and the
time of one network decision for 6 neurons (``LogicNetwork.act``, which also records the
experience; and the greedy decision alone). Targets: search over 10^5 records < 0.2 s,
decision < 0.2 ms. Writes JSON (default ``benchmarks/results/spi_speed.json``).

    python benchmarks/spi_speed.py [--out PATH] [--quick] [--repeats N]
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

from multiped_lite.logic import LogicNetwork, SPISearch, Vocabulary
from multiped_lite.logic.synthetic import random_experience

PATTERN = "SLSLSL"
TARGET_FIT_S = 0.2
TARGET_DECISION_MS = 0.2


def gait_contribution(neuron, inputs, level):
    """A robot-like signal so that the search has a realistic tree to grow: L modules
    should sweep back when module 1 is up (input_1 = 0), S modules go down at input_1 = 1."""
    is_l = np.array([c == "L" for c in PATTERN])[neuron]
    x = inputs[:, 0]
    return np.where(is_l, (level == 2) & (x == 0), (level == 2) & (x == 1)).astype(float)


def experience(n_records: int, seed: int = 0):
    return random_experience(
        max(1, n_records // len(PATTERN)),
        n_neurons=len(PATTERN),
        cycle_length=(2, 4),
        contribution=gait_contribution,
        noise=0.3,
        random_state=seed,
    )


def time_fit(n_records: int, repeats: int) -> dict:
    voc = Vocabulary(PATTERN, 3)
    exp = experience(n_records)
    SPISearch(voc).fit(exp)  # warm-up
    times = []
    for _ in range(repeats):
        # a fresh search each time: its statistics are built from all records (a search
        # kept across fits only adds the new cycles, see multiped_lite.logic.statistics)
        search = SPISearch(voc)
        t0 = time.perf_counter()
        search.fit(exp)
        times.append(time.perf_counter() - t0)
    rules = search.rules_
    return {
        "n_records": len(exp),
        "n_cycles": exp.n_cycles,
        "repeats": repeats,
        "seconds_median": statistics.median(times),
        "seconds_min": min(times),
        "n_candidates": search.n_candidates_,
        "n_accepted": len(rules.accepted()),
        "n_maximal": len(rules.leaves()),
    }


def time_decision(n_ticks: int = 3000) -> dict:
    net = LogicNetwork(PATTERN, 3, exploration="gait", random_state=0)
    net.fit(experience(10**5, seed=1))
    phases = [np.array([a, b]) for a in range(3) for b in range(3)]
    for t, x in enumerate(phases, start=1):  # warm the per-(neuron, input) cache
        net.act(x, t)
    t_start = len(phases) + 1
    t0 = time.perf_counter()
    for k in range(n_ticks):
        net.act(phases[k % len(phases)], t_start + k)
    act_ms = (time.perf_counter() - t0) / n_ticks * 1e3
    t0 = time.perf_counter()
    for k in range(n_ticks):
        net.greedy_action(phases[k % len(phases)])
    greedy_ms = (time.perf_counter() - t0) / n_ticks * 1e3
    # right after a rule update the lookup cache is empty: first decision per input
    net._set_rules(net.rules_, None)
    t0 = time.perf_counter()
    for x in phases:
        net.greedy_action(x)
    cold_ms = (time.perf_counter() - t0) / len(phases) * 1e3
    return {
        "n_neurons": len(PATTERN),
        "n_rules": len(net.rules_.accepted()),
        "ticks": n_ticks,
        "act_ms": act_ms,
        "greedy_ms": greedy_ms,
        "cold_cache_ms": cold_ms,
    }


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "spi_speed.json"))
    ap.add_argument("--quick", action="store_true", help="skip 10^6 records")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)

    sizes = [10**3, 10**4, 10**5] + ([] if args.quick else [10**6])
    fits = []
    for n in sizes:
        reps = args.repeats if n < 10**6 else max(1, min(3, args.repeats))
        fits.append(time_fit(n, reps))
        f = fits[-1]
        print(
            f"SPI fit {f['n_records']:>8} records, {f['n_cycles']:>7} cycles: "
            f"{f['seconds_median'] * 1e3:8.1f} ms  ({f['n_accepted']} rules, "
            f"{f['n_candidates']} candidates)"
        )
    dec = time_decision()
    print(
        f"decision (6 neurons): act {dec['act_ms']:.4f} ms, greedy {dec['greedy_ms']:.4f} ms, "
        f"cold cache {dec['cold_cache_ms']:.4f} ms"
    )
    fit_1e5 = next(f for f in fits if f["n_records"] >= 10**5 - 6)
    result = {
        "benchmark": "spi_speed",
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "machine": platform.machine(),
        "cpu_count": os.cpu_count(),
        "pattern": PATTERN,
        "fit": fits,
        "decision": dec,
        "targets": {"fit_1e5_seconds": TARGET_FIT_S, "decision_ms": TARGET_DECISION_MS},
        "meets_targets": {
            "fit_1e5": fit_1e5["seconds_median"] < TARGET_FIT_S,
            "decision": dec["act_ms"] < TARGET_DECISION_MS,
        },
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {out}")
    return result


if __name__ == "__main__":
    main()
