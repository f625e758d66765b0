"""Synthetic experience for teaching and testing SPI: pure noise and planted rules.

Each tick every neuron gets the same random inputs and picks a uniformly random output
level; consecutive ticks are grouped into cycles of random length, and every record of a
cycle gets the cycle's reward (as in the robot: one reward for all neurons and ticks).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from .experience import Experience

__all__ = ["random_experience", "planted_experience", "planted_contribution"]

Contribution = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]


def random_experience(
    n_ticks: int,
    n_neurons: int = 6,
    n_levels: int = 3,
    input_sizes: Sequence[int] = (3, 3),
    cycle_length: tuple[int, int] = (1, 4),
    contribution: Contribution | None = None,
    noise: float = 1.0,
    skewed: bool = False,
    coordinated: str | None = None,
    random_state: int | None = None,
) -> Experience:
    """Random-behaviour experience with shared cycle rewards.

    ``contribution(neuron, inputs, level)`` (vectorized over the records of one tick) gives
    each record's additive share; a tick's reward is the mean share of its neurons, a cycle's
    reward the mean over its ticks plus noise (normal, or exponential when ``skewed``).
    None = pure noise. ``coordinated="SLSLSL"`` (a module pattern): modules of one type
    share one random level per tick (as under per-type exploration), which makes the
    records of a tick strongly dependent.
    """
    rng = np.random.default_rng(random_state)
    n_in = len(input_sizes)
    ticks = np.arange(1, n_ticks + 1)
    tick_inputs = np.stack([rng.integers(0, s, n_ticks) for s in input_sizes], axis=1)
    levels = rng.integers(0, n_levels, (n_ticks, n_neurons))
    if coordinated is not None:
        types = sorted(set(coordinated))
        codes = np.array([types.index(c) for c in coordinated])
        levels = levels[:, codes]  # the first len(types) columns are the type draws
    neuron = np.tile(np.arange(n_neurons), n_ticks)
    inputs = np.repeat(tick_inputs, n_neurons, axis=0)
    flat_levels = levels.reshape(-1)
    exp = Experience(n_inputs=n_in, capacity=n_ticks * n_neurons)
    exp.append(np.repeat(ticks, n_neurons), neuron, inputs, flat_levels)
    if contribution is None:
        tick_r = np.zeros(n_ticks)
    else:
        share = contribution(neuron, inputs, flat_levels)
        tick_r = share.reshape(n_ticks, n_neurons).mean(axis=1)
    t = 1
    lo, hi = cycle_length
    while t <= n_ticks:
        length = int(rng.integers(lo, hi + 1))
        last = min(n_ticks, t + length - 1)
        eps = rng.exponential(noise) - noise if skewed else rng.normal(0.0, noise)
        exp.assign_reward(t, last, float(tick_r[t - 1 : last].mean() + eps))
        t = last + 1
    return exp


def planted_contribution(
    pattern: str = "SLSLSL",
    general: float = 1.0,
    extra: float = 1.0,
    module: int = 4,
) -> Contribution:
    """The planted task: a two-phase sweep of the L modules, 2 output levels.

    In phase ``input_1 = 0`` sweeping *back* earns ``+general`` and *forward* ``-general``;
    in phase 1 the reverse. Module ``module`` (1-based, an L module) is the exception: its
    sweep counts ``general + extra`` (a stronger motor). S modules do not matter. Every
    phase has mean reward 0 under random behaviour, so phase alone predicts nothing.

    Expected rules: ``∀i (input_1(i)=0, output(i)=back → r)`` and ``∀i (input_1(i)=1,
    output(i)=forward → r)`` (general), each refined by ``i=module`` (specific), nothing
    else: module ``module`` differs from its siblings only inside those phases.
    """
    is_l = np.array([c == "L" for c in pattern])
    if not is_l[module - 1]:
        raise ValueError("the exception module must be an L module")

    def contribution(neuron, inputs, level):
        sign = np.where(inputs[:, 0] == 0, 1.0, -1.0) * np.where(level == 1, 1.0, -1.0)
        amp = np.where(neuron == module - 1, general + extra, general)
        return np.where(is_l[neuron], sign * amp, 0.0)

    return contribution


def planted_experience(
    n_ticks: int = 1500,
    pattern: str = "SLSLSL",
    noise: float = 0.1,
    random_state: int | None = None,
    **kwargs,
) -> Experience:
    """Experience from :func:`planted_contribution` (2 levels, inputs (2, 2)) with shared
    cycle rewards; use it with ``Vocabulary(pattern, n_levels=2, input_sizes=(2, 2))``."""
    return random_experience(
        n_ticks,
        n_neurons=len(pattern),
        n_levels=2,
        input_sizes=(2, 2),
        contribution=planted_contribution(pattern, **kwargs),
        noise=noise,
        random_state=random_state,
    )
