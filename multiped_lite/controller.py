"""The controller interface: what `train`, checkpoints and the baselines rely on.

A controller drives the robot online. :class:`Controller` is what every one has; the other
protocols are optional parts that `train` uses when a controller has them:

* :class:`Controller`: ``act(obs, tick)`` decides one tick (one level per module);
  ``observe_cycle(first_tick, last_tick, r, **info)`` hears a closed step cycle.
* :class:`StepObserver`: ``observe_step(obs, reward, info)`` after every tick (the dense
  progress, the measured levels).
* :class:`Greedy`: ``greedy_action(obs)``, the policy without exploration (what `train`
  measures every ``eval_every`` ticks). ``greedy_action = None`` says "none".
* :class:`ForRobot`: ``pattern`` and ``n_levels``, the robot it was built for.
* :class:`RuleLearner`: ``first_seen_``, the tick each rule was first accepted.
* :class:`Checkpointable`: ``get_params()`` (JSON-able; ``type(c)(**c.get_params())`` is
  a fresh twin), ``state_dict() -> (state, arrays)`` and ``load_state_dict(state, arrays)``.

A checkpoint names a controller's class by its import path ``"module:Class"``
(:func:`class_path`); :func:`controller_class` loads it back only from the package's own
modules, and only a class that is :class:`Checkpointable` (no pickle, no foreign code).

>>> from multiped_lite.baselines.qlearning import QLearning
>>> q = QLearning("SL", random_state=0)
>>> isinstance(q, Controller), isinstance(q, Greedy), isinstance(q, Checkpointable)
(True, True, True)
>>> class_path(QLearning)
'multiped_lite.baselines.qlearning:QLearning'
>>> controller_class("multiped_lite.baselines.qlearning:QLearning") is QLearning
True
>>> controller_class("os:system")
Traceback (most recent call last):
...
ValueError: class='os:system' is not in the multiped_lite package: only its controllers load
"""

from __future__ import annotations

import importlib
import re
import sys
from typing import Any, Protocol, runtime_checkable

import numpy as np

PACKAGE = "multiped_lite"
_PATH = re.compile(r"[A-Za-z_][\w.]*:[A-Za-z_]\w*")

__all__ = [
    "Checkpointable",
    "Controller",
    "ForRobot",
    "Greedy",
    "RuleLearner",
    "StepObserver",
    "class_path",
    "controller_class",
]


@runtime_checkable
class Controller(Protocol):
    """Drives the robot online: one decision per tick, told when a step cycle closes."""

    def act(self, obs: np.ndarray, tick: int) -> np.ndarray:
        """The levels of every module for tick `tick` (1-based), given the input `obs`."""

    def observe_cycle(self, first_tick: int, last_tick: int, r: float, **info: Any) -> None:
        """The step cycle of ticks first..last closed with reward `r` (the env's cycle)."""


@runtime_checkable
class StepObserver(Protocol):
    """Hears every tick: the input after it, its dense reward and the env's info."""

    def observe_step(self, obs: np.ndarray, reward: float, info: dict) -> None: ...


@runtime_checkable
class Greedy(Protocol):
    """Has a greedy policy (no exploration, no learning)."""

    def greedy_action(self, obs: np.ndarray) -> np.ndarray: ...


@runtime_checkable
class ForRobot(Protocol):
    """Says which robot it drives."""

    pattern: str
    n_levels: int


@runtime_checkable
class RuleLearner(Protocol):
    """Learns rules: the rule set it decides by now, and the tick when each rule was first
    accepted, by the rule's text."""

    rules_: Any
    first_seen_: dict[str, int]


@runtime_checkable
class Checkpointable(Controller, Protocol):
    """A controller whose parameters and state a checkpoint saves and restores bitwise."""

    def get_params(self) -> dict:
        """The constructor's keywords (JSON-able)."""

    def state_dict(self) -> tuple[dict, dict[str, np.ndarray]]:
        """(JSON-able state, named arrays) from which `load_state_dict` continues."""

    def load_state_dict(self, state: dict, arrays: dict[str, np.ndarray]) -> None:
        """Restore a `state_dict` into a controller built with the same parameters."""


def class_path(cls: type) -> str:
    """``"module:Class"`` for `cls`, through the shortest package that exports it (e.g.
    ``multiped_lite.logic:LogicNetwork``: the path survives moves inside a package)."""
    name, module = cls.__qualname__, cls.__module__
    parts = module.split(".")
    for k in range(1, len(parts) + 1):
        mod = sys.modules.get(".".join(parts[:k]))
        if mod is not None and getattr(mod, name, None) is cls:
            return f"{'.'.join(parts[:k])}:{name}"
    return f"{module}:{name}"


def controller_class(path: Any) -> type:
    """The checkpointable controller class at ``"module:Class"``, imported only from the
    package's own modules; anything else is a ValueError naming `path`."""
    if not isinstance(path, str) or not _PATH.fullmatch(path):
        raise ValueError(f"class={path!r} is not a controller class of the form module:Class")
    module, name = path.split(":")
    if module != PACKAGE and not module.startswith(PACKAGE + "."):
        raise ValueError(
            f"class={path!r} is not in the {PACKAGE} package: only its controllers load"
        )
    try:
        cls = getattr(importlib.import_module(module), name, None)
    except ImportError as exc:
        raise ValueError(f"class={path!r}: no module {module} ({exc})") from None
    if not isinstance(cls, type) or not cls.__module__.startswith(PACKAGE + "."):
        raise ValueError(f"class={path!r}: {module} has no controller class {name}")
    if not issubclass(cls, Checkpointable):
        raise ValueError(f"class={path!r} is not a checkpointable controller")
    return cls
