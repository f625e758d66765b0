"""Learning on the 3D reference model: a short fixed-seed run walks, its rule base is ordered
as in the paper (rules pooled over modules before the narrower rules refining them), every
narrower rule being true of the module or type it names, and rules specific to one module
decide outputs of its greedy gait on the healthy robot.

A fixed-seed regression check, not a learning result: on other seeds the same budget often
ends lower (benchmarks/results has the figures over seeds)."""

import numpy as np
import pytest

from multiped_lite import RobotSpec
from multiped_lite.baselines.oracle import oracle
from multiped_lite.config import KIT
from multiped_lite.experiments import build
from multiped_lite.logic.predicates import NeuronPredicate, TypePredicate
from multiped_lite.train import train

SPEC = RobotSpec()


@pytest.fixture(scope="module")
def run():
    # gait variants played by one module alone: module-specific rules can appear
    env, net = build(KIT.replace(sim="bullet", learner={"variant_scope": "module"}))
    res = train(env, net, 1000, seed=0, eval_every=100)
    env.close()
    return net, res


def test_short_run_walks_forward_at_half_the_oracle(run):
    net, res = run
    o = oracle("bullet", SPEC).bl_per_s
    assert res.forward_m[-1] > 0
    assert res.final_greedy() >= 0.5 * o, (res.greedy, o)


def _covered(net, rule):
    """Records (rewarded) where the rule's premise and conclusion hold."""
    cols = net.experience_.columns(rewarded_only=True)
    m = rule.covers(net.vocabulary_, cols)
    return cols["neuron"][m], cols["reward"][m]


def test_pooled_rules_come_before_the_narrower_rules_refining_them(run):
    net, _ = run
    rules = net.rules_
    first = net.first_seen_
    by_id = {r.id: r for r in rules}
    refined = [r for r in rules.accepted() if r.parent is not None and not by_id[r.parent].is_root]
    assert refined, "no refinement of an accepted rule in the run"
    for r in refined:  # (the search re-runs every cycle: a rule's parent may change)
        assert r.estimate > by_id[r.parent].estimate
    narrower = [r for r in rules.accepted() if r.scope != "general"]
    assert narrower, "no rule specific to a module or a type"
    for r in narrower:
        parent = by_id[r.parent]
        # its parent is pooled, or narrower in the same way; up the chain a pooled rule
        # was there first (a root rule is there from the start)
        assert parent.scope in ("general", r.scope), (parent.formula, r.formula)
        pooled = next(q for q in rules.ancestors(r) if q.scope == "general")
        seen = -1 if pooled.is_root else first[pooled.formula]
        assert seen <= first[r.formula], (pooled.formula, r.formula)
        # true of what it names: its records are those of that module / type, and their
        # mean reward is its estimate, above the estimate of the pooled parent
        neurons, rewards = _covered(net, r)
        named = next(p for p in r.premise if isinstance(p, NeuronPredicate | TypePredicate))
        if isinstance(named, NeuronPredicate):
            assert set(neurons.tolist()) == {named.j - 1}
        else:
            types = {SPEC.module_types[i] for i in neurons.tolist()}
            assert types == {named.module_type}
        assert len(rewards) == r.n_records
        assert np.mean(rewards) == pytest.approx(r.estimate)
        assert r.estimate > parent.estimate and r.estimate > pooled.estimate


def test_module_rules_decide_in_the_greedy_gait_of_the_healthy_robot(run):
    """The step SPI is named for, on the healthy 3D robot: rules that name one module
    (``i=j``) decide outputs of the final greedy gait, each deciding only its module."""
    from multiped_lite.experiments.core import deciding_rules, env_of, greedy_speed

    net, _ = run
    env = env_of(KIT.replace(sim="bullet"))
    speed, phases = greedy_speed(env, net)
    env.close()
    assert len(phases) == speed.period
    deciding = deciding_rules(net, phases)
    assert deciding["module"], ("no module rule decides the greedy gait", deciding)
    for entry in deciding["module"]:
        j = int(entry["scope"].split()[1])
        assert {module for _, module in entry["cells"]} == {j}, entry
        assert f"i={j}" in entry["rule"]
