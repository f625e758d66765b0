"""The plain-data face of the SPI engine: Vocabulary.plain, Experience.from_arrays, Rule.level."""

import numpy as np
import pytest

from multiped_lite.logic import (
    Experience,
    InputPredicate,
    OutputPredicate,
    Rule,
    RuleSet,
    SPISearch,
    Vocabulary,
)
from multiped_lite.logic.synthetic import planted_contribution, random_experience

# planted_contribution on six modules that all count (all "L"): in phase input_1=0 level 1
# earns, in phase 1 level 0; unit 4 earns more (the module exception)
PLANTED = dict(n_neurons=6, n_levels=2, input_sizes=(2, 2), noise=0.1)


def _planted(seed: int, n_ticks: int = 1500) -> Experience:
    return random_experience(
        n_ticks, contribution=planted_contribution("LLLLLL"), random_state=seed, **PLANTED
    )


def _plain_voc() -> Vocabulary:
    return Vocabulary.plain(n_neurons=6, input_sizes=(2, 2), n_levels=2)


def _conditions(rule: Rule) -> tuple:
    return tuple(sorted(rule.input_conditions().items()))


def _columns(exp: Experience) -> dict:
    """The columns as a user's table has them: units 1-based."""
    return dict(
        neuron=exp.neuron + 1,
        inputs=exp.inputs,
        output=exp.output,
        reward=exp.reward,
        cycle=exp.cycle,
        tick=exp.tick,
    )


@pytest.mark.parametrize("seed", range(3))
def test_plain_face_finds_the_planted_general_rule_once(seed):
    voc = _plain_voc()
    exp = Experience.from_arrays(**_columns(_planted(seed)), vocabulary=voc)
    rules = SPISearch(voc, alpha=0.001).fit(exp).rules_
    general = [(_conditions(r), r.level) for r in rules.general()]
    assert sorted(general) == [(((1, 0),), 1), (((1, 1),), 0)]  # each planted rule once
    specific = rules.specific()
    assert {(r.module, r.parent) for r in specific} <= {(4, g.id) for g in rules.general()}
    assert specific  # the exception of unit 4 is found
    for r in rules:
        assert r.level == voc.symbol_level(r.conclusion.symbol)
        assert r.conclusion.symbol == f"y{r.level}"


def test_typed_robot_symbols_split_a_plain_output_column():
    """The measured problem: typed symbols give each general rule once per module type."""
    voc = Vocabulary("SLSLSL", n_levels=2, input_sizes=(2, 2))
    rules = SPISearch(voc, alpha=0.001).fit(_planted(0)).rules_
    general = sorted((_conditions(r), r.level, r.conclusion.symbol) for r in rules.general())
    assert general == [
        (((1, 0),), 1, "back"),
        (((1, 0),), 1, "down"),
        (((1, 1),), 0, "forward"),
        (((1, 1),), 0, "up"),
    ]


def test_from_arrays_equals_the_experience_it_was_read_from():
    exp = _planted(1, 300)
    assert Experience.from_arrays(**_columns(exp)).equals(exp)
    cols = _columns(exp) | {"neuron": exp.neuron}
    assert Experience.from_arrays(**cols, neuron_base=0).equals(exp)


def test_from_arrays_equals_an_experience_built_record_by_record():
    rng = np.random.default_rng(3)
    n = 40
    tick = np.sort(rng.integers(0, 15, n))
    neuron = rng.integers(1, 4, n)
    inputs = rng.integers(0, 3, (n, 2))
    output = rng.integers(0, 2, n)
    cycle = tick // 3  # cycles of three ticks
    reward = rng.normal(size=cycle.max() + 1)[cycle]
    voc = Vocabulary.plain(3, (3, 3), 2)
    got = Experience.from_arrays(neuron, inputs, output, reward, cycle, tick, vocabulary=voc)
    want = Experience(n_inputs=2, n_levels=2)
    for k in range(n):
        want.append(int(tick[k]), int(neuron[k]) - 1, inputs[k], int(output[k]))
    for c in np.unique(cycle):
        t = tick[cycle == c]
        want.assign_reward(int(t[0]), int(t[-1]), float(reward[cycle == c][0]))
    assert got.equals(want)
    assert got.n_cycles == len(np.unique(cycle))


def test_defaults_each_tick_its_own_cycle_and_each_row_its_own_tick():
    exp = Experience.from_arrays([1, 2, 1], [[0], [1], [1]], [0, 1, 1], [1.0, 2.0, 3.0])
    assert exp.tick.tolist() == [0, 1, 2] and exp.cycle.tolist() == [0, 1, 2]
    with pytest.raises(ValueError, match=r"cycle=0: reward\[0\]=1.0 but reward\[1\]=2.0"):
        Experience.from_arrays([1, 2], [0, 1], [0, 1], [1.0, 2.0], tick=[0, 0])
    shared = Experience.from_arrays([1, 2], [0, 1], [0, 1], [1.0, 1.0], tick=[0, 0])
    assert shared.cycle.tolist() == [0, 0] and shared.n_cycles == 1


def test_ticks_sorted_stably_labels_any_nan_not_rewarded_yet():
    exp = Experience.from_arrays(
        neuron=[1, 2, 3, 1],
        inputs=[0, 1, 0, 1],
        output=[0, 1, 1, 0],
        reward=[5.0, np.nan, 7.0, 5.0],
        cycle=["b", "a", "c", "b"],
        tick=[2, 1, 3, 2],
    )
    assert exp.tick.tolist() == [1, 2, 2, 3]
    assert exp.neuron.tolist() == [1, 0, 0, 2]  # stored 0-based
    assert exp.cycle.tolist() == [-1, 0, 0, 1]  # ids by first appearance, NaN: -1
    assert np.isnan(exp.reward[0]) and exp.n_rewarded == 3
    assert exp.assign_reward(1, 1, 4.0) == 1  # rewarded later, as any open record
    assert exp.cycle.tolist() == [2, 0, 0, 1]


_GOOD = dict(neuron=[1, 2, 3], inputs=[[0, 1], [1, 0], [1, 1]], output=[0, 1, 1])
_GOOD["reward"] = [0.5, 1.0, -1.0]


@pytest.mark.parametrize(
    "change, error, message",
    [
        (
            {"neuron": [0, 1, 2]},
            ValueError,
            r"neuron\[0\]=0 must be an integer in 1\.\.3 \("
            r"the vocabulary's 3 neurons, numbered from neuron_base=1.*neuron_base=0",
        ),
        ({"neuron": [1, 2, 4]}, ValueError, r"neuron\[2\]=4 must be an integer in 1\.\.3"),
        ({"neuron": [0, 1, 3], "neuron_base": 0}, ValueError, r"neuron\[2\]=3 .* in 0\.\.2"),
        ({"neuron": [1.0, 2.0, 3.0]}, TypeError, "neuron must be integers, got dtype float64"),
        ({"neuron_base": 2}, ValueError, r"neuron_base=2 must be an integer in 0\.\.1"),
        (
            {"inputs": [[0, 1], [1, 2], [1, 1]]},
            ValueError,
            r"inputs\[1, 1\]=2 must be an integer in 0\.\.1 \(input_2 has 2 values\)",
        ),
        ({"inputs": [[0, 1, 0]] * 3}, ValueError, r"inputs has 3 columns, the vocabulary 2"),
        ({"inputs": [[0, 1]] * 2}, ValueError, r"inputs of shape \(2, 2\).*3 records"),
        ({"output": [0, 2, 1]}, ValueError, r"output\[1\]=2 must be an integer in 0\.\.1"),
        ({"output": [0, 1]}, ValueError, "output has 2 records, neuron has 3"),
        ({"reward": [0.5, np.inf, 1.0]}, ValueError, r"reward\[1\]=inf \(NaN: not rewarded"),
        ({"reward": ["a", "b", "c"]}, TypeError, "reward must be numbers"),
        ({"tick": [0, -1, 2]}, ValueError, r"tick\[1\]=-1 must be an integer in 0\.\."),
        ({"cycle": [0.5, 1.0, 2.0]}, TypeError, "cycle must be integers or strings"),
        ({"cycle": [7, 7, 8]}, ValueError, r"cycle=7: reward\[0\]=0.5 but reward\[1\]=1.0"),
        ({"n_levels": 3}, ValueError, "n_levels=3, but the vocabulary has 2 levels"),
        ({"vocabulary": "SLS"}, TypeError, "must be a Vocabulary"),
    ],
)
def test_bad_columns_are_refused_naming_value_and_range(change, error, message):
    kwargs = {**_GOOD, "vocabulary": Vocabulary.plain(3, (2, 2), 2), **change}
    with pytest.raises(error, match=message):
        Experience.from_arrays(**kwargs)


def test_without_vocabulary_only_storage_ranges():
    exp = Experience.from_arrays([1, 40], [0, 99], [0, 5], [0.0, 1.0])
    assert exp.n_levels is None and exp.neuron.tolist() == [0, 39]
    assert Experience.from_arrays([1, 2], [0, 1], [0, 1], [0.0, 1.0], n_levels=2).n_levels == 2
    with pytest.raises(ValueError, match=r"output\[1\]=2 must be an integer in 0\.\.1"):
        Experience.from_arrays([1, 2], [0, 1], [0, 2], [0.0, 1.0], n_levels=2)
    with pytest.raises(ValueError, match="neuron has 0 records"):
        Experience.from_arrays([], [], [], [])


def test_plain_vocabulary():
    voc = _plain_voc()
    assert voc.is_plain and voc.symbols == ("y0", "y1") and voc.n_neurons == 6
    assert repr(voc) == "Vocabulary.plain(n_neurons=6, input_sizes=(2, 2), n_levels=2)"
    again = Vocabulary.from_dict(voc.to_dict())
    assert again == voc and again.is_plain
    named = Vocabulary.plain(2, [3], 3, symbols=("low", "mid", "high"))
    assert named.symbols == ("low", "mid", "high") and named.symbol_level("high") == 2
    assert "symbols=['low', 'mid', 'high']" in repr(named)
    assert Vocabulary.from_dict(named.to_dict()) == named
    with pytest.raises(ValueError, match=r"output symbol 'top' is not one of \['low'"):
        named.symbol_level("top")
    with pytest.raises(ValueError, match="n_neurons=0 must be an integer in 1"):
        Vocabulary.plain(0, [2], 2)
    with pytest.raises(ValueError, match="needs 3 distinct symbols"):
        Vocabulary.plain(2, [2], 3, symbols=("a", "b"))


def test_levels_of_rules_saved_loaded_and_hand_made():
    voc = _plain_voc()
    rules = SPISearch(voc, alpha=0.001).fit(_planted(0)).rules_
    again = RuleSet.from_dict(rules.to_dict())
    assert again.same_as(rules)
    assert [r.level for r in again] == [r.level for r in rules]
    hand = Rule((InputPredicate(1, 0),), OutputPredicate("y1"), 0.1, 10, 4.0, id=0)
    with pytest.raises(ValueError, match=r"rule #0: the level of output\(i\)=y1 is unknown"):
        _ = hand.level
    assert RuleSet([hand], voc)[0].level == 1


def test_robot_path_untouched():
    voc = Vocabulary("SLSLSL", 3)
    assert repr(voc) == (
        "Vocabulary(pattern='SLSLSL', n_levels=3, input_sizes=(3, 3), "
        "output_symbols='typed', type_predicates=False)"
    )
    assert not voc.is_plain
    assert voc.to_dict() == {
        "pattern": "SLSLSL",
        "n_levels": 3,
        "input_sizes": [3, 3],
        "output_symbols": "typed",
        "type_predicates": False,
        "neuron_predicates": True,
        "input_labels": None,
    }
    # typed symbols: each stands for one level, qualified where spelled alike
    assert [p.level for p in voc.output_predicates] == [0, 1, 2, 0, 1, 2]
    assert repr(voc.output_predicates[0]) == "OutputPredicate(symbol='up')"
    assert voc.output_predicates[1] == OutputPredicate("mid_S")
    assert hash(voc.output_predicates[1]) == hash(OutputPredicate("mid_S"))
    assert OutputPredicate("back").to_dict() == {"kind": "output", "symbol": "back"}
