"""The paper's step-cycle reward, checked against cycles computed by hand."""

import pytest

from multiped_lite.reward import StepCycleReward


def run(rw, trace, level0=0, x0=0.0):
    """Feed (level, x) per tick 1..n; return the closed cycles."""
    rw.reset(level0, x0)
    out = []
    for t, (level, x) in enumerate(trace, start=1):
        c = rw.update(t, level, x)
        if c is not None:
            out.append(c)
    return out


def test_a_cycle_gets_distance_over_ticks_minus_one():
    # ticks 1..4 leave level 0 and come back: S = 0.09 m, r = S / (4 - 1)
    cycles = run(StepCycleReward(), [(1, 0.01), (2, 0.03), (2, 0.06), (0, 0.09)])
    assert len(cycles) == 1
    c = cycles[0]
    assert (c["first_tick"], c["last_tick"], c["ticks"]) == (1, 4, 4)
    assert c["distance_m"] == pytest.approx(0.09)
    assert c["r"] == pytest.approx(0.03)
    assert not c["empty"] and not c["capped"]


def test_empty_step_gets_zero():
    # module 1 holds its start level: every tick closes an empty cycle with r = 0
    cycles = run(StepCycleReward(), [(0, 0.02), (0, 0.05)])
    assert [(c["first_tick"], c["last_tick"], c["r"], c["empty"]) for c in cycles] == [
        (1, 1, 0.0, True),
        (2, 2, 0.0, True),
    ]
    assert cycles[1]["distance_m"] == pytest.approx(0.03)


def test_walk_like_sequence_scores_the_push_as_empty():
    # the 4-tick walk: push at level 0 (empty step), then lift/swing/lower
    trace = [(0, 0.05), (2, 0.05), (2, 0.05), (0, 0.05)] * 2
    cycles = run(StepCycleReward(), trace)
    assert [(c["first_tick"], c["last_tick"]) for c in cycles] == [(1, 1), (2, 4), (5, 5), (6, 8)]
    assert [c["r"] for c in cycles] == [0.0, 0.0, 0.0, 0.0]


def test_cap_closes_long_cycles():
    rw = StepCycleReward(max_cycle_ticks=3)
    cycles = run(rw, [(1, 0.01), (1, 0.02), (1, 0.04), (1, 0.05), (1, 0.06), (1, 0.07)])
    assert [(c["first_tick"], c["last_tick"], c["capped"]) for c in cycles] == [
        (1, 3, True),
        (4, 6, True),
    ]
    assert cycles[0]["r"] == pytest.approx(0.04 / 2)
    assert cycles[1]["r"] == pytest.approx(0.03 / 2)
    zero = run(StepCycleReward(max_cycle_ticks=3, capped_reward="zero"), [(1, 0.1)] * 3)
    assert zero[0]["r"] == 0.0 and zero[0]["capped"]


def test_divisor_ticks():
    cycles = run(StepCycleReward(divisor="ticks"), [(1, 0.02), (0, 0.04)])
    assert cycles[0]["r"] == pytest.approx(0.02)


def test_return_rule_closes_at_the_level_of_the_cycle_start():
    # a 2-tick gait that never visits level 0: down, mid, down, mid ...
    trace = [(2, 0.01), (1, 0.03), (2, 0.04), (1, 0.06), (2, 0.07)]
    assert run(StepCycleReward(), trace) == [], "the paper's rule never closes it"
    # from level 1 at reset, every return to the cycle's start level closes a cycle
    ret = run(StepCycleReward(cycle_rule="return"), trace, level0=1)
    assert [(c["first_tick"], c["last_tick"]) for c in ret] == [(1, 2), (3, 4)]
    assert ret[1]["distance_m"] == pytest.approx(0.03)
    assert ret[1]["r"] == pytest.approx(0.03)


def test_return_rule_after_a_cap_starts_from_the_current_level():
    trace = [(2, 0.01), (1, 0.03), (2, 0.04), (1, 0.06), (2, 0.07)]
    ret = run(StepCycleReward(cycle_rule="return", max_cycle_ticks=2), trace, level0=0)
    # ticks 1-2 never return to level 0: capped; the next cycle starts at level 1
    assert [(c["first_tick"], c["last_tick"], c["capped"]) for c in ret] == [
        (1, 2, True),
        (3, 4, False),
    ]


@pytest.mark.parametrize(
    "kwargs, word",
    [
        ({"cycle_rule": "sometimes"}, "cycle_rule"),
        ({"divisor": 3}, "divisor"),
        ({"capped_reward": "half"}, "capped_reward"),
        ({"max_cycle_ticks": 1}, "max_cycle_ticks"),
        ({"max_cycle_ticks": 2.5}, "max_cycle_ticks"),
    ],
)
def test_bad_parameters(kwargs, word):
    with pytest.raises((ValueError, TypeError), match=word):
        StepCycleReward(**kwargs)


def test_period_rule_closes_once_per_period_of_the_input_pair():
    # module 1 (at level 1 after reset) plays 1, 1, 0 again and again: level 1 recurs
    # within the period, so the "return" rule splits a period into an empty step and a
    # 2-tick cycle with twice the reward per tick; "period" waits for the (level, previous
    # level) pair of the cycle start and rewards every tick alike
    trace = [(lv, 0.01 * t) for t, lv in enumerate([1, 1, 0] * 4, start=1)]
    ret = run(StepCycleReward(cycle_rule="return", divisor="ticks"), trace, level0=1)
    assert {(c["ticks"], round(c["r"], 6)) for c in ret[1:]} == {(1, 0.0), (2, 0.01)}
    per = run(StepCycleReward(cycle_rule="period", divisor="ticks"), trace, level0=1)
    assert [(c["first_tick"], c["last_tick"]) for c in per[2:]] == [(3, 5), (6, 8), (9, 11)]
    assert all(c["r"] == pytest.approx(0.01) and not c["empty"] for c in per[2:])


def test_period_rule_standing_still_and_cap():
    # holding one level repeats the pair every tick: empty 1-tick cycles, r = 0
    still = run(StepCycleReward(cycle_rule="period"), [(0, 0.0)] * 3, level0=0)
    assert [(c["ticks"], c["r"], c["empty"]) for c in still] == [(1, 0.0, True)] * 3
    # from reset (pair (0, 0)) a 2-tick gait 1, 2, 1, 2 never comes back to (0, 0): the
    # first cycle is capped, then every cycle is one period from the pair at the cap
    trace = [(lv, 0.01 * t) for t, lv in enumerate([1, 2] * 5, start=1)]
    per = run(StepCycleReward(cycle_rule="period", max_cycle_ticks=4), trace, level0=0)
    assert [(c["first_tick"], c["last_tick"], c["capped"]) for c in per] == [
        (1, 4, True),
        (5, 6, False),
        (7, 8, False),
        (9, 10, False),
    ]
