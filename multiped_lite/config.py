"""One configuration of an experiment: frozen dataclasses, plain JSON, two presets.

An :class:`Experiment` says everything a run depends on: the simulator, the robot, the run
length, the seed (once, for the robot and the learner), the environment's reward
(:class:`EnvConfig`), the learner (:class:`~multiped_lite.logic.options.LearnerConfig`)
and the fault schedule. ``multiped_lite.experiments.build(experiment)`` makes the env and
the learner from it; every summary and checkpoint saves it, and
``multiped-lite reproduce --config FILE.json`` runs a saved one again.

The presets: :data:`KIT` (the deviations from the paper that make it learn, DESIGN.md §3)
and :data:`PAPER` (the paper read literally).

>>> KIT.learner.exploration.scheme, PAPER.learner.exploration.scheme
('gait', 'neuron')
>>> e = KIT.replace(seed=3, learner={"alpha": 0.1})
>>> e.seed, e.learner.search.alpha, Experiment.from_dict(e.to_dict()) == e
(3, 0.1, True)
>>> KIT.replace(sim="mujoco")
Traceback (most recent call last):
...
ValueError: unknown sim 'mujoco': use one of lite, bullet
"""

from __future__ import annotations

import dataclasses
import json
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from multiped_lite.limits import MAX_TICKS, check_choice, check_int, check_seed, check_ticks
from multiped_lite.logic.options import (
    ExplorationConfig,
    LearnerConfig,
    SearchConfig,
    SeparationConfig,
    from_dict,
    to_dict,
)
from multiped_lite.reward import CAPPED_REWARDS, CYCLE_RULES, DIVISORS
from multiped_lite.robot import RobotSpec

__all__ = [
    "EnvConfig",
    "Experiment",
    "LearnerConfig",
    "SearchConfig",
    "ExplorationConfig",
    "SeparationConfig",
    "KIT",
    "PAPER",
    "PRESETS",
    "SIMULATORS",
    "config_text",
    "preset",
    "read_config",
    "write_config",
]

SIMULATORS = ("lite", "bullet")
CONFIG_FORMAT = "multiped-lite-experiment"
CONFIG_VERSION = 1


@dataclass(frozen=True)
class EnvConfig:
    """The environment's step cycles and reward (``make_env``'s reward options).

    Its defaults are the paper's reward; the kit's preset changes two of them."""

    cycle_rule: str = "start"
    """When a step cycle closes: ``"start"`` (module 1 back at level 0, the paper),
    ``"return"`` or ``"period"`` (one period of module 1's motion, the kit)."""
    reward_divisor: str = "paper"
    """``"paper"``: r = S / (ticks - 1) as printed; ``"ticks"``: r = S / ticks (the kit)."""
    capped_reward: str = "formula"
    """A cycle cut at ``max_cycle_ticks``: ``"formula"`` (same formula) or ``"zero"``."""
    max_cycle_ticks: int = 12
    """The longest step cycle; a longer one is closed (capped) there (2..)."""

    def __post_init__(self) -> None:
        check_choice(self.cycle_rule, "cycle_rule", CYCLE_RULES)
        check_choice(self.reward_divisor, "reward_divisor", DIVISORS)
        check_choice(self.capped_reward, "capped_reward", CAPPED_REWARDS)
        check_int(self.max_cycle_ticks, "max_cycle_ticks", 2, MAX_TICKS)
        object.__setattr__(self, "max_cycle_ticks", int(self.max_cycle_ticks))

    def options(self) -> dict:
        """As ``make_env`` keywords."""
        return to_dict(self)


@dataclass(frozen=True)
class Experiment:
    """One run: robot, length, seed, reward, learner and faults (see the module doc)."""

    sim: str = "lite"
    """The model: ``"lite"`` (fast 2.5D pymunk) or ``"bullet"`` (3D PyBullet reference)."""
    pattern: str = "SLSLSL"
    """The robot: one letter per module, S (short limb) or L (long limb)."""
    ticks: int = 1500
    """Training ticks (one tick = one command to every module)."""
    seed: int = 0
    """The one seed of the run (the robot's reset and the learner's generator)."""
    variant: str = "kit"
    """A label for summaries: the preset this configuration started from."""
    env: EnvConfig = field(default_factory=lambda: EnvConfig("period", "ticks"))
    """The environment's reward."""
    learner: LearnerConfig = field(
        default_factory=lambda: LearnerConfig(separation=SeparationConfig("mismatch"))
    )
    """The logic network's options."""
    faults: tuple[tuple[int, tuple[str, ...]], ...] = ()
    """The fault schedule: ``((tick, ("reverse:4", ...)), ...)``: after `tick` the robot
    has these faults (tick 0: from the start; ``()`` after a tick: repaired)."""
    eval_every: int = 50
    """Measure the greedy gait every this many ticks (the learning curve; 0: never)."""

    def __post_init__(self) -> None:
        check_choice(self.sim, "sim", SIMULATORS)
        if not isinstance(self.variant, str) or not self.variant:
            raise ValueError(f"variant={self.variant!r} must be a non-empty label")
        spec = self.spec  # (checks the pattern)
        object.__setattr__(self, "ticks", check_ticks(self.ticks, spec.n_modules))
        object.__setattr__(self, "seed", check_seed(self.seed))
        object.__setattr__(self, "eval_every", check_int(self.eval_every, "eval_every", 0))
        for name, cls in (("env", EnvConfig), ("learner", LearnerConfig)):
            if not isinstance(getattr(self, name), cls):
                raise TypeError(f"{name}={getattr(self, name)!r} must be a {cls.__name__}")
        object.__setattr__(self, "faults", _check_faults(self.faults, spec, self.ticks))

    @property
    def spec(self) -> RobotSpec:
        """The robot."""
        return RobotSpec(pattern=self.pattern)

    @property
    def faults_at(self) -> dict[int, list[str]]:
        """The fault schedule as ``train(faults_at=...)`` takes it."""
        return {t: list(f) for t, f in self.faults}

    def replace(self, **changes) -> Experiment:
        """A copy with fields changed; ``env=`` and ``learner=`` may be mappings of the
        fields (flat learner options, e.g. ``learner={"alpha": 0.1}``) to change."""
        if isinstance(changes.get("env"), Mapping):
            changes["env"] = dataclasses.replace(self.env, **changes["env"])
        if isinstance(changes.get("learner"), Mapping):
            changes["learner"] = self.learner.replace(**changes["learner"])
        if "faults" in changes and isinstance(changes["faults"], Mapping):
            changes["faults"] = tuple(changes["faults"].items())
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        """Plain JSON-able data (what summaries and checkpoints save)."""
        out = to_dict(self)
        out["faults"] = {str(t): list(f) for t, f in self.faults}
        return out

    def learner_changes(self) -> dict:
        """The flat learner options that differ from its variant's preset (``{}`` for a
        preset as it is, or when the variant names no preset)."""
        base = PRESETS.get(self.variant)
        if base is None:
            return {}
        ours, theirs = self.learner.options(), base.learner.options()
        return {k: v for k, v in ours.items() if v != theirs[k]}

    @classmethod
    def from_dict(cls, data: Any, where: str = "experiment") -> Experiment:
        """The experiment of :meth:`to_dict` data (missing fields: the defaults); an
        unknown field or a bad value is an error naming it."""
        if isinstance(data, Mapping) and isinstance(data.get("faults"), Mapping):
            data = {**data, "faults": list(data["faults"].items())}
        return from_dict(cls, data, where)


def _check_faults(faults, spec: RobotSpec, ticks: int) -> tuple:
    """The schedule as sorted ``((tick, (fault, ...)), ...)``, each fault checked."""
    from multiped_lite.faults import check_faults

    if isinstance(faults, Mapping):
        faults = tuple(faults.items())
    if not isinstance(faults, tuple | list):
        raise TypeError(f"faults={faults!r} must be pairs (tick, faults)")
    out = {}
    for entry in faults:
        if not isinstance(entry, tuple | list) or len(entry) != 2:
            raise TypeError(f"faults entry {entry!r} must be a pair (tick, faults)")
        t, fs = entry
        if isinstance(t, str) and t.strip().isdigit():
            t = int(t)  # (JSON keys)
        t = check_int(t, "faults tick", 0, ticks - 1)
        if t in out:
            raise ValueError(f"faults: tick {t} is given twice")
        if isinstance(fs, str):
            fs = [fs]
        out[t] = tuple(str(f) for f in check_faults(list(fs), spec))
    return tuple(sorted(out.items()))


KIT = Experiment()
"""The kit: type-specific symbols, exploration per type with held gait variants, a broken
module kept apart, step cycles of one period of module 1 with reward S / ticks."""

PAPER = Experiment(
    variant="paper",
    env=EnvConfig(),
    learner=LearnerConfig(output_symbols="shared", exploration=ExplorationConfig("neuron")),
)
"""The paper read literally (DESIGN.md §3 measured that it does not learn)."""

PRESETS = {"kit": KIT, "paper": PAPER}


def preset(name: str) -> Experiment:
    """The preset called `name` (``"kit"`` or ``"paper"``)."""
    return PRESETS[check_choice(name, "variant", tuple(PRESETS))]


def config_text(experiment: Experiment) -> str:
    """`experiment` as the JSON text of a configuration file."""
    doc = {"format": CONFIG_FORMAT, "version": CONFIG_VERSION, **experiment.to_dict()}
    return json.dumps(doc, indent=2, allow_nan=False) + "\n"


def write_config(path: str | os.PathLike, experiment: Experiment) -> Path:
    """Save `experiment` as a JSON file (atomically) that :func:`read_config` reads."""
    from multiped_lite.files import write_text

    path = Path(path)
    write_text(path, config_text(experiment))
    return path


def read_config(path: str | os.PathLike) -> Experiment:
    """The experiment saved at `path`: a :func:`write_config` file, or a summary written by
    a run (its ``"config"``); a bad file is a FormatError / ValueError naming it."""
    from multiped_lite.logic.formats import FormatError, parse_json

    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise FileNotFoundError(f"no configuration file {path}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise FormatError(f"{path}: not a readable configuration ({exc})") from None
    doc = parse_json(text, f"{path}: not a configuration")
    if isinstance(doc, dict) and "config" in doc and "format" not in doc:
        doc = doc["config"]  # a run's summary
    if not isinstance(doc, dict):
        raise FormatError(f"{path}: a configuration is a JSON object")
    head = {k: doc.pop(k, None) for k in ("format", "version")}
    if head["format"] not in (None, CONFIG_FORMAT) or head["version"] not in (
        None,
        CONFIG_VERSION,
    ):
        raise FormatError(
            f"{path}: format {head['format']!r} version {head['version']!r} is not a "
            f"{CONFIG_FORMAT} version {CONFIG_VERSION} file"
        )
    try:
        return Experiment.from_dict(doc, f"{path}")
    except (TypeError, ValueError) as exc:
        raise FormatError(f"{exc}") from None
