"""Helpers of the book (docs/conf.py): the repository the book links to, and the student
time estimate of a tutorial notebook.

The repository's public URL comes from one place: the environment variable
MULTIPED_REPOSITORY_URL if it is set (``none`` for a book without launch links), else the
checkout's ``origin`` remote when that is a GitHub repository. Without one, the book has no
Binder badge, no launch buttons and no "open in" links (docs/guide/running.md says how to
turn them on).

The estimate is made from what a student does in the notebook, not from how long the machine
takes to run it: reading its prose (hints excluded), running and reading each code cell, and
answering each exercise. The rates are those stated in the teacher's guide (READ_WORDS_PER_MIN
and the minutes below); the total is rounded up to 5 minutes.
"""

from __future__ import annotations

import math
import re
import subprocess
from pathlib import Path

import nbformat

URL_VARIABLE = "MULTIPED_REPOSITORY_URL"
BRANCH_VARIABLE = "MULTIPED_REPOSITORY_BRANCH"
NO_URL = "none"  # MULTIPED_REPOSITORY_URL=none: a book without launch links
# https://github.com/OWNER/REPO, git@github.com:OWNER/REPO.git, ssh://git@github.com/OWNER/REPO
# (any user or token before the host is dropped, never copied into the book)
_GITHUB = re.compile(
    r"^(?:(?:https?|ssh|git)://(?:[^@/]*@)?|[^@/:]+@)github\.com[:/]"
    r"(?P<owner>[A-Za-z0-9_.-]+)/(?P<repo>[A-Za-z0-9_.-]+?)(?:\.git)?/?$"
)
_BRANCH = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9._/-]*(?<![/.])$")  # no leading "-", "/", "."

READ_WORDS_PER_MIN = 100  # careful reading of technical prose with formulas
MIN_PER_CODE_CELL = 1.0  # run it, read the code and its output
MIN_PER_EXERCISE = 5.0  # a short exercise with its self-check
MIN_PER_OPTIONAL = 15.0  # an open, optional exercise (a new cell of the student's own)

_HINTS = re.compile(r"<details>.*?</details>", re.S)
_EXERCISE = re.compile(r"^#+\s*Exercise\b(.*)$", re.M)


def github_url(url: str) -> str | None:
    """`url` (https, ssh or scp-like) as ``https://github.com/OWNER/REPO`` if it names a GitHub
    repository, else None."""
    match = _GITHUB.match(url.strip())
    if match is None or match["repo"] in (".", ".."):
        return None
    return f"https://github.com/{match['owner']}/{match['repo']}"


def origin_url(root: str | Path) -> str | None:
    """The URL of the git remote ``origin`` of the checkout at `root`, or None (no git, not a
    checkout, no such remote)."""
    try:
        done = subprocess.run(
            ["git", "-C", str(root), "remote", "get-url", "origin"],
            capture_output=True,
            text=True,
            timeout=30,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    if done.returncode != 0:
        return None
    return done.stdout.strip() or None


def repository(environ: dict, root: str | Path) -> tuple[str | None, str]:
    """The public GitHub URL the book links to and its branch: MULTIPED_REPOSITORY_URL (a
    GitHub URL, or ``none``), else the checkout's ``origin`` remote if it is on GitHub, else
    None. The branch is MULTIPED_REPOSITORY_BRANCH, default ``main``."""
    branch = environ.get(BRANCH_VARIABLE, "").strip() or "main"
    if not _BRANCH.match(branch) or ".." in branch or "//" in branch:
        raise ValueError(f"{BRANCH_VARIABLE}={branch!r} is not a branch name")
    given = environ.get(URL_VARIABLE, "").strip()
    if given.lower() == NO_URL:
        return None, branch
    if given:
        url = github_url(given)
        if url is None:
            raise ValueError(
                f"{URL_VARIABLE}={given!r} is not a GitHub repository URL: give "
                f"https://github.com/OWNER/REPO, or {NO_URL!r} for a book without launch links"
            )
        return url, branch
    origin = origin_url(root)
    return (github_url(origin) if origin else None), branch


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
