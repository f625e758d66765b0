"""The book (docs/, Sphinx + myst-nb) builds from the checkout with warnings as errors, and the
built HTML is what a reader needs: one page per tutorial notebook with the figures of its
plotting cells, executed at build time; the teacher's guide; launch links per notebook; and
nothing of the course's source notebooks (their solutions).

The book is built twice into a temporary folder: the teacher's book, which executes every
notebook (about a minute and a half on two idle cores), and the students' book
(MULTIPED_BOOK_FOR_STUDENTS=1), which reuses the executed notebooks and leaves out the
guide's answers.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

pytest.importorskip("myst_nb", reason="the book needs myst-nb (requirements-dev.txt)")
from bs4 import BeautifulSoup  # noqa: E402  (jupyterlab's nbconvert brings it)

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "docs"))
import booktools  # noqa: E402

NOTEBOOKS = sorted((ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb"))
ASSIGNMENTS = sorted(p.name for p in (ROOT / "course" / "source").iterdir() if p.is_dir())
REPO = "https://github.com/example-org/multiped-lite"
# a code cell that draws: its output must hold at least one image in the book
PLOTS = re.compile(
    r"\bplt\.(show|plot|figure|subplots)\(|\bviz\.plot_\w+\(|display\(\s*(fig|Image)\b"
)
GUIDE = ("index", "syllabus", "running", "grading", "answers")


def _build(out: Path, cache: Path, *, students: bool = False) -> None:
    env = dict(os.environ, MULTIPED_REPOSITORY_URL=REPO, MULTIPED_REPOSITORY_BRANCH="main")
    env["MULTIPED_BOOK_FOR_STUDENTS"] = "1" if students else ""
    cmd = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-b", "html", "-q"]
    cmd += ["-D", f"nb_execution_cache_path={cache}", "-d", str(out / ".doctrees")]
    done = subprocess.run(
        [*cmd, "docs", str(out)], cwd=ROOT, env=env, capture_output=True, text=True, timeout=3000
    )
    assert done.returncode == 0, (
        f"the book does not build:\n{done.stdout[-3000:]}\n{done.stderr[-6000:]}"
    )


@pytest.fixture(scope="module")
def book(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("book")
    _build(out / "html", out / "cache")
    _build(out / "students", out / "cache", students=True)
    return out


def _page(path: Path) -> BeautifulSoup:
    assert path.is_file(), f"missing page {path.name}"
    return BeautifulSoup(path.read_text(encoding="utf-8"), "html.parser")


def test_one_page_per_notebook(book):
    pages = sorted(p.stem for p in (book / "html" / "notebooks").glob("*.html"))
    assert pages == [nb.stem for nb in NOTEBOOKS]


@pytest.mark.parametrize("notebook", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_page_has_its_executed_figures(book, notebook):
    """Every code cell that draws has an image in its output on the page (the notebooks are
    committed without outputs, so each image was made by the build)."""
    code = [c for c in nbformat.read(notebook, as_version=4).cells if c.cell_type == "code"]
    cells = _page(book / "html" / "notebooks" / f"{notebook.stem}.html").select("div.cell")
    assert len(cells) == len(code), "the page's code cells are not the notebook's"
    plotting = [k for k, c in enumerate(code) if PLOTS.search(c.source)]
    for k in plotting:
        output = cells[k].select_one("div.cell_output")
        images = output.find_all("img") if output else []
        assert images, f"code cell {k + 1} draws but shows no figure:\n{code[k].source[:300]}"
        for img in images:
            assert (book / "html" / "notebooks" / img["src"]).resolve().is_file(), img["src"]
    outputs = sum(bool(c.select_one("div.cell_output")) for c in cells)
    assert outputs > len(code) // 2, "most code cells show no output: was the notebook run?"


@pytest.mark.parametrize("notebook", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_page_opens_in_binder_and_colab(book, notebook):
    page = _page(book / "html" / "notebooks" / f"{notebook.stem}.html")
    line = page.select_one("p.open-in")
    assert line is not None, "no 'open in' line under the title"
    links = {a.get_text(): a["href"] for a in line.find_all("a")}
    path = f"notebooks/{notebook.name}"
    assert (
        links["open in Binder"]
        == f"https://mybinder.org/v2/gh/example-org/multiped-lite/main?urlpath=lab/tree/{path}"
    )
    assert links["open in Colab"].endswith(f"/github/example-org/multiped-lite/blob/main/{path}")
    launch = [a["href"] for a in page.select("a[href^='https://mybinder.org']")]
    assert len(launch) >= 2, "the theme's launch button is missing"


def test_front_page_has_the_binder_badge_and_every_part(book):
    page = _page(book / "html" / "index.html")
    badge = page.select_one("a[href^='https://mybinder.org'] img")
    assert badge is not None and (book / "html" / badge["src"]).is_file()
    toc = {a["href"] for a in page.select("a.reference.internal")}
    for href in [
        "guide/index.html",
        "assignments.html",
        "learner.html",
        *(f"notebooks/{nb.stem}.html" for nb in NOTEBOOKS),
    ]:
        assert href in toc, f"{href} not in the book's contents"


def test_guide_pages_exist_with_the_time_table(book):
    for name in GUIDE:
        _page(book / "html" / "guide" / f"{name}.html")
    tables = _page(book / "html" / "guide" / "syllabus.html").find_all("table")
    table = next(t for t in tables if "words to read" in t.get_text())
    rows = [tr.get_text(" ", strip=True) for tr in table.find_all("tr")]
    assert len(rows) == len(NOTEBOOKS) + 2  # header, one per notebook, total
    for nb, row in zip(NOTEBOOKS, rows[1:], strict=False):
        minutes = booktools.student_minutes(booktools.notebook_work(nb))
        assert row.endswith(f"about {minutes} min"), row


def test_students_book_has_no_answers(book):
    assert (book / "html" / "guide" / "answers.html").is_file()
    assert not (book / "students" / "guide" / "answers.html").exists()
    assert (book / "students" / "guide" / "syllabus.html").is_file()


def _solution_lines() -> set[str]:
    """Long lines of the course's solutions, hidden tests and model answers, unless the book's
    own sources also have them (a tutorial may show the same code)."""
    own = "\n".join(
        p.read_text(encoding="utf-8") for p in [*NOTEBOOKS, *(ROOT / "docs").rglob("*.md")]
    )
    lines = set()
    for name in ASSIGNMENTS:
        nb = nbformat.read(ROOT / "course" / "source" / name / f"{name}.ipynb", as_version=4)
        for cell in nb.cells:
            inside = False
            for line in cell.source.splitlines():
                text = line.strip()
                if text in ("### BEGIN SOLUTION", "### BEGIN HIDDEN TESTS"):
                    inside = True
                elif text in ("### END SOLUTION", "### END HIDDEN TESTS"):
                    inside = False
                elif inside and len(text) >= 40 and text not in own:
                    lines.add(text)
    return lines


def test_nothing_from_the_course_sources(book):
    files = [p for p in (book / "html").rglob("*") if p.is_file()]
    names = {p.stem for p in files}
    assert not names & set(ASSIGNMENTS), "an assignment's source is a page of the book"
    assert not any("course" in p.relative_to(book / "html").parts for p in files)
    solutions = _solution_lines()
    assert solutions, "found no solution text to look for"
    for page in (p for p in files if p.suffix in (".html", ".txt", ".ipynb", ".md")):
        text = page.read_text(encoding="utf-8", errors="replace")
        leaked = [line for line in solutions if line in text]
        assert not leaked, f"{page.name} shows solution text: {leaked[:3]}"


def test_links_to_repository_files_point_to_the_repository(book):
    """Links from the reference pages to files outside the book (benchmark tables, pages left
    out) go to the file in the repository, and that file exists."""
    found = 0
    for page in (book / "html").glob("*.html"):
        for a in _page(page).select("a.repository-file"):
            prefix = f"{REPO}/blob/main/"
            assert a["href"].startswith(prefix), a["href"]
            path = a["href"][len(prefix) :].split("#")[0]
            assert (ROOT / path).is_file(), f"{page.name} links to a missing file {path}"
            found += 1
    assert found > 0


def test_student_time_estimate(tmp_path):
    """The estimate counts prose outside hints, code cells and exercises, as the guide says."""
    nb = nbformat.v4.new_notebook()
    nb.cells = [
        nbformat.v4.new_markdown_cell("# 1. A title\n\n" + "word " * 296),
        nbformat.v4.new_code_cell("x = 1"),
        nbformat.v4.new_markdown_cell("### Exercise 1.1\n<details>" + "hint " * 500 + "</details>"),
        nbformat.v4.new_markdown_cell("### Exercise 1.2 (optional)"),
    ]
    path = tmp_path / "01_a.ipynb"
    nbformat.write(nb, path)
    work = booktools.notebook_work(path)
    assert work["title"] == "1. A title" and work["words"] == 307
    assert (work["code_cells"], work["exercises"], work["optional"]) == (1, 1, 1)
    # 3.07 min reading + 1 + 5 + 15 = 24.07 -> 25
    assert booktools.student_minutes(work) == 25
    assert "about 25 min" in booktools.time_table(tmp_path)
    with pytest.raises(FileNotFoundError, match="not a notebook file"):
        booktools.notebook_work(tmp_path / "missing.ipynb")
    with pytest.raises(FileNotFoundError, match="no tutorial notebooks"):
        booktools.time_table(tmp_path / "nothing")
