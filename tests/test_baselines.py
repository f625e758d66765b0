"""Baselines: Q-learning, the evolution strategy's tick budget, random and hand policies."""

import numpy as np
import pytest

from multiped_lite import RobotSpec, make_env
from multiped_lite.baselines.evolution import evolve
from multiped_lite.baselines.qlearning import QLearning
from multiped_lite.baselines.simple import RandomPolicy, hand_policy
from multiped_lite.policy import evaluate
from multiped_lite.train import train


@pytest.fixture(scope="module")
def env():
    e = make_env("bullet", spec=RobotSpec(pattern="SL"))
    yield e
    e.close()


def test_evolution_counts_every_evaluation_tick(env):
    res = evolve(env, 300, period=4, mu=2, lam=4, eval_cycles=2, seed=1)
    per_eval = (2 + 1) * 4
    assert res.ticks_used == res.evaluations * per_eval
    assert 300 <= res.ticks_used < 300 + per_eval
    assert res.curve[-1] == (res.ticks_used, res.best_bl_per_s)
    assert all(b >= a for (_, a), (_, b) in zip(res.curve[:-1], res.curve[1:], strict=True))
    assert res.best_table.shape == (4, 2)


def test_evolution_is_seeded(env):
    a = evolve(env, 120, mu=2, lam=4, seed=5)
    b = evolve(env, 120, mu=2, lam=4, seed=5)
    assert np.array_equal(a.best_table, b.best_table) and a.curve == b.curve


def test_qlearning_runs_online_and_is_deterministic(env):
    runs = [train(env, QLearning("SL", random_state=3), 120, eval_every=60) for _ in range(2)]
    assert np.array_equal(runs[0].actions, runs[1].actions)
    assert runs[0].greedy == runs[1].greedy
    assert len(runs[0].greedy) == 2


def test_qlearning_cycle_reward_and_joint_mode(env):
    q = QLearning("SL", mode="joint", reward="cycle", random_state=0)
    res = train(env, q, 80, eval_every=0)
    assert res.cycles and np.abs(q.q_).sum() > 0, "cycle rewards reached the table"
    with pytest.raises(ValueError, match="too large"):
        QLearning("SL" * 12, mode="joint")
    with pytest.raises(ValueError, match="mode"):
        QLearning(mode="central")


def test_random_and_hand_policies(env):
    spec = env.unwrapped.robot
    rnd = train(env, RandomPolicy("SL", random_state=0), 40, eval_every=10)
    assert rnd.greedy == [] and rnd.actions.min() >= 0 and rnd.actions.max() <= 2
    assert evaluate(env, hand_policy("walk", spec)).bl_per_s > 0.05


def test_every_controller_meets_the_protocol(env):
    """What train and checkpoints use (multiped_lite.controller), controller by controller."""
    from multiped_lite.baselines.hillclimb import HillClimb
    from multiped_lite.baselines.simple import FixedPolicy
    from multiped_lite.controller import (
        Checkpointable,
        Controller,
        ForRobot,
        Greedy,
        RuleLearner,
        StepObserver,
        class_path,
        controller_class,
    )
    from multiped_lite.logic import LogicNetwork

    spec = env.unwrapped.robot
    cases = [  # controller, (greedy, observes steps, for a robot, has rules, checkpoints)
        (QLearning("SL"), (True, True, True, False, True)),
        (HillClimb("SL"), (True, True, True, False, True)),
        (RandomPolicy("SL"), (False, False, True, False, True)),
        (FixedPolicy(hand_policy("walk", spec)), (True, False, False, False, False)),
        (LogicNetwork("SL"), (True, True, True, True, True)),
    ]
    for ctl, parts in cases:
        assert isinstance(ctl, Controller), ctl
        protocols = (Greedy, StepObserver, ForRobot, RuleLearner, Checkpointable)
        assert tuple(isinstance(ctl, p) for p in protocols) == parts, type(ctl).__name__
        if parts[-1]:
            assert controller_class(class_path(type(ctl))) is type(ctl)
    assert class_path(LogicNetwork) == "multiped_lite.logic:LogicNetwork", "its public home"
    assert not isinstance(object(), Controller)
