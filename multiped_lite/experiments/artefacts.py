"""The one writer of a run's files: an output folder checked (or created) before the work,
every file written atomically (`multiped_lite.files`); with no folder (``out=None``) it
writes nothing.

>>> import json, tempfile
>>> files = Artefacts(tempfile.mkdtemp(), ("summary.json",))
>>> path = files.json("summary.json", {"speed": float("nan")})
>>> json.loads(path.read_text())
{'speed': None}
>>> Artefacts(None).json("summary.json", {}) is None
True
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

__all__ = ["Artefacts", "finite", "rules_markdown"]


def finite(x):
    """`x` with every NaN or infinite float replaced by None (JSON's null)."""
    if isinstance(x, float):
        return x if np.isfinite(x) else None
    if isinstance(x, dict):
        return {k: finite(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [finite(v) for v in x]
    return x


def rules_markdown(rules) -> str:
    """The accepted rules as a markdown table marked general/specific."""
    lines = [
        "| id | scope | rule | estimate r | support (cycles) | p-value | parent | maximal |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rules.accepted():
        p = "" if r.p_value is None else f"{r.p_value:.2g}"
        parent = "" if r.parent is None else f"#{r.parent}"
        lines.append(
            f"| #{r.id} | {r.scope} | `{r.formula}` | {r.estimate:.4g} | {r.support:.1f} | {p} "
            f"| {parent} | {'yes' if r.maximal else 'exception' if r.exception else ''} |"
        )
    return "\n".join(lines) + "\n"


class Artefacts:
    """The files of one run in folder `out` (None: no files). `names`: the files it may
    write, none of which may be a folder (checked now, as the folder is created)."""

    def __init__(self, out: str | os.PathLike | None, names: tuple[str, ...] = (), what="out"):
        from multiped_lite.files import check_out

        self.folder = None if out is None else check_out(out, names, what)

    def __bool__(self) -> bool:
        return self.folder is not None

    def text(self, name: str, text: str) -> Path | None:
        """Write a text file."""
        from multiped_lite.files import write_text

        if self.folder is None:
            return None
        write_text(self.folder / name, text)
        return self.folder / name

    def json(self, name: str, data, indent: int = 1) -> Path | None:
        """Write `data` as JSON (NaN and infinities as null)."""
        return self.text(name, json.dumps(finite(data), indent=indent, allow_nan=False) + "\n")

    def figure(self, name: str, fig) -> Path | None:
        """Save a matplotlib figure (its format from the suffix) and close it."""
        from multiped_lite import plots

        if self.folder is None:
            return None
        plots.save(fig, self.folder / name)
        return self.folder / name

    def rules(self, rules, names=("rules.md", "rules.json")) -> None:
        """The accepted rules as a markdown table and every rule as JSON records."""
        md, js = names
        self.text(md, rules_markdown(rules))
        if js:
            self.text(js, json.dumps(rules.to_records(), indent=1) + "\n")

    def arrays(self, name: str, **arrays) -> Path | None:
        """Write arrays to an ``.npz`` file."""
        from multiped_lite.files import atomic_write

        if self.folder is None:
            return None
        with atomic_write(self.folder / name, "wb") as f:
            np.savez(f, **arrays)
        return self.folder / name

    def remove(self, name: str) -> None:
        """Remove an earlier run's file `name` (not one of this run)."""
        if self.folder is not None and (self.folder / name).is_file():
            (self.folder / name).unlink()
