"""The online training loop."""

import numpy as np
import pytest

from multiped_lite import make_env
from multiped_lite.baselines.qlearning import QLearning
from multiped_lite.train import TrainResult, train


def test_history_is_consistent():
    env = make_env("bullet")
    res = train(env, QLearning(random_state=1), 100, eval_every=50)
    assert res.obs.shape == (100, 2) and res.actions.shape == (100, 6)
    assert np.cumsum(res.progress_m)[-1] == pytest.approx(res.forward_m[-1])
    assert [t for t, _ in res.greedy] == [50, 100]
    ticks = [(c["first_tick"], c["last_tick"]) for c in res.cycles]
    assert all(b[0] == a[1] + 1 for a, b in zip(ticks[:-1], ticks[1:], strict=True)), (
        "cycles tile the ticks"
    )
    assert res.controller_ms_per_tick > 0 and res.sim_ms_per_tick > 0
    with pytest.raises(ValueError, match="ticks"):
        train(env, QLearning(), 0)


def test_ticks_to_target_needs_the_speed_to_stay():
    r = TrainResult(
        "lite", "SL", 0, 4, np.zeros((4, 2)), np.zeros((4, 2)), np.zeros(4), np.zeros(4)
    )
    r.greedy = [(50, 0.1), (100, 0.9), (150, 0.5), (200, 0.95), (250, 1.0)]
    assert r.ticks_to(0.85) == 200
    assert r.ticks_to(0.05) == 50
    assert r.ticks_to(2.0) is None


def test_a_controller_is_checked_against_the_protocol_and_the_robot():
    env = make_env("lite")

    class NoCycles:
        def act(self, obs, tick):
            return np.zeros(6, dtype=np.int64)

    with pytest.raises(TypeError, match=r"has no method observe_cycle\(\)"):
        train(env, NoCycles(), 10)
    with pytest.raises(ValueError, match="controller for robot 'SL' with 3 levels cannot drive"):
        train(env, QLearning("SL"), 10)


def test_the_config_of_a_run_is_kept_on_its_result():
    from multiped_lite.config import KIT

    config = KIT.replace(pattern="SL", ticks=30, eval_every=0)
    env = make_env("lite", spec=config.spec, **config.env.options())
    res = train(env, QLearning("SL", random_state=0), 30, eval_every=0, config=config)
    assert res.config is config and res.extended(40).config is config
    assert train(env, QLearning("SL"), 30, eval_every=0).config is None


def test_trainer_steps_the_run_of_train():
    from multiped_lite.train import Trainer

    faults = {20: ["reverse:4"], 45: []}
    ref = train(make_env("lite"), QLearning(random_state=3), 60, eval_every=25, faults_at=faults)
    env = make_env("lite")
    trainer = Trainer(env, QLearning(random_state=3), 30, eval_every=25, faults_at={20: faults[20]})
    assert list(trainer.steps(until=10)) == list(range(1, 11)) and trainer.tick == 10
    part = trainer.so_far()
    assert part.ticks == 10 and np.array_equal(part.actions, ref.actions[:10])
    assert part.faults_at == {} and part.greedy == []  # the switch after tick 20 is to come
    trainer.run()
    assert trainer.tick == 30 and str(env.unwrapped.faults[0]) == "reverse:4"
    trainer.extend(60, faults_at={45: []})
    res = trainer.run()
    assert res is trainer.result and res.faults_at == faults and env.unwrapped.faults == ()
    assert np.array_equal(res.actions, ref.actions) and np.array_equal(res.obs, ref.obs)
    assert np.array_equal(res.forward_m, ref.forward_m) and res.cycles == ref.cycles
    # a greedy check ends every stretch (tick 30 too), the others are train's
    assert [g for g in res.greedy if g[0] != 30] == ref.greedy
    with pytest.raises(ValueError, match="already 60 ticks long"):
        trainer.extend(50)
    with pytest.raises(ValueError, match="tick 20 is done"):
        trainer.extend(70, faults_at={20: []})
    with pytest.raises(ValueError, match="until=80 is past the run's 60 ticks"):
        list(trainer.steps(until=80))


def test_a_switch_after_the_current_tick_is_made_by_extend():
    from multiped_lite.train import Trainer

    env = make_env("lite")
    trainer = Trainer(env, QLearning(random_state=0), 10, eval_every=0)
    trainer.run()
    trainer.extend(20, faults_at={10: ["stuck:2:1"]})  # after tick 10: acts from tick 11
    assert [str(f) for f in env.unwrapped.faults] == ["stuck:2:1"]
    ref = train(
        make_env("lite"), QLearning(random_state=0), 20, eval_every=0, faults_at={10: ["stuck:2:1"]}
    )
    assert np.array_equal(trainer.run().actions, ref.actions)
