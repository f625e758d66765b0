"""Widget logic (no browser): rule inspector, module view, gait player, training dashboard."""

import numpy as np
import pytest

from multiped_lite.config import KIT
from multiped_lite.env import make_env
from multiped_lite.logic import LogicNetwork, RuleSet
from multiped_lite.logic.synthetic import planted_experience
from multiped_lite.robot import RobotSpec
from multiped_lite.train import train
from multiped_lite.widgets import (
    GaitPlayer,
    ModuleView,
    RuleInspector,
    TrainingDashboard,
    _png,
)

SPECIFIC_0 = "∀i (i=4, input_1(i)=0, output(i)=back → r)"
GENERAL_0 = "∀i (input_1(i)=0, output(i)=back → r)"


@pytest.fixture(scope="module")
def planted():
    """A network fitted on the planted task: 2 general rules, each refined for module 4."""
    exp = planted_experience(1500, random_state=0)
    net = LogicNetwork("SLSLSL", 2, input_sizes=(2, 2), random_state=0).fit(exp)
    return net, exp


@pytest.fixture(scope="module")
def typed():
    """Planted task with type predicates: some rules are type-specific."""
    exp = planted_experience(1500, random_state=1)
    net = LogicNetwork(
        "SLSLSL", 2, input_sizes=(2, 2), output_symbols="shared", type_predicates=True
    )
    return net.fit(exp), exp


def _kit_network(spec):
    return LogicNetwork(spec.pattern, spec.n_levels, config=KIT.learner, random_state=0)


@pytest.fixture(scope="module")
def dashboard():
    spec = RobotSpec()
    env = make_env("lite", spec=spec, **KIT.env.options())
    dash = TrainingDashboard(env, _kit_network(spec), seed=0, eval_every=100)
    res = dash.run(300, update_every=100)
    return dash, res


def test_inspector_filters_by_scope(planted, typed):
    net, exp = planted
    ins = RuleInspector(net, exp)
    forms = {s: {d["formula"] for d in ins.rows(scope=s)} for s in ("all", "general", "module")}
    assert SPECIFIC_0 in forms["module"] and SPECIFIC_0 not in forms["general"]
    assert GENERAL_0 in forms["general"] and GENERAL_0 not in forms["module"]
    assert forms["all"] == forms["general"] | forms["module"]
    assert all(d["scope"] == "module 4" for d in ins.rows(scope="module 4"))
    assert ins.rows(scope="module 2") == []
    assert not any(d["parent"] is None for d in ins.rows())  # roots only when asked
    assert len(ins.rows(roots=True)) == len(net.rules_)
    tnet, texp = typed
    tins = RuleInspector(tnet, texp)
    by_type = tins.rows(scope="type")
    assert by_type and all(d["scope"].startswith("type ") for d in by_type)
    spec_ids = {d["id"] for d in tins.rows(scope="specific")}
    assert spec_ids == {d["id"] for d in by_type} | {d["id"] for d in tins.rows(scope="module")}
    assert not spec_ids & {d["id"] for d in tins.rows(scope="general")}
    # root -> general -> type L -> module 4 (the type -> module hierarchy)
    leaf = tins.rows(scope="module")[0]["id"]
    assert [r.scope for r in tins.chain(leaf)] == ["general", "general", "type L", "module 4"]
    n_mod = len(tins.rows(scope="module"))
    assert f"{len(by_type)} type-specific, {n_mod} module-specific" in tins.summary.value
    with pytest.raises(ValueError, match="scope"):
        ins.rows(scope="special")
    with pytest.raises(ValueError, match="sort"):
        ins.rows(sort="name")


def test_inspector_sorts(planted):
    ins = RuleInspector(*planted)
    est = [d["estimate"] for d in ins.rows(sort="estimate")]
    assert est == sorted(est, reverse=True) and len(set(est)) > 1
    sup = [d["support"] for d in ins.rows(sort="support")]
    assert sup == sorted(sup, reverse=True)
    rows = ins.rows(sort="p_value", roots=True)
    p = [d["p_value"] for d in rows if d["p_value"] is not None]
    assert p == sorted(p) and rows[-1]["p_value"] is None  # roots (no test) last
    # the widget shows the same order
    ins.sort_w.value = "support"
    assert [v for _, v in ins.rule_w.options] == [d["id"] for d in ins.rows(sort="support")]


def test_inspector_chain_and_covered(planted):
    net, exp = planted
    ins = RuleInspector(net, exp)
    spec = next(r for r in net.rules_ if r.formula == SPECIFIC_0)
    chain = ins.chain(spec.id)
    assert [r.formula for r in chain][1:] == [GENERAL_0, SPECIFIC_0]
    assert chain[0].is_root and chain[1].parent == chain[0].id and chain[2].parent == chain[1].id
    for r in net.rules_:  # with the fitted experience: the rule's own statistics
        cov = ins.covered(r.id)
        assert cov["n_records"] == r.n_records
        assert cov["mean_reward"] == pytest.approx(r.estimate, rel=1e-12)
    cov = ins.covered(spec.id, limit=5)
    assert cov["by_module"] == {4: spec.n_records}
    assert set(cov["by_phase"]) <= {(0, 0), (0, 1)}
    assert len(cov["records"]) == 5
    assert all(d["module"] == 4 and d["output"] == "back" for d in cov["records"])
    ticks = [d["tick"] for d in cov["records"]]
    assert ticks == sorted(ticks, reverse=True)  # most recent first
    with pytest.raises(ValueError, match="no rule #99"):
        ins.chain(99)
    with pytest.raises(ValueError, match="no experience"):
        RuleInspector(net.rules_).covered(spec.id)


def test_inspector_widget_shows_selected_rule(planted):
    net, exp = planted
    ins = RuleInspector(net, exp)
    spec = next(r for r in net.rules_ if r.formula == SPECIFIC_0)
    ins.scope_w.value = "general"
    assert spec.id not in [v for _, v in ins.rule_w.options]
    ins.select(spec.id)  # switches the filter so the rule is visible
    assert ins.scope_w.value == "all" and ins.rule_w.value == spec.id
    assert "specialization chain" in ins.detail.value
    assert f"{spec.n_records} records" in ins.detail.value
    ins.scope_w.value = "module"
    assert "module 4" in ins.table.value and "general</td>" not in ins.table.value
    assert "application/vnd.jupyter.widget-view+json" in ins._repr_mimebundle_()
    with pytest.raises(TypeError, match="LogicNetwork or a RuleSet"):
        RuleInspector(exp)
    # a RuleSet read back from JSON works the same way
    again = RuleInspector(RuleSet.from_dict(net.rules_.to_dict()), exp)
    run_only = ("accepted_tick", "after_fault")  # (known from the network, not a rule set)

    def plain(rows):
        return [{k: v for k, v in d.items() if k not in run_only} for d in rows]

    assert plain(again.rows()) == plain(ins.rows(scope="all"))
    assert {d["accepted_tick"] for d in again.rows()} == {None}
    assert {d["accepted_tick"] for d in ins.rows()} == set(net.first_seen_.values())


def test_module_view_matches_greedy_action(planted):
    net, _ = planted
    view = ModuleView(net)
    cells = view.cells()
    assert len(view.phases) == 4
    for x in view.phases:
        levels = net.greedy_action(x)
        for j in range(1, 7):
            c = cells[(x, j)]
            assert c["level"] == levels[j - 1]
            d = net.neurons_[j - 1].greedy(x)
            assert c["rule"] == (None if d.rule is None else d.rule.id)
    # module 4 is decided by its own rules, module 2 by the general ones
    spec_ids = {r.id for r in net.rules_.specific()}
    assert {cells[(x, 4)]["rule"] for x in view.phases} <= spec_ids
    assert not {cells[(x, 2)]["rule"] for x in view.phases} & spec_ids
    view.module_w.value = 4
    assert "module 4" in view.detail.value and "by rule #" in view.detail.value
    view.module_w.value = 1  # an S module: no rule, the fallback decides
    assert "fallback" in view.detail.value
    with pytest.raises(ValueError, match="pattern"):
        ModuleView(net, RobotSpec(pattern="SLSL"))


def test_dashboard_is_train_and_updates(dashboard):
    dash, res = dashboard
    spec = RobotSpec()
    env = make_env("lite", spec=spec, **KIT.env.options())
    ref = train(env, _kit_network(spec), 300, seed=0, eval_every=100)
    assert np.array_equal(res.actions, ref.actions) and np.array_equal(res.obs, ref.obs)
    assert np.array_equal(res.forward_m, ref.forward_m) and res.greedy == ref.greedy
    assert res.cycles == ref.cycles and res.rules_first_seen == ref.rules_first_seen
    # rule counts recorded whenever they changed, at cycle closes
    closes = {c["last_tick"] for c in res.cycles}
    assert len(dash.counts) > 2 and all(c[0] in closes for c in dash.counts)
    assert all(a[1:] != b[1:] for a, b in zip(dash.counts, dash.counts[1:], strict=False))
    acc = dash.network.rules_.accepted()
    n_gen = sum(r.scope == "general" for r in acc)
    n_type = sum(r.scope.startswith("type ") for r in acc)
    n_mod = sum(r.scope.startswith("module ") for r in acc)
    assert n_gen + n_type + n_mod == len(acc)
    assert dash.counts[-1][1:] == (n_gen, n_type, n_mod)
    assert f"rules: {n_gen} general, {n_type} type, {n_mod} module" in dash.status.value
    assert "fault" not in dash.status.value  # a healthy run shows no fault
    assert "tick 300" in dash.status.value
    assert dash.image.value[:8] == b"\x89PNG\r\n\x1a\n"
    assert _png(dash.figure()) == dash.image.value  # drawing is deterministic too
    gait = dash.current_gait()
    table = dash.network.policy_table()
    x = next(iter(table))
    assert gait[x] == [dash.network.vocabulary_.symbol(i, lv) for i, lv in enumerate(table[x])]
    with pytest.raises(ValueError, match="update_every"):
        dash.run(10, update_every=0)


def test_gait_player_shows_ticks(dashboard):
    dash, res = dashboard
    player = dash.player()
    player.show(150)
    st = player.state(150)
    assert st["levels"] == res.actions[149].tolist()
    assert player.replay_ok  # the lite replay reproduced the recorded positions
    assert "tick 150" in player.info.value and f"{st['forward_m']:+.3f}" in player.info.value
    assert [f["module"] for f in st["fired"]] == [1, 2, 3, 4, 5, 6]
    assert str(res.decisions[149][1]) in [f["text"] for f in st["fired"]]
    png = player.image.value
    player.slider.value = 40
    assert "tick 40" in player.info.value and player.image.value != png
    # a history without the run's seed/sim: levels only, no replay
    hist = GaitPlayer({"actions": res.actions}, RobotSpec())
    assert hist.snapshot(5) is None and hist.state(5)["fired"] is None
    with pytest.raises(ValueError, match="outside 1..300"):
        player.show(301)
    with pytest.raises(ValueError, match="modules"):
        GaitPlayer({"actions": res.actions}, RobotSpec(pattern="SLSL"))


def test_widgets_follow_a_network_that_keeps_learning():
    exp = planted_experience(1500, random_state=2)
    net = LogicNetwork("SLSLSL", 2, input_sizes=(2, 2), random_state=0)
    ins, view = RuleInspector(net), ModuleView(net)
    assert ins.rows() == [] and ins.rule_w.value is None and "0 accepted rules" in ins.summary.value
    assert all(c["rule"] is None for c in view.cells().values())
    net.fit(exp)
    ins.refresh()
    view.refresh()
    assert {d["formula"] for d in ins.rows(scope="module")} >= {SPECIFIC_0}
    assert ins.rule_w.value is not None and "specialization chain" in ins.detail.value
    assert "#" in view.grid.value and any(c["rule"] is not None for c in view.cells().values())


def test_inspector_marks_exceptions():
    """Rules searched with exceptions: the exception rules are listed and marked."""
    from multiped_lite.logic import SPISearch
    from multiped_lite.logic.planted import exception_data

    voc, exp, _ = exception_data(16000, random_state=0)
    rules = SPISearch(voc, exceptions=True, fdr="bh", base_depth=2).fit(exp).rules_
    ins = RuleInspector(rules, exp)
    rows = [d for d in ins.rows(scope="module") if d.get("exception")]
    assert len(rows) >= 4 and all(d["scope"] == "module 3" for d in rows)
    assert ins.table.value.count(">exception<") == sum(r.exception for r in rules)
