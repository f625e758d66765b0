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
(`brute_force`).

The 3D oracle (``"bullet"``) is searched in 3D by `multiped_lite.baselines.class_search`
(the same stages, short screening evaluations, parallel over processes and resumable),
with the lite oracle's best gaits as extra starts; its settings are `BULLET_SETTINGS`.

Where a result comes from (`oracle`): a file shipped in ``multiped_lite/oracles/`` when
its name (simulator, pattern, a digest of spec, settings and faults) matches the request
and it carries the current `model_version` of the simulator; else the user cache
``$XDG_CACHE_HOME/multiped-lite`` (or ``~/.cache/multiped-lite``), same format; else a
search (with a progress bar), then cached. A file that is damaged, answers another
request or was made by another model version is refused with a warning naming it and the
reason, and the oracle is searched again.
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

from multiped_lite.baselines.class_search import ascent as _ascent
from multiped_lite.baselines.class_search import module1_cycles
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
BULLET_METHOD = "searched in 3D, lite candidates as extra starts"
SHIPPED_DIR = Path(__file__).resolve().parent.parent / "oracles"
"""The oracles shipped with the package (same format as the cache files)."""

MODEL_VERSIONS = {"lite": 1, "bullet": 1}
"""The version of each simulator's model; bumped by a change of the model that changes the
speed of some gait (a simulator module may define its own ``MODEL_VERSION``, which wins).
An oracle made by another version is refused."""

LITE_SETTINGS = dict(
    max_period=4, exhaustive_limit=729, starts=2, refine_top=3, warmup=12, min_ticks=24, seed=0
)
BULLET_SETTINGS = dict(
    max_period=3,  # module-1 cycles of up to 3 ticks (the lite starts may have 4)
    exhaustive_limit=81,  # typed pairs of columns tried exhaustively up to 2-tick cycles
    starts=2,  # random starts of the typed ascent of each 3-tick cycle
    screen_warmup=6,  # the typed screening: 6 ticks of warm-up, >= 6 measured
    screen_min_ticks=6,
    screen_keep=2,  # each cycle's best 2 screened gaits measured at full length
    refine_top=14,  # starts refined per module: as many as there are module-1 cycles (with 4
    # the search missed a per-module gait of another cycle 10% faster, 0.1272 vs 0.1159 BL/s)
    warmup=12,
    min_ticks=24,
    seed=0,
)
"""The 3D search's settings: sized for a few minutes of a 6-module robot on 2 quiet cores."""


def model_version(sim: str) -> int:
    """The current version of simulator `sim`'s model (see `MODEL_VERSIONS`)."""
    import importlib

    mod = importlib.import_module(f"multiped_lite.sim.{sim}")
    return int(getattr(mod, "MODEL_VERSION", MODEL_VERSIONS[sim]))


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
    model_version: int | None = None  # of the simulator's model that found it
    spec: dict | None = None  # the robot (`RobotSpec.to_dict`)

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
    progress: bool = False,
) -> OracleResult:
    """Search the policy class on `env` (see the module docstring); `extra_starts`: more
    gaits to refine per module (e.g. the healthy robot's best, adapted to a fault);
    `progress`: a progress bar (tqdm) over module-1 cycles and refined starts."""
    from tqdm.auto import tqdm

    spec: RobotSpec = env.unwrapped.robot
    k, n = spec.n_levels, spec.n_modules
    f = _Evaluator(env, warmup, min_ticks)
    rng = np.random.default_rng(seed)
    types = np.array(spec.module_types)
    has_s = bool((types[1:] == "S").any())
    has_l = bool((types == "L").any())
    found: list[tuple[float, np.ndarray]] = []
    per_cycle: list[tuple[float, np.ndarray]] = []  # the best typed gait of each cycle
    cycles = module1_cycles(k, max_period)
    desc = f"oracle search {env.unwrapped.sim_name} {spec.pattern[:24]}"
    bar = tqdm(total=len(cycles), desc=desc, unit="step", disable=not progress, leave=False)
    for cyc in cycles:
        bar.update(1)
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
    bar.total += len(begin)
    best_v, best_g = _refine(f, begin, len(begin), bar)
    bar.close()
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


def _refine(
    f, found: list[tuple[float, np.ndarray]], top: int, bar=None
) -> tuple[float, np.ndarray]:
    """Per-module coordinate ascent from the `top` best gaits; the best result."""
    best_v, best_g = max(found, key=lambda vg: vg[0])
    for _, g in found[:top]:
        if bar is not None:
            bar.update(1)
        cells = [[(t, j)] for j in range(1, g.shape[1]) for t in range(g.shape[0])]
        v2, g2 = _ascent(f, g, cells, f.spec.n_levels)
        if v2 > best_v:
            best_v, best_g = v2, g2
    return best_v, best_g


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


def _healthy_starts(
    sim: str, spec: RobotSpec, faults: list[str], cache: bool, settings: dict, **kw
) -> list:
    """The healthy robot's oracle gait as a start for a faulty robot's search, with the
    columns of reversed modules mirrored (what a per-module policy can do about them)."""
    healthy = oracle(sim, spec, cache=cache, **settings, **kw)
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


def _cache_key(sim: str, spec: RobotSpec, settings: dict, faults: list[str] | None) -> dict:
    key = {"v": CACHE_VERSION, "sim": sim, "spec": spec.to_dict(), "settings": settings}
    if faults:  # a healthy robot keeps the key it always had
        key["faults"] = list(faults)
        key["healthy_starts"] = True  # the search also refines the healthy oracle's gait
    return key


def _cache_path(sim: str, spec: RobotSpec, settings: dict, faults: list[str] | None = None) -> Path:
    return cache_dir() / oracle_file_name(sim, spec, settings, faults)


def oracle_file_name(
    sim: str, spec: RobotSpec, settings: dict, faults: list[str] | None = None
) -> str:
    """The name of the file (cached or shipped) holding the oracle of this request."""
    key = json.dumps(_cache_key(sim, spec, settings, faults), sort_keys=True)
    digest = hashlib.sha256(key.encode()).hexdigest()[:16]
    return f"oracle-{sim}-{spec.pattern[:24]}-{digest}.json"


def full_settings(sim: str, settings: dict) -> dict:
    """`settings` with the defaults of `sim`'s search filled in (ValueError: an unknown one)."""
    if sim not in MODEL_VERSIONS:
        raise ValueError(f"unknown simulator {sim!r}: expected one of {sorted(MODEL_VERSIONS)}")
    defaults = dict(BULLET_SETTINGS if sim == "bullet" else LITE_SETTINGS)
    unknown = sorted(set(settings) - set(defaults))
    if unknown:
        raise ValueError(
            f"unknown oracle setting(s) {unknown} for {sim!r}: known {sorted(defaults)}"
        )
    for name, v in settings.items():
        if isinstance(v, bool | np.bool_) or not isinstance(v, int | np.integer):
            raise ValueError(f"oracle setting {name}={v!r} must be an integer")
        defaults[name] = int(v)
    return defaults


def oracle(
    sim: str,
    spec: RobotSpec | None = None,
    *,
    cache: bool = True,
    faults: FaultsLike = None,
    progress: bool = True,
    n_jobs: int | None = None,
    **settings,
) -> OracleResult:
    """The oracle for (simulator, spec, faults): shipped, cached, or searched and cached.

    On ``"lite"`` the search of the module docstring; on ``"bullet"`` the search of
    `multiped_lite.baselines.class_search` in 3D over `n_jobs` processes (None: one per
    core; resumable), the lite oracle's best gaits among its starts. `faults`: those of the
    robot (see `multiped_lite.faults`), e.g. ``["reverse:4"]``. `cache=False`: searched
    afresh, nothing read or written. `progress`: a progress bar while searching.
    """
    spec = spec or RobotSpec()
    fault_strs = [str(f) for f in check_faults(faults, spec)]
    full = full_settings(sim, settings)
    name = oracle_file_name(sim, spec, full, fault_strs)
    want = _stored_settings(sim, full, fault_strs)
    if cache:
        for place, path in (("shipped", SHIPPED_DIR / name), ("cached", cache_dir() / name)):
            if path.exists():
                try:
                    return _cached(path, sim, spec, want)
                except (OSError, ValueError, TypeError) as e:
                    warnings.warn(
                        f"refusing the {place} oracle file {path}: {e}; searching again",
                        stacklevel=2,
                    )
    if sim == "bullet":
        result = _search_bullet(spec, fault_strs, full, settings, cache, progress, n_jobs)
    else:
        result = _search_lite(spec, fault_strs, full, settings, cache, progress)
    result.settings = want
    result.model_version = model_version(sim)
    result.spec = spec.to_dict()
    if cache:
        write_result(cache_dir() / name, result)
    return result


def write_result(path: Path, result: OracleResult) -> None:
    """Write `result` as an oracle file (whole or not at all)."""
    text = json.dumps(result.to_dict(), indent=1, allow_nan=False)
    path.parent.mkdir(parents=True, exist_ok=True)
    with contextlib.suppress(OSError):  # the temporary of versions before atomic_write
        path.with_suffix(".tmp").unlink()
    with atomic_write(path, "w") as f:
        f.write(text)


def _search_lite(spec, faults, full, given, cache, progress) -> OracleResult:
    from multiped_lite.env import make_env

    env = make_env("lite", spec=spec, faults=faults)
    try:
        kw = {"progress": progress} if progress else {}
        extra = _healthy_starts("lite", spec, faults, cache, given, **kw) if faults else None
        return search(env, **full, extra_starts=extra, **kw)
    finally:
        env.close()


def _search_bullet(spec, faults, full, given, cache, progress, n_jobs) -> OracleResult:
    """The 3D search (`class_search.search_class`), journalled in the cache folder."""
    from multiped_lite.baselines import class_search as cs

    # the lite starts: the lite oracle of the settings given that are not the 3D defaults
    lite_given = {k: v for k, v in full.items() if k in LITE_SETTINGS and v != BULLET_SETTINGS[k]}
    lite = oracle("lite", spec, cache=cache, faults=faults, progress=progress, **lite_given)
    extra = [np.array(c["gait"]) for c in lite.candidates] + [np.array(lite.gait)]
    if faults:
        kw = dict(progress=progress, n_jobs=n_jobs)
        extra += _healthy_starts("bullet", spec, faults, cache, given, **kw)
    journal = journal_path("bullet", spec, faults) if cache else None
    if journal is not None:
        cs.open_journal(journal, _journal_header("bullet", spec, faults))
    problem = cs.Problem("bullet", spec, tuple(faults), None if journal is None else str(journal))
    found = cs.search_class(problem, full, extra_starts=extra, n_jobs=n_jobs, progress=progress)
    return OracleResult(
        sim="bullet",
        pattern=spec.pattern,
        bl_per_s=found.bl_per_s,
        gait=found.gait.tolist(),
        period=int(found.gait.shape[0]),
        evaluations=found.evaluations,
        settings=dict(full),
        candidates=[{"bl_per_s": float(v), "gait": g} for v, g in found.typed[:CANDIDATES]],
    )


def _journal_header(sim: str, spec: RobotSpec, faults: list[str]) -> dict:
    """What an evaluation's speed depends on: the robot on its model (not the settings)."""
    return {"sim": sim, "model": model_version(sim), "spec": spec.to_dict(), "faults": faults}


def journal_path(sim: str, spec: RobotSpec, faults: list[str]) -> Path:
    """The journal of every evaluation of this robot's searches (kept: a search with other
    settings, or one that was stopped, reads it first)."""
    key = json.dumps(_journal_header(sim, spec, faults), sort_keys=True)
    digest = hashlib.sha256(key.encode()).hexdigest()[:16]
    return cache_dir() / f"journal-{sim}-{spec.pattern[:24]}-{digest}.jsonl"


def _stored_settings(sim: str, settings: dict, faults: list[str]) -> dict:
    """The ``settings`` a result of (sim, settings, faults) carries."""
    out = dict(settings)
    if sim == "bullet":
        out["method"] = BULLET_METHOD
    if faults:
        out["faults"] = list(faults)
    return out


def _max_rows(sim: str, settings: dict) -> int:
    """The longest gait a search with `settings` can return (3D: also the lite starts')."""
    if sim == "bullet":
        return max(settings["max_period"], LITE_SETTINGS["max_period"])
    return settings["max_period"]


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
    version = model_version(sim)
    if res.model_version is None:
        raise ValueError(f"no model_version: written before oracle files named the {sim} model")
    if isinstance(res.model_version, bool) or res.model_version != version:
        raise ValueError(
            f"model_version={res.model_version!r}: made by another version of the {sim} "
            f"model than the current one ({version})"
        )
    if res.spec != json.loads(json.dumps(spec.to_dict())):
        raise ValueError(f"spec={str(res.spec)[:80]}, but the request is for another robot")
    lowest = 0.0 if sim == "lite" else -MAX_BL_PER_S  # lite: standing still is exactly 0
    _check_speed(res.bl_per_s, "bl_per_s", lowest)
    rows = _max_rows(sim, settings)
    period = _check_gait(res.gait, "gait", spec, rows)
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
        _check_gait(c["gait"], f"candidates[{k}].gait", spec, rows)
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
