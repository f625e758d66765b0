"""Incremental statistics (logic/statistics.py) against a from-scratch EvidenceTable."""

import numpy as np
import pytest
from scipy import stats

from multiped_lite.logic import Experience, SPISearch, Vocabulary
from multiped_lite.logic.cells import mid_ranks
from multiped_lite.logic.network import LogicNetwork
from multiped_lite.logic.statistics import CycleStatistics
from multiped_lite.logic.table import EvidenceTable

PATTERN = "SLSL"


def _growing(seed, ticks=300, window=None, exclude=0.0, reorder=False, n_levels=3):
    """An experience driven tick by tick, yielded after every closed cycle: rewards with
    ties, ticks never rewarded, optionally a window, excluded records (``only``) and two
    cycles rewarded out of order."""
    rng = np.random.default_rng(seed)
    n = len(PATTERN)
    exp = Experience(2, window=window)
    start, pending = 1, None
    for t in range(1, ticks + 1):
        levels = rng.integers(0, n_levels, n)
        exp.record(t, rng.integers(0, 3, 2), levels)
        if rng.random() >= 0.4:
            continue
        r = float(np.round(np.mean(levels[1::2] == n_levels - 1) + rng.normal(0, 0.5), 1))
        if rng.random() < 0.1:  # a span that never gets a reward
            start = t + 1
            continue
        only = None
        if rng.random() < exclude:
            only = [(s, i) for s in range(start, t + 1) for i in range(n) if rng.random() < 0.5]
        if reorder and pending is None and 100 < t < 200:
            pending = (start, t, r, only)  # rewarded after the next cycle
            start = t + 1
            continue
        exp.assign_reward(start, t, r, only=only)
        if pending is not None:
            exp.assign_reward(*pending)
            pending = None
        start = t + 1
        yield exp


def _final(seed, **kw):
    *_, exp = _growing(seed, **kw)
    return exp


def _recorded(ticks=300, **overrides):
    """The experience of a short training run of the kit learner on the lite robot."""
    from multiped_lite.config import KIT
    from multiped_lite.env import make_env
    from multiped_lite.train import train

    env = make_env("lite", spec=KIT.spec, **KIT.env.options())
    net = LogicNetwork("SLSLSL", 3, config=KIT.learner, random_state=1, **overrides)
    train(env, net, ticks, seed=1, eval_every=10**9)
    return net


def _assert_matches_table(voc, exp, test, evidence, rng):
    """CycleEvidence equals EvidenceTable: per-cell sums bitwise, cycle sums to rounding."""
    ref = EvidenceTable(voc, exp, test, evidence)
    st = CycleStatistics(voc)
    st.update(exp)
    ev = st.evidence(test, evidence)
    for name in ("n_records", "n_cells", "n_cycles", "shift"):
        assert getattr(ev, name) == getattr(ref, name), name
    for name in ("cell_neuron", "cell_inputs", "cell_level", "cell_symbol", "cnt", "sum_r"):
        assert np.array_equal(getattr(ev, name), getattr(ref, name)), name
    assert np.array_equal(ev.sum_v, ref.sum_v)
    if test == "fisher":
        assert ev.threshold == ref.threshold
    M = (rng.random((20, ev.n_cells)) < 0.4).astype(float)
    for a, b in zip(ev.estimate(M), ref.estimate(M), strict=True):
        assert np.array_equal(a, b, equal_nan=True)
    for s in np.unique(ev.cell_symbol):
        idx = np.flatnonzero(ev.cell_symbol == s)
        got, want = ev.block(idx), ref.block(idx)
        assert np.array_equal(got["G_nn"], want["G_nn"])
        for g in ("G_vn", "G_vv"):
            scale = max(1.0, np.abs(want[g]).max())
            assert np.allclose(got[g], want[g], rtol=1e-10, atol=1e-12 * scale), g
        whole = np.zeros((1, ev.n_cells))
        whole[0, idx] = 1.0
        assert np.array_equal(ev.support(whole), ref.support(whole))
        K1 = (rng.random((12, len(idx))) < 0.5).astype(float)
        a, b = ev.split(idx, K1), ref.split(idx, K1)
        assert np.array_equal(a.support, b.support)  # exact: integer cycle sums
        rows = np.arange(len(K1))
        ca, cb = a.compare(rows), b.compare(rows)
        for f in ("n1", "n0", "eff1", "eff0", "mean1", "mean0"):
            assert np.array_equal(getattr(ca, f), getattr(cb, f), equal_nan=True), f
        assert np.allclose(ca.stat, cb.stat, rtol=1e-9, atol=1e-12, equal_nan=True)
        if test != "fisher":  # (Fisher rounds deflated counts: the search rebuilds for it)
            assert np.allclose(ca.p_value, cb.p_value, rtol=1e-9, atol=1e-15)


@pytest.mark.parametrize("test", ["mannwhitney", "welch", "fisher"])
@pytest.mark.parametrize("evidence", ["cycle", "record"])
@pytest.mark.parametrize(
    "kw", [{}, {"window": 250}, {"exclude": 0.4}, {"reorder": True, "exclude": 0.2}]
)
def test_cycle_evidence_equals_evidence_table(test, evidence, kw):
    voc = Vocabulary(PATTERN, 3)
    exp = _final(3, **kw)
    assert exp.n_rewarded and (kw.get("window") is None or exp.n_dropped)
    if kw.get("exclude"):
        assert np.any(exp.cycle == -2)
    _assert_matches_table(voc, exp, test, evidence, np.random.default_rng(0))


@pytest.mark.parametrize("overrides", [{}, {"variant_scope": "both", "window": 900}])
def test_cycle_evidence_equals_evidence_table_on_a_recorded_run(overrides):
    net = _recorded(**overrides)
    rng = np.random.default_rng(1)
    for test in ("mannwhitney", "welch"):
        _assert_matches_table(net.vocabulary_, net.experience_, test, "cycle", rng)


def _state(st, test="mannwhitney"):
    """Everything a fit computes from the statistics, as flat arrays."""
    ev = st.evidence(test)
    out = {k: getattr(ev, k) for k in ("cnt", "sum_r", "sum_v", "cell_neuron", "cell_inputs")}
    out["shift"] = np.array([ev.shift, ev.n_cycles, ev.n_records])
    for s in np.unique(ev.cell_symbol):
        idx = np.flatnonzero(ev.cell_symbol == s)
        N, w = ev._patterns(idx)
        out[f"N{s}"], out[f"w{s}"] = N, w
    return out


@pytest.mark.parametrize(
    "kw", [{}, {"exclude": 0.3}, {"window": 200}, {"reorder": True}, {"n_levels": 2}]
)
def test_incremental_updates_equal_a_rebuild_bitwise(kw):
    """Cycle by cycle or at once: the same state, to the bit (what a resume relies on)."""
    voc = Vocabulary(PATTERN, kw.get("n_levels", 3), (3, 3))
    live = CycleStatistics(voc)
    for k, exp in enumerate(_growing(5, ticks=250, **kw)):
        live.update(exp)
        if k % 5:
            continue
        fresh = CycleStatistics(voc)
        fresh.update(exp)
        a, b = _state(live), _state(fresh)
        assert a.keys() == b.keys()
        for name in a:
            assert np.array_equal(a[name], b[name]), name
    if kw.get("window") is None and not kw.get("reorder"):
        assert live.n_rebuilds == 1  # really incremental
    else:
        assert live.n_rebuilds > 1


def test_statistics_rebuild_when_the_experience_changes():
    voc = Vocabulary(PATTERN, 3)
    st = CycleStatistics(voc)
    a, b = _final(1), _final(2)
    st.update(a)
    st.update(b)  # another experience
    assert st.n_rebuilds == 2 and st.n_records == b.n_rewarded
    st.update(b)
    assert st.n_rebuilds == 2
    b.clear()
    st.update(b)
    assert st.n_rebuilds == 3 and st.n_records == 0 and st.evidence().n_cells == 0
    with pytest.raises(ValueError, match="inputs"):
        st.update(Experience(3))
    with pytest.raises(ValueError, match="one output symbol"):
        ev = CycleStatistics(voc)
        ev.update(a)
        ev.evidence().split(np.arange(5), np.ones((1, 5)))


@pytest.mark.parametrize(
    "kw, search",
    [
        ({}, {}),
        ({"exclude": 0.3, "reorder": True}, {"test": "welch"}),
        ({"window": 300}, {"evidence": "record"}),
        ({}, {"types": True, "min_support": 2}),
    ],
)
def test_search_on_incremental_statistics_equals_from_scratch(kw, search):
    voc = Vocabulary(PATTERN, 3, type_predicates=search.pop("types", False))
    inc = SPISearch(voc, alpha=0.2, **search)
    ref = SPISearch(voc, alpha=0.2, incremental=False, **search)
    accepted = 0
    for k, exp in enumerate(_growing(11, ticks=400, **kw)):
        if k % 3:
            continue
        a, b = inc.fit(exp).rules_, ref.fit(exp).rules_
        accepted += len(a.accepted())
        assert inc.n_candidates_ == ref.n_candidates_ and inc.n_tests_ == ref.n_tests_
        assert len(a) == len(b)
        for x, y in zip(a.to_dict()["rules"], b.to_dict()["rules"], strict=True):
            p, q = x.pop("p_value"), y.pop("p_value")
            assert x == y  # formula, id, parent, records, estimate, support: exact
            assert (p is None) == (q is None) and (p is None or p == pytest.approx(q, rel=1e-9))
    assert accepted > 0


def test_mid_ranks_are_rankdata():
    rng = np.random.default_rng(0)
    r = np.round(rng.normal(size=40), 1)
    w = rng.integers(1, 5, 40)
    assert np.array_equal(mid_ranks(r, w), stats.rankdata(np.repeat(r, w))[np.cumsum(w) - 1])


def test_resumed_network_rebuilds_its_statistics_and_continues_bitwise(drive):
    """No window: the uninterrupted network updates its statistics cycle by cycle, the
    resumed twin rebuilds them from the saved experience; rules stay identical."""
    import copy
    import json

    from multiped_lite.logic.toys import SyncToy

    env = SyncToy(random_state=2)
    net = LogicNetwork("SLSLSL", 3, env.input_sizes, random_state=2)
    obs, _ = env.reset()
    _, obs = drive(net, env, obs, range(1, 201))
    state, arrays = net.state_dict()
    twin = LogicNetwork(**net.get_params())
    twin.load_state_dict(json.loads(json.dumps(state)), arrays)
    env_copy = copy.deepcopy(env)
    a1, _ = drive(net, env, obs, range(201, 401))
    a2, _ = drive(twin, env_copy, obs, range(201, 401))
    assert np.array_equal(a1, a2) and net.rules_.same_as(twin.rules_)
    assert net.search_._statistics.n_rebuilds == 1
    assert twin.search_._statistics.n_rebuilds == 1
    assert net.rules_.accepted()


def test_large_cell_spaces_map_cells_with_a_dict(monkeypatch):
    import multiped_lite.logic.statistics as statistics

    monkeypatch.setattr(statistics, "_DENSE_SPACE", 0)
    voc = Vocabulary(PATTERN, 3)
    st = CycleStatistics(voc)
    assert isinstance(st._slot_of, dict)
    for exp in _growing(4, ticks=120, exclude=0.2):
        st.update(exp)
    _assert_matches_table(voc, exp, "mannwhitney", "cycle", np.random.default_rng(2))
    fresh = statistics.CycleStatistics(voc)
    fresh.update(exp)
    a, b = _state(st), _state(fresh)
    assert all(np.array_equal(a[k], b[k]) for k in a)
