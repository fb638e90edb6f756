"""The package layout: no import cycles (deferred imports included), shared types at the root.

Every module of ``src/golfer`` is parsed, not imported: imports inside functions and under
``TYPE_CHECKING`` count as edges too, because a deferred import that closes a cycle still ties
the two modules together (and breaks the day someone hoists it).
"""

from __future__ import annotations

import ast
import re
from collections.abc import Iterable, Mapping
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"

ROOT_MODULES = {
    "atomic",
    "config",
    "constants",
    "csr",
    "errors",
    "geometry",
    "predictions",
    "progress",
    "scenario",
}
"""The shared types: the only modules allowed at the package root (besides ``__main__``)."""


def module_names(src: Path, package: str) -> dict[str, Path]:
    """Dotted module name -> file, for every ``.py`` of ``src/package`` (generated protos aside)."""
    names: dict[str, Path] = {}
    for path in sorted((src / package).rglob("*.py")):
        if path.name.endswith("_pb2.py"):
            continue
        parts = list(path.relative_to(src).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        names[".".join(parts)] = path
    return names


def _resolve(name: str, modules: Mapping[str, Path]) -> str | None:
    """The deepest module of ``modules`` that ``name`` (a module or a name in one) refers to."""
    parts = name.split(".")
    for end in range(len(parts), 0, -1):
        candidate = ".".join(parts[:end])
        if candidate in modules:
            return candidate
    return None


def imports_of(module: str, path: Path, modules: Mapping[str, Path]) -> set[str]:
    """Modules of ``modules`` that ``module`` imports anywhere in its file."""
    is_package = path.name == "__init__.py"
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = module.split(".") if is_package else module.split(".")[:-1]
                anchor = anchor[: len(anchor) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            # ``from pkg import sub`` imports the submodule; ``from pkg import name`` the package.
            targets = [
                f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base
                for alias in node.names
            ]
        else:
            continue
        for target in targets:
            resolved = _resolve(target, modules)
            if resolved is not None and resolved != module:
                found.add(resolved)
    return found


def import_graph(src: Path, package: str = "golfer") -> dict[str, set[str]]:
    modules = module_names(src, package)
    return {name: imports_of(name, path, modules) for name, path in modules.items()}


def cycles(graph: Mapping[str, Iterable[str]]) -> list[list[str]]:
    """Strongly connected components with more than one node (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for nxt in graph.get(node, ()):
            if nxt not in index:
                visit(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in on_stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            component = []
            while True:
                top = stack.pop()
                on_stack.discard(top)
                component.append(top)
                if top == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return sorted(found)


def top_level(module: str) -> str:
    """``golfer.data.cache`` -> ``golfer.data``; root modules are their own unit."""
    return ".".join(module.split(".")[:2])


def package_graph(graph: Mapping[str, Iterable[str]]) -> dict[str, set[str]]:
    out: dict[str, set[str]] = {}
    for module, targets in graph.items():
        unit = top_level(module)
        out.setdefault(unit, set()).update(t for t in map(top_level, targets) if t != unit)
    return out


@pytest.fixture(scope="module")
def graph() -> dict[str, set[str]]:
    return import_graph(SRC)


def test_no_cycle_between_modules(graph: dict[str, set[str]]) -> None:
    assert cycles(graph) == []


def test_no_cycle_between_top_level_packages(graph: dict[str, set[str]]) -> None:
    assert cycles(package_graph(graph)) == []


def test_the_root_holds_only_shared_types(graph: dict[str, set[str]]) -> None:
    files = module_names(SRC, "golfer")
    root = {
        m.split(".")[1]
        for m, path in files.items()
        if path.parent == SRC / "golfer" and path.name != "__init__.py"
    }
    assert root - {"__main__"} <= ROOT_MODULES
    for name in ROOT_MODULES & root:
        outside = {t for t in graph[f"golfer.{name}"] if files[t].parent != SRC / "golfer"}
        assert not outside, f"golfer.{name} (a shared type) imports a pipeline stage: {outside}"


def test_the_checker_sees_deferred_relative_and_package_imports(tmp_path: Path) -> None:
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("def f():\n    from pkg.sub import b\n")
    (pkg / "sub" / "__init__.py").write_text("from .b import g\n")
    (pkg / "sub" / "b.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import pkg.a\n"
    )
    (pkg / "sub" / "c.py").write_text("from pkg.sub import g\n")
    g = import_graph(tmp_path, "pkg")
    assert g["pkg.a"] == {"pkg.sub.b"}
    assert g["pkg.sub"] == {"pkg.sub.b"}
    assert g["pkg.sub.b"] == {"pkg.a"}
    assert g["pkg.sub.c"] == {"pkg.sub"}
    assert cycles(g) == [["pkg.a", "pkg.sub.b"]]
    assert cycles(package_graph(g)) == [["pkg.a", "pkg.sub"]]


def test_tests_mirror_src() -> None:
    tests = Path(__file__).resolve().parent
    helpers = {"golfer_testing", "__pycache__"}
    folders = {p.name for p in tests.iterdir() if p.is_dir() and p.name not in helpers}
    packages = {p.parent.name for p in (SRC / "golfer").glob("*/__init__.py")}
    # tests/bench holds the tests of the benchmark scripts' own logic (bench/ at the repo root).
    assert (SRC.parent / "bench").is_dir()
    packages.add("bench")
    assert folders <= packages, f"test folders without a src package: {folders - packages}"


def test_the_readme_layout_names_every_package_and_root_module() -> None:
    readme = (SRC.parent / "README.md").read_text()
    tree = readme.split("## Layout", 1)[1].split("```", 2)[1]
    packages = {f"{p.parent.name}/" for p in (SRC / "golfer").glob("*/__init__.py")}
    modules = {f"{name}.py" for name in ROOT_MODULES}
    named = set(re.findall(r"[a-z_]+/|[a-z_]+\.py", tree))
    assert packages | modules <= named, (
        f"missing from README's layout: {(packages | modules) - named}"
    )
