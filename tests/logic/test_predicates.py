import numpy as np
import pytest

from multiped_lite.logic import (
    InputPredicate,
    NeuronPredicate,
    OutputPredicate,
    Rule,
    TypePredicate,
    Vocabulary,
)
from multiped_lite.logic.predicates import default_symbols, predicate_from_dict


def test_paper_notation():
    assert str(InputPredicate(1, 2)) == "input_1(i)=2"
    assert str(InputPredicate(2, 0, "top")) == "input_2(i)=top"
    assert str(OutputPredicate("back")) == "output(i)=back"
    assert str(NeuronPredicate(3)) == "i=3"
    assert str(TypePredicate("L")) == "type(i)=L"
    rule = Rule(
        premise=(InputPredicate(1, 2), NeuronPredicate(3)),
        conclusion=OutputPredicate("back"),
        estimate=0.25,
        n_records=10,
        support=5.0,
    )
    # premise is put in canonical order: neuron predicate first, as in the paper
    assert rule.formula == "∀i (i=3, input_1(i)=2, output(i)=back → r)"
    assert str(rule) == "∀i (i=3, input_1(i)=2, output(i)=back → r=0.25)"


def test_labels_do_not_change_identity():
    assert InputPredicate(1, 2, "down") == InputPredicate(1, 2)
    assert hash(InputPredicate(1, 2, "down")) == hash(InputPredicate(1, 2))


def test_typed_symbols_keep_types_apart():
    voc = Vocabulary("SLSLSL", 3)
    assert voc.type_symbols["S"] == ("up", "mid_S", "down")
    assert voc.type_symbols["L"] == ("forward", "mid_L", "back")
    assert voc.symbol(0, 2) == "down" and voc.symbol(1, 2) == "back"
    assert voc.level_of(1, "back") == 2
    assert voc.level_of(0, "back") is None  # an S module has no 'back'
    # output(i)=back is false for every S module, whatever its level
    neuron = np.repeat(np.arange(6), 3)
    level = np.tile(np.arange(3), 6)
    sym = voc.symbol_table[neuron, level]
    m = voc.mask(OutputPredicate("back"), neuron, np.zeros((18, 2), int), sym)
    assert set(neuron[m]) == {1, 3, 5} and set(level[m]) == {2}


def test_shared_symbols_pool_all_modules():
    voc = Vocabulary("SLSLSL", 3, output_symbols="shared")
    assert voc.symbols == ("y0", "y1", "y2")
    assert all(voc.symbol(i, 2) == "y2" for i in range(6))


def test_custom_symbols_and_errors():
    voc = Vocabulary("SL", 2, output_symbols={"S": ("lo", "hi"), "L": ("fw", "bw")})
    assert voc.symbols == ("lo", "hi", "fw", "bw")
    with pytest.raises(ValueError, match="distinct"):
        Vocabulary("SL", 2, output_symbols={"S": ("a", "a"), "L": ("b", "c")})
    with pytest.raises(ValueError, match="no entry"):
        Vocabulary("SL", 2, output_symbols={"S": ("a", "b")})
    with pytest.raises(ValueError, match="no default output symbols"):
        Vocabulary("SXS", 3)
    with pytest.raises(ValueError):
        Vocabulary("", 3)


def test_default_symbols_other_level_counts():
    assert default_symbols("S", 2) == ("up", "down")
    assert default_symbols("L", 4) == ("forward", "mid1", "mid2", "back")


def test_configurable_inputs():
    voc = Vocabulary("SSS", 3, input_sizes=(5,))
    assert voc.n_inputs == 1 and voc.n_input_combos == 5
    assert [str(p) for p in voc.input_predicates][-1] == "input_1(i)=4"
    voc2 = Vocabulary("SL", 3, input_sizes=(2, 3, 4))
    assert len(voc2.input_predicates) == 9


def test_vectorized_mask_agrees_with_holds():
    rng = np.random.default_rng(0)
    voc = Vocabulary("SLSLSL", 3, type_predicates=True)
    n = 300
    neuron = rng.integers(0, 6, n)
    inputs = rng.integers(0, 3, (n, 2))
    level = rng.integers(0, 3, n)
    sym = voc.symbol_table[neuron, level]
    preds = [*voc.refinement_predicates, *voc.output_predicates]
    for p in preds:
        m = voc.mask(p, neuron, inputs, sym)
        ref = [
            voc.holds(p, int(a), b, int(c)) for a, b, c in zip(neuron, inputs, level, strict=True)
        ]
        assert np.array_equal(m, ref), p


def test_predicate_and_vocabulary_round_trip():
    voc = Vocabulary("SLL", 3, (3, 2), type_predicates=True, input_labels=(("a", "b", "c"), None))
    for p in [*voc.refinement_predicates, *voc.output_predicates]:
        q = predicate_from_dict(p.to_dict())
        assert q == p and str(q) == str(p)
    assert Vocabulary.from_dict(voc.to_dict()) == voc
    with pytest.raises(ValueError, match="unknown predicate"):
        predicate_from_dict({"kind": "colour"})
    assert "X: input_1(i)=a" in voc.describe()
