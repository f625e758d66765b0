"""The paper's step-cycle reward (§4 of the paper).

A step cycle ends when module 1's limbs return to the starting point. If module 1 is at the
start after ticks t0 and t1 (and not between), the ticks t0+1 .. t1 form one cycle and each
of them gets

    r = S / (t1 - (t0 + 1))

where S is the forward distance the robot made over those ticks (from its position after
tick t0 to its position after tick t1). An "empty" step, t1 = t0 + 1 (module 1 held its start
point for two ticks), gets r = 0. The reward is only known when the cycle closes. A cap on
the cycle length keeps rewards flowing when module 1 never comes back.

Ticks are counted from 1 (the first `env.step`); tick 0 is the pose after reset.

>>> rw = StepCycleReward(max_cycle_ticks=8)
>>> rw.reset(level=0, x=0.0)
>>> [rw.update(t, lvl, x) for t, lvl, x in [(1, 1, 0.0), (2, 2, 0.01), (3, 0, 0.04)]][:2]
[None, None]
>>> rw.last["first_tick"], rw.last["last_tick"], round(rw.last["r"], 3)
(1, 3, 0.02)
"""

from __future__ import annotations

from multiped_lite.limits import MAX_TICKS, check_choice, check_int

CYCLE_RULES = ("start", "return", "period")
DIVISORS = ("paper", "ticks")
CAPPED_REWARDS = ("formula", "zero")


class StepCycleReward:
    """Bookkeeping of step cycles of module 1 and their reward.

    Parameters
    ----------
    start_level:
        Module 1's level that counts as the starting point (level 0: S limbs up, the
        paper's "maximum vertical position").
    max_cycle_ticks:
        A cycle that has not closed after this many ticks is closed ("capped").
    cycle_rule:
        ``"start"`` (the paper): a cycle closes when module 1 is at `start_level`.
        ``"return"``: it closes when module 1 is back at the level it had when the cycle
        began, so gaits that never visit level 0 are rewarded too (DESIGN.md §3).
        ``"period"``: it closes when module 1's (level, previous level) — the network's
        input — is back at the pair it had when the cycle began: one period of a periodic
        gait, so every tick of a steady gait gets the same reward (a deviation, see
        docs/learner.md).
    divisor:
        ``"paper"``: r = S / (ticks - 1), as printed in the paper; ``"ticks"``: r = S / ticks,
        the plain distance per tick. Empty steps get 0 either way.
    capped_reward:
        ``"formula"``: a capped cycle gets the same formula; ``"zero"``: it gets 0.
    """

    def __init__(
        self,
        start_level: int = 0,
        max_cycle_ticks: int = 12,
        cycle_rule: str = "start",
        divisor: str = "paper",
        capped_reward: str = "formula",
    ) -> None:
        check_choice(cycle_rule, "cycle_rule", CYCLE_RULES)
        check_choice(divisor, "divisor", DIVISORS, " (the env's reward_divisor)")
        check_choice(capped_reward, "capped_reward", CAPPED_REWARDS)
        self.max_cycle_ticks = check_int(max_cycle_ticks, "max_cycle_ticks", 2, MAX_TICKS)
        self.start_level = check_int(start_level, "start_level", 0)
        self.cycle_rule = cycle_rule
        self.divisor = divisor
        self.capped_reward = capped_reward
        self.last: dict | None = None
        self.reset(start_level, 0.0)

    def reset(self, level: int, x: float) -> None:
        """Start bookkeeping at tick 0 with module 1 at `level` and the body at `x`."""
        self.t0 = 0
        self.x0 = float(x)
        self.cycle_level = int(level) if self.cycle_rule != "start" else self.start_level
        self.level = self.cycle_prev = int(level)  # module 1's last level; the pair's second
        self.last = None

    def update(self, tick: int, level: int, x: float) -> dict | None:
        """Record module 1's level and the forward position after `tick`.

        Returns the cycle that this tick closes, as a dict (first/last tick, ticks,
        distance S, r, empty, capped), or None.
        """
        level, prev = int(level), self.level
        self.level = level
        if self.cycle_rule == "period":
            closes = (level, prev) == (self.cycle_level, self.cycle_prev)
        else:
            closes = level == self.cycle_level
        capped = not closes and tick - self.t0 >= self.max_cycle_ticks
        if not (closes or capped):
            return None
        ticks = tick - self.t0
        distance = float(x) - self.x0
        empty = ticks == 1
        if empty or (capped and self.capped_reward == "zero"):
            r = 0.0
        else:
            r = distance / (ticks - 1 if self.divisor == "paper" else ticks)
        cycle = {
            "first_tick": self.t0 + 1,
            "last_tick": int(tick),
            "ticks": ticks,
            "distance_m": distance,
            "r": float(r),
            "empty": empty,
            "capped": capped,
        }
        self.t0, self.x0 = int(tick), float(x)
        if self.cycle_rule in ("return", "period"):
            self.cycle_level, self.cycle_prev = level, prev
        self.last = cycle
        return cycle
