"""The rule history: when each rule entered the rule base and when it left it."""

from __future__ import annotations

from .rules import RuleSet

__all__ = ["RuleHistory"]


class RuleHistory:
    """``spans``: formula -> ``[[from tick, to tick or None (still in)], ...]``."""

    def __init__(self, spans: dict[str, list[list]] | None = None) -> None:
        self.spans: dict[str, list[list]] = spans if spans is not None else {}

    def update(self, rules: RuleSet, tick: int | None) -> None:
        """The accepted rules of ``rules`` are the rule base from ``tick`` on (None: -1)."""
        t = -1 if tick is None else tick
        now = {r.formula for r in rules.accepted()}
        for f in now:
            spans = self.spans.setdefault(f, [])
            if not spans or spans[-1][1] is not None:
                spans.append([t, None])
        for f, spans in self.spans.items():
            if f not in now and spans[-1][1] is None:
                spans[-1][1] = t

    def first_seen(self) -> dict[str, int]:
        """Formula -> tick at which the rule was first accepted."""
        return {f: spans[0][0] for f, spans in self.spans.items()}

    def stable_since(self, formula: str) -> int | None:
        """Tick since which the rule has stayed in the rule base (None: not in it now)."""
        spans = self.spans.get(formula)
        if not spans or spans[-1][1] is not None:
            return None
        return spans[-1][0]
