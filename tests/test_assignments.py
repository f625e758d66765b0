"""The course's assignments (course/, docs/assignments.md) work as nbgrader assignments.

For every assignment in course/source/, in a copy of the course: nbgrader generates the
student version (release/); graded by nbgrader as a submission, the source notebook (which
holds the solutions) scores full marks on every autograder test, and the released student
version scores 0 on every one; the release contains no line of a solution or a hidden test.

The assignments are graded in two processes at once, shared out by their running time (about
a minute on two idle cores); every notebook runs once per submission.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import nbformat
import pytest
from course_tools import ASSIGNMENTS, BEGIN, COURSE, END, solution_lines
from course_tools import nbgrader_meta as _nbgrader
from course_tools import source_notebook as _source

pytest.importorskip("nbgrader", reason="the course needs nbgrader (requirements-dev.txt)")

MARKERS = (*BEGIN, *END)

STUDENTS = ("solutions", "blank")  # who submits the source notebook, who the release


def _alembic_head() -> str:
    """The gradebook schema's version, as nbgrader asks `alembic heads` for it (a subprocess
    that takes seconds to start)."""
    import nbgrader
    from alembic.config import Config
    from alembic.script import ScriptDirectory

    config = Config()
    config.set_main_option("script_location", str(Path(nbgrader.__file__).parent / "alembic"))
    return ScriptDirectory.from_config(config).get_current_head()


def _grade(root: str, names: list[str]) -> dict:
    """In a copy of the course at `root`: generate the assignments `names`, submit each as
    "solutions" (the source notebook) and as "blank" (the release) and autograde both. Per
    student and assignment: the scores of the grade cells, the errors of failing cells and
    the release's text."""
    # nbgrader may run the `alembic` command of this environment
    os.environ["PATH"] = str(Path(sys.executable).parent) + os.pathsep + os.environ["PATH"]
    import nbgrader.api
    from nbgrader.api import Gradebook
    from nbgrader.apps import NbGraderAPI
    from traitlets.config.loader import PyFileConfigLoader

    nbgrader.api.get_alembic_version = _alembic_head  # the same answer without a subprocess

    root_path = Path(root)
    config = PyFileConfigLoader("nbgrader_config.py", path=root).load_config()
    config.CourseDirectory.root = root
    api = NbGraderAPI(config=config)
    out = {student: {} for student in STUDENTS}
    for name, student in [(n, s) for n in names for s in STUDENTS]:
        if student == STUDENTS[0]:
            made = api.generate_assignment(name)
        entry = {"generated": made["success"], "log": made["log"][-4000:], "grades": {}}
        out[student][name] = entry
        if not made["success"]:
            continue
        release = root_path / "release" / name / f"{name}.ipynb"
        entry["release"] = release.read_text(encoding="utf-8")
        src = root_path / ("source" if student == "solutions" else "release") / name
        dst = root_path / "submitted" / student / name
        shutil.copytree(src, dst)
        graded = api.autograde(name, student)
        entry["autograded"] = graded["success"]
        entry["log"] = graded["log"][-4000:]
        done = root_path / "autograded" / student / name / f"{name}.ipynb"
        errors = {}
        if done.exists():
            for cell in nbformat.read(done, as_version=4).cells:
                gid = _nbgrader(cell).get("grade_id")
                for o in cell.get("outputs", []):
                    if gid and o.get("output_type") == "error":
                        errors[gid] = f"{o['ename']}: {o['evalue']}"[:600]
        entry["errors"] = errors
        with Gradebook(f"sqlite:///{root_path / 'gradebook.db'}") as gb:
            notebook = gb.find_submission_notebook(name, name, student)
            entry["grades"] = {
                g.name: [g.cell_type, g.auto_score, g.max_score] for g in notebook.grades
            }
    return json.loads(json.dumps(out))


# the seconds it takes to grade an assignment's two submissions, roughly (others: 15)
WEIGHT = {
    "a1_step_cycle_reward": 12,
    "a3_cycle_evidence": 20,
    "a4_spi_refinement": 17,
    "a5_logic_neuron": 27,
    "a6_capstone_learner": 42,
}


def _shares(names: list[str], k: int) -> list[list[str]]:
    """`names` split into `k` lists of about equal total weight (heaviest first)."""
    shares: list[list[str]] = [[] for _ in range(k)]
    load = [0.0] * k
    for name in sorted(names, key=lambda n: -WEIGHT.get(n, 15)):
        j = load.index(min(load))
        shares[j].append(name)
        load[j] += WEIGHT.get(name, 15)
    return [s for s in shares if s]


@pytest.fixture(scope="module")
def graded(tmp_path_factory) -> dict:
    shares = _shares(ASSIGNMENTS, 2)
    ignore = shutil.ignore_patterns(
        "release", "submitted", "autograded", "feedback", "gradebook.db", ".ipynb_checkpoints"
    )
    roots = []
    for k in range(len(shares)):
        root = tmp_path_factory.mktemp(f"course-{k}")
        shutil.copytree(COURSE, root, dirs_exist_ok=True, ignore=ignore)
        roots.append(str(root))
    with ProcessPoolExecutor(len(shares), mp_context=get_context("spawn")) as pool:
        jobs = [pool.submit(_grade, root, share) for root, share in zip(roots, shares, strict=True)]
        parts = [job.result() for job in jobs]
    return {s: {n: e for part in parts for n, e in part[s].items()} for s in STUDENTS}


def test_the_course_has_six_assignments_with_autograded_and_manual_parts():
    """At least six assignments, each with three or more autograder tests worth points and
    something to write, committed without outputs; the capstone has hand-graded answers."""
    assert len(ASSIGNMENTS) >= 6
    manual = 0
    for name in ASSIGNMENTS:
        cells = [_nbgrader(c) for c in _source(name).cells]
        tests = [c for c in cells if c.get("grade") and not c.get("solution")]
        assert len(tests) >= 3 and all(c.get("points", 0) > 0 for c in tests), name
        assert any(c.get("solution") for c in cells), f"{name}: nothing for the student to write"
        ids = [c["grade_id"] for c in cells if c]
        assert len(ids) == len(set(ids)), f"{name}: grade ids repeat"
        manual += sum(bool(c.get("grade") and c.get("solution")) for c in cells)
        code = [c for c in _source(name).cells if c.cell_type == "code"]
        assert not any(c.outputs or c.execution_count for c in code), f"{name}: not stripped"
    assert manual >= 1, "the capstone's open question is graded by hand"
    assert (COURSE / "nbgrader_config.py").exists()


@pytest.mark.parametrize("name", ASSIGNMENTS)
def test_solutions_pass_every_autograder_test(graded, name):
    entry = graded["solutions"][name]
    assert entry["generated"] and entry.get("autograded"), entry["log"]
    tests = {g: s for g, s in entry["grades"].items() if s[0] == "code"}
    assert len(tests) >= 3
    failed = {
        g: entry["errors"].get(g, "no error output")
        for g, (_, auto, top) in tests.items()
        if auto != top
    }
    assert not failed, failed


@pytest.mark.parametrize("name", ASSIGNMENTS)
def test_released_student_version_fails_every_autograder_test(graded, name):
    entry = graded["blank"][name]
    assert entry["generated"] and entry.get("autograded"), entry["log"]
    tests = {g: s for g, s in entry["grades"].items() if s[0] == "code"}
    assert len(tests) >= 3
    passed = sorted(g for g, (_, auto, _top) in tests.items() if auto)
    assert not passed, f"these tests give points without any work: {passed}"


@pytest.mark.parametrize("name", ASSIGNMENTS)
def test_release_contains_no_solution_text(graded, name):
    release = graded["blank"][name]["release"]
    inside, outside = solution_lines(_source(name))
    assert len(inside) > 10
    text = "\n".join(c.source for c in nbformat.reads(release, as_version=4).cells)
    for marker in MARKERS:
        assert marker not in text, marker
    # lines that also stand outside the solutions (an import, a hint quoting a call) may stay
    leaks = sorted(s for s in inside if len(s) >= 12 and s not in outside and s in text)
    assert not leaks, leaks
