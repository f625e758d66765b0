"""Experience: the columnar log of neuron records whose reward arrives later.

Every tick appends one record per neuron: ``(tick, neuron, input_1..input_k, output level)``.
The reward is unknown until the step cycle closes; :meth:`Experience.assign_reward` then
gives every not-yet-rewarded record of ticks ``first..last`` the reward ``r`` and a *cycle
id*. Records sharing a cycle id share one reward, so they are one unit of evidence for the
statistics. Records without reward are never used for statistics.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from .formats import FormatError, read_npz, write_npz

__all__ = ["Experience"]

_KIND = "multiped-lite.experience"
_VERSION = 1
_COLUMNS = ("tick", "neuron", "inputs", "output", "reward", "cycle")


class Experience:
    """Columnar (numpy) log of ``(tick, neuron, inputs, output)`` records and their rewards.

    Parameters
    ----------
    n_inputs : number of inputs per neuron.
    window : keep at most this many most recent records (bounded memory); None = all.
    capacity : initial allocation (grows by doubling).
    """

    def __init__(self, n_inputs: int = 2, window: int | None = None, capacity: int = 1024) -> None:
        if n_inputs < 1:
            raise ValueError("n_inputs must be >= 1")
        if window is not None and window < 1:
            raise ValueError("window must be a positive number of records or None")
        self.n_inputs = int(n_inputs)
        self.window = None if window is None else int(window)
        cap = max(16, int(capacity))
        self._tick = np.zeros(cap, np.int64)
        self._neuron = np.zeros(cap, np.int16)
        self._inputs = np.zeros((cap, self.n_inputs), np.int16)
        self._output = np.zeros(cap, np.int16)
        self._reward = np.full(cap, np.nan)
        self._cycle = np.full(cap, -1, np.int64)
        self._start = 0
        self._stop = 0
        self._next_cycle = 0
        self.n_dropped = 0

    # ------------------------------------------------------------------ columns
    @property
    def tick(self) -> np.ndarray:
        return self._tick[self._start : self._stop]

    @property
    def neuron(self) -> np.ndarray:
        """0-based neuron (module) index of each record."""
        return self._neuron[self._start : self._stop]

    @property
    def inputs(self) -> np.ndarray:
        return self._inputs[self._start : self._stop]

    @property
    def output(self) -> np.ndarray:
        """Output level of each record."""
        return self._output[self._start : self._stop]

    @property
    def reward(self) -> np.ndarray:
        """Reward of each record (NaN while its cycle is open)."""
        return self._reward[self._start : self._stop]

    @property
    def cycle(self) -> np.ndarray:
        """Cycle id (unit of shared reward) of each record, -1 while unrewarded, -2 never
        (no evidence: not the changed output of a gait variant's cycle)."""
        return self._cycle[self._start : self._stop]

    @property
    def rewarded(self) -> np.ndarray:
        """Boolean mask of records that have a reward."""
        return self.cycle >= 0

    @property
    def n_rewarded(self) -> int:
        return int(np.count_nonzero(self.rewarded))

    @property
    def n_cycles(self) -> int:
        """Number of distinct reward units (cycles) among the kept records."""
        c = self.cycle
        return int(np.unique(c[c >= 0]).size)

    @property
    def last_tick(self) -> int | None:
        return int(self._tick[self._stop - 1]) if self._stop > self._start else None

    def __len__(self) -> int:
        return self._stop - self._start

    # ------------------------------------------------------------------ writing
    def _reserve(self, n: int) -> None:
        cap = len(self._tick)
        if self._stop + n <= cap:
            return
        live = self._stop - self._start
        if self.window is not None:
            keep = min(live, self.window)
            self.n_dropped += live - keep
            self._start = self._stop - keep
            live = keep
        new_cap = cap
        while live + n > new_cap:
            new_cap *= 2
        if self.window is not None:
            new_cap = max(new_cap, 2 * (self.window + n))
        for name in ("_tick", "_neuron", "_inputs", "_output", "_reward", "_cycle"):
            old = getattr(self, name)
            new = np.empty((new_cap, *old.shape[1:]), old.dtype)
            new[:live] = old[self._start : self._stop]
            if name == "_reward":
                new[live:] = np.nan
            elif name == "_cycle":
                new[live:] = -1
            setattr(self, name, new)
        self._start, self._stop = 0, live

    def append(self, tick, neuron, inputs, output) -> None:
        """Append records column-wise (arrays of equal length, or scalars for one record).

        Ticks must not decrease (records are kept in tick order).
        """
        tick = np.atleast_1d(np.asarray(tick, np.int64))
        neuron = np.atleast_1d(np.asarray(neuron))
        output = np.atleast_1d(np.asarray(output))
        inputs = np.asarray(inputs)
        if inputs.ndim == 1:
            inputs = inputs.reshape(1, -1) if len(tick) == 1 else inputs.reshape(-1, 1)
        n = max(len(tick), len(neuron), len(output), len(inputs))
        tick, neuron, output = (np.broadcast_to(a, (n,)) for a in (tick, neuron, output))
        inputs = np.broadcast_to(inputs, (n, inputs.shape[1]))
        if inputs.shape[1] != self.n_inputs:
            raise ValueError(f"expected {self.n_inputs} inputs per record, got {inputs.shape[1]}")
        if n == 0:
            return
        last = self.last_tick
        if np.any(np.diff(tick) < 0) or (last is not None and tick[0] < last):
            raise ValueError("ticks must be non-decreasing (records are kept in tick order)")
        self._reserve(n)
        s = slice(self._stop, self._stop + n)
        self._tick[s] = tick
        self._neuron[s] = neuron
        self._inputs[s] = inputs
        self._output[s] = output
        self._reward[s] = np.nan
        self._cycle[s] = -1
        self._stop += n
        if self.window is not None and len(self) > self.window:
            drop = len(self) - self.window
            self._start += drop
            self.n_dropped += drop

    def record(self, tick: int, inputs, outputs) -> None:
        """Append one tick: one record per neuron (0..n-1) with shared or per-neuron inputs."""
        outputs = np.asarray(outputs)
        n = outputs.shape[0]
        inputs = np.asarray(inputs)
        if inputs.shape[-1] != self.n_inputs:
            raise ValueError(f"expected {self.n_inputs} inputs per record, got {inputs.shape[-1]}")
        last = self.last_tick
        if last is not None and tick < last:
            raise ValueError("ticks must be non-decreasing (records are kept in tick order)")
        self._reserve(n)
        s = slice(self._stop, self._stop + n)
        self._tick[s] = tick
        self._neuron[s] = np.arange(n)
        self._inputs[s] = inputs
        self._output[s] = outputs
        self._reward[s] = np.nan
        self._cycle[s] = -1
        self._stop += n
        if self.window is not None and len(self) > self.window:
            drop = len(self) - self.window
            self._start += drop
            self.n_dropped += drop

    def assign_reward(self, first_tick: int, last_tick: int, r: float, only=None) -> int:
        """Give reward ``r`` to the unrewarded records of ticks ``first_tick..last_tick``.

        All of them form one new cycle (unit of shared reward). With ``only`` (a collection
        of ``(tick, neuron)`` pairs), only those records get it;
        the others are marked as no evidence (cycle -2) and never get a reward. Returns how
        many records got the reward (0 if none were found, e.g. dropped by the window).
        """
        if last_tick < first_tick:
            raise ValueError("last_tick < first_tick")
        if not np.isfinite(r):
            raise ValueError(f"reward must be finite, got {r!r}")
        t = self.tick
        lo = int(np.searchsorted(t, first_tick, "left"))
        hi = int(np.searchsorted(t, last_tick, "right"))
        cyc = self._cycle[self._start + lo : self._start + hi]
        free = cyc == -1
        if only is not None:  # (tick, neuron) pairs that get the reward
            pairs = {(int(t_), int(i_)) for t_, i_ in only}
            sl = slice(self._start + lo, self._start + hi)
            keep = np.array(
                [
                    (int(t_), int(i_)) in pairs
                    for t_, i_ in zip(self._tick[sl], self._neuron[sl], strict=True)
                ],
                dtype=bool,
            )
            cyc[free & ~keep] = -2
            free &= keep
        n = int(np.count_nonzero(free))
        if n:
            cyc[free] = self._next_cycle
            self._reward[self._start + lo : self._start + hi][free] = r
            self._next_cycle += 1
        return n

    def clear(self) -> None:
        self._start = self._stop = 0

    def forget(self, neurons, before_tick: int) -> int:
        """Drop the records of ``neurons`` (0-based) from ticks before ``before_tick`` (e.g.
        a module's history from before it broke). Returns how many were dropped."""
        sl = slice(self._start, self._stop)
        drop = np.isin(self._neuron[sl], np.asarray(list(neurons), np.int64)) & (
            self._tick[sl] < before_tick
        )
        n = int(np.count_nonzero(drop))
        if n:
            keep = np.flatnonzero(~drop) + self._start
            m = len(keep)
            for name in ("_tick", "_neuron", "_inputs", "_output", "_reward", "_cycle"):
                a = getattr(self, name)
                a[self._start : self._start + m] = a[keep]
            self._stop = self._start + m
            self.n_dropped += n
        return n

    # ------------------------------------------------------------------ views
    def columns(self, rewarded_only: bool = False) -> dict[str, np.ndarray]:
        """The columns as a dict of arrays (copies when ``rewarded_only``)."""
        cols = {name: getattr(self, name) for name in _COLUMNS}
        if rewarded_only:
            m = self.rewarded
            cols = {k: v[m] for k, v in cols.items()}
        return cols

    def equals(self, other: Experience) -> bool:
        """Exact equality of all columns (NaN == NaN) and settings."""
        if not isinstance(other, Experience) or len(self) != len(other):
            return False
        if (self.n_inputs, self.window, self._next_cycle) != (
            other.n_inputs,
            other.window,
            other._next_cycle,
        ):
            return False
        a, b = self.columns(), other.columns()
        return all(np.array_equal(a[k], b[k], equal_nan=(k == "reward")) for k in _COLUMNS)

    def __repr__(self) -> str:
        return (
            f"Experience({len(self)} records, {self.n_rewarded} rewarded in "
            f"{self.n_cycles} cycles, n_inputs={self.n_inputs}, window={self.window})"
        )

    def head(self, n: int = 10) -> str:
        """A small table of the first ``n`` records (neurons printed 1-based)."""
        lines = ["tick  i  inputs      out  reward     cycle"]
        for k in range(min(n, len(self))):
            ins = ",".join(str(int(x)) for x in self.inputs[k])
            r = self.reward[k]
            rs = "   -   " if np.isnan(r) else f"{r:8.4f}"
            lines.append(
                f"{int(self.tick[k]):4d} {int(self.neuron[k]) + 1:2d}  {ins:10s} "
                f"{int(self.output[k]):3d}  {rs}  {int(self.cycle[k]):5d}"
            )
        return "\n".join(lines)

    # ------------------------------------------------------------------ io
    def state(self) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
        """(JSON-able header, column arrays): everything needed to rebuild it exactly."""
        header: dict[str, Any] = {
            "n_inputs": self.n_inputs,
            "window": self.window,
            "next_cycle": self._next_cycle,
            "n_records": len(self),
            "n_dropped": self.n_dropped,
        }
        return header, {k: np.ascontiguousarray(v) for k, v in self.columns().items()}

    @classmethod
    def from_state(cls, header: dict[str, Any], arrays: dict[str, np.ndarray], source="state"):
        """Inverse of :meth:`state`; :class:`FormatError` if inconsistent."""
        try:
            n = int(header["n_records"])
            exp = cls(
                n_inputs=int(header["n_inputs"]), window=header["window"], capacity=max(n, 16)
            )
            expected = {
                "tick": ((n,), np.int64),
                "neuron": ((n,), np.int16),
                "inputs": ((n, exp.n_inputs), np.int16),
                "output": ((n,), np.int16),
                "reward": ((n,), np.float64),
                "cycle": ((n,), np.int64),
            }
            for k, (shape, dtype) in expected.items():
                if k not in arrays:
                    raise FormatError(f"{source}: corrupt experience, column {k!r} is missing")
                a = arrays[k]
                if a.shape != shape or a.dtype != dtype:
                    raise FormatError(
                        f"{source}: corrupt experience, column {k!r} has shape {a.shape} "
                        f"dtype {a.dtype}, expected {shape} {np.dtype(dtype)}"
                    )
            if n and np.any(np.diff(arrays["tick"]) < 0):
                raise FormatError(f"{source}: corrupt experience, ticks out of order")
            for k in expected:
                getattr(exp, "_" + k)[:n] = arrays[k]
            exp._stop = n
            exp._next_cycle = int(header["next_cycle"])
            exp.n_dropped = int(header.get("n_dropped", 0))
        except (KeyError, TypeError, ValueError) as exc:
            if isinstance(exc, FormatError):
                raise
            raise FormatError(f"{source}: corrupt experience header ({exc!r})") from exc
        return exp

    def save(self, path: str | os.PathLike) -> None:
        """Save to a versioned ``.npz`` (no pickle) with a JSON header."""
        header, arrays = self.state()
        write_npz(path, _KIND, _VERSION, header, arrays)

    @classmethod
    def load(cls, path: str | os.PathLike) -> Experience:
        """Load a file written by :meth:`save`; :class:`FormatError` if corrupt or foreign."""
        head, arrays = read_npz(path, _KIND, _VERSION, _COLUMNS)
        return cls.from_state(head, arrays, source=str(path))
