"""Widgets on rule scope and on a fault run: ModuleView's scope marks, rule estimates with
their unit, and the inspector, player and dashboard on a robot that breaks mid-run."""

import re

import numpy as np
import pytest

from multiped_lite.baselines.qlearning import QLearning
from multiped_lite.config import KIT
from multiped_lite.env import make_env
from multiped_lite.experiments.core import build
from multiped_lite.logic import LogicNetwork
from multiped_lite.logic.synthetic import planted_experience
from multiped_lite.robot import RobotSpec
from multiped_lite.train import train
from multiped_lite.widgets import (
    SCOPE_MARKS,
    GaitPlayer,
    ModuleView,
    RuleInspector,
    TrainingDashboard,
    fault_schedule,
    faults_during,
    scope_kind,
)

FAULT = {100: ["reverse:4"]}
TICKS = 200


@pytest.fixture(scope="module")
def typed():
    """The planted task with type predicates: known rules of all three scopes (module 4's
    own, the L modules' type rule, a general rule for the S modules)."""
    exp = planted_experience(1500, random_state=1)
    net = LogicNetwork(
        "SLSLSL", 2, input_sizes=(2, 2), output_symbols="shared", type_predicates=True
    )
    return net.fit(exp)


@pytest.fixture(scope="module")
def fault_run():
    """The dashboard trained through a fault in two calls (the switch after tick 100 falls
    on the second call's first tick), and `train`'s run of the same schedule."""
    env, net = build(KIT)
    dash = TrainingDashboard(env, net, seed=0, eval_every=100, faults_at=FAULT)
    dash.run(60, update_every=100)
    status_before = dash.status.value
    dash.run(40, update_every=100)  # ends at the switch: it acts from the next run on
    dash.run(TICKS - 100, update_every=100)
    ref_env, ref_net = build(KIT)
    ref = train(ref_env, ref_net, TICKS, seed=0, eval_every=100, faults_at=FAULT)
    return dash, ref, ref_net, status_before


def _grid_classes(html: str) -> list[list[str]]:
    """The scope class of every cell, row by row, from ModuleView's grid HTML."""
    rows = re.findall(r"<tr>(.*?)</tr>", html)
    return [re.findall(r'<td class="scope-(\w+)"', r) for r in rows if "scope-" in r]


def test_module_view_marks_cells_by_the_scope_of_the_deciding_rule(typed):
    view = ModuleView(typed)
    cells = view.cells()
    want = {1: "general", 2: "type", 3: "general", 4: "module", 5: "general", 6: "type"}
    for (x, j), c in cells.items():
        assert c["scope"] == want[j], (x, j)
        rule = typed.rules_[c["rule"]]
        assert scope_kind(rule) == c["scope"] and c["estimate"] == rule.estimate
        assert rule.input_conditions() == {1: x[0]}  # its input_1 (numbered from 1)
    # the grid: one row per phase, each cell lettered and coloured by that scope
    assert _grid_classes(view.grid.value) == [[want[j] for j in range(1, 7)]] * len(view.phases)
    letter, color, _ = SCOPE_MARKS["type"]
    assert f'style="background:{color}"' in view.grid.value
    assert f'<b class="scope-mark">{letter}</b>' in view.grid.value
    # the legend names the three scopes and the fallback
    legend = view.grid.value.split("mpl-scope-legend", 1)[1]
    for kind, (_, _, meaning) in SCOPE_MARKS.items():
        assert f"scope-legend-{kind}" in legend and meaning in legend
    assert "for this module only" in legend and "all modules of one type" in legend
    # the tooltip and the detail carry the estimate with its unit
    assert re.search(r'title="#\d+ \[module 4\] [^"]*, r=[\d.]+ m/tick"', view.grid.value)
    view.module_w.value = 2
    assert "[type L rule]" in view.detail.value and "m/tick" in view.detail.value
    assert re.search(r"r=[\d.]+ m/tick by #\d+", view.detail.value)  # per output level


def test_a_network_without_rules_is_all_fallback():
    net = LogicNetwork("SLSLSL", 2, input_sizes=(2, 2), random_state=0)
    view = ModuleView(net, unit="")
    assert {c["scope"] for c in view.cells().values()} == {"fallback"}
    assert set(sum(_grid_classes(view.grid.value), [])) == {"fallback"}
    with pytest.raises(TypeError, match="unit"):
        ModuleView(net, unit=None)


def test_inspector_estimates_carry_their_unit(typed):
    ins = RuleInspector(typed)
    assert "<th>r (m/tick)</th>" in ins.table.value
    leaf = ins.rows(scope="module")[0]
    ins.select(leaf["id"])
    assert f"r={leaf['estimate']:.4g} m/tick over" in ins.detail.value
    assert "mean reward " in ins.detail.value and "reward (m/tick)" in ins.detail.value
    chain = ins.detail.value.split("<ol>")[1].split("</ol>")[0]
    assert chain.count("m/tick") == len(ins.chain(leaf["id"]))
    plain = RuleInspector(typed, unit="")  # plain data: no unit
    assert "<th>r</th>" in plain.table.value and "m/tick" not in plain.detail.value


def test_fault_schedules_are_read_and_checked():
    spec = RobotSpec()
    assert fault_schedule(None, spec) == {}
    assert fault_schedule("reverse:4", spec) == {0: ["reverse:4"]}
    assert fault_schedule({"50": ["stuck:2:1"], 10: []}, spec) == {10: [], 50: ["stuck:2:1"]}
    sched = {0: ["reverse:4"], 100: []}
    assert [faults_during(sched, t) for t in (1, 100, 101)] == [["reverse:4"], ["reverse:4"], []]
    with pytest.raises(ValueError, match="module 7 is out of range"):
        fault_schedule({5: ["reverse:7"]}, spec)
    with pytest.raises(ValueError, match="outside the run"):
        fault_schedule({500: ["reverse:4"]}, spec, ticks=200)


def test_dashboard_trains_through_a_fault_as_train_does(fault_run):
    dash, ref, _, before = fault_run
    res = dash.result()
    assert np.array_equal(res.actions, ref.actions) and np.array_equal(res.obs, ref.obs)
    assert np.array_equal(res.forward_m, ref.forward_m)
    # every call of run ends with a greedy check too (ticks 60 and 100 here)
    assert [g for g in res.greedy if g[0] != 60] == ref.greedy and res.greedy[0][0] == 60
    assert res.rules_first_seen == ref.rules_first_seen and res.faults_at == FAULT
    assert dash.env.unwrapped.faults and str(dash.env.unwrapped.faults[0]) == "reverse:4"
    assert "tick 60" in before and "faults: none" in before
    assert "reverse:4 after tick 100" in before
    assert "faults: reverse:4" in dash.status.value
    kinds = [scope_kind(r) for r in dash.network.rules_.accepted()]
    n = [kinds.count(k) for k in ("general", "type", "module")]
    assert f"rules: {n[0]} general, {n[1]} type, {n[2]} module" in dash.status.value
    assert n[2] > 0  # the broken module got its own rules
    with pytest.raises(ValueError, match="faults_at must be a dict"):
        TrainingDashboard(*build(KIT), faults_at=["reverse:4"])
    with pytest.raises(ValueError, match="module 9 is out of range"):
        TrainingDashboard(*build(KIT), faults_at={5: ["reverse:9"]})


def test_player_replays_and_marks_a_fault_run(fault_run):
    dash, ref, _, _ = fault_run
    player = dash.player()
    assert player.faults == FAULT
    player.show(150)
    assert player.replay_ok  # replayed with the switch: the recorded positions
    assert player.state(150)["faults"] == ["reverse:4"] and player.state(100)["faults"] == []
    assert "faults now: reverse:4" in player.info.value
    assert "reverse:4 after tick 100" in player.info.value
    faulty = player.image.value
    player.show(100)
    assert "faults now: none" in player.info.value and player.image.value != faulty
    # a finished TrainResult with its schedule: the same player
    again = GaitPlayer(ref)
    assert again.faults == FAULT and again.snapshot(120) is not None and again.replay_ok
    # told the robot was healthy, the replay does not reproduce the run: levels only
    healthy = GaitPlayer({"actions": ref.actions, "forward_m": ref.forward_m}, RobotSpec())
    healthy.sim = "lite"  # (a mapping has no simulator; say it is a lite run)
    healthy.replay_ok = None
    assert healthy.snapshot(TICKS) is None and healthy.replay_ok is False


def test_player_of_a_robot_faulty_from_the_start():
    env = make_env("lite", faults=["reverse:2"])
    res = train(env, QLearning(random_state=0), 40, eval_every=0)
    assert res.faults_at == {}  # the env's own faults are not in the schedule
    told = GaitPlayer(res, faults=["reverse:2"])
    assert told.snapshot(40) is not None and told.replay_ok
    assert told.state(1)["faults"] == ["reverse:2"]
    untold = GaitPlayer(res)
    untold.show(40)
    assert untold.replay_ok is False and "faults=..." in untold.info.value


def test_inspector_opens_on_a_network_trained_through_a_fault(fault_run):
    _, ref, net, _ = fault_run
    ins = RuleInspector(net, faults=ref.faults_at)
    assert ins.fault_modules == {4}
    assert "reverse:4 after tick 100" in ins.summary.value
    assert [j + 1 for j, _ in net.separated_] == [4]
    assert "kept apart from its type: module 4 (from tick" in ins.summary.value
    rows = ins.rows()
    for d in rows:
        assert d["names_faulty_module"] == (d["scope"] == "module 4")
        assert d["after_fault"] == (d["accepted_tick"] > 100)
    named = [d for d in rows if d["names_faulty_module"]]
    assert named and all(d["after_fault"] for d in named)
    assert "module 4 (faulty)" in ins.table.value and "(after the fault)" in ins.table.value
    ins.select(named[0]["id"])
    assert "module 4" in ins.detail.value and "m/tick" in ins.detail.value
    # the same through the dashboard, and refused where the rules have no robot
    dash = fault_run[0]
    assert dash.inspector().faults == FAULT
    plain = LogicNetwork("SLSLSL", 2, input_sizes=(2, 2)).fit(planted_experience(300))
    assert RuleInspector(plain, faults={5: ["reverse:4"]}).fault_modules == {4}
    from multiped_lite.logic import Experience, SPISearch, Vocabulary

    voc = Vocabulary.plain(n_neurons=3, input_sizes=[2], n_levels=2)
    unit, x, y = [1, 2, 3] * 20, [[k % 2] for k in range(60)], [k % 2 for k in range(60)]
    exp = Experience.from_arrays(unit, x, y, [float(k % 2) for k in range(60)], vocabulary=voc)
    rules = SPISearch(voc).fit(exp).rules_
    assert RuleInspector(rules, exp, unit="").rows(roots=True)
    with pytest.raises(ValueError, match="no robot pattern"):
        RuleInspector(rules, faults=["reverse:1"])
