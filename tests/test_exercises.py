"""The notebooks' self-checks (multiped_lite.exercises): right answers pass in any notation,
wrong ones fail, blank ones report "not answered yet", and no check cell shows its answer."""

from __future__ import annotations

import re
from pathlib import Path

import nbformat
import numpy as np
import pytest

from multiped_lite import RobotSpec, make_env
from multiped_lite.exercises import EXERCISES, check, normalize_formula, verdict
from multiped_lite.logic import (
    Experience,
    InputPredicate,
    NeuronPredicate,
    OutputPredicate,
    SPISearch,
    Vocabulary,
)
from multiped_lite.logic.synthetic import planted_experience

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("[0-9][0-9]_*.ipynb"))
CHECK = re.compile(r"""check\(\s*["'](\d\d\.\d)["']""")


def status(key, answer, **context):
    return verdict(key, answer, **context).status


@pytest.fixture(scope="module")
def planted():
    exp = planted_experience(n_ticks=1500, random_state=0)
    voc = Vocabulary("SLSLSL", n_levels=2, input_sizes=(2, 2))
    return exp, SPISearch(voc).fit(exp).rules_


@pytest.fixture(scope="module")
def random_exp():
    """Notebook 02's experience: 60 ticks of random levels on the lite robot."""
    env, rng, exp = make_env("lite", spec=RobotSpec()), np.random.default_rng(0), Experience(2)
    obs, _ = env.reset(seed=0)
    for t in range(1, 61):
        levels = rng.integers(0, 3, 6)
        exp.record(t, obs, levels)
        obs, _, _, _, info = env.step(levels)
        if info["cycle"] is not None:
            c = info["cycle"]
            exp.assign_reward(c["first_tick"], c["last_tick"], c["r"])
    return exp


@pytest.fixture(scope="module")
def kit_net():
    from multiped_lite.config import KIT
    from multiped_lite.experiments import build
    from multiped_lite.train import train

    env, net = build(KIT)
    train(env, net, 300, seed=0, eval_every=100)
    return net, KIT.env.options()


def test_unanswered_reports_and_computes_nothing(capsys):
    for key in EXERCISES:
        for blank in (None, "", set(), (None, None)):
            v = verdict(key, blank)  # no context needed: nothing is computed
            assert v.status == "unanswered" and "not answered yet" in v.message
    check("02.1", set())
    assert capsys.readouterr().out.strip() == "02.1 not answered yet: set my_modules"


def test_unknown_exercise_and_missing_context_are_named():
    with pytest.raises(KeyError, match="unknown exercise '99.9'"):
        verdict("99.9", 1)
    with pytest.raises(TypeError, match=r"needs exp=\.\.\."):
        verdict("02.2", (6, False))


def test_formula_notations_are_equivalent():
    a = normalize_formula("∀i (i=3, input_1(i)=0, output(i)=mid → r)")
    for other in (
        "∀i (i=3, input_1(i)=0, output(i)=mid -> r)",
        "forall i (input_1(i)=0, i=3, output(i)=mid -> r)",
        "(input_1(i) = 0,  i = 3, output(i) = mid => r)",
    ):
        assert normalize_formula(other) == a
    assert normalize_formula("∀i (i=3, output(i)=mid → r)") != a
    with pytest.raises(ValueError, match="one arrow"):
        normalize_formula("mid")


def test_01_paper_reward_function():
    def right(d, first, last):
        return 0.0 if first == last else d / (last - first)

    assert status("01.1", right) == "right"
    assert status("01.1", lambda d, first, last: d / (last - first)) == "wrong"  # empty steps
    assert status("01.1", lambda d, first, last: d / (last - first + 1)) == "wrong"
    assert status("01.1", 0.5) == "wrong"
    assert status("01.2", "reversed") == "right"
    assert status("01.2", "walk") == "wrong"


def test_02_predicates_and_records(random_exp):
    exp = random_exp
    assert status("02.1", {2, 4, 6}) == "right"
    assert status("02.1", [6, 4, 2]) == "right"
    assert status("02.1", {1, 3, 5}) == "wrong"
    last = bool(exp.rewarded[-1])
    assert status("02.2", (6, last), exp=exp) == "right"
    assert status("02.2", (6, not last), exp=exp) == "wrong"
    assert status("02.2", (36, last), exp=exp) == "wrong"
    voc = Vocabulary("SLSLSL", 3)
    sym = voc.symbol_table[exp.neuron, exp.output]
    m = voc.mask(OutputPredicate("down"), exp.neuron, exp.inputs, sym)
    m &= voc.mask(InputPredicate(2, 1), exp.neuron, exp.inputs, sym)
    assert status("02.3", int(m.sum()), exp=exp) == "right"
    assert status("02.3", int(m.sum()) + 1, exp=exp) == "wrong"


def test_03_rules_estimate_and_support(planted):
    exp, rules = planted
    assert status("03.1", ("back", 5), rules=rules) == "right"
    assert status("03.1", ("back", 7), rules=rules) == "wrong"  # module 4's rule
    assert status("03.1", ("forward", 5), rules=rules) == "wrong"
    r4 = rules.find([InputPredicate(1, 1)], "forward")
    assert status("03.2", r4.estimate, exp=exp) == "right"
    assert status("03.2", r4.estimate + 0.01, exp=exp) == "wrong"
    r7 = rules.find([NeuronPredicate(4), InputPredicate(1, 0)], "back")
    assert status("03.3", r7.support, exp=exp) == "right"  # the definition = SPI's support
    assert status("03.3", r7.n_records, exp=exp) == "wrong"
    assert "number of records" in verdict("03.3", r7.n_records, exp=exp).message


def test_04_search(planted):
    _, rules = planted
    parent = rules.find([NeuronPredicate(4), InputPredicate(1, 1)], "forward").parent
    assert status("04.1", parent, rules=rules) == "right"
    assert status("04.1", parent + 1, rules=rules) == "wrong"
    assert status("04.2", 10) == "right"
    assert status("04.2", 5) == "wrong"
    assert status("04.3", 0) == "right"
    assert status("04.3", 2) == "wrong"


def test_05_formula_bug_and_words(toy_net):
    right = "∀i (i=3, input_1(i)=0, output(i)=mid → r)"
    assert status("05.1", right, net=toy_net) == "right"
    assert status("05.1", right.replace("→", "->"), net=toy_net) == "right"
    # accepted, but not the rule that decides module 3 in phase 0 (the phase is missing)
    assert status("05.1", "∀i (i=3, output(i)=mid → r)", net=toy_net) == "wrong"
    assert status("05.1", "mid", net=toy_net) == "wrong"
    for word in ("outputs", "rewards", "reward", " Levels.", "actions"):
        assert status("05.2", word) == "right", word
    assert status("05.2", "inputs") == "wrong"


def test_05_and_06_robot(kit_net):
    net, options = kit_net
    n_specific = len(net.rules_.specific())
    assert status("05.3", n_specific, net=net) == "right"
    assert status("05.3", n_specific + 1, net=net) == "wrong"
    from multiped_lite.policy import evaluate

    period = evaluate(make_env("lite", **options), net.greedy_action).period
    assert status("06.1", period, net=net, env_options=options) == "right"
    assert status("06.1", period + 1, net=net, env_options=options) == "wrong"
    named = [status("06.2", g, net=net, env_options=options) for g in ("walk", "reversed", "none")]
    assert named.count("right") == 1


def test_07_to_09_computed_truths():
    from multiped_lite.gaits import play

    lite, bullet = (play(make_env(s), "walk", 10, seed=0).bl_per_cycle for s in ("lite", "bullet"))
    assert status("07.1", lite / bullet) == "right"
    assert status("07.1", bullet / lite) == "wrong"
    spec12 = RobotSpec(pattern="SL" * 6)
    assert status("08.1", 3**12, spec=spec12) == "right"
    assert status("08.1", 2**12, spec=spec12) == "wrong"
    assert status("08.2", (2 + 1) * 4 * 16) == "right"
    assert status("08.2", 2 * 4 * 16) == "wrong"
    assert status("09.1", "forward") == "right"
    assert status("09.1", " Forward") == "right"
    assert status("09.1", "back") == "wrong"
    healthy, faulty = (
        play(make_env("lite", faults=f), "walk", 10, seed=0).bl_per_cycle
        for f in ([], ["reverse:4"])
    )
    assert status("09.2", faulty / healthy) == "right"
    assert status("09.2", 1 - faulty / healthy) == "wrong"


def _check_cells(path):
    nb = nbformat.read(path, as_version=4)
    return [c.source for c in nb.cells if c.cell_type == "code" and CHECK.search(c.source)]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_checks_hide_their_answers(path):
    cells = _check_cells(path)
    assert cells, f"{path.name} has no self-checked exercise"
    for src in cells:
        code = [ln for ln in src.splitlines() if ln.strip() and not ln.startswith("from ")]
        assert len(code) == 1 and code[0].startswith("check("), src  # the check call only
        key = CHECK.search(src).group(1)
        assert key in EXERCISES and key.startswith(path.name[:2])


def test_every_exercise_is_used_by_its_notebook():
    used = {CHECK.search(s).group(1) for p in NOTEBOOKS for s in _check_cells(p)}
    assert used == set(EXERCISES)
