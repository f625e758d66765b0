"""Exceptions (``SearchConfig.exceptions``): a module's refinement accepted because it earns
significantly *less* than the shared rule it refines."""

import json

import numpy as np
import pytest
from scipy import stats

from multiped_lite.logic import SPISearch, Vocabulary
from multiped_lite.logic.index import RuleIndex
from multiped_lite.logic.network import LogicNetwork
from multiped_lite.logic.options import SearchConfig
from multiped_lite.logic.planted import exception_data
from multiped_lite.logic.predicates import InputPredicate, NeuronPredicate, OutputPredicate
from multiped_lite.logic.rules import Rule, RuleSet
from multiped_lite.logic.significance import compare_sums


def _lowered(truth):
    """Where the planted exception unit earns nothing with the general rule's level: the
    lowering exceptions ``(unit, phase, level)`` the data holds."""
    unit = truth.exceptions[0][0]
    return [(unit, phase, level) for phase, level in truth.general]


def test_exceptions_are_off_by_default_and_change_nothing_then():
    voc, exp, _ = exception_data(4000, amplitudes=(0.9,) * 4, random_state=0)
    plain = SPISearch(voc).fit(exp).rules_
    off = SPISearch(voc, exceptions=False).fit(exp).rules_
    assert SearchConfig().exceptions is False
    assert [r.to_dict() for r in plain] == [r.to_dict() for r in off]
    assert not any(r.exception for r in plain)
    assert all("exception" not in r.to_dict() for r in plain)  # files as before


@pytest.mark.parametrize("seed", range(3))
def test_the_planted_lowering_exceptions_are_found(seed):
    voc, exp, truth = exception_data(16000, amplitudes=(0.9,) * 4, random_state=seed)
    rules = SPISearch(voc, exceptions=True).fit(exp).rules_
    bh = SPISearch(voc, exceptions=True, fdr="bh").fit(exp).rules_
    true = {(NeuronPredicate(u), InputPredicate(1, p), lv) for u, p, lv in _lowered(truth)}
    false = [r for r in bh if r.exception and (*r.premise, r.level) not in true]
    assert len(false) <= 1, f"Benjamini-Hochberg keeps false exceptions: {false}"
    for unit, phase, level in _lowered(truth):
        symbol = voc.output_predicates[level].symbol
        r = rules.find({NeuronPredicate(unit), InputPredicate(1, phase)}, symbol)
        assert r is not None and r.exception, (unit, phase, level)
        assert bh.find(r.premise, r.conclusion).exception
        parent = rules[r.parent]
        assert parent.module is None and r.estimate < parent.estimate and r.p_value < 0.05
    plain = SPISearch(voc).fit(exp).rules_
    assert not any(
        plain.find({NeuronPredicate(u), InputPredicate(1, p)}, voc.output_predicates[lv].symbol)
        for u, p, lv in _lowered(truth)
    ), "without exceptions the search keeps no rule that lowers an estimate"


def test_an_exception_is_a_module_leaf_below_its_parent_and_every_sub_rule():
    voc, exp, _ = exception_data(6000, noise_input=True, random_state=2)
    rules = SPISearch(voc, exceptions=True).fit(exp).rules_
    exc = [r for r in rules if r.exception]
    assert len(exc) >= 4
    for r in exc:
        parent = rules[r.parent]
        assert r.module is not None and not r.maximal and not r.children
        assert not parent.exception and set(parent.premise) < set(r.premise)
        assert r.estimate < parent.estimate and r.p_value < 0.05 and r.support >= 4
        for q in r.premise:
            sub = rules.find(set(r.premise) - {q}, r.conclusion)
            assert sub is None or sub.estimate > r.estimate
    assert not any(rules[r.parent].exception for r in rules.accepted())
    assert "! = an exception" in rules.tree()
    assert "exception to rule" in exc[0].explain()


def test_both_tails_of_the_cluster_test_add_up_to_one():
    """Independent records (one per cycle), group means shifted both ways."""
    rng = np.random.default_rng(0)
    samples = [(rng.normal(d, 1, 12), rng.normal(0, 1, 15)) for d in np.linspace(-2, 2, 9)]

    def sums(group):
        return [np.array([f(a) for a in group]) for f in (np.size, np.sum, lambda a: a @ a)]

    x, y = sums([a for a, _ in samples]), sums([b for _, b in samples])
    zero = np.zeros(len(samples))
    args = (x[0], y[0], x[1], y[1], (x[0], y[0], zero), (x[1], y[1], zero, zero))
    args += ((x[2], y[2], zero), "welch")
    up = compare_sums(*args).p_value
    down = compare_sums(*args, alternative="less").p_value
    assert np.allclose(up + down, 1.0) and down[0] < 0.01 and up[-1] < 0.01
    for (a, b), p in zip(samples, down, strict=True):  # Welch's t, cycles' degrees of freedom
        t = (a.mean() - b.mean()) / np.sqrt(a.var(ddof=1) / a.size + b.var(ddof=1) / b.size)
        assert p == pytest.approx(stats.t.cdf(t, min(a.size, b.size) - 1), rel=1e-9)
    with pytest.raises(ValueError, match="alternative"):
        compare_sums(*args, alternative="two-sided")


def test_an_exception_lowers_a_level_only_where_another_rule_predicts_it():
    voc = Vocabulary.plain(2, [2], 2)
    y0 = OutputPredicate(voc.output_predicates[0].symbol)
    root = Rule((), y0, 0.5, 100, 50.0, id=0)
    general = Rule((InputPredicate(1, 1),), y0, 0.9, 40, 20.0, 0.01, parent=0, id=1)
    exc = Rule((NeuronPredicate(1), InputPredicate(1, 1)), y0, 0.1, 20, 10.0, 0.01, 1, 2)
    exc.exception = True
    lone = Rule((NeuronPredicate(2), InputPredicate(1, 0)), y0, 0.2, 20, 10.0, 0.01, 0, 3)
    lone.exception = True
    index = RuleIndex(RuleSet([root, general, exc, lone], voc), voc, use_roots=False)
    v1, rules1 = index.values(0, (1,))
    v2, _ = index.values(1, (1,))
    assert v1[0] == 0.1 and rules1[0] is exc and v2[0] == 0.9  # module 1 only
    assert np.isnan(index.values(1, (0,))[0][0])  # alone, an exception predicts nothing


def test_exceptions_survive_files_and_network_parameters():
    voc, exp, _ = exception_data(4000, amplitudes=(0.9,) * 4, random_state=0)
    rules = SPISearch(voc, exceptions=True).fit(exp).rules_
    back = RuleSet.from_dict(json.loads(rules.to_json()))
    assert back.same_as(rules) and sum(r.exception for r in back) >= 4
    bad = json.loads(rules.to_json())
    next(d for d in bad["rules"] if d.get("exception"))["exception"] = "yes"
    with pytest.raises(Exception, match="exception='yes' must be true or false"):
        RuleSet.from_dict(bad)
    net = LogicNetwork("SL", exceptions=True)
    assert net.search_.config.exceptions is True
    assert LogicNetwork(**json.loads(json.dumps(net.get_params()))).search_.config == (
        net.search_.config
    )
    with pytest.raises(TypeError, match="exceptions"):
        SPISearch(voc, exceptions="yes")


def test_an_exception_that_keeps_a_module_from_a_shared_rule_decides_its_cell():
    from multiped_lite.experiments.core import deciding_rules

    net = LogicNetwork("SLS")
    voc = net.vocabulary_
    roots = [
        Rule((), OutputPredicate(y.symbol), 0.1, 50, 20.0, id=k)
        for k, y in enumerate(voc.output_predicates)
    ]
    mid, down = (OutputPredicate(s) for s in ("mid_S", "down"))
    sym = [y.symbol for y in voc.output_predicates]
    general = Rule((InputPredicate(1, 0),), mid, 0.9, 40, 20.0, 0.01, sym.index("mid_S"), 6)
    other = Rule((InputPredicate(1, 0),), down, 0.5, 40, 20.0, 0.01, sym.index("down"), 7)
    exc = Rule((NeuronPredicate(1), InputPredicate(1, 0)), mid, 0.2, 20, 10.0, 0.01, 6, 8)
    exc.exception = True
    net._set_rules(RuleSet([*roots, general, other, exc], voc), 0)
    levels = net.greedy_action(np.array([0, 0]))
    assert voc.symbol(0, int(levels[0])) == "down" and voc.symbol(2, int(levels[2])) == "mid_S"
    found = deciding_rules(net, [(0, 0)])
    assert found["general"] == 2
    assert found["module"] == [
        {"id": 8, "scope": "module 1", "rule": str(exc), "cells": [[[0, 0], 1]], "exception": True}
    ]


@pytest.mark.parametrize("test", ["mannwhitney", "welch"])
def test_exceptions_agree_between_the_evidence_backends(test):
    voc, exp, _ = exception_data(6000, noise_input=True, random_state=1)
    kw = dict(exceptions=True, base_depth=2, fdr="bh", alpha=0.1, test=test)
    a = SPISearch(voc, **kw).fit(exp).rules_
    b = SPISearch(voc, incremental=False, **kw).fit(exp).rules_
    assert [(r.formula, r.exception) for r in a] == [(r.formula, r.exception) for r in b]
    assert sum(r.exception for r in a) >= 2
    assert np.allclose([r.p_value or 0 for r in a], [r.p_value or 0 for r in b])
