"""The book (docs/, Sphinx + myst-nb) builds from the checkout with warnings as errors, and the
built HTML is what a reader needs: one page per tutorial notebook with the figures of its
plotting cells, executed at build time; the teacher's guide; launch links only when there is a
repository to launch from; and nothing of the course's source notebooks (their solutions).

The whole book is built once, as a checkout without a GitHub remote builds it
(MULTIPED_REPOSITORY_URL=none, the teacher's book): it executes every notebook, one per core at
a time. What the other settings change is checked in one small build of
the pages they change, without executing notebooks: the front page, the guide, one tutorial
and the results page, built with a repository URL (launch links) for students
(MULTIPED_BOOK_FOR_STUDENTS=1: no discussion answers).
"""

from __future__ import annotations

import os
import re
import runpy
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest
from course_tools import ASSIGNMENTS, solution_lines, source_notebook

pytest.importorskip("myst_nb", reason="the book needs myst-nb (requirements-dev.txt)")
from bs4 import BeautifulSoup  # noqa: E402  (jupyterlab's nbconvert brings it)

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "docs"))
import booktools  # noqa: E402

NOTEBOOKS = sorted((ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb"))
REPO = "https://github.com/example-org/multiped-lite"
SLUG = "example-org/multiped-lite"
# a code cell that draws: its output must hold at least one image in the book
PLOTS = re.compile(
    r"\bplt\.(show|plot|figure|subplots)\(|\bviz\.plot_\w+\(|display\(\s*(fig|Image)\b"
)
GUIDE = ("index", "syllabus", "running", "grading", "answers")
# the pages of the small build: those the repository URL and the students' book change
SMALL = ["index.md", "guide/*.md", f"notebooks/{NOTEBOOKS[0].name}", "results.md"]
# what a book without a repository must not show: launch services, a made-up repository
LAUNCH = re.compile(
    r"mybinder\.org/v2|colab\.research\.google\.com/github|YOUR-ORG|example-org", re.I
)


def _build(out: Path, cache: Path, env: dict[str, str], *options: str) -> None:
    environ = {k: v for k, v in os.environ.items() if not k.startswith("MULTIPED_")}
    cmd = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-b", "html", "-q"]
    cmd += ["-D", f"nb_execution_cache_path={cache}", "-d", str(out / ".doctrees"), *options]
    done = subprocess.run(
        [*cmd, "docs", str(out)],
        cwd=ROOT,
        env=environ | env,
        capture_output=True,
        text=True,
        timeout=3000,
    )
    assert done.returncode == 0, (
        f"the book does not build:\n{done.stdout[-3000:]}\n{done.stderr[-6000:]}"
    )


@pytest.fixture(scope="module")
def book(tmp_path_factory) -> Path:
    """The whole teacher's book without a repository URL, every notebook executed."""
    out = tmp_path_factory.mktemp("book")
    # -j auto: Sphinx reads (and myst-nb executes) the notebooks in parallel, one per core
    _build(out / "html", out / "cache", {"MULTIPED_REPOSITORY_URL": "none"}, "-j", "auto")
    return out / "html"


@pytest.fixture(scope="module")
def linked(tmp_path_factory) -> Path:
    """The pages of SMALL in a students' book with a repository URL (notebooks not run)."""
    out = tmp_path_factory.mktemp("linked")
    env = {
        "MULTIPED_REPOSITORY_URL": f"git@github.com:{SLUG}.git",
        "MULTIPED_REPOSITORY_BRANCH": "main",
        "MULTIPED_BOOK_FOR_STUDENTS": "1",
    }
    options = ("-D", f"include_patterns={','.join(SMALL)}", "-D", "nb_execution_mode=off")
    # the front page's contents name pages left out of this build (toc.not_readable); this
    # replaces the students' book's own suppress_warnings, checked in test_conf_settings
    options += ("-D", "suppress_warnings=toc.not_readable,toc.excluded")
    _build(out / "html", out / "cache", env, *options)
    return out / "html"


def _page(path: Path) -> BeautifulSoup:
    assert path.is_file(), f"missing page {path.name}"
    return BeautifulSoup(path.read_text(encoding="utf-8"), "html.parser")


def _pages(html: Path) -> list[Path]:
    return sorted(p for p in html.rglob("*.html") if "_static" not in p.parts)


# --- the whole book ---------------------------------------------------------------------------


def test_one_page_per_notebook(book):
    pages = sorted(p.stem for p in (book / "notebooks").glob("*.html"))
    assert pages == [nb.stem for nb in NOTEBOOKS]


@pytest.mark.parametrize("notebook", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_page_has_its_executed_figures(book, notebook):
    """Every code cell that draws has an image in its output on the page (the notebooks are
    committed without outputs, so each image was made by the build)."""
    code = [c for c in nbformat.read(notebook, as_version=4).cells if c.cell_type == "code"]
    cells = _page(book / "notebooks" / f"{notebook.stem}.html").select("div.cell")
    assert len(cells) == len(code), "the page's code cells are not the notebook's"
    plotting = [k for k, c in enumerate(code) if PLOTS.search(c.source)]
    for k in plotting:
        output = cells[k].select_one("div.cell_output")
        images = output.find_all("img") if output else []
        assert images, f"code cell {k + 1} draws but shows no figure:\n{code[k].source[:300]}"
        for img in images:
            assert (book / "notebooks" / img["src"]).resolve().is_file(), img["src"]
    outputs = sum(bool(c.select_one("div.cell_output")) for c in cells)
    assert outputs > len(code) // 2, "most code cells show no output: was the notebook run?"


def test_book_without_a_repository_has_no_launch_links(book):
    """No Binder badge, launch or repository button, "open in" line or link to a repository
    that may not exist, on any page; the front page tells how to run the tutorials instead."""
    pages = _pages(book)
    assert len(pages) > len(NOTEBOOKS) + len(GUIDE)
    for path in pages:
        page = _page(path)
        hrefs = [a.get("href", "") for a in page.find_all("a")]
        assert not [h for h in hrefs if LAUNCH.search(h)], f"{path.name} has a launch link"
        assert not page.select("p.open-in, a.repository-file"), path.name
        assert not page.select(".btn-launch-buttons, .btn-source-repository-button"), path.name
    for path in [book / "index.html", *(book / "notebooks").glob("*.html")]:
        text = _page(path).get_text(" ")
        for words in ("launch on Binder", "open in Binder", "open in Colab", "badge above"):
            assert words not in text, f"{path.name} says {words!r}"
    assert "install the kit on your own machine" in _page(book / "index.html").get_text(" ")


def test_links_to_repository_files_name_the_file(book):
    """Without a repository URL, a link to a file outside the book (a benchmark table) becomes
    text naming that file, and the file exists."""
    named = [
        s.get_text(" ", strip=True)
        for s in _page(book / "results.html").select("span.repository-file")
    ]
    assert len(named) >= 5
    for text in named:
        path = re.search(r"[\w./-]+\.md", text)
        assert path and (ROOT / path[0]).is_file(), f"names no file of the repository: {text}"


def test_front_page_has_every_part(book):
    page = _page(book / "index.html")
    toc = {a["href"] for a in page.select("a.reference.internal")}
    for href in [
        "guide/index.html",
        "assignments.html",
        "learner.html",
        *(f"notebooks/{nb.stem}.html" for nb in NOTEBOOKS),
    ]:
        assert href in toc, f"{href} not in the book's contents"


def _links_to_answers(page: BeautifulSoup) -> list[str]:
    hrefs = [a.get("href", "").split("#")[0] for a in page.find_all("a")]
    return [h for h in hrefs if h.endswith("answers.html")]


def test_guide_pages_exist_with_the_time_table(book):
    for name in GUIDE:  # the teacher's book has the discussion answers, linked from the guide
        _page(book / "guide" / f"{name}.html")
    assert _links_to_answers(_page(book / "guide" / "index.html"))
    tables = _page(book / "guide" / "syllabus.html").find_all("table")
    table = next(t for t in tables if "words to read" in t.get_text())
    rows = [tr.get_text(" ", strip=True) for tr in table.find_all("tr")]
    assert len(rows) == len(NOTEBOOKS) + 2  # header, one per notebook, total
    for nb, row in zip(NOTEBOOKS, rows[1:], strict=False):
        minutes = booktools.student_minutes(booktools.notebook_work(nb))
        assert row.endswith(f"about {minutes} min"), row


def _course_solution_lines() -> set[str]:
    """Long lines of the course's solutions and hidden tests, unless the book's own sources
    also have them (a tutorial may show the same code)."""
    own = "\n".join(
        p.read_text(encoding="utf-8") for p in [*NOTEBOOKS, *(ROOT / "docs").rglob("*.md")]
    )
    lines = set()
    for name in ASSIGNMENTS:
        inside, _ = solution_lines(source_notebook(name))
        lines |= {text for text in inside if len(text) >= 40 and text not in own}
    return lines


def test_nothing_from_the_course_sources(book):
    files = [p for p in book.rglob("*") if p.is_file()]
    names = {p.stem for p in files}
    assert not names & set(ASSIGNMENTS), "an assignment's source is a page of the book"
    assert not any("course" in p.relative_to(book).parts for p in files)
    solutions = _course_solution_lines()
    assert solutions, "found no solution text to look for"
    for page in (p for p in files if p.suffix in (".html", ".txt", ".ipynb", ".md")):
        text = page.read_text(encoding="utf-8", errors="replace")
        leaked = [line for line in solutions if line in text]
        assert not leaked, f"{page.name} shows solution text: {leaked[:3]}"


# --- the small build: a repository URL, a students' book -------------------------------------


def test_linked_front_page_has_the_binder_badge(linked):
    page = _page(linked / "index.html")
    badge = page.select_one("a[href^='https://mybinder.org'] img")
    assert badge is not None and (linked / badge["src"]).is_file()
    assert badge.parent["href"] == (
        f"https://mybinder.org/v2/gh/{SLUG}/main?urlpath=lab/tree/notebooks"
    )
    assert "badge above" in page.get_text(" ")


def test_linked_notebook_page_opens_in_binder_colab_and_github(linked):
    notebook = NOTEBOOKS[0]
    page = _page(linked / "notebooks" / f"{notebook.stem}.html")
    line = page.select_one("p.open-in")
    assert line is not None, "no 'open in' line under the title"
    links = {a.get_text(): a["href"] for a in line.find_all("a")}
    path = f"notebooks/{notebook.name}"
    assert links == {
        "open in Binder": f"https://mybinder.org/v2/gh/{SLUG}/main?urlpath=lab/tree/{path}",
        "open in Colab": f"https://colab.research.google.com/github/{SLUG}/blob/main/{path}",
        "open in GitHub": f"{REPO}/blob/main/{path}",
    }
    assert f'pip install "multiped-lite @ git+{REPO}@main"' in line.get_text()
    launch = [a["href"] for a in page.select("a[href^='https://mybinder.org']")]
    assert len(launch) >= 2, "the theme's launch button is missing"
    assert any(a["href"].startswith(REPO) for a in page.select(".btn-source-repository-button"))


def test_linked_repository_files_point_to_the_repository(linked):
    """Links from the reference pages to files outside the book (benchmark tables, pages left
    out) go to the file in the repository, and that file exists."""
    found = 0
    for page in _pages(linked):
        for a in _page(page).select("a.repository-file"):
            prefix = f"{REPO}/blob/main/"
            assert a["href"].startswith(prefix), a["href"]
            path = a["href"][len(prefix) :].split("#")[0]
            assert (ROOT / path).is_file(), f"{page.name} links to a missing file {path}"
            found += 1
    assert found >= 5


def test_students_book_has_no_answers(linked):
    """The students' book leaves out the discussion answers and every link to them; the rest of
    the guide is there."""
    assert not (linked / "guide" / "answers.html").exists()
    for name in GUIDE[:-1]:
        page = _page(linked / "guide" / f"{name}.html")
        assert not _links_to_answers(page), f"{name} links to the answers"
    assert "discussion answers" in _page(linked / "guide" / "index.html").get_text(" ").lower()


def _conf(monkeypatch, **environ: str) -> dict:
    """The settings docs/conf.py makes with the environment `environ` (MULTIPED_* only)."""
    for name in [k for k in os.environ if k.startswith("MULTIPED_")]:
        monkeypatch.delenv(name)
    for name, value in environ.items():
        monkeypatch.setenv(name, value)
    return runpy.run_path(str(ROOT / "docs" / "conf.py"))


def test_conf_settings(monkeypatch):
    """What docs/conf.py hands Sphinx and the theme with and without a repository URL, for
    the teacher and for students."""
    plain = _conf(monkeypatch, MULTIPED_REPOSITORY_URL="none")
    assert plain["repository_url"] is None and plain["book_repository"] == ["", "main"]
    theme = plain["html_theme_options"]
    assert not {"repository_url", "launch_buttons", "use_repository_button"} & set(theme)
    assert plain["myst_substitutions"]["binder_badge"] == ""
    assert "Binder" not in plain["myst_substitutions"]["run_it_yourself"]
    assert "guide/answers.md" not in plain["exclude_patterns"]
    assert not plain.get("suppress_warnings")
    with pytest.raises(ValueError, match="no repository URL"):
        plain["open_links"]("notebooks/01_robot_and_models")

    url = f"https://someone:token@github.com/{SLUG}.git"
    linked = _conf(
        monkeypatch,
        MULTIPED_REPOSITORY_URL=url,
        MULTIPED_REPOSITORY_BRANCH="course",
        MULTIPED_BOOK_FOR_STUDENTS="1",
    )
    assert linked["book_repository"] == [REPO, "course"]
    theme = linked["html_theme_options"]
    assert (theme["repository_url"], theme["repository_branch"]) == (REPO, "course")
    assert theme["use_repository_button"] and theme["launch_buttons"]["binderhub_url"]
    badge = linked["myst_substitutions"]["binder_badge"]
    assert f"(https://mybinder.org/v2/gh/{SLUG}/course?urlpath=lab/tree/notebooks)" in badge
    assert "token" not in repr({k: v for k, v in linked.items() if k != "__builtins__"})
    assert linked["open_links"]("notebooks/01_a")["GitHub"] == (
        f"{REPO}/blob/course/notebooks/01_a.ipynb"
    )
    assert "guide/answers.md" in linked["exclude_patterns"]
    assert linked["suppress_warnings"] == ["toc.excluded"]


# --- where the book's repository comes from (docs/booktools.py) ---------------------------------


@pytest.mark.parametrize(
    "url",
    [
        "https://github.com/example-org/multiped-lite",
        "https://github.com/example-org/multiped-lite.git",
        "https://github.com/example-org/multiped-lite/",
        "http://github.com/example-org/multiped-lite",
        "https://ghp_secret123@github.com/example-org/multiped-lite.git",
        "https://someone:ghp_secret123@github.com/example-org/multiped-lite",
        "ssh://git@github.com/example-org/multiped-lite.git",
        "git@github.com:example-org/multiped-lite.git",
        "  git@github.com:example-org/multiped-lite  ",
    ],
)
def test_github_url_of_every_form(url):
    assert booktools.github_url(url) == REPO


@pytest.mark.parametrize(
    "url",
    [
        "",
        "https://gitlab.com/example-org/multiped-lite",
        "https://github.com.evil.example/example-org/multiped-lite",
        "https://github.com/example-org",
        "https://github.com/example-org/multiped-lite/tree/main",
        "github.com/example-org/multiped-lite",
        "/home/me/multiped-lite",
        "https://github.com/example-org/..",
    ],
)
def test_github_url_of_anything_else_is_none(url):
    assert booktools.github_url(url) is None


def _git(root: Path, *args: str) -> None:
    subprocess.run(["git", "-C", str(root), *args], check=True, capture_output=True)


def test_repository_from_the_variable_or_the_origin_remote(tmp_path):
    assert booktools.repository({}, tmp_path) == (None, "main")  # not a checkout
    _git(tmp_path, "init", "-q")
    assert booktools.repository({}, tmp_path) == (None, "main")  # no remote
    _git(tmp_path, "remote", "add", "origin", "https://tok@github.com/example-org/multiped-lite")
    assert booktools.repository({}, tmp_path) == (REPO, "main")
    other = {"MULTIPED_REPOSITORY_URL": "git@github.com:someone/fork.git"}
    assert booktools.repository(other, tmp_path) == ("https://github.com/someone/fork", "main")
    assert booktools.repository({"MULTIPED_REPOSITORY_URL": "None"}, tmp_path) == (None, "main")
    branch = {"MULTIPED_REPOSITORY_BRANCH": "course/2027"}
    assert booktools.repository(branch, tmp_path) == (REPO, "course/2027")
    _git(tmp_path, "remote", "set-url", "origin", "https://gitlab.com/example-org/multiped-lite")
    assert booktools.repository({}, tmp_path) == (None, "main")  # not on GitHub: no links


@pytest.mark.parametrize(
    ("environ", "message"),
    [
        ({"MULTIPED_REPOSITORY_URL": "https://gitlab.com/a/b"}, "not a GitHub repository URL"),
        ({"MULTIPED_REPOSITORY_URL": "YOUR-ORG/multiped-lite"}, "not a GitHub repository URL"),
        ({"MULTIPED_REPOSITORY_BRANCH": "main branch"}, "not a branch name"),
        ({"MULTIPED_REPOSITORY_BRANCH": "../main"}, "not a branch name"),
        ({"MULTIPED_REPOSITORY_BRANCH": "-main"}, "not a branch name"),
        ({"MULTIPED_REPOSITORY_BRANCH": "main/"}, "not a branch name"),
    ],
)
def test_repository_refuses_a_bad_url_or_branch(tmp_path, environ, message):
    with pytest.raises(ValueError, match=message):
        booktools.repository(environ, tmp_path)


def test_the_book_refuses_a_bad_repository_url(monkeypatch):
    """A bad MULTIPED_REPOSITORY_URL stops docs/conf.py (and so the build), naming the variable."""
    with pytest.raises(ValueError, match="MULTIPED_REPOSITORY_URL='https://example.org/x'"):
        _conf(monkeypatch, MULTIPED_REPOSITORY_URL="https://example.org/x")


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
