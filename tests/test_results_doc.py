"""docs/results.md is what benchmarks/results_doc.py writes from its head and the results."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def results_doc():
    spec = importlib.util.spec_from_file_location("results_doc", ROOT / "benchmarks/results_doc.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # (its dataclass looks itself up there)
    try:
        spec.loader.exec_module(module)
    finally:
        del sys.modules[spec.name]
    return module


def test_docs_results_is_up_to_date(results_doc):
    assert (ROOT / "docs/results.md").read_text(encoding="utf-8") == results_doc.render(), (
        "docs/results.md is stale: run python benchmarks/results_doc.py"
    )


def test_every_results_table_is_on_the_page_with_its_command(results_doc):
    page = (ROOT / "docs/results.md").read_text(encoding="utf-8")
    for table in results_doc.TABLES:
        body = (results_doc.RESULTS / table.path).read_text(encoding="utf-8")
        rows = [line for line in body.splitlines() if line.startswith("|")]
        assert rows and all(row in page for row in rows), table.path
        assert f"Written by `{table.command}`" in page
    head = (ROOT / "docs/results.head.md").read_text(encoding="utf-8").strip()
    assert head in page, "the hand-written head comes first, whole"


def test_a_results_file_without_a_command_is_an_error(results_doc, tmp_path):
    results = tmp_path / "results"
    (results / "run").mkdir(parents=True)
    (results / "run" / "table.md").write_text("# Run\n\n| a |\n|---|\n| 1 |\n")
    (results / "other.md").write_text("| b |\n|---|\n| 2 |\n")
    head = tmp_path / "head.md"
    head.write_text("# Results\n\nProse.\n")
    tables = (results_doc.Table("run/table.md", "A run", "python run.py"),)
    with pytest.raises(ValueError, match=r"not in TABLES \['other.md'\]"):
        results_doc.render(head, results, tables)
    (results / "other.md").unlink()
    page = results_doc.render(head, results, tables)
    assert "### A run\n\nWritten by `python run.py`" in page and "#### Run" in page
    missing = (*tables, results_doc.Table("gone.md", "Gone", "python gone.py"))
    with pytest.raises(ValueError, match=r"missing files \['gone.md'\]"):
        results_doc.render(head, results, missing)
