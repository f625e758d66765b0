"""A module kept apart from its type: its own records, its own roots, rules naming it only."""

import numpy as np
import pytest

from multiped_lite import make_env
from multiped_lite.checkpoint import resume
from multiped_lite.config import KIT
from multiped_lite.logic import (
    Experience,
    NeuronPredicate,
    OutputPredicate,
    Rule,
    RuleSet,
    SPISearch,
    Vocabulary,
)
from multiped_lite.logic.network import LogicNetwork
from multiped_lite.logic.synthetic import planted_experience
from multiped_lite.train import train
from multiped_lite.widgets import RuleInspector

PLANTED_VOC = dict(pattern="SLSLSL", n_levels=2, input_sizes=(2, 2))
SPECIFIC_0 = "∀i (i=4, input_1(i)=0, output(i)=back → r)"


def _without(exp: Experience, neuron: int) -> Experience:
    head, arrays = exp.state()
    out = Experience.from_state(head, arrays)
    out.forget([neuron], before_tick=10**9)
    return out


def _rules(rules):
    return {r.formula: (r.estimate, r.n_records, r.support) for r in rules}


def test_experience_forgets_one_modules_past_only():
    exp = planted_experience(200, random_state=0)
    n, cols = len(exp), {k: v.copy() for k, v in exp.columns().items()}
    gone = exp.forget([3], before_tick=101)
    expected = (cols["neuron"] == 3) & (cols["tick"] < 101)
    assert gone == int(expected.sum()) > 0
    assert len(exp) == n - gone and exp.n_dropped == gone
    for k, v in exp.columns().items():
        assert np.array_equal(v, cols[k][~expected]), k
    assert exp.forget([3], before_tick=101) == 0


@pytest.mark.parametrize("incremental", [True, False])
def test_a_module_kept_apart_learns_from_its_own_records(incremental):
    voc = Vocabulary(**PLANTED_VOC)
    exp = planted_experience(1500, random_state=1)
    apart = SPISearch(voc, alpha=0.001, incremental=incremental).fit(exp, separate=[3]).rules_
    others = SPISearch(voc, alpha=0.001, incremental=incremental).fit(_without(exp, 3)).rules_
    # the rules not naming module 4 are exactly those of the robot without module 4
    assert _rules(r for r in apart if r.module != 4) == _rules(others)
    # module 4 has a root per output symbol of its type and its rules refine its own rules
    own = [r for r in apart if r.module == 4]
    roots = [r for r in own if r.is_root]
    assert sorted(r.conclusion.symbol for r in roots) == ["back", "forward"]
    assert all(r.p_value is None and r.parent is None for r in roots)
    assert SPECIFIC_0 in {r.formula for r in own if not r.is_root}
    for r in own:
        assert r.is_root or apart[r.parent].module == 4
    assert not any(r.is_root for r in apart.accepted())
    # roots of module 4 are the mean reward of its records only
    m4 = exp.columns(rewarded_only=True)
    back = m4["reward"][(m4["neuron"] == 3) & (m4["output"] == voc.level_of(3, "back"))]
    root = next(r for r in roots if r.conclusion.symbol == "back")
    assert root.n_records == len(back) and root.estimate == pytest.approx(back.mean())


def test_incremental_and_from_scratch_agree_when_a_module_is_kept_apart():
    voc = Vocabulary(**PLANTED_VOC)
    exp = planted_experience(900, random_state=2)
    inc = SPISearch(voc, alpha=0.01)
    inc.fit(exp)  # statistics built before the separation: the masks must be renewed
    a = inc.fit(exp, separate=(3,)).rules_
    b = SPISearch(voc, alpha=0.01, incremental=False).fit(exp, separate=[3]).rules_
    assert [r.formula for r in a] == [r.formula for r in b]
    assert [r.estimate for r in a] == pytest.approx([r.estimate for r in b], rel=1e-12)


def test_a_search_that_no_longer_keeps_a_module_apart_is_a_fresh_search():
    voc = Vocabulary(**PLANTED_VOC)
    exp = planted_experience(900, random_state=3)
    s = SPISearch(voc, alpha=0.01)
    s.fit(exp, separate=[3])
    again = s.fit(exp).rules_
    fresh = SPISearch(voc, alpha=0.01).fit(exp).rules_
    assert _rules(again) == _rules(fresh)


def test_only_the_search_makes_module_roots():
    voc = Vocabulary(**PLANTED_VOC)
    rules = SPISearch(voc, alpha=0.01).fit(planted_experience(600, random_state=0), separate=[3])
    rules = rules.rules_
    assert rules.meta["separate"] == [3]
    roots = [r for r in rules if r.is_root and r.premise]
    assert roots and all(r.root for r in roots)
    back = RuleSet.from_dict(rules.to_dict())
    assert [r.is_root for r in back] == [r.is_root for r in rules]
    assert "root of module 4" in roots[0].explain()
    # a hand-made rule naming a module, without parent or test, is a rule, not a root
    hand = Rule((NeuronPredicate(4),), OutputPredicate("back"), 0.5, 10, 4.0)
    assert not hand.is_root and not hand.to_dict().get("root")


def test_the_inspector_counts_what_the_search_counted_after_a_separation():
    net, _ = _kit_run({100: ["reverse:4"]}, ticks=400)
    insp = RuleInspector(net)
    for r in net.rules_:
        c = insp.covered(r.id)
        assert c["n_records"] == r.n_records, r.formula
        assert c["mean_reward"] == pytest.approx(r.estimate), r.formula
        if r.module is None:
            assert 4 not in c["by_module"], r.formula


def test_bad_separations_name_the_problem():
    voc = Vocabulary(**PLANTED_VOC)
    with pytest.raises(ValueError, match=r"separate=\[9\]: neurons are 0..5"):
        SPISearch(voc).fit(planted_experience(100, random_state=0), separate=[9])
    with pytest.raises(ValueError, match="unknown separate_on 'sometimes': use one of"):
        LogicNetwork(separate_on="sometimes")
    with pytest.raises(ValueError, match="mismatch_rate"):
        LogicNetwork(mismatch_rate=0)
    net = LogicNetwork(separate_on="mismatch", random_state=0)
    net.act([0, 0], 1)
    with pytest.raises(ValueError, match="info\\['levels'\\] has 4 modules, the network 6"):
        net.observe_step([0, 0], 0.0, {"levels": np.zeros(4, int)})


def _kit_run(faults_at, ticks=260, **kw):
    net = LogicNetwork("SLSLSL", 3, config=KIT.learner, random_state=3)
    res = train(make_env("lite"), net, ticks, seed=1, eval_every=0, faults_at=faults_at, **kw)
    return net, res


def test_a_broken_module_is_kept_apart_and_only_it_gets_rules_of_its_own():
    net, _ = _kit_run({100: ["reverse:4"]}, ticks=400)
    assert len(net.separated_) == 1
    j, since = net.separated_[0]
    assert j == 3 and 101 <= since <= 110  # the first tick it did not follow its command
    assert net.groups_[3] == "module 4" and net.separation_.apart == (3,)
    exp = net.experience_.columns()
    assert not np.any((exp["neuron"] == 3) & (exp["tick"] < since))  # its past is forgotten
    assert np.any((exp["neuron"] != 3) & (exp["tick"] < since))  # the others' is kept
    rules = net.rules_.accepted()
    assert {r.module for r in rules} <= {None, 4}
    # module 4 is decided by rules naming it (or explores), the others never by those
    for x in net.policy_table():
        for i, d in enumerate(n.greedy(x) for n in net.neurons_):
            if d.rule is not None:
                assert (d.rule.module == 4) == (i == 3), (x, i, d.rule.formula)


@pytest.mark.parametrize("faults_at", [{}, {100: ["friction:0.3"]}])
def test_healthy_modules_are_never_kept_apart(faults_at):
    net, res = _kit_run(faults_at)
    assert net.separated_ == [] and net.separation_.apart == ()
    assert len(res.cycles) > 20


def test_a_repaired_module_rejoins_its_type():
    net, _ = _kit_run({100: ["reverse:4"], 300: []}, ticks=500)
    assert net.separated_ == [] and net.separation_.apart == ()
    ((j, apart, since),) = net.rejoined_
    # apart from its first miss; back from after its last miss, within a window of the repair
    assert j == 3 and 101 <= apart <= 110 and 290 <= since <= 305
    assert net.groups_[3] == "L"
    exp = net.experience_.columns()
    assert not np.any((exp["neuron"] == 3) & (exp["tick"] < since))  # the broken module's past
    assert not any(r.root and r.premise for r in net.rules_)  # no roots of its own any more


@pytest.mark.parametrize("fault", ["stuck:4:0", "reverse:4", "amplitude:4:0.5"])
def test_a_module_still_broken_stays_apart(fault):
    # (a stuck module is only proven repaired when it is sent different levels and follows)
    net, _ = _kit_run({100: [fault]}, ticks=700)
    assert [j for j, _ in net.separated_] == [3] and net.rejoined_ == []


def test_resume_across_a_separation_and_a_repair_is_bitwise(tmp_path):
    path = tmp_path / "run.npz"
    schedule = {60: ["stuck:2:1"], 100: []}
    whole_net, whole = _kit_run(schedule, ticks=200)
    assert whole_net.rejoined_ and whole_net.rejoined_[0][0] == 1
    _kit_run(schedule, ticks=200, checkpoint_path=path, checkpoint_every=110)
    again = resume(path)
    for k in ("obs", "actions", "forward_m", "progress_m"):
        assert np.array_equal(getattr(again, k), getattr(whole, k)), k
    assert again.cycles == whole.cycles and again.rules_first_seen == whole.rules_first_seen


def test_resume_across_a_separation_is_bitwise(tmp_path):
    path = tmp_path / "run.npz"
    whole_net, whole = _kit_run({60: ["stuck:2:1"]}, ticks=200)
    assert whole_net.separated_ and whole_net.separated_[0][0] == 1
    _kit_run({60: ["stuck:2:1"]}, ticks=200, checkpoint_path=path, checkpoint_every=130)
    again = resume(path)
    for k in ("obs", "actions", "forward_m", "progress_m"):
        assert np.array_equal(getattr(again, k), getattr(whole, k)), k
    assert again.cycles == whole.cycles and again.rules_first_seen == whole.rules_first_seen
