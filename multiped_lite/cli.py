"""The `multiped-lite` command.

    multiped-lite walk --sim bullet --gait walk --cycles 10 [--pattern SLSLSL] [--seed N]
                       [--gif PATH] [--json]
    multiped-lite reproduce [--config FILE | --variant kit|paper] [--sim lite|bullet]
                            [--pattern SLSLSL] [--ticks N] [--seed N] [--out DIR] [--no-gif]
    multiped-lite adapt [--config FILE | --variant kit|paper] [--sim ..] [--pattern ..]
                        [--fault reverse:4] [--at TICK] [--ticks N] [--seed N] [--out DIR]
    multiped-lite benchmark [--sims ..] [--methods ..] [--patterns ..] [--seeds N] [--out DIR]
                            [--workers N | --cluster ADDRESS] [--merge]
    multiped-lite benchmark --rescore [--out DIR]
    multiped-lite config [kit|paper|FILE] [--sim ..] [--pattern ..] [--ticks N] [--seed N]
                         [--fault F --at TICK] [--set NAME=VALUE ...] [--out FILE]

A run of ``reproduce`` or ``adapt`` is one configuration (`multiped_lite.config.Experiment`):
the ``--config`` file's (one written by ``config``, or a run's ``summary.json``), else the
``--variant`` preset; the flags given change it. ``config`` prints such a file (or writes it
to ``--out``): a preset or a file with the flags and ``--set`` options applied.
``benchmark --cluster tcp://host:8786`` sends its runs to a Dask scheduler (the extra
``pip install 'multiped-lite[cluster]'``) instead of local processes.

Every argument is checked before any work starts: seeds in 0..2^32-1, run lengths within
`multiped_lite.limits.max_ticks` (also the baselines' ``--ticks x --baseline-factor`` and
walk's ``--cycles x`` the gait's ticks per cycle), ``--seeds`` at most 1000
(`experiments.plan.MAX_BENCHMARK_SEEDS`), ``--workers`` at most 4 per CPU, lists without
empty, spaced or repeated items, and with ``--gif`` at most :data:`GIF_MEMORY_BYTES` of frames (each
320 x 240 x 3 bytes: 1165 frames, 291 cycles of the walk). Output folders are created (or
refused) before the work; a GIF is written only to a ``.gif`` path and never over a file
that is not a GIF.

Errors exit with status 2 and one line ``multiped-lite: error: ...``, never a traceback;
a value longer than :data:`LONG_VALUE` characters shows there as its first
:data:`SHOWN_CHARS` and "…".
An unexpected failure (a bug) prints one line ``multiped-lite: internal error ...`` and
exits with status 1. Set ``MULTIPED_LITE_DEBUG=1`` to see the traceback of any error too.
Ctrl-C exits 130.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import time
import traceback
from pathlib import Path

from multiped_lite.limits import check_int, check_seed, check_ticks, max_ticks

GIF_SIZE = (320, 240)
"""Width and height of a walk's GIF frames (the env's default render size)."""

GIF_MEMORY_BYTES = 256 * 2**20
"""What a walk's GIF frames may take in memory (all are kept until the GIF is written)."""

LONG_VALUE = 100
"""A value the user gave of more characters is shown in a message as its first
:data:`SHOWN_CHARS` and "…"."""

SHOWN_CHARS = 60

DEBUG_VARIABLE = "MULTIPED_LITE_DEBUG"
"""Set it to 1 to see the traceback of an error above its one line."""


class CliError(Exception):
    """A user error: printed as one line, exit status 2."""


def _positive_int(text: str) -> int:
    v = _int(text)
    if v < 1:
        raise argparse.ArgumentTypeError(f"{text!r} must be at least 1")
    return v


def _int(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None


def _path(text: str) -> Path:
    if not text.strip():
        raise argparse.ArgumentTypeError(f"{text!r} is not a path")
    return Path(text)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, no usage dump
        raise CliError(message)


def build_parser() -> argparse.ArgumentParser:
    from multiped_lite import __version__

    ap = _Parser(prog="multiped-lite", description="Multiped robot with logic neurons.")
    ap.add_argument("--version", action="version", version=f"multiped-lite {__version__}")
    sub = ap.add_subparsers(dest="command", parser_class=_Parser, required=True)
    w = sub.add_parser("walk", help="play a hand-written open-loop gait and report the speed")
    w.add_argument("--sim", default="lite", help="simulator: lite (2.5D, fast) or bullet (3D)")
    w.add_argument("--gait", default="walk", help="walk, sweep-no-lift, reversed or stand")
    w.add_argument("--cycles", type=_positive_int, default=10, help="gait cycles to play")
    w.add_argument("--pattern", default="SLSLSL", help="module types front to back, e.g. SLSL")
    w.add_argument("--seed", type=_int, default=0, help="seed of the reset")
    w.add_argument("--gif", type=_path, default=None, help="write an animation of the walk")
    w.add_argument("--json", action="store_true", help="print one JSON object")
    r = sub.add_parser("reproduce", help="the paper's experiment: logic neurons learn to walk")
    _run_flags(r, "training ticks (default 1500)")
    r.add_argument("--out", type=_path, default=Path("out/reproduce"), help="output folder")
    r.add_argument("--no-gif", action="store_true", help="skip the animation")
    b = sub.add_parser("benchmark", help="methods x seeds x robots, in parallel")
    b.add_argument("--sims", default="lite", help="comma-separated: lite,bullet")
    b.add_argument(
        "--methods",
        help="comma-separated methods (default: all but ppo, which needs the extra [rl])",
    )
    b.add_argument("--patterns", default="SLSLSL", help="comma-separated robots")
    b.add_argument("--seeds", type=_positive_int, default=10, help="seeds per method and robot")
    b.add_argument("--ticks", type=_positive_int, default=1500, help="SPI's training ticks")
    b.add_argument("--baseline-factor", type=_positive_int, default=20, help="baselines' budget")
    b.add_argument("--workers", type=_positive_int, default=None, help="parallel processes")
    b.add_argument("--cluster", metavar="ADDRESS", help="run on a Dask scheduler, tcp://host:8786")
    b.add_argument("--out", type=_path, default=Path("out/benchmark"), help="output folder")
    b.add_argument(
        "--merge", action="store_true", help="add these runs to the benchmark.json in --out"
    )
    b.add_argument(
        "--rescore",
        action="store_true",
        help="run nothing: measure the benchmark.json in --out again against today's oracles",
    )
    a = sub.add_parser("adapt", help="learn, break a module during the run, measure recovery")
    _run_flags(a, "training ticks in all (default 3000)")
    _fault_flags(a)
    a.add_argument("--out", type=_path, default=Path("out/adapt"), help="output folder")
    c = sub.add_parser("config", help="print (or --out: save) a configuration for --config")
    c.add_argument("source", nargs="?", default="kit", help="kit, paper or a configuration file")
    _run_flags(c, "training ticks", config=False)
    _fault_flags(c)
    c.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="an env or learner option, e.g. alpha=0.1 or exploration=type (repeatable)",
    )
    c.add_argument("--out", type=_path, default=None, help="write the file here")
    return ap


def _run_flags(p: argparse.ArgumentParser, ticks_help: str, config: bool = True) -> None:
    """The flags of one run; not given (None): from --config, else from the --variant preset."""
    p.add_argument("--sim", help="simulator: lite (2.5D, fast; default) or bullet (3D)")
    p.add_argument("--pattern", help="module types front to back (default SLSLSL)")
    p.add_argument("--ticks", type=_positive_int, help=ticks_help)
    p.add_argument("--seed", type=_int, help="seed of the run (default 0)")
    if config:
        p.add_argument("--variant", help="kit (what learns; default) or paper (literal)")
        p.add_argument("--config", type=_path, help="a configuration file or a run's summary.json")


def _fault_flags(p: argparse.ArgumentParser) -> None:
    p.add_argument("--fault", help="e.g. reverse:4 (default), stuck:3:0, friction:0.3")
    p.add_argument("--at", type=_int, help="the fault acts after this tick (default 1500)")


# --- checks at the edge: each raises CliError (or the package's ValueError) naming the value


def _spec(pattern: str, flag: str = "--pattern"):
    """The `RobotSpec` of `pattern`, or a CliError naming the flag and the pattern."""
    from multiped_lite.robot import RobotSpec

    try:
        return RobotSpec(pattern=pattern)
    except ValueError as e:
        raise CliError(f"{flag} {pattern!r}: {e}") from None


def _names(text: str, flag: str, known: tuple[str, ...] | None = None) -> list[str]:
    """The items of a comma-separated list: at least one, none empty, spaced, repeated or
    (if `known` is given) unknown."""
    items = text.split(",")
    if not text.replace(",", "").strip():
        raise CliError(f"{flag} {text!r} is empty: give one or more names separated by commas")
    for item in items:
        if not item:
            raise CliError(f"{flag} {text!r} has an empty item: remove the extra comma")
        if item != "".join(item.split()):
            raise CliError(f"{flag} {text!r}: item {item!r} has spaces; write e.g. a,b")
        if known is not None and item not in known:
            raise CliError(f"{flag}: unknown name {item!r}: use one of {', '.join(known)}")
    for k, item in enumerate(items):
        if item in items[:k]:
            raise CliError(f"{flag} {text!r} names {item!r} twice: give each once")
    return items


def _out_folder(out: Path, artefacts: tuple[str, ...]) -> None:
    """Create the output folder `out` (or refuse it) before any work."""
    from multiped_lite.files import check_out

    check_out(out, artefacts, what="--out")


def _check_gif(gif: Path) -> None:
    """A `--gif` path `save_gif` takes, named .gif, in a folder the CLI can write to."""
    from multiped_lite.animation import check_gif_path
    from multiped_lite.files import check_writable

    check_gif_path(gif)
    if gif.suffix.lower() != ".gif":
        raise CliError(f"--gif {gif}: the file name must end in .gif")
    folder = Path(os.path.realpath(gif)).parent  # a symbolic link's target is written
    try:
        check_writable(folder)
    except OSError as e:
        raise CliError(f"cannot write {gif}: folder {folder}: {e.strerror or e}") from None


def _check_cycles(cycles: int, gait, spec, gif: bool) -> None:
    """`--cycles` within the kit's longest run, and (with --gif) the frames within memory."""
    ticks = cycles * gait.ticks
    hi = max_ticks(spec.n_modules)
    if ticks > hi:
        raise CliError(
            f"--cycles {cycles}: {cycles} cycles of the {gait.name!r} gait ({gait.ticks} ticks "
            f"each) make {ticks} ticks, more than {hi}, the longest run for {spec.n_modules} "
            "modules"
        )
    frame = GIF_SIZE[0] * GIF_SIZE[1] * 3
    if gif and (ticks + 1) * frame > GIF_MEMORY_BYTES:
        most = GIF_MEMORY_BYTES // frame - 1
        raise CliError(
            f"--cycles {cycles} with --gif: {ticks + 1} frames of {GIF_SIZE[0]}x{GIF_SIZE[1]} "
            f"are more than fit in {GIF_MEMORY_BYTES >> 20} MiB; use at most "
            f"{most // gait.ticks} cycles of {gait.name!r}"
        )


# --- one run's configuration: the flags made into an Experiment (or a BenchmarkPlan) once


def _experiment(args: argparse.Namespace):
    """The experiment of a reproduce, adapt or config command: the --config file's (config:
    its source), else the --variant preset, with the flags given; adapt's has one fault."""
    from multiped_lite.experiments.adaptation import DEFAULT_TICKS

    base = _source(args.source) if args.command == "config" else _base(args)
    fields = _fields(args, base)
    if args.command == "adapt" and args.config is None and args.ticks is None:
        fields["ticks"] = DEFAULT_TICKS
    fault_flags = (getattr(args, name, None) is not None for name in ("fault", "at"))
    if args.command == "adapt" or any(fault_flags):
        spec = _spec(fields.get("pattern", base.pattern))
        fields["faults"] = _schedule(args, base, spec, fields.get("ticks", base.ticks))
    if args.command == "config":
        fields["env"], fields["learner"] = _options(args.set)
    return base.replace(**fields)


def _base(args: argparse.Namespace):
    """The experiment a run starts from: the --config file's, else the --variant preset."""
    from multiped_lite.config import preset, read_config

    if args.config is None:
        return preset("kit" if args.variant is None else args.variant)
    if args.variant is not None:
        raise CliError(
            f"--variant {args.variant} and --config {args.config}: give one of them "
            "(a configuration names its variant)"
        )
    return read_config(args.config)


def _source(source: str):
    """The experiment `config` starts from: a preset by name, or a configuration file."""
    from multiped_lite.config import PRESETS, read_config

    if source in PRESETS:
        return PRESETS[source]
    if not Path(source).exists():
        raise CliError(f"config {source!r} is neither a preset ({', '.join(PRESETS)}) nor a file")
    return read_config(source)


def _fields(args: argparse.Namespace, base) -> dict:
    """The fields of `base` the flags given change, each checked and named by its flag."""
    from multiped_lite.env import check_simulator

    fields = {}
    if args.sim is not None:
        fields["sim"] = check_simulator(args.sim)
    if args.pattern is not None:
        fields["pattern"] = _spec(args.pattern).pattern
    spec = _spec(fields.get("pattern", base.pattern))
    if args.seed is not None:
        fields["seed"] = check_seed(args.seed, "--seed")
    if args.ticks is not None:
        fields["ticks"] = check_ticks(args.ticks, spec.n_modules, "--ticks")
    return fields


def _schedule(args: argparse.Namespace, base, spec, ticks: int) -> tuple:
    """The fault schedule of --fault and --at: what is not given comes from `base`'s first
    fault (a --config's), else reverse:4 after tick 1500; neither given: `base`'s."""
    from multiped_lite.experiments.adaptation import DEFAULT_AT, DEFAULT_FAULT
    from multiped_lite.faults import check_faults

    old = next(((t, ",".join(fs)) for t, fs in base.faults if fs), None)
    if args.fault is None and args.at is None and old is not None:
        return base.faults
    if args.fault is None and args.at is None and getattr(args, "config", None) is not None:
        raise CliError(f"--config {args.config} has no fault: give --fault and --at")
    at = args.at if args.at is not None else (old or (DEFAULT_AT,))[0]
    fault = args.fault if args.fault is not None else (old or (0, DEFAULT_FAULT))[1]
    check_int(at, "--at", 0, ticks - 1)
    try:
        faults = check_faults(fault, spec)
    except ValueError as e:
        raise CliError(f"--fault: {e}") from None
    if not faults:
        raise CliError(f"--fault {fault!r} is empty: give a fault such as reverse:4")
    return ((at, tuple(str(f) for f in faults)),)


def _options(items: list[str]) -> tuple[dict, dict]:
    """--set NAME=VALUE items as (env options, learner options); VALUE is JSON or a word."""
    from multiped_lite.config import EnvConfig

    env_names = {f.name for f in dataclasses.fields(EnvConfig)}
    env, learner = {}, {}
    for item in items:
        name, eq, text = item.partition("=")
        if not eq or not name:
            raise CliError(f"--set {item!r}: write NAME=VALUE, e.g. alpha=0.1")
        try:
            value = json.loads(text)
        except ValueError:
            value = text  # a word, e.g. exploration=type
        (env if name in env_names else learner)[name] = value
    return env, learner


BENCHMARK_FLAGS = {
    "sims": "--sims",
    "methods": "--methods",
    "patterns": "--patterns",
    "seeds": "--seeds",
    "ticks": "--ticks",
    "baseline_factor": "--baseline-factor",
}
"""The benchmark flag of each `BenchmarkPlan` field (what an error names)."""


def _plan(args: argparse.Namespace):
    """The `BenchmarkPlan` of benchmark's flags, every value checked and named by its flag."""
    from multiped_lite.env import SIMULATORS
    from multiped_lite.experiments.plan import DEFAULT_METHODS, METHODS, BenchmarkPlan

    given = ",".join(DEFAULT_METHODS) if args.methods is None else args.methods
    return BenchmarkPlan.checked(
        BENCHMARK_FLAGS,
        sims=_names(args.sims, "--sims", SIMULATORS),
        methods=_names(given, "--methods", METHODS),
        patterns=_names(args.patterns, "--patterns"),
        seeds=args.seeds,
        ticks=args.ticks,
        baseline_factor=args.baseline_factor,
    )


# --- the commands


def cmd_adapt(args: argparse.Namespace) -> int:
    from multiped_lite.experiments.adaptation import ARTEFACTS, adapt

    exp = _experiment(args)
    _out_folder(args.out, ARTEFACTS)
    at, fault = exp.faults[0][0], ",".join(exp.faults[0][1])
    print(
        f"adapting on {exp.sim} ({exp.pattern}, fault {fault} after tick {at} of "
        f"{exp.ticks}, seed {exp.seed}) ..."
    )
    _print_adapted(adapt(config=exp, out=args.out))
    print(f"wrote {args.out}/ (summary.json, adaptation.png, rules.md, rules.json)")
    return 0


def _pct(x) -> str:
    return "n/a" if x is None else f"{x:.0%}"


def _print_adapted(s) -> None:
    """The lines of an adaptation summary: speeds, recovery, rules, modules kept apart."""
    rec = s["recovery_ticks"]
    print(
        f"oracle healthy {s['oracle_healthy_bl_per_s']:.4f} BL/s, faulty "
        f"{s['oracle_faulty_bl_per_s']:.4f} BL/s; greedy before the fault "
        f"{_pct(s['fraction_before'])} of healthy, just after "
        f"{_pct(s['fraction_just_after'])}, final {_pct(s['fraction_after'])} of faulty"
    )
    print(
        ("not recovered to 85%" if rec is None else f"recovered to 85% in {rec} ticks")
        + f"; rules after the fault: {s['specific_rules_for_fault_module']} naming the faulty "
        f"module, {s['specific_rules_elsewhere']} naming others; all: "
        f"{_counts(s['rules_after_fault'])}"
    )
    apart = ", ".join(
        f"module {a['module']} from tick {a['tick']}"
        + ("" if a["rejoined"] is None else f" (rejoined its type from tick {a['rejoined']})")
        for a in s["kept_apart"]
    )
    print(f"kept apart from its type: {apart or 'none'}")


def cmd_benchmark(args: argparse.Namespace) -> int:
    from multiped_lite.experiments import benchmark as bench

    if args.rescore:
        if args.merge:
            raise CliError("--rescore runs nothing: it cannot --merge")
        result = bench.rescore(args.out)
        print(bench.markdown_table(result["summary"]), end="")
        was = result["rescored_from"][-1]
        print(f"rescored {args.out}/ against the oracles {result['oracles']} (were {was})")
        return 0
    plan = _plan(args)
    check_int(args.workers, "--workers", 1, 4 * (os.cpu_count() or 1), none_ok=True)
    _check_cluster(args.cluster, args.workers)
    if args.merge:
        bench.previous_result(args.out, plan.ticks, plan.baseline_factor)  # before the runs
    _out_folder(args.out, bench.ARTEFACTS)
    result = bench.run_benchmark(
        plan, workers=args.workers, out=args.out, merge=args.merge, cluster=args.cluster
    )
    print(bench.markdown_table(result["summary"]), end="")
    for s in result["skipped"]:
        print(f"skipped: {s}")
    print(f"wrote {args.out}/ (benchmark.json, benchmark.md, benchmark.png)")
    return 0


def _check_cluster(cluster: str | None, workers: int | None) -> None:
    """--cluster: an address, without --workers, and dask.distributed installed."""
    if cluster is None:
        return
    if workers is not None:
        raise CliError(f"--workers {workers} and --cluster: give one (the cluster has workers)")
    if not cluster.strip():
        raise CliError(f"--cluster {cluster!r} is not an address: give e.g. tcp://host:8786")
    from multiped_lite.experiments.fanout import require_distributed

    require_distributed("--cluster")


def cmd_reproduce(args: argparse.Namespace) -> int:
    from multiped_lite.experiments.reproduction import ARTEFACTS, reproduce

    exp = _experiment(args)
    _out_folder(args.out, ARTEFACTS)
    print(f"reproducing on {exp.sim} ({exp.pattern}, {exp.ticks} ticks, seed {exp.seed}) ...")
    started = time.time()
    s = reproduce(config=exp, out=args.out, animate=not args.no_gif)
    frac = s["fraction_of_oracle"]
    print(
        f"oracle {s['oracle_bl_per_s']:.4f} BL/s; learned (greedy) {s['final_bl_per_s']:.4f} BL/s"
        f" = {frac:.0%} of the oracle"
        if frac is not None
        else "oracle speed is 0"
    )
    reached = s["ticks_to_85pct"]
    when = "not reached" if reached is None else f"from tick {reached}"
    print(
        f"85% of the oracle {when}; rules: {s['rules_general']} general, specific: "
        f"{_counts(s['rules_specific'])}; controller {s['controller_ms_per_tick']:.2f} ms/tick"
    )
    files = sorted(
        p.name for p in Path(args.out).iterdir() if p.is_file() and p.stat().st_mtime >= started
    )
    print(f"wrote {args.out}/ ({', '.join(files)})")
    return 0


def cmd_config(args: argparse.Namespace) -> int:
    from multiped_lite.config import config_text, write_config
    from multiped_lite.files import check_target

    exp = _experiment(args)
    if args.out is None:
        print(config_text(exp), end="")
        return 0
    check_target(args.out, "--out")
    write_config(args.out, exp)
    print(f"wrote {args.out}")
    return 0


def cmd_walk(args: argparse.Namespace) -> int:
    from multiped_lite.env import check_simulator, make_env
    from multiped_lite.gaits import get_gait, play

    check_simulator(args.sim)
    gait = get_gait(args.gait)
    spec = _spec(args.pattern)
    check_seed(args.seed, "--seed")
    _check_cycles(args.cycles, gait, spec, gif=args.gif is not None)
    if args.gif is not None:
        _check_gif(args.gif)
        env = make_env(args.sim, spec=spec, render_mode="rgb_array", render_size=GIF_SIZE)
    else:
        env = make_env(args.sim, spec=spec)
    try:
        run = play(env, gait, args.cycles, seed=args.seed, record=args.gif is not None)
    finally:
        env.close()
    out = {"sim": args.sim, "gait": gait.name, "pattern": spec.pattern, "seed": args.seed}
    out.update(run.summary())
    if args.gif is not None:
        from multiped_lite.animation import save_gif

        save_gif(run.frames, args.gif, fps=1.0 / spec.tick_s)
        out["gif"] = str(args.gif)
    if args.json:
        print(json.dumps(out))
    else:
        print(
            f"{out['gait']} on {out['sim']} ({spec.pattern}): {out['cycles']} cycles, "
            f"{out['ticks']} ticks, {out['forward_m']:+.3f} m forward = "
            f"{out['bl_per_cycle']:+.4f} body lengths per cycle "
            f"({out['bl_per_s']:+.4f} BL/s), yaw {out['yaw_deg']:+.2f} deg"
        )
        if args.gif is not None:
            print(f"wrote {args.gif}")
    return 0


COMMANDS = {
    "walk": cmd_walk,
    "reproduce": cmd_reproduce,
    "benchmark": cmd_benchmark,
    "adapt": cmd_adapt,
    "config": cmd_config,
}


def _debug() -> None:
    """The traceback of the error being handled, if MULTIPED_LITE_DEBUG=1."""
    if os.environ.get(DEBUG_VARIABLE) == "1":
        traceback.print_exc()


def _one_line(e: BaseException, values: list[str] = ()) -> str:
    text = _shortened(" ".join(str(e).split("\n")).strip(), values)
    return text or type(e).__name__


def _shortened(message: str, values: list[str]) -> str:
    """`message` with each long value of `values` (the command's arguments, and each
    comma-separated item of one), quoted or not, cut to its first SHOWN_CHARS and "…"."""
    long = {v for a in values for v in (a, *a.split(",")) if len(v) > LONG_VALUE}
    for v in sorted(long, key=len, reverse=True):  # a list before its items
        quoted = repr(v)
        message = message.replace(quoted, f"{repr(v[:SHOWN_CHARS])[:-1]}…{quoted[-1]}")
        message = message.replace(v, f"{v[:SHOWN_CHARS]}…")
    return message


def _counts(counts: dict) -> str:
    """Rule counts ``{"general": n, "type": {"S": n}, "module": {"4": n}}`` (any of the
    three) as text, e.g. ``"2 general, 1 for type S, 3 for module 4"``, or ``"none"``."""
    parts = [f"{counts['general']} general"] if counts.get("general") else []
    for kind in ("type", "module"):
        parts += [f"{n} for {kind} {k}" for k, n in (counts.get(kind) or {}).items() if n]
    return ", ".join(parts) or "none"


def main(argv: list[str] | None = None) -> int:
    values = [str(a) for a in (sys.argv[1:] if argv is None else argv)]
    try:
        args = build_parser().parse_args(argv)
        return COMMANDS[args.command](args)
    except KeyboardInterrupt:
        print("multiped-lite: interrupted", file=sys.stderr)
        return 130
    except (CliError, ValueError, TypeError, OSError, MemoryError, ImportError) as e:
        _debug()
        print(f"multiped-lite: error: {_one_line(e, values)}", file=sys.stderr)
        return 2
    except Exception as e:
        _debug()
        print(
            f"multiped-lite: internal error ({type(e).__name__}: {_one_line(e, values)}): please "
            f"report it (set {DEBUG_VARIABLE}=1 to see the traceback)",
            file=sys.stderr,
        )
        return 1


if __name__ == "__main__":
    sys.exit(main())
