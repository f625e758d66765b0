"""Bad input to the logic package (experience, network, search, rules) gives one clear error
naming the value and its range, before anything changes; valid input of every kind (numpy
integers, int16 boundaries, None defaults) keeps working.

Each row of a table is one case: what is called, the exception type, and words (a regex)
the one-line message must hold.
"""

import json

import numpy as np
import pytest

from multiped_lite import RobotSpec, make_env
from multiped_lite.checkpoint import CheckpointError, resume
from multiped_lite.logic import (
    Experience,
    FormatError,
    LogicNetwork,
    LogicNeuron,
    RuleSet,
    SPISearch,
    Vocabulary,
)
from multiped_lite.logic.synthetic import planted_experience
from multiped_lite.train import train

SIX = dict(pattern="SLSLSL", n_levels=3)


def _case(id_, call, exc, words):
    return pytest.param(call, exc, words, id=id_)


def _exp6(**kw):
    return Experience(2, **SIX, **kw)


def _recorded(ticks=6, **kw):
    """An experience of 'SLSLSL' with `ticks` ticks recorded and the first ones rewarded."""
    exp = _exp6(**kw)
    for t in range(1, ticks + 1):
        exp.record(t, [t % 3, (t + 1) % 3], [t % 3] * 6)
    exp.assign_reward(1, max(1, ticks // 2), 0.5)
    return exp


def _net(**kw):
    return LogicNetwork("SLSL", random_state=3, **kw)


# ---------------------------------------------------------------------- the API table
API_CASES = [
    # Experience.record / append: values the columns cannot hold or the robot does not have
    _case(
        "record-level-9",
        lambda: _exp6().record(1, [0, 0], [9, 0, 0, 0, 0, 0]),
        ValueError,
        r"outputs=\[9, 0, 0, 0, 0, 0\] at tick 1: value 9 outside 0\.\.2",
    ),
    _case(
        "record-level-negative",
        lambda: _exp6().record(1, [0, 0], [-1, 0, 0, 0, 0, 0]),
        ValueError,
        "value -1 outside 0..2",
    ),
    _case(
        "record-int16-wrap",
        lambda: Experience(2).record(1, [0, 0], [70000, 0]),
        ValueError,
        r"outputs=\[70000, 0\] at tick 1: value 70000 outside 0\.\.32767",
    ),
    _case(
        "record-int16-just-over",
        lambda: Experience(2).record(1, [32768, 0], [0, 0]),
        ValueError,
        r"inputs=\[32768, 0\] .*value 32768",
    ),
    _case(
        "record-level-float",
        lambda: _exp6().record(1, [0, 0], [1.7] * 6),
        TypeError,
        r"outputs=\[1\.7, .* must be integers, got dtype float64",
    ),
    _case(
        "record-level-nan",
        lambda: _exp6().record(1, [0, 0], [np.nan] * 6),
        TypeError,
        r"outputs=\[nan, ",
    ),
    _case(
        "record-level-bool",
        lambda: Experience(2).record(1, [0, 0], [True, False]),
        TypeError,
        r"outputs=\[True, False\].*dtype bool",
    ),
    _case(
        "record-input-negative",
        lambda: _exp6().record(1, [-3, 0], [0] * 6),
        ValueError,
        r"inputs=\[-3, 0\] at tick 1: value -3",
    ),
    _case(
        "record-input-float",
        lambda: _exp6().record(1, [0.5, 0], [0] * 6),
        TypeError,
        r"inputs=\[0\.5, 0\.0\]",
    ),
    _case("record-tick-float", lambda: _exp6().record(2.7, [0, 0], [0] * 6), TypeError, "tick=2.7"),
    _case("record-tick-text", lambda: _exp6().record("a", [0, 0], [0] * 6), TypeError, "tick='a'"),
    _case(
        "record-tick-huge",
        lambda: _exp6().record(2**63, [0, 0], [0] * 6),
        ValueError,
        r"tick=9223372036854775808 must be an integer in 0\.\.9223372036854775807",
    ),
    _case(
        "record-tick-negative",
        lambda: _exp6().record(-5, [0, 0], [0] * 6),
        ValueError,
        "tick=-5",
    ),
    _case(
        "record-tick-before-last",
        lambda: _recorded(6).record(4, [0, 0], [0] * 6),
        ValueError,
        "tick=4 is before the last recorded tick 6",
    ),
    _case(
        "record-outputs-scalar",
        lambda: Experience(2).record(1, [0, 0], 0),
        ValueError,
        "outputs=0 at tick 1 must be one level per neuron",
    ),
    _case(
        "record-inputs-rows",
        lambda: Experience(2).record(1, [[0, 0]] * 3, [0, 1]),
        ValueError,
        "3 rows of inputs at tick 1 for 2 outputs",
    ),
    _case(
        "append-neuron-40",
        lambda: _exp6().append(1, 40, [0, 0], 0),
        ValueError,
        "neuron=40: value 40 outside 0..5",
    ),
    _case(
        "append-output-9",
        lambda: _exp6().append(1, 0, [0, 0], 9),
        ValueError,
        "output=9: value 9 outside 0..2",
    ),
    _case(
        "append-tick-float",
        lambda: _exp6().append([1.5], 0, [0, 0], 0),
        TypeError,
        r"tick=\[1\.5\]",
    ),
    _case(
        "append-tick-negative",
        lambda: _exp6().append([-1], 0, [0, 0], 0),
        ValueError,
        r"tick=\[-1\]: value -1",
    ),
    _case(
        "append-lengths",
        lambda: _exp6().append([1, 2, 3], [0, 1], [0, 0], 0),
        ValueError,
        "different lengths.*'tick': 3, 'neuron': 2",
    ),
    _case(
        "assign-reward-tick-text",
        lambda: _recorded().assign_reward("a", 2, 1.0),
        TypeError,
        "first_tick='a'",
    ),
    _case(
        "assign-reward-tick-float",
        lambda: _recorded().assign_reward(1, 2.5, 1.0),
        TypeError,
        "last_tick=2.5",
    ),
    _case(
        "assign-reward-complex",
        lambda: _recorded().assign_reward(1, 2, 1 + 2j),
        TypeError,
        r"r=\(1\+2j\) of the cycle of ticks 1\.\.2",
    ),
    _case(
        "experience-pattern-letters",
        lambda: Experience(2, pattern="SXL"),
        ValueError,
        "pattern='SXL' must be a non-empty string of the module types S/L",
    ),
    # LogicNetwork: every parameter at construction
    _case(
        "net-random-state-negative",
        lambda: LogicNetwork("SLSL", random_state=-1),
        ValueError,
        r"random_state=-1 must be an integer in 0\.\.4294967295",
    ),
    _case(
        "net-random-state-text",
        lambda: LogicNetwork("SLSL", random_state="a"),
        TypeError,
        "random_state='a'",
    ),
    _case(
        "net-random-state-huge",
        lambda: LogicNetwork("SLSL", random_state=2**32),
        ValueError,
        "random_state=4294967296",
    ),
    _case("net-epsilon-5", lambda: _net(epsilon=5), ValueError, r"epsilon=5 .*\[0, 1\]"),
    _case("net-epsilon-nan", lambda: _net(epsilon=float("nan")), ValueError, "epsilon=nan"),
    _case("net-epsilon-text", lambda: _net(epsilon="0.1"), TypeError, "epsilon='0.1'"),
    _case("net-gait-prob", lambda: _net(gait_prob=1.5), ValueError, "gait_prob=1.5"),
    _case(
        "net-gait-hold-huge",
        lambda: _net(gait_hold=10**12),
        ValueError,
        r"gait_hold=1000000000000 must be an integer in 1\.\.",
    ),
    _case("net-gait-hold-float", lambda: _net(gait_hold=2.0), TypeError, "gait_hold=2.0"),
    _case("net-alpha-0", lambda: _net(alpha=0), ValueError, r"alpha=0 .*\(0, 1\)"),
    _case("net-alpha-2", lambda: _net(alpha=2), ValueError, r"alpha=2 .*\(0, 1\)"),
    _case("net-min-support", lambda: _net(min_support=-1), ValueError, "min_support=-1"),
    _case("net-min-gain", lambda: _net(min_gain=float("inf")), ValueError, "min_gain=inf"),
    _case("net-max-depth", lambda: _net(max_depth=-1), ValueError, "max_depth=-1"),
    _case("net-refit-every", lambda: _net(refit_every=0), ValueError, "refit_every=0"),
    _case(
        "net-removed-option",
        lambda: _net(gait_mode="cycle"),
        ValueError,
        r"gait_mode='cycle': the option gait_mode was removed .*docs/learner\.md",
    ),
    _case(
        "net-unknown-option",
        lambda: _net(gaitprob=0.1),
        TypeError,
        "unknown learner option 'gaitprob': use one of",
    ),
    _case(
        "net-config",
        lambda: LogicNetwork("SL", config={"alpha": 0.1}),
        TypeError,
        r"config=\{'alpha': 0\.1\} must be a LearnerConfig",
    ),
    _case("net-mismatch-window", lambda: _net(mismatch_window=0), ValueError, "mismatch_window=0"),
    _case(
        "net-mismatch-window-huge",
        lambda: _net(mismatch_window=10**9),
        ValueError,
        "mismatch_window=1000000000",
    ),
    _case("net-mismatch-rate", lambda: _net(mismatch_rate=2), ValueError, "mismatch_rate=2"),
    _case("net-clock-group", lambda: _net(clock_group="yes"), ValueError, "clock_group='yes'"),
    _case("net-use-roots", lambda: _net(use_roots=1), TypeError, "use_roots=1"),
    _case("net-type-predicates", lambda: _net(type_predicates=None), TypeError, "type_predicates"),
    _case("net-window", lambda: _net(window=0), ValueError, "window=0"),
    _case("net-test", lambda: _net(test="t"), ValueError, "unknown test 't': use one of"),
    _case("net-exploration", lambda: _net(exploration=["gait"]), ValueError, r"\['gait'\]"),
    _case(
        "net-pattern",
        lambda: LogicNetwork(6),
        ValueError,
        "pattern=6 must be a non-empty string",
    ),
    _case("net-levels-float", lambda: LogicNetwork("SL", 2.5), TypeError, "n_levels=2.5"),
    _case(
        "net-input-sizes",
        lambda: LogicNetwork("SL", 3, (0, 3)),
        ValueError,
        r"input_sizes\[0\]=0 must be an integer in 1\.\.",
    ),
    _case("net-input-sizes-int", lambda: LogicNetwork("SL", 3, 3), TypeError, "input_sizes=3"),
    # LogicNetwork.act / observe_cycle
    _case("act-tick-negative", lambda: _net().act([0, 0], -1), ValueError, "tick=-1"),
    _case("act-tick-float", lambda: _net().act([0, 0], 1.5), TypeError, "tick=1.5"),
    _case(
        "observe-cycle-tick-text",
        lambda: _net().observe_cycle("a", 2, 1.0),
        TypeError,
        "first_tick='a'",
    ),
    # LogicNeuron
    _case(
        "neuron-epsilon",
        lambda: LogicNeuron(0, Vocabulary("SL"), epsilon=2),
        ValueError,
        "epsilon=2",
    ),
    _case(
        "neuron-random-state",
        lambda: LogicNeuron(0, Vocabulary("SL"), random_state=-1),
        ValueError,
        "random_state=-1",
    ),
    _case(
        "neuron-index",
        lambda: LogicNeuron(2.0, Vocabulary("SL")),
        TypeError,
        "neuron index=2.0",
    ),
    _case(
        "neuron-vocabulary",
        lambda: LogicNeuron(0, "SL"),
        TypeError,
        "vocabulary='SL' must be a Vocabulary",
    ),
    # SPISearch: every setting at construction
    _case(
        "search-vocabulary",
        lambda: SPISearch("SLSLSL"),
        TypeError,
        "vocabulary='SLSLSL' must be a Vocabulary",
    ),
    _case(
        "search-min-support-nan",
        lambda: SPISearch(Vocabulary("SL"), min_support=float("nan")),
        ValueError,
        "min_support=nan",
    ),
    _case(
        "search-max-depth-float",
        lambda: SPISearch(Vocabulary("SL"), max_depth=2.5),
        TypeError,
        "max_depth=2.5",
    ),
    _case(
        "search-binarize-nan",
        lambda: SPISearch(Vocabulary("SL"), binarize_at=float("nan")),
        ValueError,
        "binarize_at=nan",
    ),
    _case(
        "search-alpha-1",
        lambda: SPISearch(Vocabulary("SL"), alpha=1),
        ValueError,
        r"alpha=1 .*\(0, 1\)",
    ),
    _case(
        "search-alpha-bool",
        lambda: SPISearch(Vocabulary("SL"), alpha=True),
        TypeError,
        "alpha=True",
    ),
    _case(
        "search-test",
        lambda: SPISearch(Vocabulary("SL"), test="ttest"),
        ValueError,
        "unknown test 'ttest': use one of mannwhitney, welch, fisher",
    ),
    _case(
        "search-evidence",
        lambda: SPISearch(Vocabulary("SL"), evidence="tick"),
        ValueError,
        "unknown evidence 'tick': use one of cycle, record",
    ),
    _case(
        "search-separate",
        lambda: SPISearch(Vocabulary("SLSLSL", 2, (2, 2))).fit(
            planted_experience(50, random_state=0), separate=[99]
        ),
        ValueError,
        r"separate=\[99\]: neurons are 0\.\.5",
    ),
    _case(
        "search-incremental",
        lambda: SPISearch(Vocabulary("SL"), incremental="no"),
        TypeError,
        "incremental='no'",
    ),
    _case(
        "search-alpha-set-later",
        lambda: _set_then_fit(alpha=2),
        ValueError,
        "alpha=2",
    ),
]


def _set_then_fit(**settings):
    search = SPISearch(Vocabulary("SLSLSL", 2, (2, 2)))
    for k, v in settings.items():
        setattr(search, k, v)
    search.fit(planted_experience(50, random_state=0))


@pytest.mark.parametrize("call, exc, words", API_CASES)
def test_bad_logic_input_is_named(call, exc, words):
    with pytest.raises(exc, match=words) as e:
        call()
    assert "\n" not in str(e.value), "one line"
    assert type(e.value) is exc


def test_refused_records_leave_the_experience_as_it_was():
    exp = _recorded(6)
    before = exp.state()
    for bad in (
        lambda: exp.record(7, [0, 0], [9] * 6),
        lambda: exp.record(7.5, [0, 0], [0] * 6),
        lambda: exp.append([7, 8], [0, 40], [0, 0], 0),
        lambda: exp.assign_reward(4, 6, float("nan")),
    ):
        with pytest.raises((TypeError, ValueError)):
            bad()
    after = exp.state()
    assert after[0] == before[0]
    assert all(np.array_equal(after[1][k], v, equal_nan=True) for k, v in before[1].items())


def test_a_refused_tick_leaves_the_network_as_it_was():
    net = _net()
    net.act([0, 0], 5)
    rng, n = net.rng_.bit_generator.state, len(net.experience_)
    for tick in (-1, 1.5, 4):
        with pytest.raises((TypeError, ValueError), match=f"tick={tick}"):
            net.act([1, 0], tick)
    assert net.rng_.bit_generator.state == rng and len(net.experience_) == n


# ---------------------------------------------------------------------- files
@pytest.fixture(scope="module")
def good(tmp_path_factory):
    """A good experience, rules file and checkpoint."""
    d = tmp_path_factory.mktemp("good_logic")
    exp = d / "exp.npz"
    _recorded(12).save(exp)
    rules = d / "rules.json"
    SPISearch(Vocabulary("SLSLSL", 2, (2, 2))).fit(
        planted_experience(400, random_state=0)
    ).rules_.save(rules)
    ckpt = d / "run.npz"
    spec = RobotSpec(pattern="SLSL")
    train(
        make_env("lite", spec=spec),
        _net(),
        20,
        seed=1,
        eval_every=0,
        checkpoint_path=ckpt,
        checkpoint_every=10,
    )
    return {"experience": exp, "rules": rules, "checkpoint": ckpt}


def _npz_arrays(path):
    with np.load(path, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def _exp_file(header=None, column=None):
    """An experience file with its header changed by `header(h)` or a column by `column`."""

    def build(src, dst):
        arrays = _npz_arrays(src)
        h = json.loads(arrays["__header__"].tobytes())
        if header is not None:
            header(h)
        if column is not None:
            name, change = column
            arrays[name] = change(arrays[name].copy())
        arrays["__header__"] = np.frombuffer(json.dumps(h).encode(), np.uint8)
        np.savez_compressed(dst, **arrays)

    return build


def _duplicate_last_rule(src, dst):
    doc = json.loads(src.read_text())
    twin = dict(doc["rules"][-1], id=len(doc["rules"]))
    doc["rules"].append(twin)
    dst.write_text(json.dumps(doc))


def _ckpt_params(**params):
    def build(src, dst):
        arrays = _npz_arrays(src)
        h = json.loads(str(arrays.pop("header")))
        h["controller"]["params"].update(params)
        np.savez(dst, header=np.array(json.dumps(h)), **arrays)

    return build


FILE_CASES = [
    _case(
        "exp-pattern-of-more-modules",
        ("experience", _exp_file(lambda h: h.__setitem__("pattern", "SLSLSLSL"))),
        FormatError,
        r"fullest tick holds 6 records, not one per module of pattern 'SLSLSLSL' \(8\)",
    ),
    _case(
        "exp-ticks-negative",
        ("experience", _exp_file(column=("tick", lambda t: np.full_like(t, -5)))),
        FormatError,
        "tick value -5 outside 0..",
    ),
    _case(
        "exp-tick-of-two-robots",
        ("experience", _exp_file(column=("tick", lambda t: np.sort(t // 2)))),
        FormatError,
        "fullest tick holds 12 records",
    ),
    _case(
        "rules-duplicate",
        ("rules", _duplicate_last_rule),
        FormatError,
        r"rule #\d+ .* duplicates rule #\d+",
    ),
    _case("ckpt-epsilon", ("checkpoint", _ckpt_params(epsilon=5)), CheckpointError, "epsilon=5"),
    _case(
        "ckpt-random-state",
        ("checkpoint", _ckpt_params(random_state=-1)),
        CheckpointError,
        "random_state=-1",
    ),
    _case("ckpt-alpha", ("checkpoint", _ckpt_params(alpha=2)), CheckpointError, "alpha=2"),
    _case(
        "ckpt-gait-hold",
        ("checkpoint", _ckpt_params(gait_hold=10**12)),
        CheckpointError,
        "gait_hold=1000000000000",
    ),
]

LOADERS = {
    "experience": Experience.load,
    "rules": RuleSet.load,
    "checkpoint": lambda p: resume(p, progress=False),
}


@pytest.mark.parametrize("what, exc, words", FILE_CASES)
def test_bad_logic_file_is_named(good, tmp_path, what, exc, words):
    kind, build = what
    bad = tmp_path / ("bad" + good[kind].suffix)
    build(good[kind], bad)
    data = bad.read_bytes()
    with pytest.raises(exc, match=words) as e:
        LOADERS[kind](bad)
    assert "\n" not in str(e.value), "one line"
    assert bad.read_bytes() == data and sorted(tmp_path.iterdir()) == [bad]


def test_an_experience_load_would_refuse_is_not_saved(tmp_path):
    exp = _recorded(6)
    exp.forget([5], before_tick=10**9)  # module 6 has no record left
    with pytest.raises(ValueError, match="cannot save this experience: its fullest tick holds 5"):
        exp.save(tmp_path / "e.npz")
    assert not list(tmp_path.iterdir())


# ---------------------------------------------------------------------- valid input
def test_numpy_integers_and_int16_boundaries_are_accepted(tmp_path):
    exp = Experience(np.int64(2), window=np.int64(100), capacity=np.int32(4))
    exp.record(np.int64(0), np.array([32767, 0], np.int16), np.array([32767, 0], np.uint16))
    exp.append(np.array([1, 1], np.uint64), np.array([0, 1], np.int8), [[1, 2], [3, 4]], [5, 6])
    exp.assign_reward(np.int64(0), np.int64(1), np.float32(0.25))
    assert exp.output.tolist() == [32767, 0, 5, 6]
    assert exp.inputs[0].tolist() == [32767, 0] and exp.tick.tolist() == [0, 0, 1, 1]
    exp.save(tmp_path / "e.npz")
    assert Experience.load(tmp_path / "e.npz").equals(exp)
    plain = Experience(2)
    plain.record(1, [0, 0], [32767, 0])
    assert plain.output.tolist() == [32767, 0]


def test_numpy_parameters_give_the_same_network():
    def run(net):
        out = [net.act([t % 3, (t + 1) % 3], t).tolist() for t in range(1, 30)]
        net.observe_cycle(1, 29, 0.5)
        return out, net.rules_.to_dict()

    plain = LogicNetwork("SLSL", 3, (3, 3), epsilon=0.1, gait_hold=4, random_state=7)
    numpy = LogicNetwork(
        "SLSL",
        np.int64(3),
        np.array([3, 3]),
        epsilon=np.float64(0.1),
        gait_hold=np.int64(4),
        random_state=np.int64(7),
        mismatch_window=np.int32(20),
        clock_group=np.bool_(False),
    )
    assert run(plain) == run(numpy)
    assert json.dumps(numpy.get_params()) == json.dumps(plain.get_params())


def test_none_defaults_and_edges_are_accepted(tmp_path):
    net = LogicNetwork("SL", window=None, max_depth=None, random_state=None, epsilon=0)
    net.act([0, 0], 0)
    SPISearch(Vocabulary("SL"), binarize_at=None, max_depth=0, min_support=0, alpha=0.999)
    LogicNetwork("SL", epsilon=1, gait_prob=0.0, mismatch_rate=1, alpha=1e-9, min_gain=0.5)
    # a window smaller than the robot: every tick holds `window` records at most
    small = _recorded(5, window=4)
    small.save(tmp_path / "small.npz")
    assert Experience.load(tmp_path / "small.npz").equals(small)


def test_a_network_that_kept_a_module_apart_saves_and_loads(tmp_path):
    net = LogicNetwork("SLSL", separate_on="mismatch", random_state=0)
    for t in range(1, 13):
        net.act([t % 3, 0], t)
        net.observe_step([t % 3, 0], 0.0, {"levels": np.array([*net._sent[:3], 9])})
    assert net.separated_, "module 4 was kept apart (its early records are forgotten)"
    net.experience_.save(tmp_path / "e.npz")
    assert Experience.load(tmp_path / "e.npz").equals(net.experience_)
    state, arrays = net.state_dict()
    twin = LogicNetwork(**net.get_params())
    twin.load_state_dict(json.loads(json.dumps(state)), arrays)
    assert twin.experience_.equals(net.experience_)
