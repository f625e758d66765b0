import numpy as np
import pytest

from multiped_lite.logic import InputPredicate, NeuronPredicate, OutputPredicate, Rule, RuleSet
from multiped_lite.logic.network import LogicNetwork
from multiped_lite.logic.neuron import LogicNeuron
from multiped_lite.logic.predicates import Vocabulary
from multiped_lite.logic.toys import PhaseToy, SyncToy, run


def _rules(voc):
    """Roots + a general rule and a module-4 exception in phase input_1=0."""
    x0 = InputPredicate(1, 0)
    spec = [
        ((), "forward", 0.0, None),
        ((), "back", 0.0, None),
        ((x0,), "back", 0.5, 1),
        ((x0,), "forward", 0.3, 0),
        ((NeuronPredicate(4), x0), "back", 0.1, 2),  # most specific, but lower
        ((NeuronPredicate(2), x0), "forward", 0.9, 3),
    ]
    rules = [
        Rule(prem, OutputPredicate(sym), est, 50, 20.0, None if par is None else 0.01, par, id=k)
        for k, (prem, sym, est, par) in enumerate(spec)
    ]
    return RuleSet(rules, voc)


def test_most_specific_rule_decides_per_output():
    voc = Vocabulary("SLSLSL", 3)
    rules = _rules(voc)
    n6 = LogicNeuron(5, voc, rules)
    n4 = LogicNeuron(3, voc, rules)
    n2 = LogicNeuron(1, voc, rules)
    d6 = n6.greedy([0, 1])
    assert d6.symbol == "back" and d6.rule.id == 2 and d6.reason == "rule"
    # module 4: its own rule for 'back' (0.1) overrides the general one (0.5) -> forward
    d4 = n4.greedy([0, 1])
    assert d4.symbol == "forward" and d4.rule.id == 3
    assert n4.values([0, 1])[2] == pytest.approx(0.1)
    assert n2.greedy([0, 2]).rule.id == 5
    assert "rule #5" in str(n2.greedy([0, 2]))
    text = n4.explain([0, 1])
    assert "module 4" in text and "#4" in text and "mid_L: no applicable rule" in text
    # no accepted rule applies in phase 1 (roots do not decide by default)
    assert n6.greedy([1, 0]).reason == "no rule"
    roots = LogicNeuron(5, voc, rules, use_roots=True)
    assert roots.greedy([1, 0]).reason == "rule" and roots.greedy([1, 0]).rule.is_root
    # an S module has none of these outputs
    assert LogicNeuron(0, voc, rules).greedy([0, 0]).reason == "no rule"
    assert "LogicNeuron(module 6, type L" in repr(n6)


def test_neuron_exploration():
    voc = Vocabulary("SLSLSL", 3)
    rules = _rules(voc)
    greedy = LogicNeuron(5, voc, rules, epsilon=0.0, random_state=0)
    assert {greedy.act([0, 0]).level for _ in range(50)} == {2}
    always = LogicNeuron(5, voc, rules, epsilon=1.0, random_state=0)
    assert {always.act([0, 0]).level for _ in range(100)} == {0, 1, 2}
    lost = LogicNeuron(5, voc, rules, epsilon=0.0, random_state=0)
    ds = [lost.act([2, 2]) for _ in range(100)]  # no rule applies: explore
    assert {d.level for d in ds} == {0, 1, 2} and all(d.reason == "no rule" for d in ds)
    # a given draw (explore?, which level), as the network's exploration passes it
    assert greedy.act([0, 0], (0.0, 0.5)).level == 2  # epsilon 0: no exploration
    d = LogicNeuron(5, voc, rules, epsilon=0.5).act([0, 0], (0.4, 0.1))
    assert (d.level, d.reason, d.rule) == (0, "explore", None)
    assert LogicNeuron(5, voc, rules, epsilon=0.5).act([0, 0], (0.6, 0.1)).reason == "rule"
    with pytest.raises(ValueError):
        LogicNeuron(6, voc)


def test_network_records_experience_and_learns_from_cycles():
    net = LogicNetwork("SLSLSL", 3, random_state=0)
    a = net.act(np.array([0, 2]), 1)
    assert a.shape == (6,) and a.dtype.kind == "i" and np.all((0 <= a) & (a < 3))
    net.act([1, 0], 2)
    assert len(net.experience_) == 12 and net.experience_.n_rewarded == 0
    assert net.observe_cycle(first_tick=1, last_tick=2, r=0.3, distance=1.0) == 12
    assert net.experience_.n_rewarded == 12 and net.n_cycles_ == 1
    assert "module 1" in net.explain() and "module 6" in net.explain(neuron=6)
    assert "module 2" in net.explain(obs=[0, 2], neuron=2)
    with pytest.raises(ValueError, match="inputs"):
        net.act([0, 3], 3)
    with pytest.raises(ValueError, match="expected 2 inputs"):
        net.act([0], 3)
    with pytest.raises(ValueError, match="unknown exploration 'boltzmann': use one of"):
        LogicNetwork(exploration="boltzmann")
    assert "LogicNetwork(pattern='SLSLSL'" in repr(net)


def _trace(drive, seed, exploration="gait", n=300):
    env = SyncToy(random_state=seed)
    net = LogicNetwork("SLSLSL", 3, env.input_sizes, exploration=exploration, random_state=seed)
    obs, _ = env.reset()
    actions, _ = drive(net, env, obs, range(1, n + 1))
    return actions, net


def test_same_seed_same_decisions_and_rules(drive):
    a1, n1 = _trace(drive, 3)
    a2, n2 = _trace(drive, 3)
    assert np.array_equal(a1, a2)
    assert n1.rules_.same_as(n2.rules_) and n1.rules_.to_json() == n2.rules_.to_json()
    a3, _ = _trace(drive, 4)
    assert not np.array_equal(a1, a3)


def test_type_exploration_moves_modules_of_a_type_together():
    net = LogicNetwork("SLSLSL", 3, exploration="type", random_state=1)
    net_n = LogicNetwork("SLSLSL", 3, exploration="neuron", random_state=1)
    together = differ = 0
    for t in range(1, 60):  # no rules yet: every decision explores
        a = net.act([t % 3, (t - 1) % 3], t)
        assert len(set(a[0::2])) == 1 and len(set(a[1::2])) == 1
        b = net_n.act([t % 3, (t - 1) % 3], t)
        together += len(set(b[0::2])) == 1
        differ += len(set(b[0::2])) > 1
    assert differ > 30  # the paper's per-neuron scheme rarely moves them together


def test_gait_variant_is_held_for_several_cycles():
    net = LogicNetwork(
        "SLSLSL", 3, exploration="gait", gait_prob=1.0, gait_hold=4, epsilon=0.0, random_state=2
    )
    obs = [[0, 2], [1, 0], [2, 1]]
    t = 0
    seen = []
    for _cycle in range(12):
        for x in obs:
            t += 1
            a = net.act(x, t)
            v = net.variant_
            if v is not None and tuple(x) == v["phase"]:
                idx = [i for i, c in enumerate("SLSLSL") if c == v["type"]]
                assert all(a[i] == v["level"] for i in idx)
                assert all(net.decisions_[i].reason == "gait variant" for i in idx)
        net.observe_cycle(t - 2, t, 0.1)
        seen.append(None if net.variant_ is None else dict(net.variant_))
    # a variant starts, counts down 4 cycles, stops for one cycle start, and so on
    lefts = [None if s is None else s["cycles_left"] for s in seen]
    assert lefts[:6] == [4, 3, 2, 1, None, 4]
    assert seen[0]["phase"] in {tuple(x) for x in obs}


def test_window_bounds_the_networks_memory():
    env = PhaseToy(random_state=0)
    net = LogicNetwork("SSSS", 3, env.input_sizes, exploration="neuron", window=200, random_state=0)
    run(net, env, 150)
    assert len(net.experience_) == 200


def test_fit_on_given_experience_and_rule_history():
    from multiped_lite.logic.synthetic import planted_experience

    net = LogicNetwork("SLSLSL", 2, (2, 2), alpha=0.001, random_state=0)
    net.fit(planted_experience(1500, random_state=0))
    assert len(net.rules_.accepted()) == 4
    assert all(net.stable_since(r.formula) == 1500 for r in net.rules_.accepted())
    assert net.greedy_action([0, 0])[3] == 1 and net.greedy_action([1, 1])[3] == 0
    table = net.policy_table()
    assert set(table) == {(0, 0), (0, 1), (1, 0), (1, 1)}


@pytest.mark.parametrize(
    "options",
    [{}, {"variant_scope": "both", "gait_prob": 0.5}, {"exploration": "neuron"}],
)
def test_checkpoint_state_resumes_bitwise(tmp_path, options, drive):
    """get_params / state_dict / load_state_dict (the checkpoint protocol of train.py)."""
    import copy
    import json

    env = SyncToy(random_state=5)
    net = LogicNetwork(
        "SLSLSL", 3, env.input_sizes, window=500, refit_every=2, random_state=5, **options
    )
    obs, _ = env.reset()
    _, obs = drive(net, env, obs, range(1, 151))
    state, arrays = net.state_dict()
    state = json.loads(json.dumps(state))  # must survive JSON
    np.savez(tmp_path / "ctl.npz", **arrays)
    with np.load(tmp_path / "ctl.npz", allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    twin = LogicNetwork(**json.loads(json.dumps(net.get_params())))
    twin.load_state_dict(state, arrays)
    assert twin.rules_.same_as(net.rules_) and twin.experience_.equals(net.experience_)
    env_copy = copy.deepcopy(env)
    a1, _ = drive(net, env, obs, range(151, 301))
    a2, _ = drive(twin, env_copy, obs, range(151, 301))
    assert np.array_equal(a1, a2)
    assert net.rules_.same_as(twin.rules_)


def test_greedy_fallback_where_no_rule_applies():
    net = LogicNetwork("SL", 3, random_state=0)
    for t in range(1, 40):  # one phase only: no rule narrower than the roots can win
        s_level = t % 3
        net.experience_.record(t, (0, 0), [s_level, 0])
        net.experience_.assign_reward(t, t, 0.01 * (s_level == 2))
    net.fit()
    assert not net.rules_.accepted(), "only the root rules"
    assert all(np.isnan(n.values((2, 2))).all() for n in net.neurons_)
    # the most general rules decide: S "down" has the best mean, L has only "forward"
    assert net.greedy_action((2, 2)).tolist() == [2, 0]
    assert net.greedy_action((2, 2), default_level=-1).tolist() == [-1, -1]
    rest = LogicNetwork("SL", 3, greedy_fallback="level0", random_state=0)
    assert rest.greedy_action((2, 2)).tolist() == [0, 0]
    with pytest.raises(ValueError, match="unknown greedy_fallback 'guess'"):
        LogicNetwork(greedy_fallback="guess")


def test_module_variants_are_played_by_single_modules():
    env = SyncToy(random_state=3)
    net = LogicNetwork(
        "SLSLSL",
        3,
        env.input_sizes,
        variant_scope="both",
        gait_prob=1.0,
        gait_hold=1,
        random_state=3,
    )
    seen = set()
    obs, _ = env.reset()
    for t in range(1, 401):
        obs, _, _, _, info = env.step(net.act(obs, t))
        if info["cycle"]:
            net.observe_cycle(**info["cycle"])
            if net.variant_ is not None:
                v = net.variant_
                assert v["level"] != net.neurons_[v["members"][0]].greedy(v["phase"]).level
                seen.add(v["type"])
    assert {"S", "L"} <= seen  # general (per type) variants ...
    assert {f"module {j}" for j in range(1, 7)} & seen  # ... and single-module ones
    with pytest.raises(ValueError, match="unknown variant_scope 'all'"):
        LogicNetwork("SL", 3, variant_scope="all")
