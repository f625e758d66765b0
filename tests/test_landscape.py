"""One-move neighbours of a gait (`multiped_lite.landscape`), on the lite model."""

import numpy as np
import pytest

from multiped_lite import RobotSpec, make_env
from multiped_lite.landscape import Move, moves, neighbours, parse_gait, visited
from multiped_lite.policy import TablePolicy, evaluate

W1 = "000000/222222/202020"  # the walk with every S module down after module 1 came up
C = "000000/221212/202020"  # then S modules 3 and 5 at mid there: the best type-shared gait


@pytest.fixture(scope="module")
def env():
    e = make_env("lite")
    yield e
    e.close()


def _speed(env, text):
    g = parse_gait(text, RobotSpec())
    return evaluate(env, TablePolicy.from_gait(g, 3)).bl_per_s


def test_a_move_plays_the_gait_it_names(env):
    """From the walk, every S module `down` in input (0, 2) is the gait W1; from W1, the S
    modules but module 1 at `mid` there is C; both are faster than where they start."""
    walk = neighbours(env, "walk")
    assert len(walk) == 72 and walk == sorted(walk, key=lambda m: -m.bl_per_s)
    (to_w1,) = [m for m in walk if (m.group, m.inputs, m.level) == ("type S", (0, 2), 2)]
    # (the tables differ in inputs the gait never visits: the same steady gait, up to rounding)
    assert to_w1.bl_per_s == pytest.approx(_speed(env, W1), rel=1e-9)
    assert to_w1.bl_per_s > _speed(env, "walk")
    from_w1 = neighbours(env, W1, top=1)
    assert str(from_w1[0]) == "type S without module 1 at (0, 2) -> 1"
    assert from_w1[0].bl_per_s == pytest.approx(_speed(env, C), rel=1e-9)
    assert from_w1[0].bl_per_s > 1.2 * _speed(env, W1)
    assert all(m.bl_per_s < from_w1[0].bl_per_s for m in neighbours(env, W1)[1:])


def test_moves_change_one_visited_input_once_each():
    spec = RobotSpec()
    g = parse_gait("walk", spec)
    base = TablePolicy.from_gait(g, 3).table
    tables = []
    for m, pi in moves(g, spec):
        diff = np.argwhere((pi.table != base).any(axis=2))
        assert [tuple(d) for d in diff] == [m.inputs] and m.inputs in visited(g)
        tables.append(pi.table.tobytes())
    assert len(tables) == len(set(tables)) == 72
    assert isinstance(m, Move) and np.isnan(m.bl_per_s)


@pytest.mark.parametrize(
    "text, words",
    [
        ("000000/22222", "rows of 6 digits"),
        ("000000/222223", "levels must be in 0..2"),
        ("run", "give a name"),
    ],
)
def test_a_bad_gait_names_the_problem(text, words):
    with pytest.raises(ValueError, match=words):
        parse_gait(text, RobotSpec())
