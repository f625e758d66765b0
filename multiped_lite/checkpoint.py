"""Checkpoints of online training: save at any tick, resume bitwise as if uninterrupted.

A checkpoint is one ``.npz`` file (numpy arrays, never pickle) holding a JSON header — the
simulator, robot spec, environment options, seed, tick, the controller's class (its import
path, ``module:Class``), parameters and state, and the run's configuration if it had one —
and the arrays: the run's history so far and the controller's arrays. The physics is not
serialized: on resume the environment is rebuilt from the seed and the recorded actions are
replayed (both simulators are bitwise deterministic); the replay is checked against the
recorded inputs, so a simulator that does not reproduce the run is reported instead of
silently diverging. A fault schedule (``train(..., faults_at=...)``) is recorded with the
run and re-applied at the same ticks during the replay and after it.

The training loop writes checkpoints (`multiped_lite.train.save_checkpoint`); this module
reads them (`read_checkpoint`, `checkpoint_config`) and continues them (`resume`). The
controller is rebuilt through `multiped_lite.controller.controller_class`, which loads
only the package's own checkpointable classes. Version 1 files (the controller named by
its bare class name, no config) still load.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from multiped_lite.config import Experiment
from multiped_lite.controller import controller_class
from multiped_lite.files import check_target
from multiped_lite.limits import check_choice, check_int, check_seed, check_ticks
from multiped_lite.logic.formats import FormatError, npz_load, npz_shapes, parse_json
from multiped_lite.robot import RobotSpec
from multiped_lite.train import (
    CHECKPOINT_KIND,
    CHECKPOINT_VERSION,
    TrainResult,
    _Loop,
    check_config,
    check_schedule,
    save_checkpoint,
)

__all__ = [
    "CheckpointError",
    "checkpoint_config",
    "read_checkpoint",
    "resume",
    "save_checkpoint",
]

KIND, VERSION = CHECKPOINT_KIND, CHECKPOINT_VERSION
READS = (1, VERSION)
"""The versions this reader takes."""

V1_CLASSES = {
    "LogicNetwork": "multiped_lite.logic:LogicNetwork",
    "QLearning": "multiped_lite.baselines.qlearning:QLearning",
    "HillClimb": "multiped_lite.baselines.hillclimb:HillClimb",
    "RandomPolicy": "multiped_lite.baselines.simple:RandomPolicy",
}
"""Version 1 files named the controller by its class name, one of these."""


class CheckpointError(ValueError):
    """A checkpoint file that cannot be used, and why."""


def read_checkpoint(path: str | os.PathLike) -> tuple[dict, dict[str, np.ndarray]]:
    """Header and arrays of a checkpoint; a broken or foreign file raises CheckpointError
    naming what is wrong. Everything is checked before the history is loaded. (A version 1
    header's controller class comes back as its import path, as version 2 writes it.)"""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"no checkpoint at {path}")
    try:
        shapes = npz_shapes(path, "checkpoint")
        if "header" not in shapes:
            raise CheckpointError(f"{path} has no checkpoint header")
        shape, dtype = shapes.pop("header")
        if shape != () or dtype.kind != "U":
            raise CheckpointError(f"{path}: the checkpoint header is not text ({dtype} {shape})")
        text = str(npz_load(path, "checkpoint", {"header": (shape, dtype)})["header"])
        header = parse_json(text, f"{path}: the checkpoint header is not JSON")
        _check_header(path, header, shapes)
        arrays = npz_load(path, "checkpoint", shapes)
    except FormatError as e:
        raise CheckpointError(str(e)) from None
    levels = header["spec"].get("n_levels", 3)
    a = arrays["actions"]
    if a.size and (a.min() < 0 or a.max() >= levels):
        raise CheckpointError(f"{path}: array 'actions' holds levels outside 0..{levels - 1}")
    return header, arrays


def _check_header(path: Path, header, shapes: dict) -> None:
    """Every field of a checkpoint header present and typed, and the arrays it implies
    (checked on `shapes`, name -> (shape, dtype), before they are loaded)."""
    if not isinstance(header, dict) or header.get("kind") != KIND:
        raise CheckpointError(f"{path} is not a multiped-lite checkpoint")
    version = header.get("version")
    if isinstance(version, bool) or version not in READS:
        raise CheckpointError(
            f"{path} is checkpoint version {version}; this version reads "
            + ", ".join(map(str, READS))
        )
    missing = [k for k in _FIELDS if k not in header]
    if missing:
        raise CheckpointError(f"{path}: the checkpoint header has no field(s) {missing}")
    field = "spec"
    try:
        if not isinstance(header["spec"], dict):
            raise TypeError(f"spec={header['spec']!r} must be a mapping of RobotSpec fields")
        spec = RobotSpec.from_dict(header["spec"])
        field = "total_ticks"
        total = check_ticks(header["total_ticks"], spec.n_modules, "total_ticks")
        field = "tick"
        tick = check_int(header["tick"], "tick", 0, total)
        for field, ok, want in (
            ("sim", isinstance(header["sim"], str), "a simulator name"),
            ("env_options", isinstance(header["env_options"], dict), "a mapping"),
            ("controller", isinstance(header["controller"], dict), "a mapping"),
            ("cycles", isinstance(header["cycles"], list), "a list"),
            ("greedy", _is_curve(header["greedy"]), "a list of [tick, speed]"),
        ):
            if not ok:
                raise TypeError(f"{field}={header[field]!r} must be {want}")
        for field in ("controller_s", "sim_s"):
            v = header[field]
            if isinstance(v, bool) or not isinstance(v, int | float) or not v >= 0:
                raise ValueError(f"{field}={v!r} must be a number of seconds >= 0")
        field = "seed"
        check_seed(header["seed"])
        field = "eval_every"
        check_int(header["eval_every"], "eval_every", 0, none_ok=True)
        field = "checkpoint_every"
        check_int(header.get("checkpoint_every"), "checkpoint_every", 1, none_ok=True)
        field = "faults_at"
        check_schedule(header["faults_at"] or {}, spec, total)
        field = "controller"
        _check_controller(header["controller"], spec, version)
        field = "config"
        _check_config(header.get("config"), header, spec, total)
    except (TypeError, ValueError) as e:
        if isinstance(e, CheckpointError):
            raise
        raise CheckpointError(f"{path}: bad checkpoint header field {field!r}: {e}") from None
    expected = {
        "obs": ((tick, 2), "i"),
        "actions": ((tick, spec.n_modules), "i"),
        "progress_m": ((tick,), "f"),
        "forward_m": ((tick,), "f"),
    }
    for k, (shape, kind) in expected.items():
        if k not in shapes or shapes[k][0] != shape or shapes[k][1].kind != kind:
            got = shapes.get(k, ("missing", ""))[0]
            raise CheckpointError(
                f"{path}: array {k!r} is missing or not {tick} ticks long "
                f"(shape {got}, expected {shape} for tick={tick} and pattern {spec.pattern!r})"
            )


_FIELDS = (
    "sim",
    "spec",
    "env_options",
    "seed",
    "tick",
    "total_ticks",
    "eval_every",
    "faults_at",
    "controller",
    "cycles",
    "greedy",
    "controller_s",
    "sim_s",
)


def _is_curve(greedy) -> bool:
    return isinstance(greedy, list) and all(
        isinstance(g, list) and len(g) == 2 and all(isinstance(x, int | float) for x in g)
        for g in greedy
    )


def _check_controller(cinfo: dict, spec, version: int) -> None:
    """The controller's class loadable, its params and state mappings, of this robot."""
    name = cinfo.get("class")
    if version == 1:  # (a bare class name)
        check_choice(name, "class", tuple(V1_CLASSES), " (of a version 1 checkpoint)")
        name = cinfo["class"] = V1_CLASSES[name]
    controller_class(name)
    for key in ("params", "state"):
        if not isinstance(cinfo.get(key), dict):
            raise TypeError(f"{key}={cinfo.get(key)!r} must be a mapping")
    params = cinfo["params"]
    robot = (params.get("pattern", spec.pattern), params.get("n_levels", spec.n_levels))
    if robot != (spec.pattern, spec.n_levels):
        raise ValueError(
            f"params of robot {robot[0]!r} with {robot[1]} levels do not fit the checkpoint's "
            f"robot {spec.pattern!r} with {spec.n_levels} levels"
        )


def _check_config(config, header: dict, spec: RobotSpec, total: int) -> None:
    """No config (version 1, or a run without one), or an `Experiment` of this run."""
    if config is not None:
        exp = Experiment.from_dict(config, "config")
        check_config(exp, header["sim"], spec, header["env_options"], total, header["seed"])


def checkpoint_config(path: str | os.PathLike) -> Experiment | None:
    """The configuration (`multiped_lite.config.Experiment`) the checkpointed run was made
    from, or None (a run without one, or a version 1 file); a bad file: CheckpointError."""
    header, _ = read_checkpoint(path)
    return _config(header)


def _config(header: dict) -> Experiment | None:
    config = header.get("config")
    return None if config is None else Experiment.from_dict(config, "config")


def resume(
    path: str | os.PathLike,
    *,
    progress: bool | None = None,
    eval_env=None,
    checkpoint_path: str | os.PathLike | None = None,
    checkpoint_every: int | None = None,
):
    """Continue a checkpointed run to its total ticks; returns the whole `TrainResult`.

    The continued run keeps writing checkpoints every `checkpoint_every` ticks (default:
    the interval of the run that wrote `path`) to `checkpoint_path` (default: `path`); both
    are checked before the replay.
    """
    from multiped_lite.env import make_env  # (looked up now: tests trap it)

    check_int(checkpoint_every, "checkpoint_every", 1, none_ok=True)
    header, arrays = read_checkpoint(path)
    every = checkpoint_every if checkpoint_every is not None else header.get("checkpoint_every")
    target = None if every is None else (checkpoint_path or path)
    if target is not None:
        check_target(target, "checkpoint_path")
    spec = RobotSpec.from_dict(header["spec"])
    cinfo = header["controller"]
    schedule = check_schedule(header["faults_at"] or {}, spec, header["total_ticks"])
    try:
        env = make_env(header["sim"], spec=spec, **header["env_options"])
    except (TypeError, ValueError) as e:
        raise CheckpointError(f"{path}: bad checkpoint field 'sim' or 'env_options': {e}") from None
    cls = controller_class(cinfo["class"])
    ctl_arrays = {k[4:]: v for k, v in arrays.items() if k.startswith("ctl.")}
    field = "controller.params"
    try:
        controller = cls(**cinfo["params"])
        field = "controller.state"
        controller.load_state_dict(cinfo["state"], ctl_arrays)
    except (KeyError, TypeError, ValueError, IndexError) as e:
        env.close()
        raise CheckpointError(f"{path}: bad checkpoint field {field!r}: {e}") from None
    tick, total, n = header["tick"], header["total_ticks"], spec.n_modules
    res = TrainResult(
        sim=header["sim"],
        pattern=spec.pattern,
        seed=header["seed"],
        ticks=total,
        obs=np.zeros((total, 2), dtype=np.int64),
        actions=np.zeros((total, n), dtype=np.int64),
        progress_m=np.zeros(total),
        forward_m=np.zeros(total),
        cycles=header["cycles"],
        greedy=[tuple(g) for g in header["greedy"]],
        controller_s=header["controller_s"],
        sim_s=header["sim_s"],
        tick_s=spec.tick_s,
        body_length_m=spec.body_length_m,
        faults_at=schedule,
        config=_config(header),
    )
    for k in ("obs", "actions", "progress_m", "forward_m"):
        getattr(res, k)[:tick] = arrays[k]
    try:
        obs = _replay(path, env, res, tick, schedule, header["seed"])
    except BaseException:
        env.close()
        raise
    loop = _Loop(env, controller, res, header["eval_every"], eval_env, target, every)
    loop.sync_eval_faults(tick)
    return loop.run(obs, tick + 1, progress)


def _replay(path, env, res, tick: int, schedule: dict, seed: int) -> np.ndarray:
    """Rebuild the physics by replaying the recorded actions, each tick checked against the
    recorded input, progress and position; the input after `tick` ticks."""
    obs, _ = env.reset(seed=seed)
    if 0 in schedule:
        env.unwrapped.set_faults(schedule[0])
    for t in range(tick):
        if not np.array_equal(obs, res.obs[t]):
            raise CheckpointError(
                f"{path}: replaying the recorded actions gives a different input at tick "
                f"{t + 1}; the simulator does not reproduce this run"
            )
        obs, progress, _, _, info = env.step(res.actions[t])
        for name, got in (("progress_m", progress), ("forward_m", info["forward_m"])):
            recorded = float(getattr(res, name)[t])
            if got != recorded:
                raise CheckpointError(
                    f"{path}: replaying the recorded actions moves the robot differently at "
                    f"tick {t + 1} ({name} {got!r}, recorded {recorded!r}); the simulator does "
                    "not reproduce this run"
                )
        if t + 1 in schedule:
            env.unwrapped.set_faults(schedule[t + 1])
    return obs
