"""Time from a fresh `multiped-lite reproduce` to its first training tick (issue 15), as JSON.

    python benchmarks/first_start.py [--runs 3] [--timeout 300]
        [--out benchmarks/results/first_start.json]

Each run is a fresh process doing what the console script does (``multiped_lite.cli.main``
with ``reproduce --out <tmp>/out/reproduce``, the README's command with its defaults) in a
fresh user cache (``XDG_CACHE_HOME`` and ``XDG_CONFIG_HOME`` of a new temporary folder: no
cached oracle, no matplotlib font cache). The child reports the monotonic clock (one clock
for every process on Linux) when `Trainer.steps` yields tick 1, then exits: the run is stopped
there. Wall time is from just before the process is started to that tick; the child also
times its call of ``oracle()`` (shipped: read, not searched) and whether it wrote any oracle
to the fresh cache (a search). Separately, in fresh processes: the bare interpreter's start,
``import multiped_lite``, and every ``multiped_lite`` module loaded by the first tick (with
``-X importtime``: the slowest libraries they import). The machine's load is recorded before
each run. Writes ``first_start.json`` and ``first_start.md``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from multiped_lite.files import write_text

TARGET_S = 15.0
MARK = "FIRST_START "  # the child's line of times
COMMAND = ["reproduce"]  # the README's main command, its defaults (the --out is a temporary)

CHILD = r"""
import json, os, sys, time
import multiped_lite.baselines.oracle as om
import multiped_lite.train as tr
times = {"main": None, "oracle_start": None, "oracle_end": None, "first_tick": None}
found = om.oracle
def oracle(*args, **kwargs):
    times["oracle_start"] = time.monotonic()
    out = found(*args, **kwargs)
    times["oracle_end"] = time.monotonic()
    return out
om.oracle = oracle
steps = tr.Trainer.steps
def first(self, until=None):
    for tick in steps(self, until):
        if tick == 1:
            times["first_tick"] = time.monotonic()
            mods = sorted(m for m in sys.modules if m.split(".")[0] == "multiped_lite")
            print("FIRST_START " + json.dumps({"times": times, "modules": mods}), flush=True)
            os._exit(0)
        yield tick
tr.Trainer.steps = first
from multiped_lite.cli import main
sys.argv = ["multiped-lite"] + sys.argv[1:]
times["main"] = time.monotonic()
sys.exit(main())
"""


def _env(folder: Path) -> dict:
    env = dict(os.environ)
    env["XDG_CACHE_HOME"] = str(folder / "cache")
    env["XDG_CONFIG_HOME"] = str(folder / "config")
    return env


def one_run(timeout: float) -> dict:
    """One fresh process up to its first training tick."""
    with tempfile.TemporaryDirectory(prefix="first-start-") as tmp:
        folder = Path(tmp)
        out = folder / "out" / "reproduce"
        load = os.getloadavg()
        argv = [sys.executable, "-c", CHILD, *COMMAND, "--out", str(out)]
        t0 = time.monotonic()
        try:
            done = subprocess.run(
                argv, env=_env(folder), capture_output=True, text=True, timeout=timeout
            )
        except subprocess.TimeoutExpired as e:
            raise SystemExit(f"no first tick within --timeout {timeout} s: {e}") from None
        lines = [x for x in done.stdout.splitlines() if x.startswith(MARK)]
        if done.returncode != 0 or not lines:
            raise SystemExit(
                f"the run ended (exit {done.returncode}) without a first tick:\n"
                f"{done.stdout[-2000:]}\n{done.stderr[-2000:]}"
            )
        doc = json.loads(lines[-1][len(MARK) :])
        cached = sorted(p.name for p in (folder / "cache" / "multiped-lite").glob("oracle-*"))
    t = doc["times"]
    return {
        "first_tick_s": t["first_tick"] - t0,
        "to_main_s": t["main"] - t0,  # interpreter, the patched modules, the cli module
        "main_to_oracle_s": t["oracle_start"] - t["main"],
        "oracle_s": t["oracle_end"] - t["oracle_start"],
        "oracle_to_first_tick_s": t["first_tick"] - t["oracle_end"],
        "oracle_searched": bool(cached),  # an oracle written to the fresh cache
        "load_average_1_5_15": list(load),
        "_modules": doc["modules"],
    }


def _fresh_python(args: list[str], timeout: float) -> subprocess.CompletedProcess:
    """A fresh interpreter run with `args` in a fresh user cache, its output captured."""
    with tempfile.TemporaryDirectory(prefix="first-start-") as tmp:
        return subprocess.run(
            [sys.executable, *args],
            env=_env(Path(tmp)),
            capture_output=True,
            text=True,
            timeout=timeout,
            check=True,
        )


def _timed_python(code: str, timeout: float) -> float:
    """Seconds of a fresh interpreter running `code` (it prints its own perf_counter
    difference, so the interpreter's start is not counted), in a fresh cache."""
    return float(_fresh_python(["-c", code], timeout).stdout.split()[-1])


def imports_by_the_package(importtime: str) -> list[dict]:
    """From ``-X importtime`` output: the libraries imported directly by ``multiped_lite``
    modules (or at top level), by top-level name: the cumulative seconds of those imports
    and their importers, slowest first (the first importer of a library pays for it)."""
    rows = []  # (depth, name, cumulative s), children before their parent
    for line in importtime.splitlines():
        parts = line.removeprefix("import time:").split("|")
        if len(parts) != 3 or not parts[1].strip().isdigit():
            continue  # the header, or another line on stderr
        name = parts[2][1:]
        depth = (len(name) - len(name.lstrip(" "))) // 2
        rows.append((depth, name.strip(), int(parts[1]) / 1e6))
    libs: dict[str, dict] = {}
    for i, (depth, name, cum) in enumerate(rows):
        parent = next((n for d, n, _ in rows[i + 1 :] if d < depth), None)
        top = name.split(".")[0]
        if top != "multiped_lite" and (parent is None or parent.startswith("multiped_lite")):
            lib = libs.setdefault(top, {"library": top, "cumulative_s": 0.0, "imported_by": []})
            lib["cumulative_s"] += cum
            if parent not in lib["imported_by"]:
                lib["imported_by"].append(parent)
    return sorted(libs.values(), key=lambda r: -r["cumulative_s"])


def import_times(modules: list[str], timeout: float) -> dict:
    """Fresh processes: the interpreter's start, ``import multiped_lite``, the modules of
    the first tick; with ``-X importtime``, the slowest libraries those import."""
    t0 = time.monotonic()
    subprocess.run([sys.executable, "-c", "pass"], check=True, timeout=timeout)
    bare = time.monotonic() - t0
    timer = "import time; t = time.perf_counter(); {}; print(time.perf_counter() - t)"
    package = _timed_python(timer.format("import multiped_lite"), timeout)
    loop = "; ".join(f"import {m}" for m in modules)  # statements: -X importtime times them
    all_modules = _timed_python(timer.format(loop), timeout)
    done = _fresh_python(["-X", "importtime", "-c", loop], timeout)
    direct = imports_by_the_package(done.stderr)
    return {
        "interpreter_start_s": bare,
        "import_multiped_lite_s": package,
        "first_tick_modules_s": all_modules,
        "first_tick_modules": modules,
        "libraries_imported": direct[:12],
    }


def markdown(out: dict) -> str:
    imp = out["imports"]
    lines = [
        "| run | first tick (s) | to `main` (s) | `main` to `oracle()` (s) | `oracle()` (s) "
        "| oracle to first tick (s) | oracle searched | load 1/5/15 min |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for i, r in enumerate(out["runs"], 1):
        load = " / ".join(f"{x:.2f}" for x in r["load_average_1_5_15"])
        lines.append(
            f"| {i} | {r['first_tick_s']:.2f} | {r['to_main_s']:.2f} | "
            f"{r['main_to_oracle_s']:.2f} | {r['oracle_s']:.3f} | "
            f"{r['oracle_to_first_tick_s']:.2f} | {'yes' if r['oracle_searched'] else 'no'} "
            f"| {load} |"
        )
    verdict = "meets" if out["meets_target"] else "misses"
    slow = ", ".join(
        f"`{r['library']}` {r['cumulative_s']:.2f} (by "
        + ", ".join(f"`{m}`" if m else "the interpreter" for m in r["imported_by"])
        + ")"
        for r in imp["libraries_imported"][:4]
    )
    lines += [
        "",
        f"Median {out['median_first_tick_s']:.2f} s from process start to the first training "
        f"tick over {len(out['runs'])} fresh runs of `multiped-lite {' '.join(COMMAND)}` "
        f"(defaults; fresh user cache): {verdict} the target of {TARGET_S:.0f} s. "
        f"In fresh processes: the interpreter starts in {imp['interpreter_start_s']:.2f} s, "
        f"`import multiped_lite` takes {imp['import_multiped_lite_s']:.2f} s, the "
        f"{len(imp['first_tick_modules'])} package modules loaded by the first tick "
        f"{imp['first_tick_modules_s']:.2f} s (the slowest libraries they import, s: {slow}). "
        f"Python {out['python']}, {out['cpus']} CPUs; load averages before each run in the "
        f"table (the machine is shared). `python benchmarks/first_start.py`.",
    ]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3, help="fresh runs (the median is reported)")
    ap.add_argument("--timeout", type=float, default=300.0, help="seconds per run")
    default_out = Path(__file__).parent / "results" / "first_start.json"
    ap.add_argument("--out", type=Path, default=default_out)
    args = ap.parse_args(argv)
    if args.runs < 1:
        ap.error(f"--runs {args.runs}: give at least 1")
    if not args.timeout > 0:
        ap.error(f"--timeout {args.timeout}: give a positive number of seconds")
    if args.out.suffix != ".json":
        ap.error(f"--out {args.out}: give a .json path (the .md is written next to it)")
    runs = []
    for i in range(args.runs):
        runs.append(one_run(args.timeout))
        r = runs[-1]
        print(
            f"run {i + 1}: first tick at {r['first_tick_s']:.2f} s (oracle() "
            f"{r['oracle_s']:.3f} s, searched: {r['oracle_searched']}; load "
            f"{r['load_average_1_5_15'][0]:.2f})",
            flush=True,
        )
    imports = import_times(runs[-1]["_modules"], args.timeout)
    median = statistics.median(r["first_tick_s"] for r in runs)
    out = {
        "command": f"multiped-lite {' '.join(COMMAND)} --out <fresh temporary>",
        "python": platform.python_version(),
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
        "bytecode_written": not os.environ.get("PYTHONDONTWRITEBYTECODE"),
        "target_s": TARGET_S,
        "median_first_tick_s": median,
        "meets_target": median < TARGET_S,
        "runs": [{k: v for k, v in r.items() if not k.startswith("_")} for r in runs],
        "imports": imports,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_text(args.out, json.dumps(out, indent=1) + "\n")
    write_text(args.out.with_suffix(".md"), markdown(out))
    print(f"median {median:.2f} s; import multiped_lite {imports['import_multiped_lite_s']:.2f} s")
    return out


if __name__ == "__main__":
    main()
