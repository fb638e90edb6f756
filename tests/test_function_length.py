"""Functions short enough to read on one screen: at most 80 lines, 60 where they split into phases.

A function's length runs from its ``def`` to its last line, docstring included (generated protos
aside). The lists below name the exceptions; each entry must still be long, so that a function
that was shortened leaves its list.
"""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"
HARD_LIMIT = 80
SOFT_LIMIT = 60

ONE_PHASE: dict[str, str] = {}
"""Functions of 61-80 lines that do one thing in one pass; splitting them would only scatter it."""

NOT_YET_SPLIT: set[str] = set()
"""Still to be split along their phases (issue 13); this set may only shrink."""


def function_lengths(src: Path) -> dict[str, int]:
    """``path:qualname`` -> lines, for every function and method under ``src/golfer``."""
    out: dict[str, int] = {}
    for path in sorted((src / "golfer").rglob("*.py")):
        if path.name.endswith("_pb2.py"):
            continue
        rel = path.relative_to(src).as_posix()

        def visit(node: ast.AST, prefix: str, rel: str = rel) -> None:
            for child in ast.iter_child_nodes(node):
                if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    name = f"{prefix}{child.name}"
                    assert child.end_lineno is not None
                    out[f"{rel}:{name}"] = child.end_lineno - child.lineno + 1
                    visit(child, f"{name}.")
                elif isinstance(child, ast.ClassDef):
                    visit(child, f"{prefix}{child.name}.")

        visit(ast.parse(path.read_text(), filename=str(path)), "")
    return out


def test_no_function_over_80_lines() -> None:
    lengths = function_lengths(SRC)
    over = {k: n for k, n in lengths.items() if n > HARD_LIMIT and k not in NOT_YET_SPLIT}
    assert not over, f"split these along their phases (<= {HARD_LIMIT} lines): {over}"


def test_none_over_60_unless_one_phase() -> None:
    lengths = function_lengths(SRC)
    allowed = set(ONE_PHASE) | NOT_YET_SPLIT
    over = {k: n for k, n in lengths.items() if n > SOFT_LIMIT and k not in allowed}
    assert not over, f"split these along their phases (<= {SOFT_LIMIT} lines): {over}"


def test_the_exception_lists_are_current() -> None:
    lengths = function_lengths(SRC)
    stale = {k for k in set(ONE_PHASE) | NOT_YET_SPLIT if lengths.get(k, 0) <= SOFT_LIMIT}
    assert not stale, f"no longer long (or gone): remove from the lists: {sorted(stale)}"
    assert not {k for k in ONE_PHASE if lengths[k] > HARD_LIMIT}


def test_lengths_count_methods_and_nested_functions(tmp_path: Path) -> None:
    (tmp_path / "golfer").mkdir()
    (tmp_path / "golfer" / "m.py").write_text(
        "class C:\n    def f(self):\n        def g():\n            pass\n        return g\n"
    )
    assert function_lengths(tmp_path) == {"golfer/m.py:C.f": 4, "golfer/m.py:C.f.g": 2}
