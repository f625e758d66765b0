"""Shared test helpers."""

import numpy as np
import pytest


def _drive(net, env, obs, ticks):
    """Run `net` online on a toy `env` from input `obs` over `ticks`: (actions, last input)."""
    acts = []
    for t in ticks:
        a = net.act(obs, t)
        acts.append(a)
        obs, _, _, _, info = env.step(a)
        if info["cycle"]:
            net.observe_cycle(**info["cycle"])
    return np.array(acts), obs


@pytest.fixture
def drive():
    """:func:`_drive`, the online loop continued from a given input and tick range."""
    return _drive
