"""Keeping a broken module apart from its type, and letting it rejoin (a deviation from the
paper, ``separate_on="mismatch"``; docs/learner.md "Deviations").

The paper's joint training rests on the modules of one type being alike. A module whose
measured level (``info["levels"]``) differs from the level it was sent on at least
``mismatch_rate`` of the last ``mismatch_window`` ticks (a reversed, stuck or weakened motor)
no longer is: it is *kept apart* — it explores on its own, its records from before the
mismatch are forgotten and its rules are learned from its own records (every one names
``i=j``; the search is given the modules kept apart as ``SPISearch.fit(...,
separate=apart)``). A module kept apart that follows its commands again (no miss in
``mismatch_window`` ticks while sent different levels: repaired) rejoins its type.

:class:`Separation` is the detector and the record of who is apart since when; the network
acts on what it reports (forgets, refits).
"""

from __future__ import annotations

import numpy as np

from multiped_lite.limits import check_int

from .options import SeparationConfig
from .state import ints, rows

__all__ = ["Separation"]


class Separation:
    """Who is kept apart, and the ring buffers of the last ``mismatch_window`` ticks: per
    module whether it missed its command, the tick, and the level it was sent."""

    def __init__(self, config: SeparationConfig, n_neurons: int) -> None:
        self.config = config
        self.n_neurons = n = n_neurons
        W = config.mismatch_window
        self.separated: list[list[int]] = []  # [neuron (0-based), tick kept apart from]
        self.rejoined: list[list[int]] = []  # [neuron, kept apart from, rejoined from]
        self.miss = np.zeros((W, n), bool)
        self.miss_tick = np.full(W, -1, np.int64)
        self.sent_ring = np.full((W, n), -1, np.int64)
        self.n_observed = 0

    @property
    def apart(self) -> tuple[int, ...]:
        """The neurons kept apart now (0-based, sorted): what the search is given."""
        return tuple(sorted(j for j, _ in self.separated))

    def groups(self, neuron_types) -> list[str]:
        """The exploration group of every neuron: its type, or its own if kept apart."""
        apart = self.apart
        return [f"module {i + 1}" if i in apart else t for i, t in enumerate(neuron_types)]

    def observe(self, sent, measured, tick: int) -> tuple[list, list]:
        """Add one tick (levels ``sent``, ``measured``); returns the modules to keep apart
        and those to rejoin now, each as (neuron, since tick)."""
        measured = np.asarray(measured).reshape(-1)
        if measured.shape[0] != self.n_neurons:
            n = measured.shape[0]
            raise ValueError(f"info['levels'] has {n} modules, the network {self.n_neurons}")
        W = self.config.mismatch_window
        k = self.n_observed % W
        self.miss[k] = measured != np.asarray(sent)
        self.miss_tick[k] = tick
        self.sent_ring[k] = sent
        self.n_observed += 1
        need = max(1, int(np.ceil(self.config.mismatch_rate * W)))
        apart = self.apart
        leave = [
            (int(j), int(self.miss_tick[self.miss[:, j]].min()))
            for j in np.flatnonzero(self.miss.sum(axis=0) >= need)
            if int(j) not in apart
        ]
        if self.n_observed < W:
            return leave, []
        # repaired: no miss in the last W ticks although it was sent different levels
        # (a stuck module that is only ever sent its stuck level proves nothing)
        since = int(self.miss_tick.min())
        back = [
            (j, since)
            for j in apart
            if not self.miss[:, j].any() and len(set(self.sent_ring[:, j])) > 1
        ]
        return leave, back

    def keep_apart(self, neuron: int, since_tick: int) -> bool:
        """Record module ``neuron`` as kept apart (False: it already is)."""
        if neuron in self.apart:
            return False
        self.separated.append([int(neuron), int(since_tick)])
        return True

    def rejoin(self, neuron: int, since_tick: int) -> bool:
        """Record module ``neuron`` as back with its type (False: it was not apart)."""
        apart = {j: t for j, t in self.separated}
        if neuron not in apart:
            return False
        self.separated = [e for e in self.separated if e[0] != neuron]
        self.rejoined.append([int(neuron), int(apart[neuron]), int(since_tick)])
        return True

    # ------------------------------------------------------------------ checkpoints
    def state(self) -> tuple[dict, dict[str, np.ndarray]]:
        """(JSON-able fields, arrays) of the network's state."""
        fields = {
            "separated": [list(e) for e in self.separated],
            "rejoined": [list(e) for e in self.rejoined],
            "mismatch_n": self.n_observed,
        }
        arrays = {
            "net.mismatch": self.miss.astype(np.uint8),
            "net.mismatch_tick": self.miss_tick.copy(),
            "net.sent_ring": self.sent_ring.copy(),
        }
        return fields, arrays

    def load_state(self, state: dict, arrays: dict[str, np.ndarray]) -> None:
        """Restore :meth:`state` (every field checked first; a state without the rings,
        of an older version, starts them empty)."""
        n, W = self.n_neurons, self.config.mismatch_window
        n_observed = check_int(state.get("mismatch_n", 0), "state mismatch_n", 0)
        lists = {}
        for name, width in (("separated", 2), ("rejoined", 3)):
            for row in rows(state.get(name, []), name):
                ints(row, name, width)
                check_int(row[0], f"state {name} neuron", 0, n - 1)
            lists[name] = [[int(v) for v in row] for row in state.get(name, [])]
        rings = None
        if arrays.get("net.mismatch") is not None:
            shapes = {"mismatch": (W, n), "mismatch_tick": (W,), "sent_ring": (W, n)}
            rings = {k: _ring(arrays, k, shape) for k, shape in shapes.items()}
        self.separated, self.rejoined = lists["separated"], lists["rejoined"]
        self.n_observed = n_observed
        if rings is not None:
            self.miss = rings["mismatch"].astype(bool)
            self.miss_tick = np.asarray(rings["mismatch_tick"], np.int64).copy()
            self.sent_ring = np.asarray(rings["sent_ring"], np.int64).copy()


def _ring(arrays: dict, key: str, shape: tuple) -> np.ndarray:
    """The saved ring ``net.<key>``, of ``shape`` and an integer or boolean type."""
    a = arrays.get(f"net.{key}")
    if a is None or a.shape != shape or a.dtype.kind not in "iub":
        got = None if a is None else a.shape
        raise ValueError(f"the saved {key} history {got} does not fit {shape}")
    return a
