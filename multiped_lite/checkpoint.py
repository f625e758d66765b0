"""Checkpoints of online training: save at any tick, resume bitwise as if uninterrupted.

A checkpoint is one ``.npz`` file (numpy arrays, never pickle) holding a JSON header — the
simulator, robot spec, environment options, seed, tick, the controller's class, parameters
and state — and the arrays: the run's history so far and the controller's arrays. The
physics is not serialized: on resume the environment is rebuilt from the seed and the
recorded actions are replayed (both simulators are bitwise deterministic); the replay is
checked against the recorded inputs, so a simulator that does not reproduce the run is
reported instead of silently diverging. A fault schedule (``train(..., faults_at=...)``) is
recorded with the run and re-applied at the same ticks during the replay and after it.
"""

from __future__ import annotations

import importlib
import json
import os
from pathlib import Path

import numpy as np

KIND = "multiped-lite-checkpoint"
VERSION = 1

CONTROLLERS = {
    "LogicNetwork": "multiped_lite.logic.neuron",
    "QLearning": "multiped_lite.baselines.qlearning",
    "HillClimb": "multiped_lite.baselines.hillclimb",
    "RandomPolicy": "multiped_lite.baselines.simple",
}


class CheckpointError(ValueError):
    """A checkpoint file that cannot be used, and why."""


def save_checkpoint(path: str | os.PathLike, loop, tick: int) -> Path:
    """Write the state of a training loop after `tick` ticks (atomically)."""
    ctl = loop.controller
    name = type(ctl).__name__
    if name not in CONTROLLERS or not hasattr(ctl, "state_dict"):
        raise TypeError(f"{name} cannot be checkpointed (known: {', '.join(CONTROLLERS)})")
    res, base = loop.res, loop.env.unwrapped
    state, arrays = ctl.state_dict()
    header = {
        "kind": KIND,
        "version": VERSION,
        "sim": base.sim_name,
        "spec": base.robot.to_dict(),
        "env_options": base.options,
        "seed": res.seed,
        "tick": int(tick),
        "total_ticks": res.ticks,
        "eval_every": loop.eval_every,
        "checkpoint_every": loop.ckpt_every,
        "faults_at": {str(t): f for t, f in res.faults_at.items()},
        "controller": {"class": name, "params": ctl.get_params(), "state": state},
        "cycles": res.cycles,
        "greedy": res.greedy,
        "controller_s": res.controller_s,
        "sim_s": res.sim_s,
    }
    data = {
        "header": np.array(json.dumps(header)),
        "obs": res.obs[:tick],
        "actions": res.actions[:tick],
        "progress_m": res.progress_m[:tick],
        "forward_m": res.forward_m[:tick],
    }
    for k, v in arrays.items():
        data[f"ctl.{k}"] = np.asarray(v)
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as f:
        np.savez(f, **data)
    tmp.replace(path)
    return path


def read_checkpoint(path: str | os.PathLike) -> tuple[dict, dict[str, np.ndarray]]:
    """Header and arrays of a checkpoint; a broken or foreign file raises CheckpointError."""
    path = Path(path)
    if not path.exists():
        raise CheckpointError(f"no checkpoint at {path}")
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError) as e:
        raise CheckpointError(f"{path} is not a readable checkpoint (.npz): {e}") from None
    if "header" not in arrays:
        raise CheckpointError(f"{path} has no checkpoint header")
    try:
        header = json.loads(str(arrays.pop("header")))
    except ValueError as e:
        raise CheckpointError(f"{path}: the checkpoint header is not JSON: {e}") from None
    if not isinstance(header, dict) or header.get("kind") != KIND:
        raise CheckpointError(f"{path} is not a multiped-lite checkpoint")
    if header.get("version") != VERSION:
        raise CheckpointError(
            f"{path} is checkpoint version {header.get('version')}; this version reads {VERSION}"
        )
    tick = header.get("tick")
    for k in ("obs", "actions", "progress_m", "forward_m"):
        if k not in arrays or len(arrays[k]) != tick:
            raise CheckpointError(f"{path}: array {k!r} is missing or not {tick} ticks long")
    return header, arrays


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
    the interval of the run that wrote `path`) to `checkpoint_path` (default: `path`).
    """
    from multiped_lite.env import make_env
    from multiped_lite.robot import RobotSpec
    from multiped_lite.train import TrainResult, _Loop, check_schedule

    header, arrays = read_checkpoint(path)
    try:
        spec = RobotSpec.from_dict(header["spec"])
        cinfo = header["controller"]
        module = CONTROLLERS[cinfo["class"]]
        schedule = check_schedule(header.get("faults_at") or {}, spec, header["total_ticks"])
    except (KeyError, TypeError, ValueError) as e:
        raise CheckpointError(f"{path}: bad checkpoint contents: {e}") from None
    env = make_env(header["sim"], spec=spec, **header["env_options"])
    cls = getattr(importlib.import_module(module), cinfo["class"])
    controller = cls(**cinfo["params"])
    ctl_arrays = {k[4:]: v for k, v in arrays.items() if k.startswith("ctl.")}
    controller.load_state_dict(cinfo["state"], ctl_arrays)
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
    )
    for k in ("obs", "actions", "progress_m", "forward_m"):
        getattr(res, k)[:tick] = arrays[k]
    obs, _ = env.reset(seed=header["seed"])
    if 0 in schedule:
        env.unwrapped.set_faults(schedule[0])
    for t in range(tick):  # rebuild the physics by replaying the recorded actions
        if not np.array_equal(obs, res.obs[t]):
            raise CheckpointError(
                f"{path}: replaying the recorded actions gives a different input at tick "
                f"{t + 1}; the simulator does not reproduce this run"
            )
        obs, _, _, _, info = env.step(res.actions[t])
        if info["forward_m"] != res.forward_m[t]:
            raise CheckpointError(
                f"{path}: replaying the recorded actions moves the robot differently at tick "
                f"{t + 1}; the simulator does not reproduce this run"
            )
        if t + 1 in schedule:
            env.unwrapped.set_faults(schedule[t + 1])
    every = checkpoint_every if checkpoint_every is not None else header.get("checkpoint_every")
    if every is not None and (isinstance(every, bool) or not isinstance(every, int) or every < 1):
        raise CheckpointError(f"{path}: bad checkpoint interval {every!r}")
    target = None if every is None else (checkpoint_path or path)
    loop = _Loop(env, controller, res, header["eval_every"], eval_env, target, every)
    loop.sync_eval_faults(tick)
    return loop.run(obs, tick + 1, progress)
