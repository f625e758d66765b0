"""Keep the tutorial notebooks committable: no outputs except the checked ones.

nbval (``pytest --nbval-lax``) compares only the outputs of cells marked
``# NBVAL_CHECK_OUTPUT``; those keep their output and execution count (nbval skips a
reference cell without a count), every other output and count and any widget state is
stripped, so the notebooks diff cleanly and carry no stale results.

    python notebooks/strip_outputs.py            # strip in place (keeps checked outputs)
    python notebooks/strip_outputs.py --execute  # run each notebook, keep the fresh checked outputs
    python notebooks/strip_outputs.py --check    # exit 1 if any notebook is not stripped

Files default to every ``notebooks/*.ipynb``. ``--execute`` needs nbclient and ipykernel
(requirements-dev.txt) and runs each notebook in its own folder, as nbval does.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

MARK = "NBVAL_CHECK_OUTPUT"
HERE = Path(__file__).resolve().parent


def is_checked(cell) -> bool:
    """A code cell whose output nbval compares."""
    return cell.get("cell_type") == "code" and MARK in "".join(cell.get("source", ""))


def strip(nb) -> bool:
    """Strip `nb` in place; True if anything changed."""
    changed = False
    meta = nb.setdefault("metadata", {})
    if "widgets" in meta:
        del meta["widgets"]
        changed = True
    lang = meta.get("language_info")
    if lang is not None and set(lang) != {"name"}:  # the kernel's version details: not committed
        meta["language_info"] = {"name": lang.get("name", "python")}
        changed = True
    for cell in nb.get("cells", []):
        meta = cell.get("metadata", {})
        for key in ("execution", "collapsed", "scrolled"):
            if key in meta:
                del meta[key]
                changed = True
        if cell.get("cell_type") != "code":
            continue
        if cell.get("execution_count") is not None and not is_checked(cell):
            cell["execution_count"] = None
            changed = True
        outputs = cell.get("outputs", [])
        keep = [_clean_output(o) for o in outputs] if is_checked(cell) else []
        if keep != outputs:
            cell["outputs"] = keep
            changed = True
    return changed


def _clean_output(out):
    out.get("metadata", {}).pop("execution", None)
    return out


def problems(nb) -> list[str]:
    """Why `nb` is not in its committed form (empty list: it is)."""
    found = []
    if "widgets" in nb.get("metadata", {}):
        found.append("metadata.widgets present")
    checked = 0
    for k, cell in enumerate(nb.get("cells", [])):
        if cell.get("cell_type") != "code":
            continue
        if is_checked(cell):
            checked += 1
            if not cell.get("outputs") or cell.get("execution_count") is None:
                found.append(f"cell {k}: checked cell without its committed output and count")
            continue
        if cell.get("execution_count") is not None:
            found.append(f"cell {k}: execution count")
        elif cell.get("outputs"):
            found.append(f"cell {k}: unchecked cell with outputs")
    if not checked:
        found.append(f"no {MARK} cell")
    return found


def execute(nb, path: Path, timeout: int = 600):
    from nbclient import NotebookClient

    NotebookClient(
        nb,
        timeout=timeout,
        kernel_name="python3",
        resources={"metadata": {"path": str(path.parent)}},
    ).execute()
    return nb


def main(argv: list[str] | None = None) -> int:
    import nbformat

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="*", type=Path)
    ap.add_argument("--execute", action="store_true", help="run first, keep fresh checked outputs")
    ap.add_argument("--check", action="store_true", help="only report; exit 1 if not stripped")
    args = ap.parse_args(argv)
    files = args.files or sorted(HERE.glob("*.ipynb"))
    bad = 0
    for path in files:
        nb = nbformat.read(path, as_version=4)
        if args.check:
            found = problems(nb)
            for p in found:
                print(f"{path.name}: {p}")
            bad += bool(found)
            continue
        if args.execute:
            t0 = time.perf_counter()
            execute(nb, path)
            print(f"{path.name}: executed in {time.perf_counter() - t0:.1f} s")
        if strip(nb) or args.execute:
            nbformat.write(nb, path)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
