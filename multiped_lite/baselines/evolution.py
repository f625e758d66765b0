"""A (μ, λ) evolution strategy over periodic gait tables — the population method the paper
contrasts with: every evaluation of every population member costs simulated ticks.

A genome is a table of levels (period, modules), played open loop. Fitness is its speed in
body lengths per second over `eval_cycles` cycles after one warm-up cycle; every tick of
every evaluation counts against the budget. ``evolve(..., parents=...)`` continues from a
population (e.g. the last one before a fault, on the faulty robot: `EvolutionResult.parents`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from multiped_lite.baselines.simple import check_fraction
from multiped_lite.limits import MAX_TICKS, check_int
from multiped_lite.train import check_env


@dataclass
class EvolutionResult:
    """Best table found and the budget spent: `curve` is (ticks used, best speed so far)."""

    best_table: np.ndarray
    best_bl_per_s: float
    ticks_used: int
    evaluations: int
    curve: list[tuple[int, float]] = field(default_factory=list)
    parents: list[np.ndarray] = field(default_factory=list)  # the last population


def play_speed(env, table: np.ndarray, eval_cycles: int, seed: int = 0) -> tuple[float, int]:
    """Open-loop speed (BL/s) of a gait table after one warm-up cycle, and the ticks used."""
    spec = env.unwrapped.robot
    env.reset(seed=seed)
    info = None
    for row in table:
        _, _, _, _, info = env.step(row)
    start = info["forward_m"]
    for _ in range(eval_cycles):
        for row in table:
            _, _, _, _, info = env.step(row)
    ticks = eval_cycles * len(table)
    speed = (info["forward_m"] - start) / spec.body_length_m / (ticks * spec.tick_s)
    return float(speed), (eval_cycles + 1) * len(table)


def evolve(
    env,
    budget_ticks: int,
    *,
    period: int = 4,
    mu: int = 4,
    lam: int = 16,
    eval_cycles: int = 2,
    mutation_rate: float | None = None,
    seed: int = 0,
    parents: list[np.ndarray] | None = None,
) -> EvolutionResult:
    """Run a (μ, λ)-ES until `budget_ticks` simulated ticks are used (from random tables, or
    from `parents`, which are evaluated again first: the robot may have changed)."""
    spec = check_env(env).robot
    k, n = spec.n_levels, spec.n_modules
    check_int(budget_ticks, "budget_ticks", 1, MAX_TICKS)
    check_int(period, "period", 1, MAX_TICKS)
    check_int(eval_cycles, "eval_cycles", 1, MAX_TICKS)
    check_int(mu, "mu", 1)
    check_int(lam, "lam", mu)
    check_int(seed, "seed", 0)  # any seed of numpy's generator (a restart adds an offset)
    if mutation_rate is not None:
        check_fraction(mutation_rate, "mutation_rate")
    if parents is not None:
        parents = [np.asarray(p, dtype=np.int64) for p in parents]
        if not parents or any(p.shape != (period, n) for p in parents):
            raise ValueError(f"parents must be tables of shape ({period}, {n})")
        if any(p.min() < 0 or p.max() >= k for p in parents):
            raise ValueError(f"parent tables need levels in 0..{k - 1}")
    rng = np.random.default_rng(seed)
    rate = mutation_rate if mutation_rate is not None else 1.5 / (period * n)
    used, evals = 0, 0
    best_t, best_v = None, -np.inf
    curve: list[tuple[int, float]] = []

    def fitness(table: np.ndarray) -> float:
        nonlocal used, evals, best_t, best_v
        v, t = play_speed(env, table, eval_cycles)
        used += t
        evals += 1
        if v > best_v:
            best_v, best_t = v, table.copy()
        curve.append((used, float(best_v)))
        return v

    if parents is None:
        parents = [rng.integers(0, k, (period, n)) for _ in range(mu)]
    for p in parents:
        if used >= budget_ticks:
            break
        fitness(p)
    while used < budget_ticks:
        children, child_scores = [], []
        for _ in range(lam):
            if used >= budget_ticks:
                break
            c = parents[int(rng.integers(len(parents)))].copy()
            mask = rng.random(c.shape) < rate
            if not mask.any():
                mask.flat[int(rng.integers(mask.size))] = True
            c[mask] = (c[mask] + rng.integers(1, k, int(mask.sum()))) % k
            children.append(c)
            child_scores.append(fitness(c))
        if len(children) >= mu:
            order = np.argsort(-np.array(child_scores), kind="stable")[:mu]
            parents = [children[i] for i in order]
    return EvolutionResult(best_t, float(best_v), used, evals, curve, [p.copy() for p in parents])
