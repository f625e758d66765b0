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


@pytest.fixture(scope="module")
def toy_net():
    """Notebook 05's toy network (exploration per neuron, 400 ticks): module rules decide."""
    from multiped_lite.logic import LogicNetwork, toys

    env = toys.PhaseToy(random_state=0)
    net = LogicNetwork(
        env.pattern,
        env.n_levels,
        input_sizes=env.input_sizes,
        exploration="neuron",
        epsilon=0.1,
        random_state=0,
    )
    toys.run(net, env, 400, eval_every=50)
    return net


@pytest.fixture
def drive():
    """:func:`_drive`, the online loop continued from a given input and tick range."""
    return _drive


REL_TOL = 1e-9
"""Pinned floats agree to this relative tolerance: the same code gives the same run bitwise
on one machine, but numpy's and the simulators' vectorised arithmetic may round the last
bits differently on another processor (e.g. AVX-512 vs AVX2)."""


def _differences(got, want, where="") -> list[str]:
    """Where `got` and `want` (JSON-like data) differ: floats beyond `REL_TOL`, anything
    else at all."""
    if isinstance(want, float) or isinstance(got, float):
        ok = isinstance(got, int | float) and isinstance(want, int | float)
        ok = ok and bool(np.isclose(got, want, rtol=REL_TOL, atol=1e-15, equal_nan=True))
        return [] if ok else [f"{where or 'value'}: {got!r} != {want!r}"]
    if isinstance(want, dict) and isinstance(got, dict):
        if set(got) != set(want):
            return [f"{where or 'value'}: keys {sorted(got)} != {sorted(want)}"]
        return [d for k in want for d in _differences(got[k], want[k], f"{where}[{k!r}]")]
    if isinstance(want, list) and isinstance(got, list | tuple):
        if len(got) != len(want):
            return [f"{where or 'value'}: {len(got)} items != {len(want)}"]
        return [
            d
            for i, (a, b) in enumerate(zip(got, want, strict=True))
            for d in _differences(a, b, f"{where}[{i}]")
        ]
    return [] if got == want else [f"{where or 'value'}: {got!r} != {want!r}"]


@pytest.fixture
def same_numbers():
    """``same_numbers(got, want)``: assert equal JSON-like data, floats within `REL_TOL`."""

    def check(got, want):
        diffs = _differences(got, want)
        assert not diffs, "; ".join(diffs[:5])

    return check
