import numpy as np
import pytest
from scipy import stats

from multiped_lite.logic import (
    Experience,
    InputPredicate,
    OutputPredicate,
    SPISearch,
    Vocabulary,
)
from multiped_lite.logic.significance import compare_groups
from multiped_lite.logic.synthetic import planted_experience, random_experience
from multiped_lite.logic.table import EvidenceTable

GENERAL_0 = "∀i (input_1(i)=0, output(i)=back → r)"
GENERAL_1 = "∀i (input_1(i)=1, output(i)=forward → r)"
SPECIFIC_0 = "∀i (i=4, input_1(i)=0, output(i)=back → r)"
SPECIFIC_1 = "∀i (i=4, input_1(i)=1, output(i)=forward → r)"
PLANTED_VOC = dict(pattern="SLSLSL", n_levels=2, input_sizes=(2, 2))


@pytest.mark.parametrize("seed", range(6))
def test_planted_general_rule_and_module_exception(seed):
    voc = Vocabulary(**PLANTED_VOC)
    rules = SPISearch(voc, alpha=0.001).fit(planted_experience(1500, random_state=seed)).rules_
    by_formula = {r.formula: r for r in rules.accepted()}
    # both planted general rules, both module-4 exceptions, and nothing else
    assert set(by_formula) == {GENERAL_0, GENERAL_1, SPECIFIC_0, SPECIFIC_1}
    for g, s in [(GENERAL_0, SPECIFIC_0), (GENERAL_1, SPECIFIC_1)]:
        gen, spec = by_formula[g], by_formula[s]
        assert gen.scope == "general" and rules[gen.parent].is_root
        assert spec.scope == "module 4" and spec.module == 4
        assert spec.parent == gen.id  # the exception refines the general rule
        assert spec.maximal and not gen.maximal
        assert spec.estimate > gen.estimate > rules[gen.parent].estimate


@pytest.mark.parametrize("test", ["welch", "fisher"])
def test_other_tests_find_the_planted_rules(test):
    voc = Vocabulary(**PLANTED_VOC)
    for seed in range(3):
        exp = planted_experience(1500, random_state=seed)
        found = {
            r.formula for r in SPISearch(voc, alpha=0.001, test=test).fit(exp).rules_.accepted()
        }
        assert {GENERAL_0, GENERAL_1} <= found <= {GENERAL_0, GENERAL_1, SPECIFIC_0, SPECIFIC_1}
        if test == "welch":
            assert found == {GENERAL_0, GENERAL_1, SPECIFIC_0, SPECIFIC_1}


def _noise_rate(test, evidence, seeds, neuron_predicates=True, **kw):
    voc = Vocabulary("SLSLSL", 3, neuron_predicates=neuron_predicates)
    acc = cand = 0
    for seed in seeds:
        exp = random_experience(300, random_state=seed, **kw)
        s = SPISearch(voc, test=test, evidence=evidence, alpha=0.05).fit(exp)
        acc += len(s.rules_.accepted())
        cand += s.n_candidates_
    return acc / cand, cand


@pytest.mark.parametrize("test", ["mannwhitney", "welch"])
def test_noise_false_acceptances_stay_near_alpha(test):
    """Pure noise with rewards shared by the neurons and ticks of a cycle, 40 seeds."""
    rate, cand = _noise_rate(test, "cycle", range(40), skewed=True)
    assert cand > 1500
    assert 0.03 <= rate <= 0.07, rate


def test_noise_fisher_is_not_anticonservative():
    rate, _ = _noise_rate("fisher", "cycle", range(40), skewed=True)
    assert rate <= 0.06, rate


def test_record_level_evidence_overstates_shared_rewards():
    """Modules of a type acting together (as under per-type exploration) and cycles of
    several ticks: counting records as independent accepts far more noise than alpha,
    counting cycles does not. (Input refinements only: with modules acting together a
    rule naming one module never differs from its siblings, so it is never testable.)"""
    kw = dict(coordinated="SLSLSL", cycle_length=(3, 5), neuron_predicates=False)
    naive, _ = _noise_rate("mannwhitney", "record", range(30), **kw)
    cycle, _ = _noise_rate("mannwhitney", "cycle", range(30), **kw)
    assert naive > 0.12, naive
    assert 0.02 <= cycle <= 0.07, cycle


def _single_record_experience(seed, n=120, effect=0.6):
    """One neuron, every tick its own cycle: every record is an independent unit."""
    rng = np.random.default_rng(seed)
    exp = Experience(n_inputs=1)
    for t in range(1, n + 1):
        x = int(rng.integers(2))
        y = int(rng.integers(2))
        exp.record(t, [x], [y])
        exp.assign_reward(t, t, float(rng.normal() + effect * (x == 0 and y == 1)))
    return exp


def _groups(exp, test):
    voc = Vocabulary("L", 2, (2,))
    ev = EvidenceTable(voc, exp, test=test)
    back = OutputPredicate("back")
    k1 = ev.mask((InputPredicate(1, 0),), back).astype(float)[None]
    kp = ev.mask((), back).astype(float)[None]
    cmp = compare_groups(k1, kp - k1, ev.cnt, ev.sum_v, ev.G_vv, ev.G_vn, ev.G_nn, test, ev.shift)
    cols = exp.columns()
    is_back = cols["output"] == 1
    a = cols["reward"][is_back & (cols["inputs"][:, 0] == 0)]
    b = cols["reward"][is_back & (cols["inputs"][:, 0] == 1)]
    return cmp, a, b, ev


@pytest.mark.parametrize("seed", range(5))
def test_tests_reduce_to_classical_ones_for_independent_records(seed):
    exp = _single_record_experience(seed)
    cmp, a, b, _ = _groups(exp, "welch")
    ref = stats.ttest_ind(a, b, equal_var=False, alternative="greater")
    assert cmp.stat[0] == pytest.approx(ref.statistic, rel=1e-9)
    assert cmp.p_value[0] >= ref.pvalue - 1e-12  # min(n)-1 degrees of freedom: conservative
    cmp, a, b, _ = _groups(exp, "mannwhitney")
    ranks = stats.rankdata(exp.reward) / len(exp)
    m = exp.output == 1
    ra, rb = ranks[m & (exp.inputs[:, 0] == 0)], ranks[m & (exp.inputs[:, 0] == 1)]
    assert cmp.stat[0] == pytest.approx(stats.ttest_ind(ra, rb, equal_var=False).statistic)
    mw = stats.mannwhitneyu(a, b, alternative="greater").pvalue
    assert (cmp.p_value[0] < 0.05) == (mw < 0.05) or abs(mw - 0.05) < 0.03
    cmp, a, b, ev = _groups(exp, "fisher")
    table = [[np.sum(a > ev.threshold), np.sum(a <= ev.threshold)]]
    table.append([np.sum(b > ev.threshold), np.sum(b <= ev.threshold)])
    assert cmp.p_value[0] == pytest.approx(stats.fisher_exact(table, alternative="greater")[1])


def test_cycle_and_record_evidence_agree_without_shared_rewards():
    voc = Vocabulary("L", 2, (2,))
    exp = _single_record_experience(7, n=400)
    a = SPISearch(voc, evidence="cycle").fit(exp).rules_
    b = SPISearch(voc, evidence="record").fit(exp).rules_
    assert [r.formula for r in a] == [r.formula for r in b]
    for ra, rb in zip(a, b, strict=True):
        assert ra.p_value == pytest.approx(rb.p_value) if ra.p_value else rb.p_value is None
        assert ra.support == pytest.approx(rb.support)


def test_every_premise_predicate_must_matter():
    """input_2=0 happens only with input_1=0, and only input_2=0 pays. The rule
    (input_1=0, input_2=0, back) beats its parent (input_1=0, back) significantly but
    covers the same records as its sub-rule (input_2=0, back): it must be rejected."""
    rng = np.random.default_rng(0)
    exp = Experience(n_inputs=2)
    for t in range(1, 1201):
        x1 = int(rng.integers(2))
        x2 = int(rng.integers(2)) if x1 == 0 else 1
        y = rng.integers(0, 2, 2)
        exp.record(t, [x1, x2], y)
        r = 0.5 * np.sum((y == 1) & (x2 == 0)) + rng.normal(0, 0.3)
        exp.assign_reward(t, t, float(r))
    voc = Vocabulary("LL", 2, (2, 2))
    rules = SPISearch(voc, alpha=0.01).fit(exp).rules_
    found = {r.formula for r in rules.accepted()}
    assert "∀i (input_2(i)=0, output(i)=back → r)" in found
    assert "∀i (input_1(i)=0, output(i)=back → r)" in found
    assert "∀i (input_1(i)=0, input_2(i)=0, output(i)=back → r)" not in found
    ev = EvidenceTable(voc, exp)
    back = OutputPredicate("back")
    both = ev.mask((InputPredicate(1, 0), InputPredicate(2, 0)), back).astype(float)[None]
    parent = ev.mask((InputPredicate(1, 0),), back).astype(float)[None]
    assert ev.estimate(both)[1][0] > ev.estimate(parent)[1][0] + 0.1


def test_search_is_deterministic_and_ordered(tmp_path):
    voc = Vocabulary("SLSLSL", 3)
    exp = random_experience(400, random_state=5, contribution=lambda n, x, lv: (lv == 2) * 1.0)
    a = SPISearch(voc).fit(exp).rules_
    exp.save(tmp_path / "e.npz")
    b = SPISearch(voc).fit(Experience.load(tmp_path / "e.npz")).rules_
    assert a.same_as(b) and a.to_json() == b.to_json()
    assert [r.id for r in a] == list(range(len(a)))
    depths = [len(r.premise) for r in a]
    assert depths == sorted(depths)


def test_hyperparameters_limit_the_search():
    voc = Vocabulary(**PLANTED_VOC)
    exp = planted_experience(800, random_state=0)
    s = SPISearch(voc, min_support=10**6).fit(exp)
    assert not s.rules_.accepted() and s.n_candidates_ == 0
    s = SPISearch(voc, max_depth=1).fit(exp)
    assert s.rules_.accepted() and all(r.depth == 1 for r in s.rules_.accepted())
    s = SPISearch(voc, min_gain=10.0).fit(exp)
    assert not s.rules_.accepted()
    assert SPISearch(voc).fit(Experience(2)).rules_.rules == []
    with pytest.raises(ValueError, match="test"):
        SPISearch(voc, test="chi2").fit(exp)
    with pytest.raises(ValueError, match="evidence"):
        SPISearch(voc, evidence="tick").fit(exp)
    with pytest.raises(ValueError, match="alpha"):
        SPISearch(voc, alpha=1.5).fit(exp)
    with pytest.raises(ValueError, match="inputs outside"):
        SPISearch(Vocabulary("SLSLSL", 2, (1, 2))).fit(exp)
    assert "SPISearch(test='mannwhitney'" in repr(SPISearch(voc))


@pytest.mark.parametrize("seed", range(3))
def test_type_predicates_put_type_rules_between_general_and_module(seed):
    exp = planted_experience(1500, random_state=seed)
    voc = Vocabulary(**PLANTED_VOC, output_symbols="shared", type_predicates=True)
    rules = SPISearch(voc, alpha=0.001).fit(exp).rules_
    spec = [r for r in rules.accepted() if r.module is not None]
    assert {r.formula for r in spec} == {
        "∀i (i=4, input_1(i)=0, output(i)=y1 → r)",
        "∀i (i=4, input_1(i)=1, output(i)=y0 → r)",
    }
    for r in spec:
        parent = rules[r.parent]
        assert parent.scope == "type L"
        assert rules[parent.parent].scope == "general"
    acc = rules.accepted()
    n_type = sum(r.scope.startswith("type") for r in acc)
    n_gen = sum(r.scope == "general" for r in acc)
    assert n_type and f"({n_gen} general, {n_type} per type, {len(spec)} specific)" in repr(rules)


def test_shared_symbols_mix_types_in_general_rules():
    """DESIGN §3 'mixed pooling': with shared symbols the general rule pools the S modules
    (which do not matter) with the L modules and its estimate is diluted."""
    for seed in range(3):
        exp = planted_experience(1500, random_state=seed)
        typed = SPISearch(Vocabulary(**PLANTED_VOC), alpha=0.001).fit(exp).rules_
        shared = SPISearch(Vocabulary(**PLANTED_VOC, output_symbols="shared"), alpha=0.001)
        shared = shared.fit(exp).rules_
        g_typed = typed.find((InputPredicate(1, 0),), "back")
        g_shared = shared.find((InputPredicate(1, 0),), "y1")
        assert g_typed.n_records < g_shared.n_records  # only the L modules' records
        assert g_typed.estimate > 1.5 * g_shared.estimate


def test_gram_matrices_pairwise_equal_sparse():
    """Both ways of computing the per-cycle Gram matrices agree (small vs large data)."""
    rng = np.random.default_rng(0)
    n, m, C = 500, 13, 60
    inv = rng.integers(0, m, n)
    cyc = rng.integers(0, C, n)  # deliberately not sorted
    vc = rng.normal(size=n)
    a, b = EvidenceTable.__new__(EvidenceTable), EvidenceTable.__new__(EvidenceTable)
    a._pair_gram(inv, cyc, vc, m, np.bincount(cyc, minlength=C))
    b._sparse_gram(inv, cyc, vc, m, C)
    Mn = np.zeros((m, C))
    Mv = np.zeros((m, C))
    np.add.at(Mn, (inv, cyc), 1.0)
    np.add.at(Mv, (inv, cyc), vc)
    for name, ref in [("G_nn", Mn @ Mn.T), ("G_vn", Mv @ Mn.T), ("G_vv", Mv @ Mv.T)]:
        assert np.allclose(getattr(a, name), ref) and np.allclose(getattr(b, name), ref)


def test_search_explains_itself():
    voc = Vocabulary(**PLANTED_VOC)
    s = SPISearch(voc, alpha=0.001)
    assert "not fitted" in s.summary()
    s.fit(planted_experience(600, random_state=0))
    text = s.summary()
    assert "rewarded records" in text and "by chance" in text and "RuleSet(" in text
