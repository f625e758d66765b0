"""The learner stays readable (issue 14): no function in multiped_lite/logic over 60 lines,
the network's own file at most 400."""

import ast
from pathlib import Path

LOGIC = Path(__file__).resolve().parents[2] / "multiped_lite" / "logic"
MAX_FUNCTION_LINES = 60
MAX_NETWORK_LINES = 400


def _functions(path: Path):
    """(name, lines) of every function and method of a module (nested ones too)."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            yield f"{path.name}:{node.lineno} {node.name}", node.end_lineno - node.lineno + 1


def test_no_function_is_longer_than_60_lines():
    files = sorted(LOGIC.glob("*.py"))
    assert len(files) > 10
    long = [
        f"{name} ({n} lines)" for p in files for name, n in _functions(p) if n > MAX_FUNCTION_LINES
    ]
    assert not long, "functions over 60 lines: " + ", ".join(long)


def test_the_network_file_is_at_most_400_lines():
    n = len((LOGIC / "network.py").read_text(encoding="utf-8").splitlines())
    assert n <= MAX_NETWORK_LINES, f"logic/network.py has {n} lines"
