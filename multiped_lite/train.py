"""Online training: the robot learns while it walks (no episodes, no population).

`train(env, controller, ticks)` is the paper's loop::

    obs = env.reset(seed)
    for t in 1..ticks:
        a = controller.act(obs, t)              # decide (and record experience)
        obs, progress, _, _, info = env.step(a)
        controller.observe_step(...)            # dense reward, for RL baselines (optional)
        if info["cycle"]: controller.observe_cycle(**info["cycle"])   # rules update

Every `eval_every` ticks the controller's greedy policy (``controller.greedy_action``) is
run on a separate copy of the environment and its steady speed recorded; that measuring
costs the learner nothing.

A **fault schedule** ``faults_at={tick: faults}`` changes the robot during the run: after
tick ``tick`` (0: before the first) the training robot *and* the greedy-evaluation robot
get those faults (``[]`` repairs it); the greedy speed measured at ``tick`` is the last one
before the change. Checkpoints record the schedule, so a resume is bitwise the same run
across the change. The result keeps the per-tick history, the closed cycles, the
greedy-speed curve, when each rule was first accepted (for controllers that have rules)
and the time spent in the controller and the simulator.

What a controller must have, and what `train` uses when it has it, is
`multiped_lite.controller`. With ``checkpoint_path`` and ``checkpoint_every`` the loop
writes its state here (`save_checkpoint`); `multiped_lite.checkpoint` reads it back and
resumes the run (it imports this module, never the reverse). ``config=`` (an
`multiped_lite.config.Experiment`) is kept on the result and in every checkpoint.

`Trainer` is the same run stepped from outside, a tick at a time: ``train(...)`` is
``Trainer(...).run()``; the training dashboard draws between its ticks.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from multiped_lite.controller import (
    PACKAGE,
    Checkpointable,
    Controller,
    ForRobot,
    Greedy,
    RuleLearner,
    StepObserver,
    class_path,
    controller_class,
)
from multiped_lite.env import MultipedEnv
from multiped_lite.faults import check_faults
from multiped_lite.files import atomic_write, check_target
from multiped_lite.limits import check_int, check_seed, check_ticks
from multiped_lite.policy import evaluate

if TYPE_CHECKING:  # pragma: no cover
    from multiped_lite.config import Experiment

CHECKPOINT_KIND = "multiped-lite-checkpoint"
CHECKPOINT_VERSION = 2
"""Version 2 names the controller's class by its import path and keeps the config."""


@dataclass
class TrainResult:
    """What happened during `train`: history per tick, cycles, greedy curve, timing."""

    sim: str
    pattern: str
    seed: int
    ticks: int
    obs: np.ndarray  # (ticks, 2) input before each tick's decision
    actions: np.ndarray  # (ticks, n_modules)
    progress_m: np.ndarray  # (ticks,) forward progress of each tick
    forward_m: np.ndarray  # (ticks,) position along the initial heading after each tick
    cycles: list[dict] = field(default_factory=list)
    greedy: list[tuple[int, float]] = field(default_factory=list)  # (tick, BL/s)
    rules_first_seen: dict[str, int] = field(default_factory=dict)
    faults_at: dict[int, list[str]] = field(default_factory=dict)  # the fault schedule
    controller_s: float = 0.0
    sim_s: float = 0.0
    tick_s: float = 0.25
    body_length_m: float = 0.6
    config: Experiment | None = None  # the configuration the run was made from, if given

    @property
    def controller_ms_per_tick(self) -> float:
        return 1000.0 * self.controller_s / max(self.ticks, 1)

    @property
    def sim_ms_per_tick(self) -> float:
        return 1000.0 * self.sim_s / max(self.ticks, 1)

    def ticks_to(self, target_bl_per_s: float) -> int | None:
        """First checked tick from which the greedy speed stays at or above the target."""
        return ticks_to(self.greedy, target_bl_per_s)

    def extended(self, ticks: int) -> TrainResult:
        """This result made room for `ticks` ticks in all (to continue the run)."""

        def grow(a):
            out = np.zeros((ticks, *a.shape[1:]), dtype=a.dtype)
            out[: len(a)] = a
            return out

        arrays = {k: grow(getattr(self, k)) for k in ("obs", "actions", "progress_m", "forward_m")}
        return dataclasses.replace(
            self,
            ticks=ticks,
            cycles=list(self.cycles),
            greedy=list(self.greedy),
            rules_first_seen=dict(self.rules_first_seen),
            faults_at=dict(self.faults_at),
            **arrays,
        )

    def final_greedy(self) -> float | None:
        return self.greedy[-1][1] if self.greedy else None

    def cycle_rewards(self) -> np.ndarray:
        """(first_tick, last_tick, r) of every closed cycle."""
        return np.array([(c["first_tick"], c["last_tick"], c["r"]) for c in self.cycles])

    def walked_bl_per_s(self, last: int | None = None) -> float:
        """Mean speed while training over the last `last` ticks (all by default)."""
        f = np.concatenate([[0.0], self.forward_m])
        k = len(self.forward_m) if last is None else min(last, len(self.forward_m))
        if k == 0:
            return 0.0
        return float((f[-1] - f[-1 - k]) / self.body_length_m / (k * self.tick_s))


def ticks_to(curve, target: float) -> int | None:
    """First tick of a [(tick, value), ...] curve from which the value stays at or above
    `target` to the end (None: never; a None value counts as below)."""
    hit = None
    for tick, v in curve:
        if v is not None and v >= target:
            hit = tick if hit is None else hit
        else:
            hit = None
    return hit


def train(
    env,
    controller: Controller,
    ticks: int,
    *,
    seed: int = 0,
    eval_every: int = 50,
    eval_env=None,
    progress: bool | None = None,
    checkpoint_path=None,
    checkpoint_every: int | None = None,
    faults_at: dict | None = None,
    config: Experiment | None = None,
) -> TrainResult:
    """Run `controller` on `env` for `ticks` ticks, learning online (see the module doc).

    With `checkpoint_path` and `checkpoint_every`, a checkpoint is written every that many
    ticks; `multiped_lite.checkpoint.resume` continues it bitwise as if uninterrupted.
    `faults_at` ``{tick: ["reverse:4", ...]}``: the fault schedule (module doc).
    `config`: the `Experiment` the run was made from (its sim, robot, ticks, seed and
    reward must be the run's), kept as ``result.config`` and in the checkpoints.
    ``train(...)`` is ``Trainer(...).run(progress)``: `Trainer` steps the same run tick by tick.
    """
    trainer = Trainer(
        env,
        controller,
        ticks,
        seed=seed,
        eval_every=eval_every,
        eval_env=eval_env,
        checkpoint_path=checkpoint_path,
        checkpoint_every=checkpoint_every,
        faults_at=faults_at,
        config=config,
    )
    return trainer.run(progress)


class Trainer:
    """A training run stepped from outside: the run of `train` (same arguments, same
    result, bitwise), one tick at a time.

    >>> from multiped_lite.baselines.qlearning import QLearning
    >>> from multiped_lite.env import make_env
    >>> trainer = Trainer(make_env("lite"), QLearning(random_state=0), 40, eval_every=20)
    >>> [t for t in trainer.steps(until=25)][-1], trainer.tick
    (25, 25)
    >>> trainer.run().greedy == train(make_env("lite"), QLearning(random_state=0), 40,
    ...                               eval_every=20).greedy
    True

    `steps` yields every tick once it is done (the caller may draw, stop and go on later),
    `run` finishes the run, `extend` makes it longer (and adds fault switches), `so_far` is
    the `TrainResult` of the ticks done. ``.result`` is the result being filled in.
    """

    def __init__(
        self,
        env,
        controller: Controller,
        ticks: int,
        *,
        seed: int = 0,
        eval_every: int = 50,
        eval_env=None,
        checkpoint_path=None,
        checkpoint_every: int | None = None,
        faults_at: dict | None = None,
        config: Experiment | None = None,
    ):
        base = check_env(env)
        spec = base.robot
        check_controller(controller, spec)
        ticks = check_ticks(ticks, spec.n_modules)
        seed = check_seed(seed)
        check_int(eval_every, "eval_every", 0, none_ok=True)
        if eval_env is not None:
            check_env(eval_env, spec, "eval_env")
        schedule = check_schedule(faults_at, spec, ticks)
        check_int(checkpoint_every, "checkpoint_every", 1, none_ok=True)
        if checkpoint_every is not None and checkpoint_path is None:
            raise ValueError(f"checkpoint_every={checkpoint_every} needs a checkpoint_path")
        if checkpoint_every is not None:  # written during the run: refused now, not then
            check_target(checkpoint_path, "checkpoint_path")
            checkpoint_class(controller)
        config = check_config(config, base.sim_name, spec, base.options, ticks, seed)
        res = empty_result(base, seed, ticks, faults_at=schedule, config=config)
        self._loop = _Loop(
            env, controller, res, eval_every, eval_env, checkpoint_path, checkpoint_every
        )
        self._loop.obs, _ = env.reset(seed=seed)
        self._loop.switch_faults(0)
        self.tick = 0
        """The ticks done."""

    @property
    def result(self) -> TrainResult:
        """The result being filled in (arrays of the whole run; ticks 1..`tick` done)."""
        return self._loop.res

    @property
    def controller(self) -> Controller:
        return self._loop.controller

    @property
    def env(self):
        return self._loop.env

    def steps(self, until: int | None = None):
        """Run ticks up to `until` (default: the end of the run), yielding each one done."""
        end = self.result.ticks if until is None else check_int(until, "until", self.tick)
        if end > self.result.ticks:
            raise ValueError(f"until={end} is past the run's {self.result.ticks} ticks")
        while self.tick < end:
            self._loop.step(self.tick + 1)
            self.tick += 1
            yield self.tick
        self._loop.finish()

    def run(self, progress: bool | None = None) -> TrainResult:
        """The remaining ticks (a tqdm bar if `progress`, see `train`); the whole result."""
        bar = _progress_bar(self.result.ticks - self.tick, progress)
        for _ in self.steps():
            if bar is not None:
                bar.update(1)
        if bar is not None:
            bar.close()
        return self.result

    def extend(self, ticks: int, faults_at: dict | None = None) -> None:
        """Make the run `ticks` ticks long in all, with the fault switches `faults_at` (of
        ticks not done yet: a switch after the current tick acts from the next one)."""
        res = self.result
        spec = self._loop.env.unwrapped.robot
        ticks = check_ticks(ticks, spec.n_modules)
        if ticks < res.ticks:
            raise ValueError(f"ticks={ticks}: the run is already {res.ticks} ticks long")
        more = check_schedule(faults_at, spec, ticks)
        for t in more:
            if t < self.tick or t in res.faults_at:
                raise ValueError(
                    f"faults_at: tick {t} is done or has its switch already (the run is at "
                    f"tick {self.tick}, its schedule {sorted(res.faults_at)})"
                )
        res = res.extended(ticks)
        res.faults_at = dict(sorted({**res.faults_at, **more}.items()))
        self._loop.res = res
        if self.tick in more:
            self._loop.switch_faults(self.tick)

    def so_far(self) -> TrainResult:
        """A copy of the result cut at the ticks done (the switches made so far)."""
        res, k = self.result, self.tick
        self._loop.finish()
        cut = {name: getattr(res, name)[:k].copy() for name in _ARRAYS}
        return dataclasses.replace(
            res,
            ticks=k,
            cycles=list(res.cycles),
            greedy=list(res.greedy),
            rules_first_seen=dict(res.rules_first_seen),
            faults_at={t: list(f) for t, f in res.faults_at.items() if t < k},
            **cut,
        )


_ARRAYS = ("obs", "actions", "progress_m", "forward_m")


def empty_result(base: MultipedEnv, seed: int, ticks: int, **fields) -> TrainResult:
    """A `TrainResult` of `ticks` ticks on the env `base`, nothing done yet."""
    spec = base.robot
    return TrainResult(
        sim=base.sim_name,
        pattern=spec.pattern,
        seed=int(seed),
        ticks=int(ticks),
        obs=np.zeros((ticks, 2), dtype=np.int64),
        actions=np.zeros((ticks, spec.n_modules), dtype=np.int64),
        progress_m=np.zeros(ticks),
        forward_m=np.zeros(ticks),
        tick_s=spec.tick_s,
        body_length_m=spec.body_length_m,
        **fields,
    )


def check_env(env, spec=None, name: str = "env") -> MultipedEnv:
    """The `MultipedEnv` under `env` (of the robot `spec` if given), or a TypeError."""
    base = getattr(env, "unwrapped", None)
    if not isinstance(base, MultipedEnv):
        raise TypeError(f"{name} must be a multiped environment (make_env), got {env!r}")
    if spec is not None and base.robot != spec:
        raise ValueError(f"{name} robot {base.robot.pattern!r} is not the run's {spec.pattern!r}")
    return base


def check_controller(controller, spec) -> None:
    """A `Controller` and, if it says which (`ForRobot`), one of the env's robot."""
    if not isinstance(controller, Controller):
        for method in ("act", "observe_cycle"):
            if not callable(getattr(controller, method, None)):
                raise TypeError(f"controller {controller!r} has no method {method}()")
    if isinstance(controller, ForRobot):
        pattern, levels = controller.pattern, controller.n_levels
        if (pattern, levels) != (spec.pattern, spec.n_levels):
            raise ValueError(
                f"controller for robot {pattern!r} with {levels} levels cannot drive the env's "
                f"robot {spec.pattern!r} with {spec.n_levels} levels"
            )


def checkpoint_class(controller) -> str:
    """The import path a checkpoint names `controller`'s class by (``module:Class``), or a
    TypeError if it cannot be checkpointed (see `multiped_lite.controller`)."""
    cls = type(controller)
    if not isinstance(controller, Checkpointable):
        raise TypeError(
            f"{cls.__name__} cannot be checkpointed: it needs get_params(), state_dict() and "
            "load_state_dict()"
        )
    if not cls.__module__.startswith(PACKAGE + "."):
        raise TypeError(
            f"{cls.__name__} cannot be checkpointed: it is defined in {cls.__module__}, and a "
            f"checkpoint loads only the {PACKAGE} package's controllers"
        )
    path = class_path(cls)
    try:
        found = controller_class(path)
    except ValueError as e:
        raise TypeError(f"{cls.__name__} cannot be checkpointed: {e}") from None
    if found is not cls:  # (a class shadowed at its path)
        raise TypeError(f"{cls.__name__} cannot be checkpointed: {path} is another class")
    return path


def check_config(
    config, sim: str, robot, options: dict, ticks: int, seed: int
) -> Experiment | None:
    """`config` if it is an `Experiment` of this run (its simulator, robot, ticks, seed and
    the env's reward `options`), None if None; else a TypeError / ValueError naming it."""
    if config is None:
        return None
    from multiped_lite.config import Experiment  # (it loads the learner's options)

    if not isinstance(config, Experiment):
        raise TypeError(
            f"config must be a multiped_lite.config.Experiment, got {type(config).__name__}"
        )
    if config.spec != robot:
        raise ValueError(
            f"config pattern={config.pattern!r} (its RobotSpec) is not the run's robot {robot!r}"
        )
    for name, given, run in (
        ("sim", config.sim, sim),
        ("ticks", config.ticks, ticks),
        ("seed", config.seed, seed),
    ):
        if given != run:
            raise ValueError(f"config {name}={given!r} is not the run's {name} {run!r}")
    for key, value in config.env.options().items():
        if options.get(key) != value:
            raise ValueError(
                f"config env {key}={value!r} is not the env's {key}={options.get(key)!r}"
            )
    return config


def check_schedule(faults_at: dict | None, spec, ticks: int) -> dict[int, list[str]]:
    """A fault schedule ``{tick: faults}`` checked against the robot and the run's length,
    as ``{tick: [fault strings]}`` sorted by tick (a bad entry raises ValueError)."""
    if faults_at is None:
        return {}
    if not isinstance(faults_at, dict):
        raise ValueError(f"faults_at must be a dict {{tick: faults}}, got {faults_at!r}")
    out = {}
    for t, faults in faults_at.items():
        if isinstance(t, str) and t.strip().isdigit():
            t = int(t)  # from JSON
        if isinstance(t, bool) or not isinstance(t, int | np.integer):
            raise ValueError(f"faults_at: tick {t!r} must be an integer")
        if not 0 <= t < ticks:
            raise ValueError(
                f"faults_at: tick {t} is outside the run (0..{ticks - 1} for {ticks} ticks)"
            )
        out[int(t)] = [str(f) for f in check_faults(faults, spec)]
    return dict(sorted(out.items()))


class _Loop:
    """The state of a training run between ticks (what a checkpoint saves)."""

    def __init__(self, env, controller, res, eval_every, eval_env, ckpt_path, ckpt_every):
        self.env, self.controller, self.res = env, controller, res
        self.eval_every = int(eval_every or 0)
        self.greedy_fn = controller.greedy_action if isinstance(controller, Greedy) else None
        self.observe_step = (
            controller.observe_step if isinstance(controller, StepObserver) else None
        )
        if self.eval_every and self.greedy_fn is not None and eval_env is None:
            eval_env = env.unwrapped.twin()
        self.eval_env = eval_env
        self.ckpt_path, self.ckpt_every = ckpt_path, ckpt_every
        self.obs = None  # the input before the next tick

    def switch_faults(self, tick: int) -> None:
        """Apply the schedule's change after `tick` to the training and evaluation robots."""
        faults = self.res.faults_at.get(tick)
        if faults is None:
            return
        self.env.unwrapped.set_faults(faults)
        if self.eval_env is not None:
            self.eval_env.unwrapped.set_faults(faults, persist=True)  # it resets per measure

    def sync_eval_faults(self, tick: int) -> None:
        """Give the evaluation robot the faults in force after `tick` (on resume)."""
        if self.eval_env is None:
            return
        past = [t for t in self.res.faults_at if t <= tick]
        if past:
            self.eval_env.unwrapped.set_faults(self.res.faults_at[max(past)], persist=True)

    def step(self, t: int) -> None:
        """Tick `t` from the input ``self.obs``: decide, move, learn, measure, switch faults,
        checkpoint."""
        controller, res, obs = self.controller, self.res, self.obs
        c0 = time.perf_counter()
        a = controller.act(obs, t)
        c1 = time.perf_counter()
        res.obs[t - 1] = obs
        res.actions[t - 1] = a
        obs, r, _, _, info = self.env.step(a)
        c2 = time.perf_counter()
        if self.observe_step is not None:
            self.observe_step(obs, r, info)
        if info["cycle"] is not None:
            res.cycles.append(info["cycle"])
            controller.observe_cycle(**info["cycle"])
        c3 = time.perf_counter()
        res.controller_s += (c1 - c0) + (c3 - c2)
        res.sim_s += c2 - c1
        res.progress_m[t - 1] = r
        res.forward_m[t - 1] = info["forward_m"]
        self.obs = obs
        if self.greedy_fn is not None and self.eval_every:
            if t % self.eval_every == 0 or t == res.ticks:
                res.greedy.append((t, evaluate(self.eval_env, self.greedy_fn).bl_per_s))
        if res.faults_at:
            self.switch_faults(t)
        if self.ckpt_every and t % self.ckpt_every == 0 and t < res.ticks:
            save_checkpoint(self.ckpt_path, self, t)

    def finish(self) -> None:
        """Record when the controller's rules were first accepted (so far)."""
        ctl = self.controller
        self.res.rules_first_seen = dict(ctl.first_seen_) if isinstance(ctl, RuleLearner) else {}

    def run(self, obs, start: int, progress: bool | None) -> TrainResult:
        """Ticks `start`..`res.ticks` from input `obs` (a resumed run); the input after the
        last tick is kept in ``self.obs``."""
        self.obs = obs
        bar = _progress_bar(self.res.ticks - start + 1, progress)
        for t in range(start, self.res.ticks + 1):
            self.step(t)
            if bar is not None:
                bar.update(1)
        if bar is not None:
            bar.close()
        self.finish()
        return self.res


def _plain(value):
    """numpy scalars (a parameter given as np.int64 / np.float32) as their Python value."""
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"{type(value).__name__} {value!r} cannot be written to a checkpoint")


def save_checkpoint(path: str | os.PathLike, loop: _Loop, tick: int) -> Path:
    """Write the state of a training loop after `tick` ticks (atomically: a killed or
    failing write leaves the previous checkpoint as it was). The file's layout and its
    reader: `multiped_lite.checkpoint`."""
    ctl = loop.controller
    name = checkpoint_class(ctl)
    res, base = loop.res, loop.env.unwrapped
    state, arrays = ctl.state_dict()
    header = {
        "kind": CHECKPOINT_KIND,
        "version": CHECKPOINT_VERSION,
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
        "config": None if res.config is None else res.config.to_dict(),
        "cycles": res.cycles,
        "greedy": res.greedy,
        "controller_s": res.controller_s,
        "sim_s": res.sim_s,
    }
    try:
        text = json.dumps(header, allow_nan=False, default=_plain)
    except (ValueError, TypeError) as e:  # a NaN/infinity or an object: not readable back
        raise ValueError(f"{path}: cannot checkpoint tick {tick}: {e}") from None
    data = {
        "header": np.array(text),
        "obs": res.obs[:tick],
        "actions": res.actions[:tick],
        "progress_m": res.progress_m[:tick],
        "forward_m": res.forward_m[:tick],
    }
    for k, v in arrays.items():
        data[f"ctl.{k}"] = np.asarray(v)
    path = Path(path)
    with contextlib.suppress(OSError):  # the temporary of versions before atomic_write
        path.with_name(path.name + ".tmp").unlink()
    with atomic_write(path, "wb") as f:
        np.savez(f, **data)
    return path


def _progress_bar(total: int, progress: bool | None):
    """A tqdm bar (notebook-aware) when asked, or by default on long runs in a terminal."""
    import sys

    if progress is None:
        progress = total >= 2000 and sys.stderr.isatty()
    if not progress:
        return None
    from tqdm.auto import tqdm

    return tqdm(total=total, unit="tick", leave=False)
