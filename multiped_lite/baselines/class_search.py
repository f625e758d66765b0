"""The policy-class search run in parallel and resumably (the 3D oracle's search).

The same class as `multiped_lite.baselines.oracle`: module 1's cycle of levels fixes the
phases, every other module plays one level per phase. The search (`search_class`):

1. **typed screening** — for every module-1 cycle up to `max_period` ticks, the gaits in
   which all further S modules share one column and all L modules another: every pair of
   columns where that is at most `exhaustive_limit` gaits, else coordinate ascent (one phase
   of one type at a time) from `starts` random starts. These evaluations are short
   (`screen_warmup`, `screen_min_ticks`);
2. each cycle's best `screen_keep` typed gaits measured at full length
   (`warmup`, `min_ticks`); the best of each cycle is that cycle's start;
3. the starts — every cycle's best, plus `extra_starts` (the lite model's best gaits, the
   healthy robot's gait mirrored for a fault) — measured at full length, and the best
   `refine_top` refined per module by coordinate ascent (one phase of one module at a time;
   the 3D default refines 14, as many as there are module-1 cycles of up to 3 ticks: with
   4 the healthy robot's oracle was 10% low).

The oracle is the fastest gait measured at full length. Each step is a list of independent
tasks run over `n_jobs` processes (joblib, loky backend; each worker builds its own env and
keeps it); every evaluation is deterministic, so the result does not depend on `n_jobs`.
Every evaluation is appended to a journal file (one JSON line); a search started again
with the same journal reads it first and evaluates only what is missing, so a killed
search continues where it stopped and gives the same result.
"""

from __future__ import annotations

import itertools
import json
import os
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from multiped_lite.policy import TablePolicy, evaluate
from multiped_lite.robot import RobotSpec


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


JOURNAL_FORMAT = 1
BATCH = 16  # gaits per evaluation task of the screening


@dataclass(frozen=True)
class Problem:
    """What a worker needs to build its env and find the journal."""

    sim: str
    spec: RobotSpec
    faults: tuple[str, ...]
    journal: str | None  # path of the journal file; None: keep nothing on disk


def gait_key(gait: np.ndarray, length: tuple[int, int]) -> str:
    """The journal's name of (gait, evaluation length): rows of levels, e.g. ``12/20@12,24``."""
    rows = "/".join(".".join(str(int(v)) for v in row) for row in gait)
    return f"{rows}@{length[0]},{length[1]}"


class _Worker:
    """One process's env and memo of evaluations (the journal read so far, and its own)."""

    def __init__(self, problem: Problem) -> None:
        from multiped_lite.env import make_env

        self.problem = problem
        self.env = make_env(problem.sim, spec=problem.spec, faults=list(problem.faults))
        self.memo: dict[str, float] = {}
        self.offset = 0  # bytes of the journal read

    def read_journal(self) -> None:
        """Take in the evaluations other processes appended since the last read."""
        path = self.problem.journal
        if path is None or not os.path.exists(path):
            return
        with open(path, "rb") as f:
            f.seek(self.offset)
            data = f.read()
        end = data.rfind(b"\n") + 1  # a line still being written is read next time
        self.offset += end
        self.memo.update(parse_lines(data[:end]))

    def speed(self, gait: np.ndarray, length: tuple[int, int]) -> float:
        key = gait_key(gait, length)
        if key not in self.memo:
            pi = TablePolicy.from_gait(gait, self.problem.spec.n_levels)
            v = evaluate(self.env, pi, warmup=length[0], min_ticks=length[1]).bl_per_s
            self.memo[key] = v
            if self.problem.journal is not None:
                line = json.dumps({"k": key, "v": v}) + "\n"
                fd = os.open(self.problem.journal, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
                try:
                    os.write(fd, line.encode())  # one write: whole lines from every process
                finally:
                    os.close(fd)
        return self.memo[key]


def parse_lines(data: bytes) -> dict[str, float]:
    """The evaluations in journal lines; the header and damaged lines are skipped."""
    out = {}
    for line in data.splitlines():
        try:
            d = json.loads(line)
            if isinstance(d, dict) and isinstance(d.get("k"), str):
                v = d["v"]
                if isinstance(v, float) and np.isfinite(v):
                    out[d["k"]] = v
        except (ValueError, KeyError):
            continue
    return out


_WORKERS: dict[Problem, _Worker] = {}


def _worker(problem: Problem) -> _Worker:
    w = _WORKERS.get(problem)
    if w is None:
        close_workers()  # one env per process
        w = _WORKERS[problem] = _Worker(problem)
    w.read_journal()
    return w


def close_workers() -> None:
    """Close this process's env of the search (the serial search's, at its end)."""
    for w in _WORKERS.values():
        w.env.close()
    _WORKERS.clear()


def run_task(problem: Problem, task: tuple) -> tuple[list[tuple[float, list]], list[str]]:
    """One task: ``("eval", gaits, length)`` or ``("ascent", gait, groups, length)``.

    Returns the (speed, gait) results and the keys of every evaluation the task asked for.
    """
    w = _worker(problem)
    asked: list[str] = []

    def f(g: np.ndarray, length: tuple[int, int]) -> float:
        asked.append(gait_key(g, length))
        return w.speed(g, length)

    if task[0] == "eval":
        _, gaits, length = task
        out = [(f(np.array(g), length), g) for g in gaits]
    else:
        _, gait, groups, length = task
        v, g = ascent(lambda x: f(x, length), np.array(gait), groups, problem.spec.n_levels)
        out = [(v, g.tolist())]
    return out, asked


def ascent(f, gait: np.ndarray, cells: list[list[tuple[int, int]]], k: int):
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


class Runner:
    """Runs lists of tasks serially or over processes, with one progress bar."""

    def __init__(self, problem: Problem, n_jobs: int | None, progress: bool) -> None:
        from tqdm.auto import tqdm

        if n_jobs is None:
            n_jobs = os.cpu_count() or 1
        if isinstance(n_jobs, bool) or not isinstance(n_jobs, int) or n_jobs < 1:
            raise ValueError(f"n_jobs={n_jobs!r} must be a whole number of processes >= 1")
        self.problem, self.n_jobs = problem, n_jobs
        self.asked: set[str] = set()
        desc = f"oracle search {problem.sim} {problem.spec.pattern[:24]}"
        self.bar = tqdm(total=0, desc=desc, unit="task", disable=not progress, leave=False)

    def run(self, tasks: list[tuple]) -> list[list[tuple[float, list]]]:
        """The results of `tasks`, in their order."""
        self.bar.total += len(tasks)
        self.bar.refresh()
        if self.n_jobs == 1:
            results = (run_task(self.problem, t) for t in tasks)
        else:
            from joblib import Parallel, delayed

            pool = Parallel(n_jobs=self.n_jobs, backend="loky", return_as="generator")
            results = pool(delayed(run_task)(self.problem, t) for t in tasks)
        out = []
        for res, asked in results:
            out.append(res)
            self.asked.update(asked)
            self.bar.update(1)
        return out

    def close(self) -> None:
        self.bar.close()
        if self.n_jobs == 1:
            close_workers()


def typed_gait(spec: RobotSpec, m1, s_col, l_col) -> np.ndarray:
    """Module 1 plays `m1`, every further S module `s_col`, every L module `l_col`."""
    types = np.array(spec.module_types)
    g = np.where(types[None, :] == "S", np.asarray(s_col)[:, None], np.asarray(l_col)[:, None])
    g[:, 0] = m1
    return g.astype(np.int64)


def _typed_tasks(spec: RobotSpec, cycles, s: dict, length) -> list[tuple[int, tuple]]:
    """(cycle index, task) of the typed screening, in a fixed order."""
    k, n = spec.n_levels, spec.n_modules
    types = np.array(spec.module_types)
    has_s, has_l = bool((types[1:] == "S").any()), bool((types == "L").any())
    rng = np.random.default_rng(s["seed"])
    out = []
    for c, cyc in enumerate(cycles):
        p = len(cyc)
        s_cols = list(itertools.product(range(k), repeat=p)) if has_s else [(0,) * p]
        l_cols = list(itertools.product(range(k), repeat=p)) if has_l else [(0,) * p]
        if len(s_cols) * len(l_cols) <= s["exhaustive_limit"]:
            gaits = [
                typed_gait(spec, cyc, sc, lc).tolist()
                for sc, lc in itertools.product(s_cols, l_cols)
            ]
            for i in range(0, len(gaits), BATCH):
                out.append((c, ("eval", gaits[i : i + BATCH], length)))
            continue
        groups = [
            [(t, j) for j in range(1, n) if types[j] == typ]
            for t in range(p)
            for typ in ("S", "L")
            if any(types[j] == typ for j in range(1, n))
        ]
        for _ in range(s["starts"]):
            g = typed_gait(spec, cyc, rng.integers(0, k, p), rng.integers(0, k, p))
            out.append((c, ("ascent", g.tolist(), groups, length)))
    return out


@dataclass
class ClassSearchResult:
    """The fastest gait found at full length, the evaluations asked for, and the stages'."""

    bl_per_s: float
    gait: np.ndarray
    evaluations: int
    typed: list[tuple[float, list]]  # each module-1 cycle's best typed gait, at full length
    refined: list[tuple[float, list]]  # the refined starts' results


def search_class(
    problem: Problem,
    settings: dict,
    *,
    extra_starts: list[np.ndarray] | None = None,
    n_jobs: int | None = None,
    progress: bool = True,
) -> ClassSearchResult:
    """Search the policy class (see the module docstring) with `settings` (the keys of
    `multiped_lite.baselines.oracle.BULLET_SETTINGS`) over `n_jobs` processes (None: one
    per core)."""

    s, spec = settings, problem.spec
    full = (s["warmup"], s["min_ticks"])
    screen = (s["screen_warmup"], s["screen_min_ticks"])
    cycles = module1_cycles(spec.n_levels, s["max_period"])
    runner = Runner(problem, n_jobs, progress)
    try:
        tagged = _typed_tasks(spec, cycles, s, screen)
        screened: list[list[tuple[float, list]]] = [[] for _ in cycles]
        for (c, _), res in zip(tagged, runner.run([t for _, t in tagged]), strict=True):
            screened[c].extend(res)
        keep = [sorted(r, key=lambda vg: -vg[0])[: s["screen_keep"]] for r in screened]
        measured = runner.run([("eval", [g for _, g in r], full) for r in keep])
        typed = [max(r, key=lambda vg: vg[0]) for r in measured]
        starts = [g for cyc, (_, g) in zip(cycles, typed, strict=True) if len(cyc) > 1]
        starts += [np.asarray(g, dtype=np.int64).tolist() for g in extra_starts or []]
        starts = list({json.dumps(g): g for g in starts}.values())  # each once, first kept
        chunks = [starts[i : i + 4] for i in range(0, len(starts), 4)]
        begin = [vg for r in runner.run([("eval", c, full) for c in chunks]) for vg in r]
        begin.sort(key=lambda vg: -vg[0])  # stable: ties keep their order
        n = spec.n_modules
        tasks = [
            ("ascent", g, [[(t, j)] for j in range(1, n) for t in range(len(g))], full)
            for _, g in begin[: s["refine_top"]]
        ]
        refined = [r[0] for r in runner.run(tasks)]
    finally:
        runner.close()
    best_v, best_g = max(typed + begin + refined, key=lambda vg: vg[0])
    typed_sorted = sorted(typed, key=lambda vg: -vg[0])
    return ClassSearchResult(
        float(best_v), np.array(best_g), len(runner.asked), typed_sorted, refined
    )


def open_journal(path: Path, header: dict) -> None:
    """Start or continue the journal at `path` for the search `header` names; a journal of
    another search (or a damaged one) is set aside with a warning and a new one begun."""
    head = json.dumps({"journal": JOURNAL_FORMAT, "search": header}, sort_keys=True)
    if path.exists():
        with open(path, "rb") as f:
            first = f.readline().decode("utf-8", "replace").strip()
        if first == head:
            return
        warnings.warn(
            f"the oracle search journal {path} is of another search or damaged "
            f"(header {first[:120]!r}); starting a new one",
            stacklevel=3,
        )
        path.unlink()
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(head + "\n", encoding="utf-8")
