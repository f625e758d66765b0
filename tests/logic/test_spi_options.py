"""The search's configuration (issue 14: one place for every default) and its two options
beyond the paper's scheme (issue 17): the base depth and false-discovery control."""

import dataclasses
import json

import numpy as np
import pytest
from scipy import stats

from multiped_lite.logic import LearnerConfig, SPISearch, Vocabulary
from multiped_lite.logic.network import LogicNetwork
from multiped_lite.logic.options import SearchConfig
from multiped_lite.logic.planted import exception_data, exceptions_found, noise_rules
from multiped_lite.logic.predicates import InputPredicate, NeuronPredicate, OutputPredicate
from multiped_lite.logic.spi import bh_cutoff
from multiped_lite.logic.synthetic import planted_experience, random_experience
from multiped_lite.logic.table import EvidenceTable

PLANTED_VOC = dict(pattern="SLSLSL", n_levels=2, input_sizes=(2, 2))


# ---------------------------------------------------------------------------- one config
def test_the_config_is_the_search_s_one_set_of_defaults():
    voc = Vocabulary("SL")
    s = SPISearch(voc)
    assert s.config == SearchConfig() and (s.base_depth, s.fdr) == (1, "none")
    cfg = SearchConfig(alpha=0.01, min_support=8)
    s = SPISearch(voc, cfg, max_depth=2)  # options override the config's fields
    assert s.config == dataclasses.replace(cfg, max_depth=2) and s.alpha == 0.01
    assert s.get_params() == {**dataclasses.asdict(s.config), "binarize_at": None}
    s.alpha = 0.2  # an attribute set between fits makes a new config, checked
    assert s.config.alpha == 0.2 and cfg.alpha == 0.01
    net = LogicNetwork("SL", base_depth=2, fdr="bh")
    assert net.search_.config == SearchConfig(base_depth=2, fdr="bh")
    twin = LogicNetwork(**json.loads(json.dumps(net.get_params())))
    assert twin.search_.config == net.search_.config
    assert LearnerConfig().replace(base_depth=3).search.base_depth == 3


@pytest.mark.parametrize(
    "make, exc, words",
    [
        (lambda v: SPISearch(v, base_depth=0), ValueError, r"base_depth=0 .*1\.\.4"),
        (lambda v: SPISearch(v, base_depth=2.0), TypeError, "base_depth=2.0"),
        (lambda v: SPISearch(v, base_depth=5), ValueError, "base_depth=5"),
        (lambda v: SPISearch(v, fdr="holm"), ValueError, "unknown fdr 'holm': use one of none, bh"),
        (lambda v: SPISearch(v, fdr=True), ValueError, "unknown fdr True"),
        (lambda v: SPISearch(v, alhpa=0.1), TypeError, "unknown search option 'alhpa': .*alpha"),
        (lambda v: SPISearch(v, {"alpha": 0.1}), TypeError, "must be a SearchConfig"),
        (lambda v: setattr(SPISearch(v), "fdr", "by"), ValueError, "unknown fdr 'by'"),
        (lambda v: LogicNetwork("SL", base_depth=-1), ValueError, "base_depth=-1"),
    ],
)
def test_bad_search_options_are_named(make, exc, words):
    with pytest.raises(exc, match=words):
        make(Vocabulary("SL"))


def test_the_defaults_are_the_paper_s_scheme():
    """base_depth=1 and fdr="none" are today's search, whatever way they are given."""
    voc = Vocabulary(**PLANTED_VOC)
    exp = planted_experience(800, random_state=3)
    ref = SPISearch(voc, alpha=0.01).fit(exp).rules_
    for other in (
        SPISearch(voc, SearchConfig(alpha=0.01, base_depth=1, fdr="none")),
        SPISearch(voc, alpha=0.01, incremental=False),
    ):
        rules = other.fit(exp).rules_
        assert [(r.formula, r.parent, r.estimate) for r in rules] == [
            (r.formula, r.parent, r.estimate) for r in ref
        ]
    assert SearchConfig().base_depth == 1 and SearchConfig().fdr == "none"


# ---------------------------------------------------------------------------- base depth
def _below_root(exp, voc, unit, phase, level) -> bool:
    """Both one-predicate sub-rules of the exception estimate less than its root."""
    ev = EvidenceTable(voc, exp)
    y = OutputPredicate(voc.output_predicates[level].symbol)
    masks = [
        ev.mask(prem, y).astype(float)
        for prem in ((), (NeuronPredicate(unit),), (InputPredicate(1, phase),))
    ]
    _, (root, by_unit, by_phase) = ev.estimate(np.array(masks))
    return by_unit < root and by_phase < root


@pytest.mark.parametrize("seed", range(3))
def test_a_base_depth_reaches_exceptions_below_their_root(seed):
    voc, exp, truth = exception_data(4000, amplitudes=(0.9,) * 4, random_state=seed)
    paper = SPISearch(voc).fit(exp).rules_
    deep = SPISearch(voc, base_depth=2).fit(exp).rules_
    unreachable = [x for x in truth.exceptions if _below_root(exp, voc, *x)]
    assert unreachable, "the data plants exceptions whose sub-rules are below the root"
    for unit, phase, level in unreachable:
        premise = {NeuronPredicate(unit), InputPredicate(1, phase)}
        symbol = voc.output_predicates[level].symbol
        assert paper.find(premise, symbol) is None  # never tried: no sub-rule accepted
    found = [
        deep.find({NeuronPredicate(u), InputPredicate(1, p)}, voc.output_predicates[lv].symbol)
        for u, p, lv in unreachable
    ]
    found = [r for r in found if r is not None]  # (a rule set holds accepted rules and roots)
    assert found, "the base depth finds at least one exception the paper's scheme never tries"
    for r in found:
        parent = deep[r.parent]
        assert parent.is_root or parent.depth == 1
        assert r.estimate > parent.estimate and r.p_value < 0.05 and r.support >= 4
    assert exceptions_found(deep, truth) > exceptions_found(paper, truth)


def test_every_rule_of_a_deep_search_passes_the_tests_against_its_parent():
    voc, exp, _ = exception_data(3000, noise_input=True, random_state=1)
    rules = SPISearch(voc, base_depth=3).fit(exp).rules_
    assert len(rules.accepted()) > 8 and max(r.depth for r in rules) == 3
    for r in rules.accepted():
        parent = rules[r.parent]
        assert set(parent.premise) < set(r.premise) and parent.conclusion == r.conclusion
        assert r.estimate > parent.estimate and r.p_value < 0.05 and r.support >= 4
        for q in r.premise:  # every predicate matters
            sub = rules.find(set(r.premise) - {q}, r.conclusion)
            assert sub is None or sub.estimate < r.estimate


def test_deep_search_and_bh_agree_between_the_evidence_backends():
    voc, exp, _ = exception_data(6000, noise_input=True, random_state=1)
    kw = dict(base_depth=2, fdr="bh", alpha=0.1)
    a = SPISearch(voc, **kw).fit(exp).rules_
    b = SPISearch(voc, incremental=False, **kw).fit(exp).rules_
    assert [r.formula for r in a] == [r.formula for r in b] and len(a.accepted()) > 6
    assert np.allclose([r.estimate for r in a], [r.estimate for r in b])


# ---------------------------------------------------------------------------- BH
def test_bh_cutoff_is_scipy_s_procedure():
    rng = np.random.default_rng(0)
    for _ in range(50):
        k = int(rng.integers(1, 30))
        p = np.concatenate([rng.uniform(0, 0.01, k // 3), rng.uniform(0, 1, k - k // 3)])
        m = k + int(rng.integers(0, 20))  # untested hypotheses count with p = 1
        adjusted = stats.false_discovery_control(np.r_[p, np.ones(m - k)])[:k]
        assert np.array_equal(p <= bh_cutoff(p, m, 0.05), adjusted <= 0.05)
    assert bh_cutoff(np.array([0.2, 0.3]), 2, 0.05) == -1.0
    with pytest.raises(ValueError, match="m=1 hypotheses"):
        bh_cutoff(np.array([0.1, 0.2]), 1, 0.05)


def test_bh_rejects_noise_rules_that_plain_tests_accept():
    """Pure noise (rewards shared by a cycle's records): every accepted rule is false."""
    voc = Vocabulary("SLSLSL", 3)
    exp = random_experience(300, random_state=3)
    plain = SPISearch(voc).fit(exp)
    bh = SPISearch(voc, fdr="bh").fit(exp)
    assert len(plain.rules_.accepted()) >= 3  # noise that passes p < 0.05 on its own
    assert not bh.rules_.accepted()
    assert bh.n_fdr_rejected_ >= len([r for r in plain.rules_.accepted() if r.depth == 1])
    assert "Benjamini-Hochberg" in bh.summary()


def test_bh_keeps_the_planted_rules_and_drops_the_noise_input():
    voc, exp, truth = exception_data(12000, noise_input=True, random_state=0)
    plain = SPISearch(voc).fit(exp).rules_
    bh = SPISearch(voc, fdr="bh").fit(exp).rules_
    assert noise_rules(plain, truth) >= 2 and noise_rules(bh, truth) == 0
    general = {
        frozenset({InputPredicate(1, p)}): voc.output_predicates[lv] for p, lv in truth.general
    }
    for prem, y in general.items():
        assert bh.find(prem, y) is not None
