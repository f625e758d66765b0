"""The oracle: the best speed reachable in the controller's own policy class.

The class (see `multiped_lite.policy`) is every deterministic map from the shared input to
each module's output. Module 1's column fixes the cycle of phases — a cycle that never
repeats a (level, previous level) pair — and the other modules choose one level per phase.
The search:

1. every module-1 cycle up to `max_period` ticks;
2. for each, the other modules by type (all further S modules share a column, all L
   modules share one): exhaustively where that is at most `exhaustive_limit` gaits,
   else by coordinate ascent (one phase of one type changed at a time) from a few starts;
3. the best `refine_top` gaits, and the best gait of every module-1 cycle, then refined
   per module by coordinate ascent (one phase of one module changed at a time); for a
   faulty robot also the healthy robot's oracle gait, with reversed modules mirrored.

Per-module refinement starting only from the few best type-shared gaits missed better
per-module gaits of other module-1 cycles (a 2-tick gait at 0.149 BL/s when the search
reported 0.122), hence step 3 starts from every cycle's best.

On a tiny robot the result is checked against brute force over the whole class
(`brute_force`). Results are cached per (simulator, spec, faults, search settings) as JSON
under ``$XDG_CACHE_HOME/multiped-lite`` (or ``~/.cache/multiped-lite``).
"""

from __future__ import annotations

import contextlib
import hashlib
import itertools
import json
import os
import warnings
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from multiped_lite.faults import FaultsLike, check_faults
from multiped_lite.files import atomic_write
from multiped_lite.logic.formats import parse_json
from multiped_lite.policy import TablePolicy, evaluate
from multiped_lite.robot import RobotSpec

CACHE_VERSION = 3
CANDIDATES = 10  # best gaits kept from the typed stage (they seed the 3D search)
MAX_BL_PER_S = 1000.0
"""No gait of the kit's robots comes near a thousand body lengths a second: a cached speed
beyond it is not a result."""
BULLET_METHOD = "lite candidates, refined in 3D"


def module1_cycles(n_levels: int, max_period: int) -> list[tuple[int, ...]]:
    """Module 1's possible cycles of levels: no (level, previous level) pair repeats.

    One representative per rotation, shortest first.

    >>> module1_cycles(2, 3)
    [(0,), (1,), (0, 1), (0, 0, 1), (0, 1, 1)]
    """
    out: set[tuple[int, ...]] = set()
    for p in range(1, max_period + 1):
        for seq in itertools.product(range(n_levels), repeat=p):
            pairs = {(seq[(t - 1) % p], seq[(t - 2) % p]) for t in range(p)}
            if len(pairs) == p:
                out.add(min(seq[i:] + seq[:i] for i in range(p)))
    return sorted(out, key=lambda s: (len(s), s))


@dataclass
class OracleResult:
    """The fastest gait found in the policy class, and how it was found."""

    sim: str
    pattern: str
    bl_per_s: float
    gait: list[list[int]]  # (period, modules) levels, row t played at phase t
    period: int
    evaluations: int
    settings: dict = field(default_factory=dict)
    candidates: list[dict] = field(default_factory=list)  # the best gaits of the typed stage

    def policy(self, n_levels: int) -> TablePolicy:
        return TablePolicy.from_gait(np.array(self.gait), n_levels)

    def to_dict(self) -> dict:
        return asdict(self)


class _Evaluator:
    """Speed of gaits on one env, memoized, counting evaluations."""

    def __init__(self, env, warmup: int, min_ticks: int) -> None:
        self.env, self.warmup, self.min_ticks = env, warmup, min_ticks
        self.spec: RobotSpec = env.unwrapped.robot
        self.cache: dict[bytes, float] = {}

    def __call__(self, gait: np.ndarray) -> float:
        key = gait.astype(np.int8).tobytes() + bytes([gait.shape[0]])
        if key not in self.cache:
            pi = TablePolicy.from_gait(gait, self.spec.n_levels)
            speed = evaluate(self.env, pi, warmup=self.warmup, min_ticks=self.min_ticks)
            self.cache[key] = speed.bl_per_s
        return self.cache[key]


def _typed_gait(spec: RobotSpec, m1: np.ndarray, s_col: np.ndarray, l_col: np.ndarray):
    types = np.array(spec.module_types)
    g = np.where(types[None, :] == "S", s_col[:, None], l_col[:, None])
    g[:, 0] = m1
    return g


def _ascent(f, gait: np.ndarray, cells: list[list[tuple[int, int]]], k: int):
    """Coordinate ascent: change one group of cells (same phase) to another level at a time."""
    best = f(gait)
    improved = True
    while improved:
        improved = False
        for group in cells:
            for level in range(k):
                trial = gait.copy()
                for t, j in group:
                    trial[t, j] = level
                if np.array_equal(trial, gait):
                    continue
                v = f(trial)
                if v > best + 1e-12:
                    best, gait, improved = v, trial, True
    return best, gait


def search(
    env,
    *,
    max_period: int = 4,
    exhaustive_limit: int = 729,
    starts: int = 2,
    refine_top: int = 3,
    warmup: int = 12,
    min_ticks: int = 24,
    seed: int = 0,
    extra_starts: list[np.ndarray] | None = None,
) -> OracleResult:
    """Search the policy class on `env` (see the module docstring); `extra_starts`: more
    gaits to refine per module (e.g. the healthy robot's best, adapted to a fault)."""
    spec: RobotSpec = env.unwrapped.robot
    k, n = spec.n_levels, spec.n_modules
    f = _Evaluator(env, warmup, min_ticks)
    rng = np.random.default_rng(seed)
    types = np.array(spec.module_types)
    has_s = bool((types[1:] == "S").any())
    has_l = bool((types == "L").any())
    found: list[tuple[float, np.ndarray]] = []
    per_cycle: list[tuple[float, np.ndarray]] = []  # the best typed gait of each cycle
    for cyc in module1_cycles(k, max_period):
        first = len(found)
        p = len(cyc)
        # module 1 plays its next level: at phase t it is at cyc[t-1] and goes to cyc[t]
        m1 = np.array(cyc, dtype=np.int64)
        s_cols = list(itertools.product(range(k), repeat=p)) if has_s else [(0,) * p]
        l_cols = list(itertools.product(range(k), repeat=p)) if has_l else [(0,) * p]
        if len(s_cols) * len(l_cols) <= exhaustive_limit:
            for sc, lc in itertools.product(s_cols, l_cols):
                g = _typed_gait(spec, m1, np.array(sc), np.array(lc))
                found.append((f(g), g))
        else:
            groups = []
            for t in range(p):
                for typ in ("S", "L"):
                    js = [j for j in range(1, n) if types[j] == typ]
                    if js:
                        groups.append([(t, j) for j in js])
            for _ in range(starts):
                g = _typed_gait(spec, m1, rng.integers(0, k, p), rng.integers(0, k, p))
                found.append(_ascent(f, g, groups, k))
        if p > 1:  # module 1 standing still: no cycle, nothing to refine
            per_cycle.append(max(found[first:], key=lambda vg: vg[0]))
    found.sort(key=lambda vg: -vg[0])
    extra = [np.asarray(g, dtype=np.int64) for g in extra_starts or []]
    begin = found[:refine_top] + per_cycle + [(f(g), g) for g in extra]
    # each distinct gait once (the best gaits are also their cycle's best)
    begin = list({(g.shape, g.tobytes()): (v, g) for v, g in begin}.values())
    best_v, best_g = _refine(f, begin, len(begin))
    settings = dict(
        max_period=max_period,
        exhaustive_limit=exhaustive_limit,
        starts=starts,
        refine_top=refine_top,
        warmup=warmup,
        min_ticks=min_ticks,
        seed=seed,
    )
    return OracleResult(
        sim=env.unwrapped.sim_name,
        pattern=spec.pattern,
        bl_per_s=float(best_v),
        gait=best_g.tolist(),
        period=int(best_g.shape[0]),
        evaluations=len(f.cache),
        settings=settings,
        candidates=[{"bl_per_s": float(v), "gait": g.tolist()} for v, g in found[:CANDIDATES]],
    )


def _refine(f, found: list[tuple[float, np.ndarray]], top: int) -> tuple[float, np.ndarray]:
    """Per-module coordinate ascent from the `top` best gaits; the best result."""
    best_v, best_g = max(found, key=lambda vg: vg[0])
    for _, g in found[:top]:
        cells = [[(t, j)] for j in range(1, g.shape[1]) for t in range(g.shape[0])]
        v2, g2 = _ascent(f, g, cells, f.spec.n_levels)
        if v2 > best_v:
            best_v, best_g = v2, g2
    return best_v, best_g


def transfer(
    env, candidates: list[dict], *, refine_top: int = 2, warmup: int = 12, min_ticks: int = 24
) -> tuple[float, np.ndarray, int]:
    """Re-evaluate another model's best gaits on `env`, then refine the best per module.

    How the 3D oracle is found: a search of the whole class costs too many 3D evaluations,
    so the lite model's best gaits seed it. Returns (bl_per_s, gait, evaluations).
    """
    f = _Evaluator(env, warmup, min_ticks)
    found = [(f(np.array(c["gait"], dtype=np.int64)), np.array(c["gait"])) for c in candidates]
    found.sort(key=lambda vg: -vg[0])
    v, g = _refine(f, found, refine_top)
    return float(v), g, len(f.cache)


def brute_force(env, *, warmup: int = 12, min_ticks: int = 24) -> tuple[float, np.ndarray]:
    """Best speed over EVERY policy table (feasible only on tiny robots): (bl_per_s, table)."""
    spec: RobotSpec = env.unwrapped.robot
    k, n = spec.n_levels, spec.n_modules
    actions = list(itertools.product(range(k), repeat=n))
    n_states = k * k
    if len(actions) ** n_states > 100_000:
        raise ValueError(f"brute force over {len(actions)}^{n_states} policies is not feasible")
    best, best_t = -np.inf, None
    for choice in itertools.product(actions, repeat=n_states):
        table = np.array(choice, dtype=np.int64).reshape(k, k, n)
        v = evaluate(env, TablePolicy(table), warmup=warmup, min_ticks=min_ticks).bl_per_s
        if v > best:
            best, best_t = v, table
    return float(best), best_t


def _healthy_starts(spec: RobotSpec, faults: list[str], cache: bool, settings: dict) -> list:
    """The healthy robot's oracle gait as a start for a faulty robot's search, with the
    columns of reversed modules mirrored (what a per-module policy can do about them)."""
    healthy = oracle("lite", spec, cache=cache, **settings)
    g = np.array(healthy.gait, dtype=np.int64)
    mirrored = g.copy()
    for fault in check_faults(faults, spec):
        if fault.kind == "reverse":
            j = fault.module - 1
            mirrored[:, j] = spec.n_levels - 1 - mirrored[:, j]
    return [g, mirrored]


def cache_dir() -> Path:
    root = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(root) / "multiped-lite"


def _cache_path(sim: str, spec: RobotSpec, settings: dict, faults: list[str] | None = None) -> Path:
    key = {"v": CACHE_VERSION, "sim": sim, "spec": spec.to_dict(), "settings": settings}
    if faults:  # a healthy robot keeps the key it always had
        key["faults"] = list(faults)
        key["healthy_starts"] = True  # the search also refines the healthy oracle's gait
    key = json.dumps(key, sort_keys=True)
    digest = hashlib.sha256(key.encode()).hexdigest()[:16]
    return cache_dir() / f"oracle-{sim}-{spec.pattern[:24]}-{digest}.json"


def oracle(
    sim: str,
    spec: RobotSpec | None = None,
    *,
    cache: bool = True,
    faults: FaultsLike = None,
    **settings,
) -> OracleResult:
    """The oracle for (simulator, spec, faults), from the cache when it has been found before.

    On ``"lite"`` the search of the module docstring; on ``"bullet"`` the lite oracle's best
    gaits re-evaluated in 3D and refined there per module (`transfer`). `faults`: those of
    the robot (see `multiped_lite.faults`), e.g. ``["reverse:4"]``.
    """
    from multiped_lite.env import make_env

    spec = spec or RobotSpec()
    fault_strs = [str(f) for f in check_faults(faults, spec)]
    defaults = dict(
        max_period=4, exhaustive_limit=729, starts=2, refine_top=3, warmup=12, min_ticks=24, seed=0
    )
    unknown = sorted(set(settings) - set(defaults))
    if unknown:
        raise ValueError(f"unknown oracle setting(s) {unknown}")
    defaults.update(settings)
    path = _cache_path(sim, spec, defaults, fault_strs)
    if cache and path.exists():
        try:
            return _cached(path, sim, spec, _stored_settings(sim, defaults, fault_strs))
        except (OSError, ValueError, TypeError) as e:
            warnings.warn(f"ignoring a broken oracle cache file {path}: {e}", stacklevel=2)
    if sim == "bullet":
        lite = oracle("lite", spec, cache=cache, faults=fault_strs, **settings)
        env = make_env("bullet", spec=spec, faults=fault_strs)
        try:
            v, g, evals = transfer(
                env,
                lite.candidates + [{"gait": lite.gait}],
                refine_top=min(2, defaults["refine_top"]),
                warmup=defaults["warmup"],
                min_ticks=defaults["min_ticks"],
            )
        finally:
            env.close()
        result = OracleResult(
            "bullet", spec.pattern, v, g.tolist(), int(g.shape[0]), evals, {**defaults}
        )
    else:
        env = make_env(sim, spec=spec, faults=fault_strs)
        try:
            extra = _healthy_starts(spec, fault_strs, cache, settings) if fault_strs else None
            result = search(env, **defaults, extra_starts=extra)
        finally:
            env.close()
    result.settings = _stored_settings(sim, result.settings, fault_strs)
    if cache:
        text = json.dumps(result.to_dict(), indent=1, allow_nan=False)
        path.parent.mkdir(parents=True, exist_ok=True)
        with contextlib.suppress(OSError):  # the temporary of versions before atomic_write
            path.with_suffix(".tmp").unlink()
        with atomic_write(path, "w") as f:
            f.write(text)
    return result


def _stored_settings(sim: str, settings: dict, faults: list[str]) -> dict:
    """The ``settings`` a result of (sim, settings, faults) carries."""
    out = dict(settings)
    if sim == "bullet":
        out["method"] = BULLET_METHOD
    if faults:
        out["faults"] = list(faults)
    return out


def _cached(path: Path, sim: str, spec: RobotSpec, settings: dict) -> OracleResult:
    """The result cached in `path` for (sim, spec, settings), checked whole: the request it
    answers, gaits of the robot's shape and levels, finite speeds (ValueError / TypeError
    naming the first field that is wrong)."""
    doc = parse_json(path.read_text(encoding="utf-8"), f"{path}")
    if not isinstance(doc, dict):
        raise TypeError(f"expected a JSON object, found {type(doc).__name__}")
    res = OracleResult(**doc)
    for name, want in (("sim", sim), ("pattern", spec.pattern)):
        if getattr(res, name) != want:
            raise ValueError(f"{name}={getattr(res, name)!r}, but the request is for {want!r}")
    want = json.loads(json.dumps(settings))  # as stored
    if res.settings != want:
        raise ValueError(f"settings={res.settings!r}, but the request is for {want!r}")
    lowest = 0.0 if sim == "lite" else -MAX_BL_PER_S  # lite: standing still is exactly 0
    _check_speed(res.bl_per_s, "bl_per_s", lowest)
    period = _check_gait(res.gait, "gait", spec, settings["max_period"])
    if isinstance(res.period, bool) or res.period != period:
        raise ValueError(f"period={res.period!r}, but the gait has {period} rows")
    if isinstance(res.evaluations, bool) or not isinstance(res.evaluations, int):
        raise TypeError(f"evaluations={res.evaluations!r} must be an integer")
    if res.evaluations < 0:
        raise ValueError(f"evaluations={res.evaluations!r} must be >= 0")
    if not isinstance(res.candidates, list) or len(res.candidates) > CANDIDATES:
        raise ValueError(f"candidates must be a list of at most {CANDIDATES} gaits")
    for k, c in enumerate(res.candidates):
        if not isinstance(c, dict) or set(c) != {"bl_per_s", "gait"}:
            raise ValueError(f"candidates[{k}]={c!r} must be {{'bl_per_s': ..., 'gait': ...}}")
        _check_speed(c["bl_per_s"], f"candidates[{k}].bl_per_s", -MAX_BL_PER_S)
        _check_gait(c["gait"], f"candidates[{k}].gait", spec, settings["max_period"])
    return res


def _check_speed(v, name: str, lowest: float) -> None:
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise TypeError(f"{name}={v!r} must be a number (BL/s)")
    if not lowest <= v <= MAX_BL_PER_S:  # also NaN
        raise ValueError(f"{name}={v!r} must be a finite speed in {lowest:g}..{MAX_BL_PER_S:g}")


def _check_gait(gait, name: str, spec: RobotSpec, max_period: int) -> int:
    """The period of `gait`: 1..max_period rows of one level per module, or an error."""
    rows = gait if isinstance(gait, list) else None
    if (
        not rows
        or len(rows) > max_period
        or not all(isinstance(r, list) and len(r) == spec.n_modules for r in rows)
    ):
        raise ValueError(
            f"{name} must be 1..{max_period} rows of {spec.n_modules} levels (one per module "
            f"of {spec.pattern!r}), got {str(gait)[:80]}"
        )
    for r in rows:
        for v in r:
            if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v < spec.n_levels:
                raise ValueError(
                    f"{name} holds the level {v!r}; the robot has levels 0..{spec.n_levels - 1}"
                )
    return len(rows)
