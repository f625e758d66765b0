import json

import pytest

from multiped_lite.logic import (
    FormatError,
    InputPredicate,
    NeuronPredicate,
    OutputPredicate,
    Rule,
    RuleSet,
    SPISearch,
    TypePredicate,
    Vocabulary,
)
from multiped_lite.logic.synthetic import planted_experience


@pytest.fixture(scope="module")
def fitted():
    voc = Vocabulary("SLSLSL", 2, (2, 2))
    return SPISearch(voc, alpha=0.01).fit(planted_experience(900, random_state=2)).rules_


def test_rule_scope_and_structure():
    g = Rule((InputPredicate(1, 0),), OutputPredicate("back"), 0.2, 100, 30.0, 0.01, 0, id=1)
    s = Rule((NeuronPredicate(4), InputPredicate(1, 0)), OutputPredicate("back"), 0.3, 30, 20.0)
    t = Rule((TypePredicate("L"),), OutputPredicate("y1"), 0.1, 60, 10.0)
    assert g.scope == "general" and g.is_general and g.module is None
    assert s.scope == "module 4" and s.module == 4 and not s.is_general
    assert t.scope == "type L" and t.module_type == "L"
    assert s.depth == 2 and not s.is_root
    voc = Vocabulary("SLSLSL", 3, type_predicates=True)
    assert s.applies(voc, 3, (0, 2)) and not s.applies(voc, 1, (0, 2))
    assert not s.applies(voc, 3, (1, 2))
    assert g.applies(voc, 1, (0, 0)) and not g.applies(voc, 0, (0, 0))  # S has no 'back'
    assert "refines rule #0" in g.explain()


def test_rule_records_round_trip():
    r = Rule(
        (NeuronPredicate(4), InputPredicate(1, 0, "top")), OutputPredicate("back"), 0.1, 3, 2.5
    )
    d = r.to_dict()
    assert d["formula"] == "∀i (i=4, input_1(i)=top, output(i)=back → r)"
    assert d["scope"] == "module 4" and d["p_value"] is None
    assert Rule.from_dict(json.loads(json.dumps(d))).same_as(r)


def test_ruleset_tree_links_and_leaves(fitted):
    rules = fitted
    assert len(rules.roots()) == 4
    for r in rules.accepted():
        parent = rules[r.parent]
        assert r.id in parent.children
        assert set(parent.premise) < set(r.premise)
        assert r.estimate > parent.estimate
        assert r.p_value < 0.01
    leaves = rules.leaves()
    assert leaves and all(not r.children and not r.is_root for r in leaves)
    text = rules.tree()
    for r in rules.accepted():
        assert str(r) in text
    assert "RuleSet(4 roots" in repr(rules)
    spec = rules.specific()[0]
    assert rules.ancestors(spec)[-1].is_root
    assert rules.find(spec.premise, spec.conclusion.symbol) is spec


def test_ruleset_json_export_and_round_trip(fitted, tmp_path):
    doc = json.loads(fitted.to_json())
    assert doc["format"] == "multiped-lite.rules" and doc["version"] == 1
    assert [d["formula"] for d in doc["rules"]] == [r.formula for r in fitted]
    records = fitted.to_records()
    assert {"formula", "estimate", "p_value", "parent", "scope", "support"} <= set(records[0])
    p = tmp_path / "rules.json"
    fitted.save(p)
    back = RuleSet.load(p)
    assert back.same_as(fitted)
    assert [r.estimate for r in back] == [r.estimate for r in fitted]  # exact floats
    assert back.vocabulary == fitted.vocabulary


def test_corrupt_rules_files(fitted, tmp_path):
    p = tmp_path / "rules.json"
    fitted.save(p)
    text = p.read_text()
    (tmp_path / "cut.json").write_text(text[: len(text) // 2])
    with pytest.raises(FormatError, match="not a readable"):
        RuleSet.load(tmp_path / "cut.json")
    doc = json.loads(text)
    doc["version"] = 2
    (tmp_path / "v2.json").write_text(json.dumps(doc))
    with pytest.raises(FormatError, match="version 2 is not supported"):
        RuleSet.load(tmp_path / "v2.json")
    doc = json.loads(text)
    doc["format"] = "multiped-lite.experience"
    (tmp_path / "fmt.json").write_text(json.dumps(doc))
    with pytest.raises(FormatError, match="expected a 'multiped-lite.rules'"):
        RuleSet.load(tmp_path / "fmt.json")
    doc = json.loads(text)
    del doc["rules"][1]["premise"]
    (tmp_path / "broken.json").write_text(json.dumps(doc))
    with pytest.raises(FormatError, match="corrupt rules file"):
        RuleSet.load(tmp_path / "broken.json")
    doc = json.loads(text)
    doc["rules"][-1]["parent"] = 999
    (tmp_path / "parent.json").write_text(json.dumps(doc))
    with pytest.raises(FormatError, match="invalid parent"):
        RuleSet.load(tmp_path / "parent.json")
