"""Helpers of the book (docs/conf.py): the student time estimate of a tutorial notebook.

The estimate is made from what a student does in the notebook, not from how long the machine
takes to run it: reading its prose (hints excluded), running and reading each code cell, and
answering each exercise. The rates are those stated in the teacher's guide (READ_WORDS_PER_MIN
and the minutes below); the total is rounded up to 5 minutes.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import nbformat

READ_WORDS_PER_MIN = 100  # careful reading of technical prose with formulas
MIN_PER_CODE_CELL = 1.0  # run it, read the code and its output
MIN_PER_EXERCISE = 5.0  # a short exercise with its self-check
MIN_PER_OPTIONAL = 15.0  # an open, optional exercise (a new cell of the student's own)

_HINTS = re.compile(r"<details>.*?</details>", re.S)
_EXERCISE = re.compile(r"^#+\s*Exercise\b(.*)$", re.M)


def notebook_work(path: str | Path) -> dict:
    """What a student works through in the notebook at `path`: words of prose outside hints,
    code cells, exercises and optional exercises, and the first heading (its title)."""
    path = Path(path)
    if path.suffix != ".ipynb" or not path.is_file():
        raise FileNotFoundError(f"not a notebook file: {path}")
    nb = nbformat.read(path, as_version=4)
    markdown = "\n".join(c.source for c in nb.cells if c.cell_type == "markdown")
    exercises = _EXERCISE.findall(markdown)
    optional = sum("optional" in title.lower() for title in exercises)
    titles = re.findall(r"^#\s+(.+)$", markdown, re.M)
    return {
        "title": titles[0].strip() if titles else path.stem,
        "words": len(_HINTS.sub("", markdown).split()),
        "code_cells": sum(c.cell_type == "code" for c in nb.cells),
        "exercises": len(exercises) - optional,
        "optional": optional,
    }


def student_minutes(work: dict) -> int:
    """The estimated student time in minutes for `work` (see `notebook_work`), rounded up
    to 5 minutes."""
    minutes = (
        work["words"] / READ_WORDS_PER_MIN
        + work["code_cells"] * MIN_PER_CODE_CELL
        + work["exercises"] * MIN_PER_EXERCISE
        + work["optional"] * MIN_PER_OPTIONAL
    )
    return 5 * math.ceil(minutes / 5)


def time_table(notebooks: str | Path) -> str:
    """A markdown table of the tutorials in `notebooks` (01_*.ipynb ...): their work and the
    estimated student time, with the total."""
    paths = sorted(Path(notebooks).glob("[0-9][0-9]_*.ipynb"))
    if not paths:
        raise FileNotFoundError(f"no tutorial notebooks (NN_name.ipynb) in {notebooks}")
    rows = [
        "| notebook | words to read | code cells | exercises (optional) | student time |",
        "|---|---|---|---|---|",
    ]
    total = 0
    for path in paths:
        work = notebook_work(path)
        minutes = student_minutes(work)
        total += minutes
        rows.append(
            f"| [{work['title']}](../notebooks/{path.stem}.ipynb) | {work['words']} "
            f"| {work['code_cells']} | {work['exercises']} ({work['optional']}) "
            f"| about {minutes} min |"
        )
    hours, minutes = divmod(total, 60)
    rows.append(f"| **all tutorials** | | | | **about {hours} h {minutes:02d} min** |")
    return "\n".join(rows)
