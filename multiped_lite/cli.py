"""The `multiped-lite` command.

    multiped-lite walk --sim bullet --gait walk --cycles 10 [--pattern SLSLSL] [--seed N]
                       [--gif PATH] [--json]
    multiped-lite reproduce [--sim lite|bullet] [--pattern SLSLSL] [--ticks N] [--seed N]
                            [--variant kit|paper] [--out DIR]
    multiped-lite benchmark [--sims ..] [--methods ..] [--patterns ..] [--seeds N] [--out DIR]
    multiped-lite adapt [--sim lite|bullet] [--pattern SLSLSL] [--fault reverse:4] [--at TICK]
                        [--ticks N] [--seed N] [--out DIR]

Errors (an unknown simulator or gait, a bad number, a bad pattern) exit with status 2 and
a one-line message, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path


class CliError(Exception):
    """A user error: printed as one line, exit status 2."""


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"{text!r} must be at least 1")
    return v


def _int(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, no usage dump
        raise CliError(message)


def build_parser() -> argparse.ArgumentParser:
    from multiped_lite import __version__
    from multiped_lite.benchmark import METHODS

    ap = _Parser(prog="multiped-lite", description="Multiped robot with logic neurons.")
    ap.add_argument("--version", action="version", version=f"multiped-lite {__version__}")
    sub = ap.add_subparsers(dest="command", parser_class=_Parser, required=True)
    w = sub.add_parser("walk", help="play a hand-written open-loop gait and report the speed")
    w.add_argument("--sim", default="lite", help="simulator: lite (2.5D, fast) or bullet (3D)")
    w.add_argument("--gait", default="walk", help="walk, sweep-no-lift, reversed or stand")
    w.add_argument("--cycles", type=_positive_int, default=10, help="gait cycles to play")
    w.add_argument("--pattern", default="SLSLSL", help="module types front to back, e.g. SLSL")
    w.add_argument("--seed", type=_int, default=0, help="seed of the reset")
    w.add_argument("--gif", type=Path, default=None, help="write an animation of the walk")
    w.add_argument("--json", action="store_true", help="print one JSON object")
    r = sub.add_parser("reproduce", help="the paper's experiment: logic neurons learn to walk")
    r.add_argument("--sim", default="lite", help="simulator: lite (2.5D, fast) or bullet (3D)")
    r.add_argument("--pattern", default="SLSLSL", help="module types front to back")
    r.add_argument("--ticks", type=_positive_int, default=1500, help="training ticks")
    r.add_argument("--seed", type=_int, default=0, help="seed of the run")
    r.add_argument("--variant", default="kit", help="kit (what learns) or paper (literal)")
    r.add_argument("--out", type=Path, default=Path("out/reproduce"), help="output folder")
    r.add_argument("--no-gif", action="store_true", help="skip the animation")
    b = sub.add_parser("benchmark", help="methods x seeds x robots, in parallel")
    b.add_argument("--sims", default="lite", help="comma-separated: lite,bullet")
    b.add_argument("--methods", default=",".join(METHODS), help="comma-separated methods")
    b.add_argument("--patterns", default="SLSLSL", help="comma-separated robots")
    b.add_argument("--seeds", type=_positive_int, default=10, help="seeds per method and robot")
    b.add_argument("--ticks", type=_positive_int, default=1500, help="SPI's training ticks")
    b.add_argument("--baseline-factor", type=_positive_int, default=20, help="baselines' budget")
    b.add_argument("--workers", type=_positive_int, default=None, help="parallel processes")
    b.add_argument("--out", type=Path, default=Path("out/benchmark"), help="output folder")
    b.add_argument(
        "--merge", action="store_true", help="add these runs to the benchmark.json in --out"
    )
    a = sub.add_parser("adapt", help="learn, break a module during the run, measure recovery")
    a.add_argument("--sim", default="lite", help="simulator: lite (2.5D, fast) or bullet (3D)")
    a.add_argument("--pattern", default="SLSLSL", help="module types front to back")
    a.add_argument("--fault", default="reverse:4", help="e.g. reverse:4, stuck:3:0, friction:0.3")
    a.add_argument("--at", type=_int, default=1500, help="the fault acts after this tick")
    a.add_argument("--ticks", type=_positive_int, default=3000, help="training ticks in all")
    a.add_argument("--seed", type=_int, default=0, help="seed of the run")
    a.add_argument("--variant", default="kit", help="kit (what learns) or paper (literal)")
    a.add_argument("--out", type=Path, default=Path("out/adapt"), help="output folder")
    return ap


def _check_sim_and_variant(args: argparse.Namespace) -> None:
    from multiped_lite.env import SIMULATORS
    from multiped_lite.experiment import VARIANTS

    if args.sim not in SIMULATORS:
        raise CliError(f"unknown simulator {args.sim!r}: use one of {', '.join(SIMULATORS)}")
    if args.variant not in VARIANTS:
        raise CliError(f"unknown variant {args.variant!r}: use one of {', '.join(VARIANTS)}")


def cmd_adapt(args: argparse.Namespace) -> int:
    from multiped_lite.adapt import adapt
    from multiped_lite.faults import check_faults
    from multiped_lite.robot import RobotSpec

    _check_sim_and_variant(args)
    try:
        spec = RobotSpec(pattern=args.pattern)
        faults = check_faults(args.fault, spec)
    except ValueError as e:
        raise CliError(str(e)) from None
    if args.at < 0:
        raise CliError(f"--at {args.at} must be >= 0 (the fault acts after that tick)")
    if args.at >= args.ticks:
        raise CliError(f"--at {args.at} must be less than --ticks {args.ticks}")
    if not faults:
        raise CliError("--fault is empty: give a fault such as reverse:4")
    if args.out.exists() and not args.out.is_dir():
        raise CliError(f"--out {args.out} exists and is not a folder")
    print(
        f"adapting on {args.sim} ({spec.pattern}, fault {args.fault} after tick {args.at} of "
        f"{args.ticks}, seed {args.seed}) ..."
    )
    s = adapt(
        args.sim,
        spec.pattern,
        faults,
        args.at,
        args.ticks,
        args.seed,
        variant=args.variant,
        out=args.out,
    )

    def pct(x):
        return "n/a" if x is None else f"{x:.0%}"

    rec = s["recovery_ticks"]
    print(
        f"oracle healthy {s['oracle_healthy_bl_per_s']:.4f} BL/s, faulty "
        f"{s['oracle_faulty_bl_per_s']:.4f} BL/s; greedy before the fault "
        f"{pct(s['fraction_before'])} of healthy, just after {pct(s['fraction_just_after'])}, "
        f"final {pct(s['fraction_after'])} of faulty"
    )
    print(
        ("not recovered to 85%" if rec is None else f"recovered to 85% in {rec} ticks")
        + f"; rules after the fault: {s['specific_rules_for_fault_module']} naming the faulty "
        f"module, {s['specific_rules_elsewhere']} naming others, {s['rules_after_fault']}"
    )
    apart = ", ".join(
        f"module {a['module']} from tick {a['tick']}"
        + ("" if a["rejoined"] is None else f" (rejoined its type from tick {a['rejoined']})")
        for a in s["kept_apart"]
    )
    print(f"kept apart from its type: {apart or 'none'}")
    print(f"wrote {args.out}/ (summary.json, adaptation.png, rules.md)")
    return 0


def cmd_benchmark(args: argparse.Namespace) -> int:
    from multiped_lite.benchmark import METHODS, markdown_table, run_benchmark
    from multiped_lite.env import SIMULATORS
    from multiped_lite.robot import RobotSpec

    sims = [s for s in args.sims.split(",") if s]
    methods = [m for m in args.methods.split(",") if m]
    patterns = [p for p in args.patterns.split(",") if p]
    for s in sims:
        if s not in SIMULATORS:
            raise CliError(f"unknown simulator {s!r}: use one of {', '.join(SIMULATORS)}")
    for m in methods:
        if m not in METHODS:
            raise CliError(f"unknown method {m!r}: use one of {', '.join(METHODS)}")
    for p in patterns:
        try:
            RobotSpec(pattern=p)
        except ValueError as e:
            raise CliError(str(e)) from None
    if args.merge:
        from multiped_lite.benchmark import previous_result

        try:  # before hours of runs, not after
            previous_result(args.out, args.ticks, args.baseline_factor)
        except ValueError as e:
            raise CliError(str(e)) from None
    result = run_benchmark(
        sims,
        methods,
        patterns,
        args.seeds,
        args.ticks,
        args.baseline_factor,
        workers=args.workers,
        out=args.out,
        merge=args.merge,
    )

    print(markdown_table(result["summary"]), end="")
    for s in result["skipped"]:
        print(f"skipped: {s}")
    print(f"wrote {args.out}/ (benchmark.json, benchmark.md, benchmark.png)")
    return 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    from multiped_lite.experiment import reproduce
    from multiped_lite.robot import RobotSpec

    _check_sim_and_variant(args)
    try:
        RobotSpec(pattern=args.pattern)
    except ValueError as e:
        raise CliError(str(e)) from None
    if args.out.exists() and not args.out.is_dir():
        raise CliError(f"--out {args.out} exists and is not a folder")
    print(f"reproducing on {args.sim} ({args.pattern}, {args.ticks} ticks, seed {args.seed}) ...")
    started = time.time()
    s = reproduce(
        args.sim,
        args.pattern,
        args.ticks,
        args.seed,
        variant=args.variant,
        out=args.out,
        animate=not args.no_gif,
    )
    frac = s["fraction_of_oracle"]
    print(
        f"oracle {s['oracle_bl_per_s']:.4f} BL/s; learned (greedy) {s['final_bl_per_s']:.4f} BL/s"
        f" = {frac:.0%} of the oracle"
        if frac is not None
        else "oracle speed is 0"
    )
    print(
        f"85% of the oracle from tick {s['ticks_to_85pct']}; rules: {s['rules_general']} general,"
        f" specific {s['rules_specific']}; controller {s['controller_ms_per_tick']:.2f} ms/tick"
    )
    files = sorted(
        p.name for p in Path(args.out).iterdir() if p.is_file() and p.stat().st_mtime >= started
    )
    print(f"wrote {args.out}/ ({', '.join(files)})")
    return 0


def cmd_walk(args: argparse.Namespace) -> int:
    from multiped_lite.env import SIMULATORS, make_env
    from multiped_lite.gaits import get_gait, play
    from multiped_lite.robot import RobotSpec

    if args.sim not in SIMULATORS:
        raise CliError(f"unknown simulator {args.sim!r}: use one of {', '.join(SIMULATORS)}")
    try:
        gait = get_gait(args.gait)
        spec = RobotSpec(pattern=args.pattern)
    except ValueError as e:
        raise CliError(str(e)) from None
    if args.gif is not None and not args.gif.parent.exists():
        raise CliError(f"cannot write {args.gif}: folder {args.gif.parent} does not exist")
    env = make_env(args.sim, spec=spec, render_mode="rgb_array" if args.gif else None)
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


def main(argv: list[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
        commands = {
            "walk": cmd_walk,
            "reproduce": cmd_reproduce,
            "benchmark": cmd_benchmark,
            "adapt": cmd_adapt,
        }
        return commands[args.command](args)
    except CliError as e:
        print(f"multiped-lite: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("multiped-lite: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
