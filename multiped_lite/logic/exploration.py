"""Exploration: how the network tries outputs its rules do not choose (DESIGN.md §3).

Three strategies, one per ``ExplorationConfig.scheme``; each has a decision step (every
tick, :meth:`Exploration.decide`), a cycle step (when a step cycle closes,
:meth:`Exploration.cycle_closed`) and its own state for checkpoints:

- :class:`PerNeuron` (``"neuron"``, the paper): every neuron draws on its own
  (:meth:`~.neuron.LogicNeuron.act`);
- :class:`PerType` (``"type"``): one draw and one explored level per exploration group — a
  module type, or a module kept apart from its type — shared by its modules;
- :class:`GaitVariants` (``"gait"``, the kit): as ``"type"``, plus whole-gait variants: at
  a cycle start, with probability ``gait_prob``, one group's output (``variant_scope``:
  or one module's) in one phase of the last cycle is switched to a non-greedy level and
  held for ``gait_hold`` cycles.

All draw from the network's generator, in a fixed order (a run is reproducible bitwise).
"""

from __future__ import annotations

from multiped_lite.limits import check_int

from .neuron import Decision, LogicNeuron
from .options import ExplorationConfig, removed_option
from .predicates import Vocabulary
from .state import ints, rows

__all__ = [
    "Exploration",
    "PerNeuron",
    "PerType",
    "GaitVariants",
    "STRATEGIES",
    "make_exploration",
    "check_removed_state",
]

MAX_OPEN_TICKS = 10_000
"""Ticks of open cycles remembered (cycles never closed: memory stays bounded)."""


class Exploration:
    """What every strategy has; ``groups`` are the exploration groups of the neurons (their
    types, or ``"module j"`` for a module kept apart), ``rng`` the network's generator."""

    def __init__(self, config: ExplorationConfig, vocabulary: Vocabulary) -> None:
        self.config = config
        self.vocabulary = vocabulary

    variant: dict | None = None  # a held gait variant (only GaitVariants has them)

    def decide(self, x, neurons: list[LogicNeuron], groups: list[str], rng) -> list[Decision]:
        """Every neuron's decision for the inputs ``x`` (a tuple)."""
        raise NotImplementedError

    def record(self, tick: int, x: tuple[int, ...]) -> None:
        """The inputs of a tick were acted on (a cycle step may need them)."""

    def cycle_closed(self, first: int, last: int, neurons, groups, rng) -> None:
        """A step cycle of ticks ``first..last`` closed (the rules are refitted already)."""

    def drop_variant(self) -> None:
        """Forget a held variant (the robot changed: it was measured on another one)."""

    def state(self) -> dict:
        """The JSON-able state (fields of the network's state)."""
        return {"variant": None, "tick_obs": []}

    def load_state(self, state: dict) -> None:
        """Restore :meth:`state` (every field checked first)."""
        if state.get("variant") is not None:
            raise ValueError(
                f"state variant={state['variant']!r}: a held gait variant, but the "
                f"exploration is {self.config.scheme!r}"
            )


class PerNeuron(Exploration):
    """``exploration="neuron"`` (the paper): every neuron explores on its own draw."""

    def decide(self, x, neurons: list[LogicNeuron], groups: list[str], rng) -> list[Decision]:
        """Two uniforms per neuron (explore?, which level)."""
        u = rng.random(2 * len(neurons)).tolist()
        return [n.act(x, (u[2 * k], u[2 * k + 1])) for k, n in enumerate(neurons)]


class PerType(Exploration):
    """``exploration="type"``: the modules of one exploration group share one draw."""

    def decide(self, x, neurons: list[LogicNeuron], groups: list[str], rng) -> list[Decision]:
        """Two uniforms per group (groups in order of first appearance), shared by its
        modules."""
        order = list(dict.fromkeys(groups))
        u = rng.random(2 * len(order)).tolist()
        draw = {g: (u[2 * k], u[2 * k + 1]) for k, g in enumerate(order)}
        return [n.act(x, draw[groups[n.index]]) for n in neurons]


class GaitVariants(PerType):
    """``exploration="gait"`` (the kit): per group, plus held whole-gait variants.

    ``variant``: None or ``{"type": group label, "members": neurons, "phase": inputs,
    "level": level, "cycles_left": n}``; ``tick_obs``: the inputs of the ticks of open cycles
    (the phases a new variant may change).
    """

    def __init__(self, config: ExplorationConfig, vocabulary: Vocabulary) -> None:
        super().__init__(config, vocabulary)
        self.variant = None
        self.tick_obs: dict[int, tuple[int, ...]] = {}

    def decide(self, x, neurons: list[LogicNeuron], groups: list[str], rng) -> list[Decision]:
        """As :class:`PerType`; the members of a held variant send its level in its phase."""
        out = super().decide(x, neurons, groups, rng)
        v = self.variant
        if v is None or v["phase"] != x:
            return out
        members = v["members"]
        return [
            neurons[d.neuron].send(x, v["level"], "gait variant") if d.neuron in members else d
            for d in out
        ]

    def record(self, tick: int, x: tuple[int, ...]) -> None:
        self.tick_obs[tick] = x
        if len(self.tick_obs) > MAX_OPEN_TICKS:  # cycles never closed
            for t in sorted(self.tick_obs)[: MAX_OPEN_TICKS // 2]:
                del self.tick_obs[t]

    def cycle_closed(self, first: int, last: int, neurons, groups, rng) -> None:
        """Count the held variant down, or start a new one in a phase of the closed cycle."""
        span = range(first, last + 1)
        phases = list(dict.fromkeys(self.tick_obs[t] for t in span if t in self.tick_obs))
        for t in [t for t in self.tick_obs if t <= last]:
            del self.tick_obs[t]
        v = self.variant
        if v is not None:
            v["cycles_left"] -= 1
            if v["cycles_left"] <= 0:
                self.variant = None
            return
        if not phases or rng.random() >= self.config.gait_prob:
            return
        label, members = self._players(groups, rng)
        phase = phases[int(rng.integers(len(phases)))]
        greedy = neurons[members[0]].greedy(phase).level
        others = [lv for lv in range(self.vocabulary.n_levels) if lv != greedy]
        level = others[int(rng.integers(len(others)))]
        self.variant = {
            "type": label,
            "members": list(members),
            "phase": tuple(phase),
            "level": int(level),
            "cycles_left": self.config.gait_hold,
        }

    def _players(self, groups: list[str], rng) -> tuple[str, list[int]]:
        """Who plays the next variant: one exploration group or, with ``variant_scope``
        "module" (or "both", half of the time), one module alone."""
        scope = self.config.variant_scope
        if scope == "both":
            scope = "type" if rng.random() < 0.5 else "module"
        if scope == "module":
            j = int(rng.integers(len(groups)))
            return f"module {j + 1}", [j]
        labels = list(dict.fromkeys(groups))
        g = labels[int(rng.integers(len(labels)))]
        return g, [i for i, h in enumerate(groups) if h == g]

    def drop_variant(self) -> None:
        self.variant = None

    def state(self) -> dict:
        v = self.variant
        return {
            "variant": None
            if v is None
            else {**v, "members": list(v["members"]), "phase": list(v["phase"])},
            "tick_obs": [[t, list(x)] for t, x in self.tick_obs.items()],
        }

    def load_state(self, state: dict) -> None:
        voc = self.vocabulary
        v = _checked_variant(state.get("variant"), voc.n_neurons, voc.n_levels, voc.n_inputs)
        tick_obs = _checked_ticks(state.get("tick_obs", []), "tick_obs", voc.n_inputs)
        self.variant = None if v is None else {**v, "phase": tuple(v["phase"])}
        self.tick_obs = {int(t): tuple(x) for t, x in tick_obs}


STRATEGIES = {"neuron": PerNeuron, "type": PerType, "gait": GaitVariants}
"""Exploration scheme -> strategy class."""


def make_exploration(config: ExplorationConfig, vocabulary: Vocabulary) -> Exploration:
    """The strategy of ``config.scheme``."""
    return STRATEGIES[config.scheme](config, vocabulary)


def _checked_ticks(x, name: str, width: int | None) -> list:
    """A saved ``[[tick, values], ...]`` list."""
    if not isinstance(x, list) or not all(isinstance(r, list) and len(r) == 2 for r in x):
        raise TypeError(f"state {name} must be a list of [tick, values]")
    for t, values in x:
        check_int(t, f"state {name} tick", 0)
        ints(values, name, width, 0)
    return x


def _checked_variant(v, n: int, L: int, n_inputs: int) -> dict | None:
    """A held gait variant of a saved state (None or a phase variant)."""
    if v is None:
        return None
    if not isinstance(v, dict) or not isinstance(v.get("type"), str):
        raise TypeError(f"state variant={v!r} must be a mapping with a 'type'")
    ints(v.get("members"), "variant members", None, 0, n - 1)
    ints(v.get("phase"), "variant phase", n_inputs, 0)
    check_int(v.get("level"), "state variant level", 0, L - 1)
    check_int(v.get("cycles_left"), "state variant cycles_left")
    return v


def check_removed_state(state: dict) -> None:
    """States saved before options were removed load while they hold nothing those options
    made (``tick_act``, the levels sent per tick for whole-cycle variants, is ignored)."""
    if _checked_ticks(state.get("tick_var", []), "tick_var", None):
        raise removed_option("variant_credit", "variant", "the state holds variant ticks")
    if rows(state.get("variant_queue", []), "variant_queue"):
        raise removed_option("variant_order", "sweep", "the state holds a variant queue")
    v = state.get("variant")
    if isinstance(v, dict) and "table" in v:
        raise removed_option("gait_mode", "cycle", "the state holds a whole-cycle variant")
