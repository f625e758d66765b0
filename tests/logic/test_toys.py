"""The two toy tasks of issue 4 ("Done when"), over several seeds."""

import numpy as np
import pytest

from multiped_lite.logic import InputPredicate
from multiped_lite.logic.network import LogicNetwork
from multiped_lite.logic.toys import PhaseToy, SyncToy, optimal_fraction, run


def test_toy_interfaces():
    env = PhaseToy()
    obs, info = env.reset()
    assert obs.tolist() == [0] and info == {}
    obs, score, term, trunc, info = env.step(env.optimal_action(0))
    assert score == 1.0 and info["cycle"] is None and not term and not trunc
    obs, score, _, _, info = env.step(env.optimal_action(1))
    assert info["cycle"]["first_tick"] == 1 and info["cycle"]["last_tick"] == 2
    assert abs(info["cycle"]["r"] - 1.0) < 0.3
    assert env.optimal_action(0).tolist() == [0, 0, 1, 0]
    sync = SyncToy(cycle_ticks=1, noise=0.0)
    sync.reset()
    almost = sync.optimal_action(0)
    almost[1] = 1
    assert sync.step(almost)[4]["cycle"]["r"] == 0.0
    assert sync.step(sync.optimal_action(1))[4]["cycle"]["r"] == 1.0


def _phase_run(seed):
    env = PhaseToy(random_state=seed)
    net = LogicNetwork(
        "SSSS", 3, env.input_sizes, exploration="neuron", epsilon=0.1, window=800, random_state=seed
    )
    curve = run(net, env, 1000, eval_every=10)
    return net, np.mean([c for t, c in curve if t > 800])


@pytest.fixture(scope="module")
def phase_runs():
    return [_phase_run(seed) for seed in range(6)]


def test_phase_toy_is_learned_to_95_percent(phase_runs):
    """4 modules, a 2-phase input, one right output per phase, module 3 different in
    phase 0 (mid instead of up). Greedy actions over the last 200 of 1000 ticks are
    optimal in >= 95% of (module, phase) pairs, averaged over 6 seeds."""
    scores = [score for _, score in phase_runs]
    assert np.mean(scores) >= 0.95, scores
    assert min(scores) >= 0.85, scores


@pytest.mark.parametrize("seed", range(6))
def test_phase_toy_general_rules_before_the_module_rule(phase_runs, seed):
    net, _ = phase_runs[seed]
    up0 = net.rules_.find((InputPredicate(1, 0),), "up")
    down1 = net.rules_.find((InputPredicate(1, 1),), "down")
    assert up0 is not None and down1 is not None and up0.is_general and down1.is_general
    d3 = net.neurons_[2].greedy([0])
    spec = d3.rule
    # the exception is decided by a rule naming module 3, the others by general rules
    assert d3.symbol == "mid" and spec.module == 3 and spec.scope == "module 3"
    for i in (0, 1, 3):
        assert net.neurons_[i].greedy([0]).symbol == "up"
    seen = net.first_seen_
    assert min(seen[up0.formula], seen[down1.formula]) < seen[spec.formula]
    assert seen[up0.formula] < net.stable_since(spec.formula)


def _sync_success(net, env):
    return float(
        np.mean(
            [
                np.all(net.greedy_action([p], default_level=-1) == env.optimal_action(p))
                for p in range(env.n_phases)
            ]
        )
    )


def _sync_runs(exploration, seeds, n=500):
    out = []
    for seed in seeds:
        env = SyncToy(random_state=seed)
        net = LogicNetwork(
            "SLSLSL", 3, env.input_sizes, exploration=exploration, epsilon=0.1, random_state=seed
        )
        curve = run(net, env, n, eval_every=50, evaluate=lambda m, e=env: _sync_success(m, e))
        out.append(curve[-1][1])
    return np.array(out)


def test_sync_toy_needs_coordinated_exploration():
    """Reward only when the S group and the L group switch together. Exploration shared
    within a type (and whole-gait variants) learns it; the paper's per-neuron scheme does
    not in the same time."""
    seeds = range(6)
    gait = _sync_runs("gait", seeds)
    per_type = _sync_runs("type", seeds)
    per_neuron = _sync_runs("neuron", seeds)
    assert gait.mean() >= 0.8, gait
    assert per_type.mean() >= 0.8, per_type
    assert per_neuron.mean() <= 0.25, per_neuron
    assert min(gait.mean(), per_type.mean()) > 3 * per_neuron.mean()


def test_optimal_fraction_counts_missing_rules_as_wrong():
    env = PhaseToy()
    net = LogicNetwork("SSSS", 3, env.input_sizes)
    assert optimal_fraction(net, env) == 0.0
