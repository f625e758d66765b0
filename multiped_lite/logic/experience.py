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

from multiped_lite.limits import MAX_RECORDS, check_int, check_real
from multiped_lite.robot import MODULE_TYPES

from .formats import MAX_CODES, FormatError, read_npz, write_npz
from .options import LearnerConfig
from .predicates import Vocabulary

__all__ = ["Experience", "check_span"]

_KIND = "multiped-lite.experience"
_VERSION = 1
_COLUMNS = ("tick", "neuron", "inputs", "output", "reward", "cycle")
_INT64_MAX = int(np.iinfo(np.int64).max)


def _check_robot(pattern, n_levels) -> tuple[str | None, int | None]:
    """The robot identity (pattern, n_levels) of an experience, None where unknown."""
    if pattern is not None and (
        not isinstance(pattern, str)
        or not 0 < len(pattern) <= MAX_CODES
        or not set(pattern) <= set(MODULE_TYPES)
    ):
        raise ValueError(
            f"pattern={pattern!r} must be a non-empty string of the module types "
            f"{'/'.join(MODULE_TYPES)} (at most {MAX_CODES})"
        )
    return pattern, check_int(n_levels, "n_levels", 2, MAX_CODES, none_ok=True)


def check_span(first_tick, last_tick) -> tuple[int, int]:
    """The ticks ``first_tick..last_tick`` of a cycle as ints, or an error naming them."""
    first = check_int(first_tick, "first_tick", 0, _INT64_MAX)
    last = check_int(last_tick, "last_tick", 0, _INT64_MAX)
    if last < first:
        raise ValueError(f"last_tick={last} < first_tick={first}")
    return first, last


def _outside(a: np.ndarray, hi: int) -> int | None:
    """A value of `a` outside 0..hi-1 (None: all inside), from one min and one max (of a
    list for a row of one tick: numpy's reductions cost microseconds each)."""
    if not a.size:
        return None
    if a.size <= 64:
        row = a.ravel().tolist()
        lo, top = min(row), max(row)
    else:
        lo, top = a.min(), a.max()
    return int(lo) if lo < 0 else int(top) if top >= hi else None


def _show(a: np.ndarray) -> str:
    return str(a.tolist()) if a.size <= 12 else f"(an array of shape {a.shape})"


def _codes(values, name: str, hi: int | None, at: str = "") -> np.ndarray:
    """`values` as an integer array in 0..hi-1 (None: what int16 stores), or a TypeError /
    ValueError naming them (`at`: where, e.g. " at tick 3")."""
    a = np.asarray(values)
    top = MAX_CODES if hi is None else hi
    if a.size and a.dtype.kind not in "iu":
        raise TypeError(f"{name}={_show(a)}{at} must be integers, got dtype {a.dtype}")
    v = _outside(a, top)
    if v is not None:
        raise ValueError(f"{name}={_show(a)}{at}: value {v} outside 0..{top - 1}")
    return a


def _column(values, name: str, n: int | None, kinds: str) -> np.ndarray:
    """`values` as a 1-D array of `n` records (None: any) of a dtype kind in `kinds`."""
    a = np.asarray(values)
    if a.ndim != 1:
        raise ValueError(f"{name} of shape {a.shape} must be a column: one value per record")
    if n is not None and len(a) != n:
        raise ValueError(f"{name} has {len(a)} records, neuron has {n}")
    if a.dtype == object and "U" in kinds and all(isinstance(x, str) for x in a):
        a = a.astype(str)  # e.g. a pandas column of strings
    if a.size and a.dtype.kind not in kinds:
        want = {"iu": "integers", "iuf": "numbers", "iuUS": "integers or strings"}[kinds]
        raise TypeError(f"{name} must be {want}, got dtype {a.dtype}")
    return a


def _in_range(a: np.ndarray, name: str, lo: int, hi: int, why: str = "", col=None) -> None:
    """A ValueError naming the first row of `a` outside lo..hi (of column `col` of `name`),
    its value and the range."""
    bad = np.flatnonzero((a < lo) | (a > hi))
    if bad.size:
        k = int(bad[0])
        at = f"{name}[{k}]" if col is None else f"{name}[{k}, {col}]"
        try:
            check_int(a[k], at, lo, hi)
        except ValueError as exc:
            raise ValueError(f"{exc}{why}") from None


def _ranges(vocabulary, n_levels) -> tuple[int, tuple[int, ...] | None, int | None]:
    """(number of neurons, input sizes, levels) that plain records must fit: those of
    `vocabulary`, else what the columns store (and `n_levels` where given)."""
    n_levels = check_int(n_levels, "n_levels", 2, MAX_CODES, none_ok=True)
    if vocabulary is None:
        return MAX_CODES, None, n_levels
    if not isinstance(vocabulary, Vocabulary):
        raise TypeError(f"vocabulary={vocabulary!r} must be a Vocabulary or None")
    if n_levels is not None and n_levels != vocabulary.n_levels:
        raise ValueError(
            f"n_levels={n_levels}, but the vocabulary has {vocabulary.n_levels} levels"
        )
    return vocabulary.n_neurons, vocabulary.input_sizes, vocabulary.n_levels


def _input_rows(inputs, n: int, sizes: tuple[int, ...] | None) -> np.ndarray:
    """`inputs` as `n` rows of integers, each input within its size (None: any stored)."""
    inputs = np.asarray(inputs)
    if inputs.ndim == 1:
        inputs = inputs.reshape(-1, 1)
    if inputs.ndim != 2 or len(inputs) != n:
        raise ValueError(
            f"inputs of shape {inputs.shape}: give one row of inputs for each of the "
            f"{n} records (shape ({n}, number of inputs))"
        )
    if inputs.dtype.kind not in "iu":
        raise TypeError(f"inputs must be integers, got dtype {inputs.dtype}")
    if sizes is not None and inputs.shape[1] != len(sizes):
        raise ValueError(
            f"inputs has {inputs.shape[1]} columns, the vocabulary {len(sizes)} inputs "
            f"(input_sizes={list(sizes)})"
        )
    for k in range(inputs.shape[1]):
        hi = MAX_CODES if sizes is None else sizes[k]
        why = "" if sizes is None else f" (input_{k + 1} has {hi} values)"
        _in_range(inputs[:, k], "inputs", 0, hi - 1, why, col=k)
    return inputs


def _cycle_ids(cycle: np.ndarray, reward: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Cycle ids 0.. by first appearance of the rewarded records' `cycle` labels (-1: not
    rewarded); a cycle whose records have different rewards is a ValueError (`rows`: the
    records' rows in the caller's columns)."""
    ids = np.full(len(cycle), -1, np.int64)
    done = np.flatnonzero(~np.isnan(reward))
    if not done.size:
        return ids
    labels, first, inv = np.unique(cycle[done], return_index=True, return_inverse=True)
    rank = np.empty(len(labels), np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(len(labels))
    r = reward[done]
    ref = first[inv.reshape(-1)]
    bad = np.flatnonzero(r != r[ref])
    if bad.size:
        k = int(bad[0])
        a, b = int(rows[done[ref[k]]]), int(rows[done[k]])
        raise ValueError(
            f"cycle={cycle[done[k]].item()!r}: reward[{a}]={r[ref[k]]} but reward[{b}]={r[k]}; the "
            "records of one cycle share one reward (give each its own cycle if they do not)"
        )
    ids[done] = rank[inv.reshape(-1)]
    return ids


class Experience:
    """Columnar (numpy) log of ``(tick, neuron, inputs, output)`` records and their rewards.

    Parameters
    ----------
    n_inputs : number of inputs per neuron.
    window : keep at most this many most recent records (bounded memory); None = all.
    capacity : initial allocation (grows by doubling).
    pattern, n_levels : the robot the records come from (its module types and output
        levels), when known: a search or network of another robot refuses them
        (:meth:`check_fits`). None: plain data of no particular robot.
    """

    def __init__(
        self,
        n_inputs: int = 2,
        window: int | None = LearnerConfig.window,
        capacity: int = 1024,
        *,
        pattern: str | None = None,
        n_levels: int | None = None,
    ) -> None:
        self.n_inputs = check_int(n_inputs, "n_inputs", 1, MAX_CODES)
        self.window = check_int(window, "window", 1, MAX_RECORDS, none_ok=True)
        capacity = check_int(capacity, "capacity", 0, MAX_RECORDS)
        self.pattern, self.n_levels = _check_robot(pattern, n_levels)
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

    @classmethod
    def from_arrays(
        cls,
        neuron,
        inputs,
        output,
        reward,
        cycle=None,
        tick=None,
        *,
        vocabulary=None,
        n_levels: int | None = None,
        neuron_base: int = 1,
    ) -> Experience:
        """An experience from plain columns of one record per row, in one call.

        ``neuron``: the unit of each record, numbered from ``neuron_base`` (default 1, as
        rules print ``i=j``; 0 for 0-based numbers). ``inputs``: one row of input values per
        record (or a 1-D column for one input). ``output``: the output level. ``reward``:
        the record's reward, NaN = not rewarded yet (kept, never used by the statistics,
        rewardable later by :meth:`assign_reward`). ``cycle``: group ids (integers or
        strings, only equality matters): records of one cycle share one reward and are one
        unit of evidence; default: the tick. ``tick``: integers >= 0 (records are kept
        sorted by tick, stably); default: the row number, so by default every record is
        its own cycle. With a ``vocabulary`` (or ``n_levels``), neurons, inputs and levels
        are checked against its ranges. Stored 0-based, as everywhere inside.

        A bad column is a TypeError / ValueError naming it, the row, the value and the
        expected range (in the numbering given).
        """
        base = check_int(neuron_base, "neuron_base", 0, 1)
        neuron = _column(neuron, "neuron", None, "iu")
        n = len(neuron)
        if not 0 < n <= MAX_RECORDS:
            raise ValueError(f"neuron has {n} records: give 1..{MAX_RECORDS}")
        n_neurons, sizes, n_levels = _ranges(vocabulary, n_levels)
        units = "the neurons" if vocabulary is None else f"the vocabulary's {n_neurons} neurons"
        hint = f" ({units}, numbered from neuron_base={base}"
        hint += ", as rules print i=j; neuron_base=0 for 0-based numbers)" if base else ")"
        _in_range(neuron, "neuron", base, base + n_neurons - 1, hint)
        inputs = _input_rows(inputs, n, sizes)
        output = _column(output, "output", n, "iu")
        why = "" if n_levels is None else f" ({n_levels} output levels)"
        _in_range(output, "output", 0, (n_levels or MAX_CODES) - 1, why)
        reward = _column(reward, "reward", n, "iuf").astype(np.float64)
        bad = np.flatnonzero(np.isinf(reward))
        if bad.size:
            k = int(bad[0])
            check_real(reward[k], f"reward[{k}]", of=" (NaN: not rewarded yet)")
        tick = np.arange(n) if tick is None else _column(tick, "tick", n, "iu")
        _in_range(tick, "tick", 0, _INT64_MAX)
        cycle = tick if cycle is None else _column(cycle, "cycle", n, "iuUS")
        order = np.argsort(tick, kind="stable")
        exp = cls(inputs.shape[1], capacity=n, n_levels=n_levels)
        exp.append(tick[order], neuron[order] - base, inputs[order], output[order])
        ids = _cycle_ids(cycle[order], reward[order], order)
        exp._reward[:n] = reward[order]
        exp._cycle[:n] = ids
        exp._next_cycle = int(ids.max()) + 1
        return exp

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
        (no evidence: left out by ``assign_reward(..., only=...)``)."""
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
    def next_cycle(self) -> int:
        """The id the next rewarded cycle gets (ids below it are taken; read-only)."""
        return self._next_cycle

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

        Ticks must not decrease (records are kept in tick order); neurons, output levels
        and inputs must be integers in range (of the pattern and levels, where known).
        """
        tick = np.atleast_1d(_codes(tick, "tick", _INT64_MAX + 1)).astype(np.int64)
        neuron = np.atleast_1d(_codes(neuron, "neuron", self._n_neurons))
        output = np.atleast_1d(_codes(output, "output", self.n_levels))
        inputs = _codes(inputs, "inputs", None)
        if inputs.ndim == 0 or inputs.ndim > 2:
            raise ValueError(f"inputs={_show(inputs)} must be one or more rows of inputs")
        if inputs.ndim == 1:
            inputs = inputs.reshape(1, -1) if len(tick) == 1 else inputs.reshape(-1, 1)
        lengths = {"tick": len(tick), "neuron": len(neuron), "output": len(output)}
        lengths["inputs"] = len(inputs)
        n = max(lengths.values())
        if not set(lengths.values()) <= {1, n}:
            raise ValueError(f"columns of different lengths {lengths}: give one length (or 1)")
        tick, neuron, output = (np.broadcast_to(a, (n,)) for a in (tick, neuron, output))
        inputs = np.broadcast_to(inputs, (n, inputs.shape[1]))
        if inputs.shape[1] != self.n_inputs:
            raise ValueError(f"expected {self.n_inputs} inputs per record, got {inputs.shape[1]}")
        if n == 0:
            return
        if np.any(np.diff(tick) < 0):
            raise ValueError("ticks must be non-decreasing (records are kept in tick order)")
        self.check_tick(tick[0])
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
        """Append one tick: one record per neuron (0..n-1) with shared or per-neuron inputs.

        The output levels and inputs must be integers in range, `tick` an integer >= 0 not
        before the last one: else a TypeError / ValueError naming the value.
        """
        tick = self.check_tick(tick)
        at = f" at tick {tick}"
        outputs = _codes(outputs, "outputs", self.n_levels, at)
        n = outputs.shape[0] if outputs.ndim == 1 else 0
        if self.pattern is not None and n != len(self.pattern):
            raise ValueError(
                f"{n} outputs{at}: this experience is of the {len(self.pattern)} "
                f"modules of pattern {self.pattern!r}"
            )
        if not 0 < n <= MAX_CODES:
            raise ValueError(f"outputs={_show(outputs)}{at} must be one level per neuron")
        inputs = _codes(inputs, "inputs", None, at)
        if inputs.ndim not in (1, 2) or inputs.shape[-1] != self.n_inputs:
            got = inputs.shape[-1] if inputs.ndim else 0
            raise ValueError(f"expected {self.n_inputs} inputs per record{at}, got {got}")
        if inputs.ndim == 2 and inputs.shape[0] != n:
            raise ValueError(f"{inputs.shape[0]} rows of inputs{at} for {n} outputs")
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

    def check_tick(self, tick) -> int:
        """`tick` as an int if records of it may be appended now (an integer >= 0, not
        before the last recorded tick), else a TypeError / ValueError naming it."""
        tick = check_int(tick, "tick", 0, _INT64_MAX)
        last = self.last_tick
        if last is not None and tick < last:
            raise ValueError(
                f"tick={tick} is before the last recorded tick {last}: ticks must be "
                "non-decreasing (records are kept in tick order)"
            )
        return tick

    @property
    def _n_neurons(self) -> int | None:
        return None if self.pattern is None else len(self.pattern)

    def assign_reward(self, first_tick: int, last_tick: int, r: float, only=None) -> int:
        """Give reward ``r`` to the unrewarded records of ticks ``first_tick..last_tick``.

        All of them form one new cycle (unit of shared reward). With ``only`` (a collection
        of ``(tick, neuron)`` pairs), only those records get it;
        the others are marked as no evidence (cycle -2) and never get a reward. Returns how
        many records got the reward (0 if none were found, e.g. dropped by the window).
        """
        first_tick, last_tick = check_span(first_tick, last_tick)
        check_real(r, "reward r", of=f" of the cycle of ticks {first_tick}..{last_tick}")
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
        mine = (self.n_inputs, self.window, self._next_cycle, self.pattern, self.n_levels)
        if mine != (
            other.n_inputs,
            other.window,
            other._next_cycle,
            other.pattern,
            other.n_levels,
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
        """(JSON-able header, column arrays): everything needed to rebuild it exactly (a
        snapshot: copies, which later records do not change)."""
        header: dict[str, Any] = {
            "n_inputs": self.n_inputs,
            "window": self.window,
            "next_cycle": self._next_cycle,
            "n_records": len(self),
            "n_dropped": self.n_dropped,
            "pattern": self.pattern,
            "n_levels": self.n_levels,
        }
        return header, {k: np.array(v, order="C", copy=True) for k, v in self.columns().items()}

    @classmethod
    def from_state(
        cls, header: dict[str, Any], arrays: dict[str, np.ndarray], source="state", fits=None
    ):
        """Inverse of :meth:`state`; :class:`FormatError` if inconsistent. With `fits` (a
        network's (pattern, n_levels)), records of another robot are refused first."""
        shapes = {k: (np.shape(a), getattr(a, "dtype", None)) for k, a in arrays.items()}
        h = _check_header(header, shapes, source)
        if fits is not None:
            _check_fits((h["pattern"], h["n_levels"]), *fits)
        _check_columns(h, arrays, source)
        n = h["n_records"]
        exp = cls(
            h["n_inputs"], h["window"], max(n, 16), pattern=h["pattern"], n_levels=h["n_levels"]
        )
        for k in _COLUMNS:
            getattr(exp, "_" + k)[:n] = arrays[k]
        exp._stop = n
        exp._next_cycle = h["next_cycle"]
        exp.n_dropped = h["n_dropped"]
        return exp

    def check_fits(self, pattern: str, n_levels: int, what: str = "network") -> None:
        """Refuse to feed these records to a `what` of another robot (pattern, n_levels)."""
        _check_fits((self.pattern, self.n_levels), pattern, n_levels, what)

    def save(self, path: str | os.PathLike) -> None:
        """Save to a versioned ``.npz`` (no pickle) with a JSON header; records that
        :meth:`load` would refuse (e.g. a tick of fewer modules than the pattern's after
        :meth:`forget`) are a ValueError and nothing is written."""
        header, arrays = self.state()
        bad = _columns_problem(header, arrays)
        if bad is not None:
            raise ValueError(f"{path}: cannot save this experience: {bad}")
        write_npz(path, _KIND, _VERSION, header, arrays)

    @classmethod
    def load(cls, path: str | os.PathLike) -> Experience:
        """Load a file written by :meth:`save`; :class:`FormatError` if corrupt or foreign."""
        source = str(path)
        head, arrays = read_npz(
            path, _KIND, _VERSION, _COLUMNS, lambda h, shapes: _check_header(h, shapes, source)
        )
        return cls.from_state(head, arrays, source=source)


def _check_fits(robot: tuple, pattern: str, n_levels: int, what: str = "network") -> None:
    """Refuse the records of `robot` (pattern, n_levels; None: unknown) for a `what` of
    another robot."""
    mine = (robot[0] or pattern, robot[1] or n_levels)
    if mine != (pattern, n_levels):
        of = "robot" if robot[0] else "a robot of unknown pattern"
        of += f" {robot[0]!r}" if robot[0] else ""
        levels = f"{robot[1]} levels" if robot[1] else "unknown levels"
        raise ValueError(
            f"this experience is of {of} with {levels}; it does not fit a {what} of robot "
            f"{pattern!r} with {n_levels} levels"
        )


def _check_header(header: Any, shapes: dict, source: str) -> dict[str, Any]:
    """The header's fields, checked, and the column shapes it implies checked against
    `shapes` (name -> (shape, dtype)), before any column is allocated."""
    if not isinstance(header, dict):
        raise FormatError(f"{source}: corrupt experience header ({type(header).__name__})")
    try:
        for key in ("n_inputs", "window", "next_cycle", "n_records"):
            if key not in header:
                raise ValueError(f"field {key!r} is missing")
        h = {
            "n_inputs": check_int(header["n_inputs"], "n_inputs", 1, MAX_CODES),
            "window": check_int(header["window"], "window", 1, MAX_RECORDS, none_ok=True),
            "next_cycle": check_int(header["next_cycle"], "next_cycle", 0, _INT64_MAX),
            "n_records": check_int(header["n_records"], "n_records", 0, MAX_RECORDS),
            "n_dropped": check_int(header.get("n_dropped", 0), "n_dropped", 0, _INT64_MAX),
        }
        h["pattern"], h["n_levels"] = _check_robot(header.get("pattern"), header.get("n_levels"))
        n, window = h["n_records"], h["window"]
        if window is not None and n > window:
            raise ValueError(f"n_records={n} is more than window={window} records")
    except (TypeError, ValueError) as exc:
        raise FormatError(f"{source}: corrupt experience header: {exc}") from None
    expected = {
        "tick": ((n,), np.int64),
        "neuron": ((n,), np.int16),
        "inputs": ((n, h["n_inputs"]), np.int16),
        "output": ((n,), np.int16),
        "reward": ((n,), np.float64),
        "cycle": ((n,), np.int64),
    }
    for k, (shape, dtype) in expected.items():
        if k not in shapes:
            raise FormatError(f"{source}: corrupt experience, column {k!r} is missing")
        got_shape, got_dtype = shapes[k]
        if got_shape != shape or got_dtype != dtype:
            raise FormatError(
                f"{source}: corrupt experience, column {k!r} has shape {got_shape} "
                f"dtype {got_dtype}, expected {shape} {np.dtype(dtype)} (n_records={n})"
            )
    return h


def _check_columns(h: dict[str, Any], arrays: dict[str, np.ndarray], source: str) -> None:
    """:func:`_columns_problem` as a :class:`FormatError`."""
    bad = _columns_problem(h, arrays)
    if bad is not None:
        raise FormatError(f"{source}: corrupt experience, {bad}")


def _columns_problem(h: dict[str, Any], arrays: dict[str, np.ndarray]) -> str | None:
    """What is wrong with the records' values (None: nothing): ticks >= 0 and in order,
    neurons, levels and inputs in range, one record per module at the fullest tick (where
    the pattern is known), cycle ids below next_cycle, rewards finite where rewarded."""
    tick, cycle, reward = arrays["tick"], arrays["cycle"], arrays["reward"]
    bad = None
    if len(tick) and np.any(np.diff(tick) < 0):
        bad = "ticks out of order"
    pattern = h["pattern"]
    for k, hi in (
        ("tick", _INT64_MAX + 1),
        ("neuron", MAX_CODES if pattern is None else len(pattern)),
        ("output", h["n_levels"] or MAX_CODES),
        ("inputs", MAX_CODES),
    ):
        v = None if bad is not None else _outside(arrays[k], hi)
        if v is not None:
            bad = f"{k} value {v} outside 0..{hi - 1}"
    if bad is None and pattern is not None and len(tick):
        starts = np.flatnonzero(np.r_[True, tick[1:] != tick[:-1]])
        fullest = int(np.diff(np.r_[starts, len(tick)]).max())
        want = min(len(pattern), h["window"] or len(pattern))
        if fullest != want:
            bad = (
                f"its fullest tick holds {fullest} records, not one per module of pattern "
                f"{pattern!r} ({want})"
            )
    if bad is None and len(cycle) and (cycle.min() < -2 or cycle.max() >= h["next_cycle"]):
        bad = f"cycle ids {int(cycle.min())}..{int(cycle.max())} outside -2..next_cycle-1"
    rewarded = cycle >= 0
    if bad is None and not np.all(np.isfinite(reward[rewarded])):
        k = int(np.flatnonzero(rewarded & ~np.isfinite(reward))[0])
        bad = f"reward={reward[k]} of the record at tick {int(tick[k])} is not finite"
    return bad
