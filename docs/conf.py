"""Sphinx configuration of the multiped-lite book: the tutorials (executed at build time), the
teacher's guide and the reference pages. Build it from the repository root with

    python -m sphinx -W --keep-going -b html docs build/book

`docs/notebooks` is a link to `notebooks/`, so the tutorial pages are the committed notebooks,
run by myst-nb while the book is built (outputs cached in `build/.jupyter_cache`; pass
`-D nb_execution_mode=force` to run them all again).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from docutils import nodes
from sphinx import addnodes

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS))
from booktools import repository, time_table  # noqa: E402  (docs/booktools.py)

# --- the repository the book links to -------------------------------------------------------------
# The public GitHub repository of the kit, from MULTIPED_REPOSITORY_URL (``none``: no links) or
# else this checkout's ``origin`` remote when that is on GitHub; the branch from
# MULTIPED_REPOSITORY_BRANCH (default main). With a URL the book has the Binder badge, the
# theme's launch and repository buttons and an "open in Binder / Colab / GitHub" line on every
# tutorial; without one it has none of them (docs/guide/running.md, "Launch links").
repository_url, repository_branch = repository(os.environ, DOCS.parent)
book_repository = [repository_url or "", repository_branch]  # a change rebuilds every page
# --------------------------------------------------------------------------------------------------

# A book for students leaves out the guide's answers to the open questions:
# MULTIPED_BOOK_FOR_STUDENTS=1 python -m sphinx ... (the teacher's book has them).
for_students = os.environ.get("MULTIPED_BOOK_FOR_STUDENTS", "") == "1"

project = "multiped-lite"
author = "the multiped-lite authors"
copyright = "the multiped-lite authors, MIT licence"

extensions = ["myst_nb"]
root_doc = "index"
source_suffix = {".md": "myst-nb", ".ipynb": "myst-nb"}
# Not in the book: the generator's input for results.md, the maintainers' page, the notebook
# tools next to the tutorials and anything the build or Jupyter leaves behind.
exclude_patterns = [
    "_build",
    "results.head.md",
    "development.md",
    "notebooks/*.py",
    "**/.ipynb_checkpoints",
]
WITHHELD = {"guide/answers"}  # the teacher's pages a students' book leaves out
if for_students:
    exclude_patterns += [f"{doc}.md" for doc in sorted(WITHHELD)]
    suppress_warnings = ["toc.excluded"]  # the guide's table of contents names that page

# --- MyST and myst-nb -----------------------------------------------------------------------------
myst_enable_extensions = ["dollarmath", "amsmath", "substitution", "colon_fence", "deflist"]
myst_heading_anchors = 5  # docs link to "page.md#a-heading"; GitHub's anchors for headings
nb_execution_mode = "cache"  # run each notebook when it changed; `-D nb_execution_mode=force`
nb_execution_cache_path = str(DOCS.parent / "build" / ".jupyter_cache")
nb_execution_timeout = 600  # seconds per cell (nbclient's limit); the longest cell takes ~10 s
nb_execution_raise_on_error = True  # a failing cell fails the build
nb_execution_show_tb = True
nb_merge_streams = True

# --- HTML -----------------------------------------------------------------------------------------
html_theme = "sphinx_book_theme"
html_title = "multiped-lite: logical-probabilistic control of a modular robot"
html_static_path = ["_static"]
html_last_updated_fmt = None
html_theme_options = {"use_download_button": True, "show_toc_level": 2}
if repository_url:
    html_theme_options |= {
        "repository_url": repository_url,
        "repository_branch": repository_branch,
        # the pages of notebooks/ sit at notebooks/ in the book and in the repository
        "path_to_docs": "",
        "use_repository_button": True,
        "launch_buttons": {
            "binderhub_url": "https://mybinder.org",
            "colab_url": "https://colab.research.google.com",
            "notebook_interface": "jupyterlab",
        },
    }
    _slug = repository_url.removeprefix("https://github.com/")
    binder_url = f"https://mybinder.org/v2/gh/{_slug}/{repository_branch}"
    pip_install = f'pip install "multiped-lite @ git+{repository_url}@{repository_branch}"'
    binder_badge = (
        f"[![launch on Binder](_static/binder-badge.svg)]({binder_url}?urlpath=lab/tree/notebooks)"
    )
    run_it_yourself = (
        "press the *launch on Binder* badge above (a JupyterLab in your browser, ready in a few "
        'minutes), use the "open in" line at the top of each tutorial, or install the kit on '
        'your own machine (the project\'s README, "Quick start")'
    )
else:
    binder_url = pip_install = binder_badge = None
    run_it_yourself = (
        'install the kit on your own machine (the project\'s README, "Quick start") and open '
        "the tutorials in JupyterLab"
    )

myst_substitutions = {
    "binder_badge": binder_badge or "",
    "run_it_yourself": run_it_yourself,
    "student_times": time_table(DOCS / "notebooks"),
}


def open_links(docname: str) -> dict[str, str]:
    """Where a tutorial page's notebook opens: Binder (JupyterLab), Colab, the raw file (only
    when the book has a repository URL)."""
    if not repository_url:
        raise ValueError("the book has no repository URL, so no notebook opens anywhere")
    path = f"{docname}.ipynb"
    return {
        "Binder": f"{binder_url}?urlpath=lab/tree/{path}",
        "Colab": f"https://colab.research.google.com/github/{_slug}/blob/{repository_branch}/{path}",
        "GitHub": f"{repository_url}/blob/{repository_branch}/{path}",
    }


def add_open_in_line(app, doctree) -> None:
    """Put "Open this notebook in Binder · Colab · GitHub" under a tutorial's title (a book
    without a repository URL has no such line)."""
    docname = app.env.docname
    if not docname.startswith("notebooks/") or not repository_url:
        return
    line = nodes.paragraph(classes=["open-in"])
    line += nodes.Text("Run this notebook yourself: ")
    for k, (name, url) in enumerate(open_links(docname).items()):
        if k:
            line += nodes.Text(" · ")
        line += nodes.reference("", f"open in {name}", refuri=url, classes=[f"open-in-{name}"])
    line += nodes.Text(" (Colab has no multiped-lite: run ")
    line += nodes.literal(text=f"!{pip_install}")
    line += nodes.Text(" in a first cell there).")
    section = next(iter(doctree.findall(nodes.section)), None)
    if section is None:
        raise ValueError(f"{docname}: a tutorial notebook needs a title (a '# ...' heading)")
    title = next(iter(section.findall(nodes.title)))
    section.insert(section.index(title) + 1, line)


def repository_file(app, target: str) -> str | None:
    """The repository path of a link target that is a file of the repository but no page of the
    book (`../benchmarks/results/x.md`, an excluded page), or None."""
    base = Path(target) if Path(target).is_absolute() else Path(app.srcdir) / target
    for path in (base, *(base.with_name(base.name + s) for s in (".md", ".ipynb"))):
        if path.is_file():
            try:
                return path.resolve().relative_to(DOCS.parent).as_posix()
            except ValueError:
                return None
    return None


def link_repository_files(app, doctree) -> None:
    """Links to repository files outside the book point to the file in the repository (in a
    book without a repository URL they become text naming the file)."""
    for node in list(doctree.findall(addnodes.pending_xref)):
        if node.get("reftype") != "myst" or node.get("refdomain") != "doc":
            continue
        if node["reftarget"] in app.env.found_docs:
            continue
        if for_students and node["reftarget"] in WITHHELD:
            node.replace_self(nodes.inline("", "", *node.children))  # no link to the answers
            continue
        path = repository_file(app, node["reftarget"])
        if path is None:
            continue  # left to MyST, which reports the broken link
        if not repository_url:  # no repository to link to: name the file instead
            text = nodes.inline("", "", *node.children, classes=["repository-file"])
            if path not in node.astext():
                text += nodes.Text(" (")
                text += nodes.literal(text=path)
                text += nodes.Text(" in the repository)")
            node.replace_self(text)
            continue
        url = f"{repository_url}/blob/{repository_branch}/{path}"
        if node.get("reftargetid"):
            url += f"#{node['reftargetid']}"
        ref = nodes.reference("", "", *node.children, refuri=url, classes=["repository-file"])
        node.replace_self(ref)


def setup(app):
    app.add_config_value("book_repository", ["", "main"], "env", types=[list])
    app.connect("doctree-read", add_open_in_line)
    app.connect("doctree-read", link_repository_files)
    return {"parallel_read_safe": True}
