"""Edge cases a code review found after the bad-input tables: a refused state leaves the
network whole, numpy parameters checkpoint, temporaries of similar names, permissions,
numbers JSON cannot hold, messages for an unknown robot, savers of file objects."""

from __future__ import annotations

import io
import os
import stat

import numpy as np
import pytest

from multiped_lite import RobotSpec, make_env
from multiped_lite.checkpoint import resume
from multiped_lite.files import atomic_write, clean_stale_temporaries, write_text
from multiped_lite.logic import Experience, LogicNetwork, Vocabulary
from multiped_lite.logic.formats import FormatError, parse_json
from multiped_lite.train import train


def _trained(**kw):
    net = LogicNetwork("SLSL", 3, random_state=0, **kw)
    train(make_env("lite", spec=RobotSpec(pattern="SLSL")), net, 60, seed=0, eval_every=0)
    return net


def test_a_refused_state_leaves_the_network_as_it_was():
    net = _trained()
    state, arrays = net.state_dict()
    before = (net.n_cycles_, len(net.experience_), len(net.rules_), net.rng_.bit_generator.state)
    with pytest.raises(ValueError, match="state rng"):
        net.load_state_dict({**state, "rng": {"bit_generator": "MT19937"}}, arrays)
    after = (net.n_cycles_, len(net.experience_), len(net.rules_), net.rng_.bit_generator.state)
    assert after == before and before[0] > 0


def test_numpy_parameters_checkpoint_and_resume(tmp_path):
    spec = RobotSpec(pattern="SLSL")
    kw = dict(epsilon=np.float32(0.1), window=np.int64(5000), gait_hold=np.int64(3))
    path = tmp_path / "c.npz"
    whole = train(
        make_env("lite", spec=spec),
        LogicNetwork("SLSL", 3, random_state=1, **kw),
        40,
        seed=1,
        eval_every=0,
        checkpoint_path=path,
        checkpoint_every=20,
    )
    again = resume(path, progress=False)
    assert np.array_equal(again.actions, whole.actions)


def test_stale_temporaries_of_a_similar_name_are_left_alone(tmp_path):
    other = tmp_path / ".run1.json.999999.tmp"  # another file's temporary
    mine = tmp_path / ".run[1].json.999999.tmp"  # (pid 999999: no such process)
    other.write_text("x")
    mine.write_text("x")
    removed = clean_stale_temporaries(tmp_path / "run[1].json")
    assert removed == [mine] and other.exists() and not mine.exists()


def test_a_rewritten_file_keeps_its_permissions(tmp_path):
    p = tmp_path / "private.txt"
    p.write_text("old")
    os.chmod(p, 0o600)
    write_text(p, "new")
    assert p.read_text() == "new" and stat.S_IMODE(p.stat().st_mode) == 0o600


def test_a_failed_write_keeps_the_old_file(tmp_path):
    p = tmp_path / "a.bin"
    p.write_bytes(b"good")
    with pytest.raises(RuntimeError), atomic_write(p) as f:
        f.write(b"half")
        raise RuntimeError("killed")
    assert p.read_bytes() == b"good" and os.listdir(tmp_path) == ["a.bin"]


@pytest.mark.parametrize("text", ['{"r": 1e999}', '{"r": -1e400}', "[NaN]", "[Infinity]"])
def test_json_numbers_that_are_not_finite_are_refused(text):
    with pytest.raises(FormatError, match="not a finite number"):
        parse_json(text, "x.json")


@pytest.mark.parametrize(
    "robot, words",
    [
        (dict(pattern=None, n_levels=2), "unknown pattern with 2 levels.*'SLS' with 3"),
        (dict(pattern="SLSL", n_levels=None), "robot 'SLSL' with unknown levels.*'SLS' with 3"),
    ],
)
def test_another_robots_experience_is_named_with_what_is_known(robot, words):
    exp = Experience(2, **robot)
    with pytest.raises(ValueError, match=words):
        exp.check_fits("SLS", 3)


def test_a_string_cycle_column_of_object_dtype_is_accepted():
    voc = Vocabulary.plain(n_neurons=2, input_sizes=[2], n_levels=2)
    cols = ([1, 2, 1, 2], [0, 1, 0, 1], [0, 1, 1, 0], [1.0, 1.0, 0.5, 0.5])
    cycle = np.array(["a", "a", "b", "b"], dtype=object)
    exp = Experience.from_arrays(*cols, cycle=cycle, vocabulary=voc)
    assert exp.cycle.tolist() == [0, 0, 1, 1]


def test_savers_take_file_objects_and_generators(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from multiped_lite import plots
    from multiped_lite.animation import save_gif

    buf = io.BytesIO()
    plots.save(plt.figure(), buf)
    assert buf.getvalue()[:4] == b"\x89PNG"
    frames = (np.zeros((4, 4, 3), np.uint8) for _ in range(3))
    assert save_gif(frames, tmp_path / "a.gif").read_bytes()[:6] == b"GIF89a"


def test_a_missing_dependency_is_a_user_error(monkeypatch, capsys):
    import multiped_lite.cli as cli

    def missing(args):
        raise ImportError("pybullet is not installed: pip install pybullet")

    monkeypatch.setitem(cli.COMMANDS, "walk", missing)
    assert cli.main(["walk"]) == 2
    assert "pybullet is not installed" in capsys.readouterr().err


def test_a_benchmark_with_nothing_to_run_leaves_no_folder(tmp_path):
    from multiped_lite.experiments import BenchmarkPlan, run_benchmark

    out = tmp_path / "a" / "b"
    with pytest.raises(ValueError, match="nothing to run"):
        run_benchmark(BenchmarkPlan(["lite"], ["q-joint"], ["SLSLSLSL"], 1, 100, 2), out=out)
    assert not (tmp_path / "a").exists()
