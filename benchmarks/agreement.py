"""The lite model against the 3D reference on the agreement set of issue 15, part 3.

    python benchmarks/agreement.py [--jobs 1] [--quick] [--no-search]
        [--skip-search bullet:SLSLSLSL,...] [--out-dir DIR]

The set, each gait played on both models and measured as the oracle measures (steady BL/s
of `policy.evaluate`: 12 ticks of warm-up, then whole periods over at least 24 ticks; the
listed gaits outside the policy class open-loop over the same ticks):

- on SLSLSL and SLSLSLSL: the top gaits of each model's oracle search (the oracle's gait
  and the candidates its file keeps; in 3D, when the search's journal is in the user cache,
  the `TOP` fastest gaits it measured at full length), the type-shared ceilings of both
  models (module 1 free: the search's best type-shared gait; module 1 in the S column:
  `oracle_search.one_column_per_type`, read from ``results/oracles.json`` when it is
  current), `RANDOM` random policies of the class (fixed seed) and the 17 listed gaits
  (`gait_set`, also those of ``tests/test_agreement.py``);
- on L, S, LS, SL, SLS and LSL: the walk and each model's oracle gait.

Then the issue's targets, each met or not and by how much (`targets`), and the reference's
own uncertainty: the 3D speed of the top gaits under other solver settings (`VARIANTS`).
Oracles come from `oracle()` with the current search settings (shipped, cached, else
searched and cached; ``--no-search``: none searched, ``--skip-search``: not these); a robot
without one has no oracle cases and its oracle targets are "not measured". Writes
``agreement.json`` and ``agreement.md`` (``--quick``: a small slice, ``agreement-quick.*``).
``tests/test_agreement.py`` runs the CI-sized slice `CI` through `run`.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.util
import json
import os
import platform
import sys
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.stats import spearmanr

from multiped_lite import RobotSpec, make_env
from multiped_lite.baselines import class_search as cs
from multiped_lite.baselines import oracle as om
from multiped_lite.gaits import GAITS, Gait, gait_table
from multiped_lite.policy import TablePolicy, evaluate

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results"
ROBOTS = ("SLSLSL", "SLSLSLSL")
SMALL = ("L", "S", "LS", "SL", "SLS", "LSL")
TOP = 20  # top gaits per model's search
RANDOM = 100
CI_RANDOM = 20
RANDOM_SEED = 15
RANDOM_MAX_PERIOD = 4  # the lite search's module-1 cycles
WARMUP, MIN_TICKS = om.LITE_SETTINGS["warmup"], om.LITE_SETTINGS["min_ticks"]
STILL = 0.005  # |BL/s| below this counts as standing still (the test's 0.005 BL per cycle)
FAST = 0.3  # "fast": faster on either model than this fraction of the robot's 3D oracle
TOLERANCE = 0.2  # a fast gait's lite speed within +-20% of its 3D speed
SPEARMAN = 0.9
TRANSFER = 0.9  # the lite oracle's gait walks >= 90% of the 3D oracle in 3D
ORACLE_GAP = 0.05  # the two oracles the same gait or within 5% on both models
VARIANTS = {
    "default": {},
    "200 solver iterations": {"iterations": 200},
    "CFM 1e-4": {"cfm": 1e-4},
    "480 Hz physics": {"hz": 480},
}
"""Solver settings of the 3D reference (default: 50 MLCP iterations, CFM 1e-6, 240 Hz);
at 480 Hz the motors' servo profile changes too (confounded)."""
SIMS = ("lite", "bullet")
LABEL = {"lite": "lite", "bullet": "3D"}


def gait_set() -> list[Gait]:
    """The 17 listed open-loop gaits: the named ones, amplitude variants that use the middle
    levels, phase shifts of the walk's L column, and random S/L columns (seed 2024)."""
    gaits = [GAITS[k] for k in ("walk", "sweep-no-lift", "reversed", "stand")]
    gaits += [
        # amplitude variants, middle levels
        Gait("walk-mid-lift", s=(0, 0.5, 0.5, 0), l=(1, 1, 0, 0)),  # S mid: no lift
        Gait("walk-half-back", s=(0, 1, 1, 0), l=(1, 1, 0.5, 0.5)),
        Gait("walk-half-front", s=(0, 1, 1, 0), l=(0.5, 0.5, 0, 0)),
        Gait("walk-mid-push", s=(0.5, 1, 1, 0.5), l=(1, 1, 0, 0)),
        Gait("reversed-mid", s=(0, 1, 1, 0), l=(0.5, 0.5, 1, 1)),
        # two-tick gaits: S and L move together (DESIGN §3's best learned gait first)
        Gait("two-tick", s=(0.5, 1), l=(1, 0)),
        Gait("two-tick-up", s=(0, 1), l=(1, 0)),
        # phase shifts of the walk's L column against its S column
        Gait("walk-l-early", s=(0, 1, 1, 0), l=(1, 0, 0, 1)),
        Gait("walk-l-late", s=(0, 1, 1, 0), l=(0, 1, 1, 0)),
    ]
    rng = np.random.default_rng(2024)
    for k in range(4):
        s = tuple(float(v) for v in rng.choice([0.0, 0.5, 1.0], 4))
        lv = tuple(float(v) for v in rng.choice([0.0, 0.5, 1.0], 4))
        gaits.append(Gait(f"random-{k}", s=s, l=lv))
    return gaits


@dataclass
class Case:
    """One gait on one robot, in every group that holds it, with its speeds."""

    robot: str
    gait: list[list[int]]
    names: list[str] = field(default_factory=list)  # "group: name", one per membership
    stored: dict[str, float] = field(default_factory=dict)  # a search's speed, per model
    speed: dict[str, float] = field(default_factory=dict)  # measured BL/s, per model

    @property
    def groups(self) -> list[str]:
        return sorted({n.split(":")[0] for n in self.names})

    @property
    def in_class(self) -> bool:
        try:
            TablePolicy.from_gait(np.array(self.gait), RobotSpec(pattern=self.robot).n_levels)
        except ValueError:
            return False
        return True


class CaseSet:
    """Cases keyed by (robot, gait): a gait in several groups is measured once."""

    def __init__(self) -> None:
        self.cases: dict[tuple[str, str], Case] = {}

    def add(self, robot: str, group: str, name: str, gait, stored: dict | None = None) -> Case:
        g = np.asarray(gait, dtype=np.int64).tolist()
        key = (robot, json.dumps(g))
        case = self.cases.setdefault(key, Case(robot, g))
        case.names.append(f"{group}: {name}")
        for sim, v in (stored or {}).items():
            case.stored.setdefault(sim, float(v))
        return case

    def get(self, robot: str, gait) -> Case | None:
        return self.cases.get((robot, json.dumps(np.asarray(gait, dtype=np.int64).tolist())))

    def __iter__(self):
        return iter(self.cases.values())

    def __len__(self) -> int:
        return len(self.cases)


# --- where the gaits come from -------------------------------------------------------------
def oracle_search_module():
    """``benchmarks/oracle_search.py`` (its type-shared ceiling search)."""
    name = "_agreement_oracle_search"
    spec = importlib.util.spec_from_file_location(name, HERE / "oracle_search.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # (dataclasses look their module up there)
    try:
        spec.loader.exec_module(module)
    finally:
        del sys.modules[name]
    return module


def oracle_of(sim: str, pattern: str, *, search: bool, jobs: int, faults: tuple = ()):
    """The oracle of `pattern` (with `faults`) on `sim` with the current search settings,
    and where it came from: `oracle()`'s shipped or cached file, else (when `search`) a
    search; else (None, why not). A file `oracle()` refuses is not searched again unless
    `search`."""
    spec = RobotSpec(pattern=pattern)
    name = om.oracle_file_name(sim, spec, om.full_settings(sim, {}), list(faults))
    kw = {"n_jobs": jobs} if sim == "bullet" else {}
    places = [p for p in ("shipped", "cached") if (_folder(p) / name).exists()]
    if places:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error", UserWarning)  # a refused file: no search
                res = om.oracle(sim, spec, faults=list(faults), progress=True, **kw)
            return res, f"{places[0]} {name}"
        except UserWarning as e:
            if not search:
                return None, f"{LABEL[sim]} oracle refused, not searched: {e}"
    elif not search:
        return None, f"no {LABEL[sim]} oracle of the current settings shipped or cached ({name})"
    return om.oracle(sim, spec, faults=list(faults), progress=True, **kw), f"searched ({name})"


def mirrored_fault_oracles(sim: str, pattern: str) -> list[tuple[str, list, float]]:
    """The shipped or cached oracles of `pattern` with one motor reversed (``reverse:j``),
    module j's column mirrored: gaits of the same speed on the healthy robot if the model
    is mirror-symmetric, so the healthy oracle should be at least as fast (name, gait,
    speed with the fault)."""
    out = []
    for j in range(1, len(pattern) + 1):
        res, _ = oracle_of(sim, pattern, search=False, jobs=1, faults=(f"reverse:{j}",))
        if res is not None:
            g = np.array(res.gait)
            g[:, j - 1] = RobotSpec(pattern=pattern).n_levels - 1 - g[:, j - 1]
            out.append((f"reverse:{j} oracle, module {j} mirrored", g.tolist(), res.bl_per_s))
    return out


def _folder(place: str) -> Path:
    return om.SHIPPED_DIR if place == "shipped" else om.cache_dir()


def journal_tops(res: om.OracleResult, top: int) -> list[tuple[list, float]]:
    """The `top` fastest gaits the 3D search of `res` measured at full length, from its
    journal in the user cache (empty when there is none)."""
    if res.sim != "bullet":
        return []
    path = om.journal_path(res.sim, RobotSpec(pattern=res.pattern), [])
    if not path.exists():
        return []
    suffix = f"@{res.settings['warmup']},{res.settings['min_ticks']}"
    found = []
    for key, v in cs.parse_lines(path.read_bytes()).items():
        rows, _, length = key.partition("@")
        if "@" + length == suffix:
            found.append(([[int(x) for x in r.split(".")] for r in rows.split("/")], v))
    found.sort(key=lambda gv: -gv[1])
    return found[:top]


def stored_module1_in_s(sim: str, pattern: str) -> dict | None:
    """The module-1-in-S ceiling of ``results/oracles.json`` if it answers the current
    model version and search settings of `sim`, else None."""
    path = RESULTS / "oracles.json"
    if not path.exists():
        return None
    doc = json.loads(path.read_text(encoding="utf-8"))
    if doc.get("model_versions", {}).get(sim) != om.model_version(sim):
        return None
    keys = ("max_period", "warmup", "min_ticks", "screen_warmup", "screen_min_ticks")
    now, then = om.full_settings(sim, {}), doc.get("settings", {}).get(sim, {})
    if any(now.get(k) != then.get(k) for k in keys):  # what `one_column_per_type` reads
        return None
    for row in doc.get("rows", []):
        if (row["sim"], row["pattern"], row["faults"]) == (sim, pattern, []):
            return row.get("best_type_shared_module1_in_s")
    return None


def module1_in_s(sim: str, pattern: str, *, compute: bool, jobs: int) -> dict | None:
    """The best gait with one column per type, module 1 in the S column: stored, or
    computed (`oracle_search.one_column_per_type`) when `compute`."""
    found = stored_module1_in_s(sim, pattern)
    if found is None and compute:
        found = oracle_search_module().one_column_per_type(sim, RobotSpec(pattern=pattern), jobs)
    return found


def random_gaits(pattern: str, count: int, seed: int = RANDOM_SEED) -> list[np.ndarray]:
    """`count` random policies of the class as their steady gaits: a module-1 cycle of 2
    to `RANDOM_MAX_PERIOD` ticks drawn uniformly, every other module's level per phase
    uniform (a policy whose module 1 stands still stands still: left out)."""
    spec = RobotSpec(pattern=pattern)
    k, n = spec.n_levels, spec.n_modules
    cycles = [c for c in cs.module1_cycles(k, RANDOM_MAX_PERIOD) if len(c) > 1]
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        cyc = cycles[rng.integers(len(cycles))]
        g = rng.integers(0, k, (len(cyc), n))
        g[:, 0] = cyc
        out.append(g)
    return out


def add_tops(cases: CaseSet, res: om.OracleResult, top: int, journal: bool) -> str | None:
    """The oracle's gait, then the fastest of its file's candidates and (`journal`) of the
    3D search's gaits measured at full length: `top` distinct gaits at most; a note when
    there are fewer."""
    group = f"{LABEL[res.sim]} top"
    found = journal_tops(res, top) if journal else []
    entries = sorted([(c["gait"], c["bl_per_s"]) for c in res.candidates] + found,
                     key=lambda gv: -gv[1])  # fmt: skip
    names = {json.dumps(res.gait): "oracle"}
    cases.add(res.pattern, group, "oracle", res.gait, {res.sim: res.bl_per_s})
    for gait, v in entries:
        if len(names) == top:
            break
        if json.dumps(gait) not in names:
            names[json.dumps(gait)] = name = f"#{len(names) + 1}"
            cases.add(res.pattern, group, name, gait, {res.sim: v})
    where = "the oracle file" + (" and the search's journal" if found else "")
    return None if len(names) == top else f"{group}: {len(names)} gaits, not {top} ({where})"


@dataclass
class Plan:
    """What to build: the slice of the set and where oracles come from."""

    robots: tuple[str, ...] = ROBOTS
    small: tuple[str, ...] = SMALL
    top: int = TOP
    journal: bool = True  # 3D tops also from the search's journal in the user cache
    random: int = RANDOM
    listed: int = 17
    small_oracles: bool = True  # each model's oracle gait on the small robots
    ceilings_computed: bool = True  # module 1 in S computed when not stored
    search: bool = True  # oracles searched when neither shipped nor cached ...
    skip_search: tuple[str, ...] = ()  # ... except these "sim:pattern"
    variants: tuple[str, ...] = tuple(VARIANTS)

    def searches(self, sim: str, pattern: str) -> bool:
        return self.search and f"{sim}:{pattern}" not in self.skip_search


QUICK = Plan(
    robots=("SLSLSL",),
    small=("L", "LS", "SL"),
    top=5,
    journal=False,
    random=10,
    listed=6,
    small_oracles=False,
    ceilings_computed=False,
    search=False,
    variants=("default", "CFM 1e-4"),
)
CI = Plan(
    robots=("SLSLSL",),
    small=(),
    journal=False,
    random=CI_RANDOM,
    small_oracles=False,
    ceilings_computed=False,
    search=False,
    variants=(),
)
"""The CI-sized slice (``tests/test_agreement.py``): on the default robot the stored tops
(each shipped or cached oracle file's gait and candidates) and ceilings, 20 random
policies and the 17 listed gaits; nothing searched."""


def build(plan: Plan, jobs: int = 1) -> tuple[CaseSet, dict]:
    """The cases of `plan` and, per robot, its oracles and notes (what a file holds)."""
    cases, robots = CaseSet(), {}
    for pattern in plan.robots:
        info = robots[pattern] = {"oracle": {}, "notes": []}
        spec = RobotSpec(pattern=pattern)
        for sim in SIMS:
            res, source = oracle_of(sim, pattern, search=plan.searches(sim, pattern), jobs=jobs)
            if res is None:
                info["notes"].append(source)
            else:
                info["oracle"][sim] = {"bl_per_s": res.bl_per_s, "gait": res.gait, "file": source}
                note = add_tops(cases, res, plan.top, plan.journal)
                if note:
                    info["notes"].append(note)
            for name, gait, _ in mirrored_fault_oracles(sim, pattern):
                cases.add(pattern, f"{LABEL[sim]} top", name, gait)
            if res is not None and res.candidates:  # the search's best type-shared gait
                c = res.candidates[0]
                name = f"{LABEL[sim]} type-shared"
                cases.add(pattern, "ceiling", name, c["gait"], {sim: c["bl_per_s"]})
            found = module1_in_s(sim, pattern, compute=plan.ceilings_computed, jobs=jobs)
            if found is None:
                info["notes"].append(f"{LABEL[sim]} module-1-in-S ceiling not stored: left out")
            else:
                name = f"{LABEL[sim]} type-shared, module 1 in S"
                cases.add(pattern, "ceiling", name, found["gait"], {sim: found["bl_per_s"]})
        for k, g in enumerate(random_gaits(pattern, plan.random)):
            cases.add(pattern, "random", f"random-{k}", g)
        for g in gait_set()[: plan.listed]:
            cases.add(pattern, "listed", g.name, gait_table(g, spec))
    for pattern in plan.small:
        info = robots[pattern] = {"oracle": {}, "notes": []}
        cases.add(pattern, "small", "walk", gait_table("walk", RobotSpec(pattern=pattern)))
        if not plan.small_oracles:
            info["notes"].append("oracles not in this slice")
            continue
        for sim in SIMS:
            res, source = oracle_of(sim, pattern, search=plan.searches(sim, pattern), jobs=jobs)
            if res is None:
                info["notes"].append(source)
                continue
            info["oracle"][sim] = {"bl_per_s": res.bl_per_s, "gait": res.gait, "file": source}
            cases.add(pattern, "small", f"{LABEL[sim]} oracle", res.gait, {sim: res.bl_per_s})
    return cases, robots


# --- measuring ---------------------------------------------------------------------------
def open_loop_speed(env, gait: np.ndarray, warmup: int = WARMUP, min_ticks: int = MIN_TICKS):
    """Steady BL/s of a gait table played open-loop: `warmup` ticks, then whole periods
    over at least `min_ticks` ticks (for a gait outside the policy class)."""
    spec = env.unwrapped.robot
    p = len(gait)
    _, info = env.reset(seed=0)
    for t in range(warmup):
        _, _, _, _, info = env.step(gait[t % p])
    ticks = p * -(-min_ticks // p)
    start = info["forward_m"]
    for t in range(warmup, warmup + ticks):
        _, _, _, _, info = env.step(gait[t % p])
    return (info["forward_m"] - start) / spec.body_length_m / (ticks * spec.tick_s)


def measure(cases: CaseSet, jobs: int = 1, progress: bool = True) -> dict[str, float]:
    """Both models' speed of every case (in place); wall seconds per model."""
    walls = {}
    for sim in SIMS:
        t0 = time.perf_counter()
        for robot in dict.fromkeys(c.robot for c in cases):
            mine = [c for c in cases if c.robot == robot]
            inside = [c for c in mine if c.in_class]
            problem = cs.Problem(sim, RobotSpec(pattern=robot), (), None)
            runner = cs.Runner(problem, jobs, progress)
            try:
                chunks = [inside[i : i + 8] for i in range(0, len(inside), 8)]
                tasks = [("eval", [c.gait for c in ch], (WARMUP, MIN_TICKS)) for ch in chunks]
                for ch, res in zip(chunks, runner.run(tasks), strict=True):
                    for c, (v, _) in zip(ch, res, strict=True):
                        c.speed[sim] = float(v)
            finally:
                runner.close()
            outside = [c for c in mine if not c.in_class]
            if outside:
                env = make_env(sim, spec=RobotSpec(pattern=robot))
                try:
                    for c in outside:
                        c.speed[sim] = float(open_loop_speed(env, np.array(c.gait)))
                finally:
                    env.close()
        walls[sim] = time.perf_counter() - t0
    return walls


@contextlib.contextmanager
def _physics_hz(hz: int):
    """The 3D model's physics rate set to `hz` for the block (read by its constructor and
    reset)."""
    from multiped_lite.sim import bullet

    saved = bullet.PHYSICS_HZ
    bullet.PHYSICS_HZ = hz
    try:
        yield
    finally:
        bullet.PHYSICS_HZ = saved


def variant_simulator(spec: RobotSpec, iterations: int = 50, cfm: float = 1e-6, hz: int = 240):
    """The 3D model with other solver settings, through PyBullet's own calls: its
    ``setPhysicsEngineParameter`` at every reset gets `iterations` and `cfm`, and the
    physics rate is `hz` (the settle and every tick included)."""
    from multiped_lite.sim.bullet import BulletSimulator

    class VariantBullet(BulletSimulator):
        def reset(self, seed=None):
            client = self._client
            plain = client.setPhysicsEngineParameter

            def tuned(**kw):
                kw.update(numSolverIterations=iterations, globalCFM=cfm)
                return plain(**kw)

            client.setPhysicsEngineParameter = tuned  # shadows the client's pybullet call
            try:
                with _physics_hz(hz):
                    super().reset(seed)
            finally:
                del client.setPhysicsEngineParameter

    with _physics_hz(hz):
        return VariantBullet(spec)


def reference_uncertainty(robots: dict, variants, progress: bool = True) -> list[dict]:
    """3D speed of the 3D oracle's gait, the lite oracle's gait and the walk of each robot
    with a 3D oracle, under every solver variant (none: no rows)."""
    rows = []
    if not variants:
        return rows
    for pattern, info in robots.items():
        if len(pattern) < 6 or "bullet" not in info["oracle"]:
            continue
        spec = RobotSpec(pattern=pattern)
        gaits = {f"{LABEL[s]} oracle": info["oracle"][s]["gait"] for s in ("bullet", "lite")}
        gaits = {k: v for k, v in gaits.items() if v is not None}
        gaits["walk"] = gait_table("walk", spec).tolist()
        for label, gait in gaits.items():
            row = {"robot": pattern, "gait_name": label, "gait": gait, "bl_per_s": {}}
            for name in variants:
                env = make_env("bullet", spec=spec)
                env.unwrapped.sim.close()
                env.unwrapped.sim = variant_simulator(spec, **VARIANTS[name])
                pi = TablePolicy.from_gait(np.array(gait), spec.n_levels)
                v = evaluate(env, pi, warmup=WARMUP, min_ticks=MIN_TICKS).bl_per_s
                env.close()
                row["bl_per_s"][name] = v
                if progress:
                    print(f"  reference {pattern} {label:10s} {name:22s} {v:+.4f}", flush=True)
            vs = list(row["bl_per_s"].values())
            row["spread"] = (max(vs) - min(vs)) / abs(row["bl_per_s"]["default"]) if vs else None
            rows.append(row)
    return rows


# --- the targets ---------------------------------------------------------------------------
def sign(v: float) -> int:
    return 0 if abs(v) < STILL else int(np.sign(v))


def canonical(gait) -> tuple:
    """A gait up to the phase it starts at (the smallest rotation of its rows)."""
    rows = [tuple(r) for r in gait]
    return min(tuple(rows[i:] + rows[:i]) for i in range(len(rows)))


def _fmt(v: float) -> str:
    return f"{v:+.4f}"


def targets(cases: CaseSet, robots: dict) -> list[dict]:
    """The issue's targets on `cases`: each with its measured value, met or not, detail."""
    return set_targets(cases, robots) + oracle_targets(cases, robots)


def set_targets(cases: CaseSet, robots: dict) -> list[dict]:
    """The targets over the set: fast gaits within +-20%, Spearman, sign agreement."""
    out = []
    measured = [c for c in cases if set(c.speed) == set(SIMS)]
    fast, worst = [], None
    for c in measured:
        o3 = robots.get(c.robot, {}).get("oracle", {}).get("bullet")
        if o3 is None or o3["bl_per_s"] < STILL:
            continue  # (no 3D oracle, or it stands still: a lone S module)
        if max(c.speed.values()) <= FAST * o3["bl_per_s"]:
            continue  # (fast on either model: an overrated gait counts)
        v3 = c.speed["bullet"]
        rel = c.speed["lite"] / v3 - 1 if abs(v3) >= STILL else float("inf")  # 3D: still
        fast.append(abs(rel) <= TOLERANCE)
        if worst is None or abs(rel) > abs(worst[0]):
            worst = (rel, c)
    out.append(
        {
            "target": f"every gait faster than {FAST} of the 3D oracle within +-{TOLERANCE:.0%}",
            "met": bool(fast) and all(fast),
            "value": f"{sum(fast)}/{len(fast)} within",
            "detail": (
                f"worst {worst[0]:+.0%}: {worst[1].robot} {worst[1].names[0]} "
                f"(lite {_fmt(worst[1].speed['lite'])}, 3D {_fmt(worst[1].speed['bullet'])})"
                if worst
                else "no robot with a 3D oracle"
            ),
            "n": len(fast),
            "within": int(sum(fast)),
            "worst_relative": None if worst is None else worst[0],
        }
    )
    rho = float("nan")
    lite, bullet = ([c.speed[s] for c in measured] for s in SIMS)
    if len(measured) > 2 and len(set(lite)) > 1 and len(set(bullet)) > 1:
        rho = float(spearmanr(lite, bullet)[0])  # (undefined on a constant input: NaN)
    out.append(
        {
            "target": f"Spearman >= {SPEARMAN} over the set",
            "met": bool(rho >= SPEARMAN),
            "value": f"{rho:.3f}",
            "detail": f"{len(measured)} distinct gaits, every robot pooled",
            "spearman": rho,
        }
    )
    bad = [c for c in measured if sign(c.speed["lite"]) != sign(c.speed["bullet"])]
    out.append(
        {
            "target": "sign agreement everywhere",
            "met": not bad,
            "value": f"{len(bad)} of {len(measured)} disagree",
            "detail": "; ".join(
                f"{c.robot} {c.names[0]} lite {_fmt(c.speed['lite'])} 3D {_fmt(c.speed['bullet'])}"
                for c in bad[:6]
            )
            + (" ..." if len(bad) > 6 else "")
            + f" (|BL/s| < {STILL} counts as still)",
            "disagreements": len(bad),
        }
    )
    return out


def oracle_targets(cases: CaseSet, robots: dict) -> list[dict]:
    """Per robot: the lite oracle's gait in 3D, and the two oracles against each other."""
    out = []
    for pattern, info in robots.items():
        o = info["oracle"]
        if set(o) != set(SIMS):
            for tgt in ("transfer", "oracles"):
                out.append(
                    {
                        "target": f"{pattern}: {tgt}",
                        "met": None,
                        "value": "not measured",
                        "detail": "; ".join(info["notes"]) or "an oracle is missing",
                    }
                )
            continue
        g_lite = cases.get(pattern, o["lite"]["gait"])  # each oracle's gait on both models
        g_3d = cases.get(pattern, o["bullet"]["gait"])
        o3 = g_3d.speed["bullet"]
        if abs(o3) < STILL:  # (a lone S module: nothing walks)
            for tgt in ("transfer", "oracles"):
                out.append(
                    {
                        "target": f"{pattern}: {tgt}",
                        "met": None,
                        "value": "not measured",
                        "detail": f"the 3D oracle stands still ({_fmt(o3)} BL/s)",
                    }
                )
            continue
        frac = g_lite.speed["bullet"] / o3 if o3 > 0 else float("nan")
        out.append(
            {
                "target": f"{pattern}: the lite oracle's gait in 3D >= {TRANSFER:.0%} of the 3D "
                "oracle",
                "met": bool(o3 > 0 and frac >= TRANSFER),
                "value": f"{frac:.0%}" if o3 > 0 else "3D oracle <= 0",
                "detail": f"{_fmt(g_lite.speed['bullet'])} of {_fmt(o3)} BL/s",
                "fraction": frac,
            }
        )
        same = canonical(o["lite"]["gait"]) == canonical(o["bullet"]["gait"])
        gaps = {  # per model: how far the other model's oracle gait falls short of its own
            sim: abs(mine.speed[sim] - other.speed[sim]) / abs(mine.speed[sim])
            if mine.speed[sim]
            else float("inf")
            for sim, mine, other in (("lite", g_lite, g_3d), ("bullet", g_3d, g_lite))
        }
        out.append(
            {
                "target": f"{pattern}: the two oracles the same gait or within "
                f"{ORACLE_GAP:.0%} on both models",
                "met": bool(same or max(gaps.values()) <= ORACLE_GAP),
                "value": "same gait"
                if same
                else f"{gaps['lite']:.0%} apart on lite, {gaps['bullet']:.0%} in 3D",
                "detail": "lite oracle gait: lite "
                f"{_fmt(g_lite.speed['lite'])}, 3D {_fmt(g_lite.speed['bullet'])}; 3D oracle "
                f"gait: lite {_fmt(g_3d.speed['lite'])}, 3D {_fmt(g_3d.speed['bullet'])}",
                "gap": gaps,
                "same_gait": same,
            }
        )
    return out


def stored_mismatch(cases: CaseSet) -> float:
    """The largest |measured - stored| BL/s of a gait on the model whose search stored it
    (0 while the oracle files answer the current models)."""
    gaps = [abs(c.speed[s] - v) for c in cases for s, v in c.stored.items() if s in c.speed]
    return max(gaps, default=0.0)


def group_stats(cases: CaseSet, robots: dict) -> list[dict]:
    """Per group and per robot: n, Spearman, sign disagreements, fast gaits within +-20%."""
    rows = []
    keys = [("all", lambda c: True)]
    groups = sorted({g for c in cases for g in c.groups})
    keys += [(f"group {g}", lambda c, g=g: g in c.groups) for g in groups]
    keys += [(f"robot {r}", lambda c, r=r: c.robot == r) for r in robots]
    for label, pick in keys:
        mine = CaseSet()
        for c in cases:
            if pick(c) and set(c.speed) == set(SIMS):
                mine.cases[(c.robot, json.dumps(c.gait))] = c
        if not len(mine):
            continue
        t = set_targets(mine, robots)
        rows.append(
            {
                "subset": label,
                "n": len(mine),
                "spearman": t[1]["spearman"],
                "sign_disagreements": t[2]["disagreements"],
                "fast": t[0]["n"],
                "fast_within": t[0]["within"],
                "worst_relative": t[0]["worst_relative"],
            }
        )
    return rows


# --- output ----------------------------------------------------------------------------------
def _table(gait) -> str:
    return "`" + " / ".join("".join(str(v) for v in row) for row in gait) + "`"


def _ratio(c: Case) -> float | None:
    return c.speed["lite"] / c.speed["bullet"] if abs(c.speed["bullet"]) >= STILL else None


def case_rows(cases: CaseSet) -> list[dict]:
    return [
        {
            "robot": c.robot,
            "names": c.names,
            "gait": c.gait,
            "in_class": c.in_class,
            "lite_bl_per_s": c.speed.get("lite"),
            "bullet_bl_per_s": c.speed.get("bullet"),
            "ratio": _ratio(c) if set(c.speed) == set(SIMS) else None,
            "stored": c.stored,
        }
        for c in cases
    ]


def finite(x):
    """`x` with every NaN or infinite float as None (strict JSON)."""
    if isinstance(x, dict):
        return {k: finite(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [finite(v) for v in x]
    if isinstance(x, float) and not np.isfinite(x):
        return None
    return x


def markdown(doc: dict) -> str:
    met = {True: "**met**", False: "not met", None: "not measured"}
    lines = [
        f"Agreement of the lite model with the 3D reference (issue 15, part 3): "
        f"{doc['n_cases']} distinct gaits on {len(doc['robots'])} robots. "
        f"`{doc.get('command', 'python benchmarks/agreement.py')}`"
        f" ({doc['wall_s'] / 60:.1f} min, --jobs {doc['jobs']}, load average "
        f"{doc['load_average']:.1f}).",
        "",
        "| target | result | measured | detail |",
        "|---|---|---|---|",
    ]
    for t in doc["targets"]:
        lines.append(f"| {t['target']} | {met[t['met']]} | {t['value']} | {t['detail']} |")
    lines += ["", "| subset | gaits | Spearman | signs disagree | fast gaits within ±20% | worst |"]
    lines.append("|---|---|---|---|---|---|")
    for s in doc["subsets"]:
        worst = "—" if s["worst_relative"] is None else f"{s['worst_relative']:+.0%}"
        lines.append(
            f"| {s['subset']} | {s['n']} | {s['spearman']:.3f} | {s['sign_disagreements']} "
            f"| {s['fast_within']}/{s['fast']} | {worst} |"
        )
    lines += [
        "",
        "| robot | lite oracle (lite) | 3D oracle (3D) | fastest 3D gait of the set | notes |",
        "|---|---|---|---|---|",
    ]
    for pattern, info in doc["robots"].items():
        cells = []
        for sim in SIMS:
            o = info["oracle"].get(sim)
            cells.append(f"{o['bl_per_s']:+.4f} {_table(o['gait'])}" if o else "—")
        b = info.get("best_3d_in_set")
        cells.append(f"{b['bl_per_s']:+.4f} {_table(b['gait'])} ({b['names'][0]})" if b else "—")
        lines.append(f"| {pattern} | {' | '.join(cells)} | {'; '.join(info['notes'])} |")
    if doc["reference"]:
        names = list(doc["reference"][0]["bl_per_s"])
        lines += ["", "3D speed (BL/s) under other solver settings of the reference:", ""]
        lines.append("| robot | gait | " + " | ".join(names) + " | spread |")
        lines.append("|---|---|" + "---|" * (len(names) + 1))
        for r in doc["reference"]:
            vs = " | ".join(f"{r['bl_per_s'][n]:+.4f}" for n in names)
            gait = f"{r['gait_name']} {_table(r['gait'])}"
            lines.append(f"| {r['robot']} | {gait} | {vs} | {r['spread']:.0%} |")
    lines += [
        "",
        "Cases (random policies: see agreement.json; ratio = lite / 3D, — where the 3D "
        f"speed is below {STILL} BL/s):",
        "",
        "| robot | case | gait | lite BL/s | 3D BL/s | ratio |",
        "|---|---|---|---|---|---|",
    ]
    for c in doc["cases"]:
        if all(n.startswith("random") for n in c["names"]):
            continue
        ratio = "—" if c["ratio"] is None else f"{c['ratio']:.2f}"
        lines.append(
            f"| {c['robot']} | {'; '.join(c['names'])} | {_table(c['gait'])} "
            f"| {c['lite_bl_per_s']:+.4f} | {c['bullet_bl_per_s']:+.4f} | {ratio} |"
        )
    lines += [
        "",
        f"Speeds: steady BL/s as `policy.evaluate` measures the oracle ({WARMUP} ticks of "
        f"warm-up, whole periods over at least {MIN_TICKS} ticks; gaits outside the policy "
        f"class open-loop over the same ticks). Fast: above {FAST} of the robot's 3D oracle "
        "on either model. Random policies: a module-1 cycle of 2 to "
        f"{RANDOM_MAX_PERIOD} ticks and every other module's level per phase, uniform "
        f"(seed {RANDOM_SEED}). Largest |measured - stored| speed of a stored gait on its "
        f"own model: {doc['stored_mismatch_bl_per_s']:.2g} BL/s. Model versions: "
        f"{json.dumps(doc['model_versions'])}.",
    ]
    return "\n".join(lines) + "\n"


def run(plan: Plan, jobs: int = 1, progress: bool = True) -> dict:
    """Build, measure and judge `plan`'s set; the whole report as a dict."""
    t0 = time.perf_counter()
    cases, robots = build(plan, jobs)
    t_build = time.perf_counter() - t0
    if progress:
        print(f"{len(cases)} distinct gaits ({t_build:.0f} s to gather)", flush=True)
    walls = measure(cases, jobs, progress)
    for pattern, info in robots.items():  # the oracle is a search result: a lower bound
        mine = [c for c in cases if c.robot == pattern and "bullet" in c.speed]
        best = max(mine, key=lambda c: c.speed["bullet"], default=None)
        if best is not None:
            v = best.speed["bullet"]
            info["best_3d_in_set"] = {"bl_per_s": v, "gait": best.gait, "names": best.names}
    reference = reference_uncertainty(robots, plan.variants, progress)
    return {
        "quick": plan is QUICK,
        "plan": {k: v for k, v in plan.__dict__.items()},
        "n_cases": len(cases),
        "robots": robots,
        "targets": targets(cases, robots),
        "subsets": group_stats(cases, robots),
        "reference": reference,
        "stored_mismatch_bl_per_s": stored_mismatch(cases),
        "cases": case_rows(cases),
        "model_versions": {s: om.model_version(s) for s in SIMS},
        "wall_s": time.perf_counter() - t0,
        "wall_s_stages": {"gather": t_build, **{f"measure {s}": w for s, w in walls.items()}},
        "jobs": jobs,
        "load_average": os.getloadavg()[0],
        "python": platform.python_version(),
    }


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=1, help="processes (joblib); default 1")
    ap.add_argument("--quick", action="store_true", help="a small slice (agreement-quick.*)")
    ap.add_argument("--no-search", action="store_true", help="only shipped or cached oracles")
    ap.add_argument(
        "--skip-search", default="", help="oracles not searched, e.g. bullet:SLSLSLSL,lite:L"
    )
    ap.add_argument("--out-dir", default=str(RESULTS))
    a = ap.parse_args(argv)
    if a.jobs < 1:
        ap.error(f"--jobs {a.jobs}: needs at least 1 process")
    skip = tuple(x for x in a.skip_search.split(",") if x)
    for x in skip:
        sim, _, pattern = x.partition(":")
        if sim not in SIMS or pattern not in ROBOTS + SMALL:
            ap.error(
                f"--skip-search {x!r}: expected SIM:PATTERN with SIM in {SIMS} and PATTERN "
                f"one of the set's robots {ROBOTS + SMALL}"
            )
    plan = QUICK if a.quick else Plan(search=not a.no_search, skip_search=skip)
    doc = run(plan, a.jobs)
    doc["command"] = " ".join(["python benchmarks/agreement.py", *(argv or sys.argv[1:])])
    out = Path(a.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    stem = "agreement-quick" if a.quick else "agreement"
    (out / f"{stem}.json").write_text(json.dumps(finite(doc), indent=1, allow_nan=False) + "\n")
    (out / f"{stem}.md").write_text(markdown(doc))
    for t in doc["targets"]:
        print(f"{t['target']}: {t['met']} ({t['value']}; {t['detail']})")
    print(f"wrote {out / stem}.json and .md in {doc['wall_s']:.0f} s")
    return doc


if __name__ == "__main__":
    main()
