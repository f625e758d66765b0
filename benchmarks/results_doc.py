"""Write docs/results.md: its hand-written head, then every table of benchmarks/results/.

    python benchmarks/results_doc.py           # rewrite docs/results.md
    python benchmarks/results_doc.py --check   # exit 1 (and say so) if it is stale

The head is ``docs/results.head.md`` (the prose: what was run and what it means). After it
comes every ``*.md`` of ``benchmarks/results/`` and its folders, in the order of `TABLES`,
each under its title with the command that wrote it, verbatim (its own headings moved below
the title). A results file that `TABLES` does not name, or a named one that is missing, is
an error: a new table needs its command here. ``tests/test_results_doc.py`` fails when
docs/results.md is not what this script writes.
"""

from __future__ import annotations

import argparse
import re
import sys
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
HEAD = ROOT / "docs" / "results.head.md"
DOC = ROOT / "docs" / "results.md"
SECTION_LEVEL = 3  # each table's title is a ### heading, under "## Result tables"


@dataclass(frozen=True)
class Table:
    """One results file, its title on the page and the command that writes it."""

    path: str  # under benchmarks/results/
    title: str
    command: str
    note: str = ""  # after the command, e.g. how the file was updated since


_ADAPT_SPI = (
    "python benchmarks/adapt.py --methods spi --spi-config "
    '\'spi-no-separation={"separate_on":"never"}\' --workers 1'
)

TABLES = (
    Table(
        "benchmark-lite/benchmark.md",
        "Benchmark, lite model",
        "multiped-lite benchmark --sims lite --seeds 10 --out benchmarks/results/benchmark-lite",
    ),
    Table(
        "benchmark-bullet/benchmark.md",
        "Benchmark, 3D model",
        "multiped-lite benchmark --sims bullet --seeds 10 --baseline-factor 4 "
        "--out benchmarks/results/benchmark-bullet",
    ),
    Table("scaling/scaling.md", "Scaling", "python benchmarks/scaling.py --run"),
    Table(
        "scaling/benchmark.md",
        "Scaling: the benchmark table of its runs",
        "python benchmarks/scaling.py --run",
    ),
    Table("ablation.md", "Ablation of the learner", "python benchmarks/ablation.py --seeds 10"),
    Table(
        "adapt.md",
        "Recovery from faults: the baselines",
        "python benchmarks/adapt.py --seeds 10",
        "re-scored against the current oracles with `--rescore`",
    ),
    Table(
        "adapt-spi.md",
        "Recovery from faults: SPI with and without keeping a module apart",
        f"{_ADAPT_SPI} --out benchmarks/results/adapt-spi",
    ),
    Table(
        "adapt-spi-10-19.md",
        "Recovery from faults: SPI on seeds 10-19",
        f"{_ADAPT_SPI} --first-seed 10 --out benchmarks/results/adapt-spi-10-19",
    ),
    Table(
        "adapt-bullet.md",
        "Recovery from a reversed motor in 3D",
        "python benchmarks/adapt_bullet.py",
    ),
    Table(
        "adapt-bullet-1000.md",
        "Recovery from a reversed motor in 3D, 1000 ticks before and after",
        "python benchmarks/adapt_bullet.py --at 1000 --after 1000 "
        "--out benchmarks/results/adapt-bullet-1000",
    ),
    Table(
        "spi_planted.md",
        "SPI on planted data: base depth and false discoveries",
        "python benchmarks/spi_planted.py",
    ),
    Table(
        "agreement.md",
        "Agreement of the lite model with the 3D reference (issue 15, part 3)",
        "python benchmarks/agreement.py --jobs 1 --skip-search bullet:SLSLSLSL",
    ),
    Table(
        "agreement-quick.md",
        "Agreement, the quick slice",
        "python benchmarks/agreement.py --quick",
    ),
    Table(
        "ppo.md",
        "PPO (stable-baselines3), the deep-RL baseline",
        "python benchmarks/ppo.py --sim lite --seeds 10 --budget 30000 --marks 1500,3000,30000",
        "3D rows: --sim bullet --seeds 3 --budget 6000 --marks 1500,3000,6000",
    ),
    Table(
        "learner-500.md",
        "The learner on evaluation seeds 500-509: rewards above the recent mean (issue 17)",
        "python benchmarks/ablation.py --first-seed 500 --seeds 10 --only 'kit|variants by type "
        "or module|rewards above the recent mean (reward_baseline 0.1)|reward_baseline 0.1 + "
        "variants by type or module' --out benchmarks/results/learner-500.json",
    ),
    Table(
        "learner-500-bullet.md",
        "The learner on evaluation seeds 500-509 in 3D: rewards above the recent mean",
        "python benchmarks/ablation.py --sim bullet --first-seed 500 --seeds 10 --only "
        "'kit|rewards above the recent mean (reward_baseline 0.1)' "
        "--out benchmarks/results/learner-500-bullet.json",
    ),
    Table(
        "learner-0-bullet.md",
        "The learner on the benchmark's seeds 0-9 in 3D: rewards above the recent mean",
        "python benchmarks/ablation.py --sim bullet --first-seed 0 --seeds 10 --only "
        "'kit|rewards above the recent mean (reward_baseline 0.1)' "
        "--out benchmarks/results/learner-0-bullet.json",
    ),
    Table(
        "landscape.md",
        "The landscape around the hand walk: one-move neighbours of a gait (issue 17)",
        "python benchmarks/landscape.py",
    ),
    Table(
        "oracles.md",
        "The oracles: best gait of the policy class, type-shared ceilings, the walk",
        "python benchmarks/oracle_search.py report",
    ),
    Table(
        "first_start.md",
        "First start: a fresh `multiped-lite reproduce` to its first training tick",
        "python benchmarks/first_start.py",
    ),
)

_FENCE = re.compile(r"^\s*(```|~~~)")
_HEADING = re.compile(r"^(#{1,6})(\s)")


def results_files(results: Path = RESULTS) -> list[str]:
    """Every ``*.md`` under `results`, as paths relative to it."""
    return sorted(p.relative_to(results).as_posix() for p in results.rglob("*.md"))


def nested(text: str, below: int) -> str:
    """`text` with every markdown heading (outside code blocks) moved `below` levels
    deeper, at most to level 6.

    >>> nested("# A\\n```\\n# code\\n```\\n## B", 3)
    '#### A\\n```\\n# code\\n```\\n##### B'
    """
    out, fenced = [], False
    for line in text.split("\n"):
        if _FENCE.match(line):
            fenced = not fenced
        elif not fenced:
            line = _HEADING.sub(lambda m: "#" * min(6, len(m[1]) + below) + m[2], line)
        out.append(line)
    return "\n".join(out)


def section(table: Table, results: Path = RESULTS) -> str:
    """One table's part of the page: its title, the command, the file verbatim."""
    body = (results / table.path).read_text(encoding="utf-8").strip("\n")
    link = f"../benchmarks/results/{table.path}"
    return (
        f"{'#' * SECTION_LEVEL} {table.title}\n\n"
        f"Written by `{table.command}`{f' ({table.note})' if table.note else ''}: "
        f"[`benchmarks/results/{table.path}`]({link}).\n\n"
        f"{nested(body, SECTION_LEVEL)}\n"
    )


def render(head: Path = HEAD, results: Path = RESULTS, tables=TABLES) -> str:
    """The page: the head, then every results table (a ValueError if `tables` and the
    files of `results` differ)."""
    named = [t.path for t in tables]
    unnamed = sorted(set(results_files(results)) - set(named))
    missing = [p for p in named if not (results / p).is_file()]
    if unnamed or missing or len(set(named)) != len(named):
        raise ValueError(
            f"benchmarks/results and TABLES of {Path(__file__).name} differ: "
            f"not in TABLES {unnamed}, missing files {missing}"
            + ("" if len(set(named)) == len(named) else ", a file named twice")
        )
    parts = [
        f"<!-- Written by benchmarks/results_doc.py from {head.name} and "
        "benchmarks/results/: edit those and run it, not this file. -->\n",
        head.read_text(encoding="utf-8").strip("\n") + "\n",
        "## Result tables\n",
        "Every results file of `benchmarks/results/`, verbatim, with the command that wrote it.\n",
        *(section(t, results) for t in tables),
    ]
    return "\n".join(parts)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--check", action="store_true", help="only say whether it is stale")
    args = ap.parse_args(argv)
    text = render()
    if args.check:
        stale = not DOC.is_file() or DOC.read_text(encoding="utf-8") != text
        if stale:
            print(f"{DOC.relative_to(ROOT)} is stale: run python benchmarks/results_doc.py")
        return int(stale)
    DOC.write_text(text, encoding="utf-8")
    print(f"wrote {DOC.relative_to(ROOT)} ({len(TABLES)} tables)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
