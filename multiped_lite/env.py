"""The gymnasium environment: the paper's inputs, outputs and step-cycle reward.

``make_env("bullet" | "lite", spec=RobotSpec(...), **options)`` returns a `MultipedEnv`.
Its reward options default to the paper's (``cycle_rule="start"``,
``reward_divisor="paper"``); the kit's runs (`reproduce`, `adapt`, the `KIT` preset) use
``make_env(sim, **KIT.env.options())``: one period of module 1 per cycle, reward S / ticks
(`multiped_lite.config`, docs/learner.md).

* **action** (`MultiDiscrete`): one output level per module, 0 .. n_levels-1.
* **observation** (`MultiDiscrete([n_levels, n_levels])`): the neurons' shared input, the
  state of module 1's limbs as in the paper: ``[level_now, level_prev]``, module 1's
  *measured* limb angle quantized to the nearest level after this tick and after the
  previous one. The pair makes the phase of a cycle observable: holding a level and
  arriving at it look different. After reset both are the rest level 0.
* **reward** returned by `step`: the dense forward progress of this tick (metres along the
  initial heading), for standard RL baselines. The paper's reward is in
  ``info["cycle"]``: ``None``, or the cycle that this tick closed
  (``first_tick``, ``last_tick``, ``ticks``, ``distance_m``, ``r``, ``empty``, ``capped``);
  every tick from first to last gets ``r`` (see `multiped_lite.reward`).
* ``info`` also has ``tick``, ``forward_m`` (displacement since reset along the initial
  heading), ``yaw_deg`` (heading change since reset), ``progress_m``, ``levels``
  (every module's measured level) and ``faults`` (the active faults, as strings).

**Faults** (`multiped_lite.faults`): ``make_env(..., faults=["reverse:4"])`` builds a
faulty robot (kept in ``options["faults"]`` as strings, so a checkpoint rebuilds it);
``env.unwrapped.set_faults([...])`` switches faults during a run, from the next tick on.
`reset` restores the constructor's faults, so an env is a pure function of its options,
the seed, the actions and the fault switches made since reset (``persist=True`` makes a
switch the robot's faults at reset too, and updates ``options``). The observation stays
the measured angle quantized by the *nominal* level table: a reversed module 1 shows in
the input, as it would on a real robot.

Bad options are refused at construction (``render_size`` too, not at the first render;
``gui=True`` without a display, which would end the process), a bad seed at `reset`; a
closed env raises a RuntimeError on `reset`, `step`, `render`. The constructor resets the
robot (seed None, which is the same world as any seed: both models are deterministic), so
`step` may come before the first `reset`. ``env.unwrapped.twin(**changes)`` makes a new env
of the same settings (e.g. a second robot to measure on).
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from multiped_lite.faults import Fault, FaultsLike, check_faults
from multiped_lite.limits import check_choice, check_int, check_seed
from multiped_lite.reward import StepCycleReward
from multiped_lite.robot import RobotSpec
from multiped_lite.sim.base import Simulator, check_image_size

SIMULATORS = ("lite", "bullet")


def check_simulator(name: Any) -> str:
    """`name` if it names a simulator, else a ValueError listing them."""
    return check_choice(name, "simulator", SIMULATORS)


def make_simulator(name: str, spec: RobotSpec, **options: Any) -> Simulator:
    """Build a physics backend by name: ``"bullet"`` (3D reference) or ``"lite"`` (2.5D)."""
    check_simulator(name)
    if name == "bullet":
        from multiped_lite.sim.bullet import BulletSimulator

        return BulletSimulator(spec, **options)
    from multiped_lite.sim.lite import LiteSimulator

    return LiteSimulator(spec, **options)


class MultipedEnv(gym.Env):
    """The multiped robot as a gymnasium environment (see the module docstring)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self,
        sim: str = "lite",
        spec: RobotSpec | None = None,
        *,
        render_mode: str | None = None,
        render_size: tuple[int, int] = (320, 240),
        max_ticks: int | None = None,
        max_cycle_ticks: int = 12,
        cycle_rule: str = "start",
        reward_divisor: str = "paper",
        capped_reward: str = "formula",
        gui: bool = False,
        faults: FaultsLike = None,
    ) -> None:
        if spec is None:
            spec = RobotSpec()
        if not isinstance(spec, RobotSpec):
            raise ValueError(f"spec must be a RobotSpec, got {type(spec).__name__}")
        check_simulator(sim)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode={render_mode!r}: use None or 'rgb_array'")
        max_ticks = check_int(max_ticks, "max_ticks", 1, none_ok=True)
        if not isinstance(gui, bool | np.bool_):
            raise TypeError(f"gui={gui!r} must be True or False")
        if gui and sim != "bullet":
            raise ValueError(f"gui=True needs sim='bullet': the {sim!r} model has no window")
        reset_faults = check_faults(faults, spec)
        self.robot = spec
        self._level_angles = spec.level_angle_table()  # (modules, levels), for quantizing
        self.sim_name = sim
        self.render_mode = render_mode
        self.render_size = check_image_size(render_size)
        self.max_ticks = max_ticks
        # the options that change the dynamics or the reward (a checkpoint rebuilds from them)
        self.options = {
            "max_ticks": max_ticks,
            "max_cycle_ticks": max_cycle_ticks,
            "cycle_rule": cycle_rule,
            "reward_divisor": reward_divisor,
            "capped_reward": capped_reward,
            "faults": [str(f) for f in reset_faults],
        }
        self._reset_faults = reset_faults
        self.cycles = StepCycleReward(
            start_level=0,
            max_cycle_ticks=max_cycle_ticks,
            cycle_rule=cycle_rule,
            divisor=reward_divisor,
            capped_reward=capped_reward,
        )
        n, k = spec.n_modules, spec.n_levels
        self.action_space = spaces.MultiDiscrete(np.full(n, k, dtype=np.int64))
        self.observation_space = spaces.MultiDiscrete(np.array([k, k], dtype=np.int64))
        self.metadata = {**self.metadata, "render_fps": 1.0 / spec.tick_s}
        options = {"gui": True} if gui else {}
        self.sim = make_simulator(sim, spec, **options)
        if reset_faults:
            self.sim.set_faults(reset_faults)
            self.sim.reset()
        self._start()

    # --- gymnasium API -------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict]:
        self.sim.check_open()
        if seed is not None:
            seed = check_seed(seed)
        super().reset(seed=seed)
        if options:
            raise ValueError(f"reset() takes no options, got {sorted(options)}")
        if self.sim.faults != self._reset_faults:
            self.sim.set_faults(self._reset_faults)
        self.sim.reset(seed)
        self._start()
        return self._obs(), self._info(progress=0.0, cycle=None)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict]:
        self.sim.check_open()
        levels = self._check_action(action)
        self.sim.step(levels)
        self.tick += 1
        self._levels = self._measure_levels()
        self._prev_level, self._level = self._level, int(self._levels[0])
        fwd_before = self._forward
        self._forward, self._yaw = self._pose()
        progress = self._forward - fwd_before
        cycle = self.cycles.update(self.tick, self._level, self._forward)
        truncated = self.max_ticks is not None and self.tick >= self.max_ticks
        return self._obs(), float(progress), False, truncated, self._info(progress, cycle)

    def render(self) -> np.ndarray | None:
        self.sim.check_open()
        if self.render_mode != "rgb_array":
            return None
        return self.sim.render(*self.render_size)

    def close(self) -> None:
        self.sim.close()

    def twin(self, **changes: Any) -> MultipedEnv:
        """A new env of this one's settings — simulator, robot, reward and dynamics options,
        render mode and size — with `changes` (constructor keywords) replaced, e.g.
        ``env.twin(faults=[])``. It has the faults this env resets to (``options["faults"]``),
        not a switch made since reset, and no GUI window unless ``gui=True`` is a change."""
        settings = {
            "sim": self.sim_name,
            "spec": self.robot,
            "render_mode": self.render_mode,
            "render_size": self.render_size,
            **self.options,
        }
        unknown = sorted(set(changes) - set(settings) - {"gui"})
        if unknown:
            raise TypeError(
                f"twin() got unknown settings {unknown}: it takes {sorted([*settings, 'gui'])}"
            )
        settings.update(changes)
        return MultipedEnv(settings.pop("sim"), **settings)

    # --- faults --------------------------------------------------------------------
    @property
    def faults(self) -> tuple[Fault, ...]:
        """The faults acting now."""
        return self.sim.faults

    def set_faults(self, faults: FaultsLike, *, persist: bool = False) -> None:
        """Switch the robot's faults (``[]``: healthy); the next `step` runs with them.

        Until the next `reset`, which restores ``options["faults"]`` — unless `persist`,
        which makes these the robot's faults at reset too (and updates ``options``).
        """
        self.sim.check_open()
        faults = check_faults(faults, self.robot)
        self.sim.set_faults(faults)
        if persist:
            self._reset_faults = faults
            self.options["faults"] = [str(f) for f in faults]

    # --- internals -----------------------------------------------------------------
    def _start(self) -> None:
        pose = self.sim.body_pose()
        self._origin = (pose.x, pose.y, pose.yaw)
        self.tick = 0
        self._levels = self._measure_levels()
        self._level = self._prev_level = int(self._levels[0])
        self._forward, self._yaw = 0.0, 0.0
        self.cycles.reset(self._level, 0.0)

    def _measure_levels(self) -> np.ndarray:
        angles = np.asarray(self.sim.limb_angles())
        return np.abs(self._level_angles - angles[:, None]).argmin(axis=1).astype(np.int64)

    def _pose(self) -> tuple[float, float]:
        p = self.sim.body_pose()
        x0, y0, yaw0 = self._origin
        forward = (p.x - x0) * math.cos(yaw0) + (p.y - y0) * math.sin(yaw0)
        dyaw = (p.yaw - yaw0 + math.pi) % (2 * math.pi) - math.pi
        return float(forward), float(math.degrees(dyaw))

    def _obs(self) -> np.ndarray:
        return np.array([self._level, self._prev_level], dtype=np.int64)

    def _info(self, progress: float, cycle: dict | None) -> dict:
        return {
            "tick": self.tick,
            "forward_m": self._forward,
            "yaw_deg": self._yaw,
            "progress_m": float(progress),
            "levels": self._levels.copy(),
            "cycle": cycle,
            "faults": [str(f) for f in self.sim.faults],
        }

    def _check_action(self, action: Any) -> np.ndarray:
        n, k = self.robot.n_modules, self.robot.n_levels
        a = np.asarray(action)
        if a.dtype == object or not (np.issubdtype(a.dtype, np.integer) and a.dtype != np.bool_):
            raise ValueError(
                f"action must be integers (one level index per module), got dtype {a.dtype}: "
                f"{action!r}"
            )
        if a.shape != (n,):
            raise ValueError(
                f"action must have shape ({n},), one level per module, got shape {a.shape}"
            )
        if a.min() < 0 or a.max() >= k:
            raise ValueError(f"action {a.tolist()} has a level outside 0..{k - 1}")
        return a.astype(np.int64)


def make_env(sim: str = "lite", spec: RobotSpec | None = None, **options: Any) -> MultipedEnv:
    """The multiped environment on simulator `sim` ("lite" or "bullet"); the reward options
    default to the paper's, the kit's are ``**KIT.env.options()`` (`multiped_lite.config`).

    >>> env = make_env("bullet")
    >>> obs, info = env.reset(seed=0)
    >>> obs.tolist(), info["tick"]
    ([0, 0], 0)
    """
    return MultipedEnv(sim, spec, **options)
