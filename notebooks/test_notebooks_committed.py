"""The tutorial notebooks are committed stripped: only `# NBVAL_CHECK_OUTPUT` cells keep
their (real, checked) outputs; no other outputs, execution counts or widget state."""

import sys
from pathlib import Path

import nbformat
import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from strip_outputs import problems  # noqa: E402

NOTEBOOKS = sorted(HERE.glob("[0-9][0-9]_*.ipynb"))


def test_there_are_tutorials_in_teaching_order():
    assert len(NOTEBOOKS) >= 9
    assert [p.name[:2] for p in NOTEBOOKS] == [f"{k:02d}" for k in range(1, len(NOTEBOOKS) + 1)]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_is_stripped_and_states_its_goals(path):
    nb = nbformat.read(path, as_version=4)
    assert problems(nb) == []
    assert "Learning goals" in "".join(nb.cells[0].source)
