"""What the course's tests share (tests/test_assignments.py, tests/test_book.py): the course's
folders and the solution text of its source notebooks.

nbgrader removes two kinds of region from a source notebook when it generates the student
version: the code between ``### BEGIN SOLUTION`` and ``### END SOLUTION`` in a solution cell,
and the tests between ``### BEGIN HIDDEN TESTS`` and ``### END HIDDEN TESTS`` in a grade cell.
"""

from __future__ import annotations

from pathlib import Path

import nbformat

COURSE = Path(__file__).resolve().parents[1] / "course"
ASSIGNMENTS = sorted(p.name for p in (COURSE / "source").iterdir() if p.is_dir())
BEGIN = ("### BEGIN SOLUTION", "### BEGIN HIDDEN TESTS")
END = ("### END SOLUTION", "### END HIDDEN TESTS")


def nbgrader_meta(cell) -> dict:
    """The nbgrader metadata of a cell ({} for a cell nbgrader does not grade)."""
    return cell.metadata.get("nbgrader", {})


def source_notebook(assignment: str) -> nbformat.NotebookNode:
    """The source notebook (with its solutions) of `assignment`, e.g. ``a1_step_cycle_reward``."""
    path = COURSE / "source" / assignment / f"{assignment}.ipynb"
    if not path.is_file():
        raise FileNotFoundError(f"no source notebook for assignment {assignment!r}: {path}")
    return nbformat.read(path, as_version=4)


def solution_lines(nb) -> tuple[set[str], str]:
    """The stripped lines inside the solution and hidden-test regions of `nb` that nbgrader
    removes (in solution or grade cells), and the text outside them."""
    inside, outside = set(), []
    for cell in nb.cells:
        meta = nbgrader_meta(cell)
        region = False
        for line in cell.source.splitlines():
            text = line.strip()
            if text in BEGIN:
                region = True
            elif text in END:
                region = False
            elif region and (meta.get("solution") or meta.get("grade")):
                inside.add(text)
            else:
                outside.append(line)
    return inside, "\n".join(outside)
