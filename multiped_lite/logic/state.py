"""Checks of the saved state of a network (``LogicNetwork.state_dict``), field by field.

A state comes from a checkpoint file, so every field is typed and ranged before anything
is restored; a bad one is a ValueError / TypeError naming it.
"""

from __future__ import annotations

from multiped_lite.limits import check_int, check_real

__all__ = ["ints", "rows", "require", "check_network_state"]

STATE_FIELDS = ("rng", "experience", "rules", "n_cycles", "variant", "tick_obs", "last_tick")
"""The fields every saved network state has."""


def require(state, keys: tuple[str, ...], what: str = "network state") -> dict:
    """`state` if it is a mapping with every field of `keys`."""
    if not isinstance(state, dict):
        raise TypeError(f"a {what} must be a mapping, got {type(state).__name__}")
    for key in keys:
        if key not in state:
            raise ValueError(f"the {what} has no field {key!r}")
    return state


def ints(x, name: str, n: int | None = None, lo: int | None = None, hi: int | None = None):
    """`x` as a list of integers in lo..hi (of length `n` if given), or TypeError/ValueError."""
    if not isinstance(x, list) or (n is not None and len(x) != n):
        count = "" if n is None else f"{n} "
        raise TypeError(f"state {name}={x!r} must be a list of {count}integers")
    return [check_int(v, f"state {name}", lo, hi) for v in x]


def rows(x, name: str) -> list:
    """`x` if it is a list of lists."""
    if not isinstance(x, list) or not all(isinstance(r, list) for r in x):
        raise TypeError(f"state {name}={x!r} must be a list of lists")
    return x


def check_network_state(state, n: int, n_levels: int, rng) -> dict:
    """The network's own fields of a saved state (``n`` neurons, ``n_levels`` levels, a
    generator ``rng`` of the bit generator the state's ``rng`` must be), each typed and in
    range; the parts' fields are checked by the parts."""
    require(state, STATE_FIELDS)
    check_int(state["n_cycles"], "state n_cycles", 0)
    check_int(state["last_tick"], "state last_tick", 0, none_ok=True)
    check_real(state.get("baseline"), "state baseline", none_ok=True)
    if state.get("sent") is not None:
        ints(state["sent"], "sent", n, 0, n_levels - 1)
    spans = state.get("rule_spans", {})
    if not isinstance(spans, dict) or not all(
        isinstance(sp, list) and all(isinstance(x, list) and len(x) == 2 for x in sp)
        for sp in spans.values()
    ):
        raise TypeError("state rule_spans must map formulas to lists of [from, to] ticks")
    kind = type(rng.bit_generator)
    try:
        kind().state = state["rng"]
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"state rng is not a {kind.__name__} state ({exc!r})") from None
    return state
