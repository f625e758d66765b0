"""One configuration of a run (`multiped_lite.config`): presets, JSON both ways, files."""

import json

import pytest

from multiped_lite.config import (
    KIT,
    PAPER,
    PRESETS,
    EnvConfig,
    Experiment,
    config_text,
    preset,
    read_config,
    write_config,
)
from multiped_lite.logic.formats import FormatError


def test_the_presets_are_the_kit_and_the_paper():
    assert PRESETS == {"kit": KIT, "paper": PAPER} and preset("paper") is PAPER
    assert KIT.env.options() == {
        "cycle_rule": "period",
        "reward_divisor": "ticks",
        "capped_reward": "formula",
        "max_cycle_ticks": 12,
    }
    assert PAPER.env == EnvConfig()  # make_env's defaults: the paper's reward
    kit, paper = KIT.learner.options(), PAPER.learner.options()
    assert (kit["output_symbols"], kit["exploration"], kit["separate_on"]) == (
        "typed",
        "gait",
        "mismatch",
    )
    assert (paper["output_symbols"], paper["exploration"], paper["separate_on"]) == (
        "shared",
        "neuron",
        "never",
    )
    with pytest.raises(ValueError, match="unknown variant 'fast'"):
        preset("fast")


def test_json_both_ways_and_the_changes_from_the_preset():
    e = KIT.replace(seed=7, ticks=300, learner={"alpha": 0.1}, faults={100: ["reverse:4"]})
    d = json.loads(json.dumps(e.to_dict()))
    assert d["faults"] == {"100": ["reverse:4"]} and Experiment.from_dict(d) == e
    assert e.faults_at == {100: ["reverse:4"]}
    assert e.learner_changes() == {"alpha": 0.1} and KIT.learner_changes() == {}
    assert PAPER.replace(seed=3).learner_changes() == {}
    assert Experiment(variant="q-joint").learner_changes() == {}  # no preset: nothing to say


def test_files_round_trip_and_a_summary_is_a_config(tmp_path):
    e = PAPER.replace(sim="bullet", pattern="SL", ticks=40)
    path = write_config(tmp_path / "c.json", e)
    assert read_config(path) == e and path.read_text() == config_text(e)
    (tmp_path / "summary.json").write_text(json.dumps({"seed": 9, "config": e.to_dict()}))
    assert read_config(tmp_path / "summary.json") == e


@pytest.mark.parametrize(
    "text, exc, words",
    [
        ("[1,", FormatError, "not a configuration"),
        ("[1]", FormatError, "JSON object"),
        ('{"format": "x"}', FormatError, "'x'"),
        ('{"version": 7}', FormatError, "version 7"),
        ('{"sim": "mujoco"}', FormatError, "unknown sim 'mujoco'"),
        ('{"learner": {"search": {"alpha": 2}}}', FormatError, "alpha=2"),
        ('{"speed": 1}', FormatError, "no field 'speed'"),
        ('{"faults": {"9999": ["reverse:4"]}}', FormatError, "9999"),
        ('{"ticks": NaN}', FormatError, "NaN"),
    ],
)
def test_bad_files_name_the_problem(tmp_path, text, exc, words):
    path = tmp_path / "bad.json"
    path.write_text(text)
    with pytest.raises(exc, match=words) as e:
        read_config(path)
    assert "\n" not in str(e.value)
    with pytest.raises(FileNotFoundError, match="no configuration file"):
        read_config(tmp_path / "missing.json")
