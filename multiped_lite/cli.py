"""The `multiped-lite` command.

    multiped-lite walk --sim bullet --gait walk --cycles 10 [--pattern SLSLSL] [--seed N]
                       [--gif PATH] [--json]

Errors (an unknown simulator or gait, a bad number, a bad pattern) exit with status 2 and
a one-line message, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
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
    return ap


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
        return {"walk": cmd_walk}[args.command](args)
    except CliError as e:
        print(f"multiped-lite: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("multiped-lite: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
