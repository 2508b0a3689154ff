"""The import graph of the harness package has no cycle.

Every module under harness/ is parsed with ``ast`` (nothing is imported), and
each ``import`` and ``from ... import`` in it, at module level or inside a
function, becomes an edge to the harness module it loads: ``from harness.a
import b`` is an edge to ``harness.a.b`` where that is a module, else to
``harness.a``; importing a module also loads its packages, so there are edges
to those too (``harness.a`` for ``harness.a.b``). Why function-level imports
count: a cycle dodged by importing inside a function is still a cycle of
the design (two modules that each need the other), only hidden from Python.
The vendored renderer (harness/_vendor, the pyrender release kept byte for
byte) is not the harness's design and is left out.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def module_names(package_dir: Path) -> dict[str, Path]:
    """{dotted module name: file} of every .py file under ``package_dir``."""
    base = package_dir.parent
    out = {}
    for p in sorted(package_dir.rglob("*.py")):
        if "_vendor" in p.relative_to(package_dir).parts:
            continue
        parts = list(p.relative_to(base).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


def _imported(node: ast.AST, module: str, is_package: bool) -> list[str]:
    """The dotted names an import statement may load (targets not yet resolved to modules)."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    if isinstance(node, ast.ImportFrom):
        if node.level:  # relative: from the importing module's package
            pkg = module.split(".") if is_package else module.split(".")[:-1]
            pkg = pkg[:len(pkg) - (node.level - 1)]
            base = ".".join(pkg + ([node.module] if node.module else []))
        else:
            base = node.module or ""
        return [base] + [f"{base}.{a.name}" for a in node.names]
    return []


def import_graph(package_dir: Path) -> dict[str, set[str]]:
    """{module: the package's modules it imports}, function-level imports included."""
    modules = module_names(package_dir)
    graph: dict[str, set[str]] = {m: set() for m in modules}
    for mod, path in modules.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for node in ast.walk(tree):
            for name in _imported(node, mod, path.name == "__init__.py"):
                parts = name.split(".")
                for i in range(1, len(parts) + 1):  # the target and every package above it
                    target = ".".join(parts[:i])
                    if target in modules and target != mod:
                        graph[mod].add(target)
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle as a path [a, b, ..., a], or None (iterative depth-first search)."""
    WHITE, GREY, BLACK = 0, 1, 2
    colour = dict.fromkeys(graph, WHITE)
    for start in sorted(graph):
        if colour[start] != WHITE:
            continue
        stack = [(start, iter(sorted(graph[start])))]
        colour[start] = GREY
        while stack:
            node, children = stack[-1]
            for child in children:
                if colour.get(child, BLACK) == GREY:
                    path = [n for n, _ in stack]
                    return path[path.index(child):] + [child]
                if colour.get(child) == WHITE:
                    colour[child] = GREY
                    stack.append((child, iter(sorted(graph[child]))))
                    break
            else:
                colour[node] = BLACK
                stack.pop()
    return None


def test_the_harness_has_no_import_cycle():
    graph = import_graph(ROOT / "harness")
    assert len(graph) > 80 and graph["harness.campaign.sampler"] >= {"harness.campaign.spec"}
    cycle = find_cycle(graph)
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_the_campaign_spec_and_its_sampler_import_one_way():
    graph = import_graph(ROOT / "harness")
    assert "harness.campaign.sampler" not in graph["harness.campaign.spec"]
    assert "harness.campaign.params" in graph["harness.campaign.spec"]


def _write(root: Path, files: dict[str, str]) -> Path:
    for rel, text in files.items():
        p = root / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
    return root / "pkg"


@pytest.mark.parametrize("files, expected", [
    # a function-level import closes the cycle
    ({"pkg/__init__.py": "", "pkg/a.py": "import pkg.b\n", "pkg/b.py": "def f():\n    from pkg import a\n"},
     ["pkg.a", "pkg.b", "pkg.a"]),
    # relative imports, through a subpackage's __init__
    ({"pkg/__init__.py": "", "pkg/sub/__init__.py": "from .c import x\n", "pkg/sub/c.py": "from ..d import y\n",
      "pkg/d.py": "from pkg.sub import c\n"},
     ["pkg.d", "pkg.sub", "pkg.sub.c", "pkg.d"]),
])
def test_a_cycle_is_found_and_printed(tmp_path, files, expected):
    cycle = find_cycle(import_graph(_write(tmp_path, files)))
    assert cycle is not None and cycle[0] == cycle[-1]
    assert sorted(set(cycle)) == sorted(set(expected)) and len(cycle) == len(expected)


def test_an_acyclic_package_passes(tmp_path):
    pkg = _write(tmp_path, {"pkg/__init__.py": "", "pkg/a.py": "from pkg import b\nimport os\n",
                            "pkg/b.py": "from . import c\n", "pkg/c.py": "import json\n"})
    graph = import_graph(pkg)
    assert graph["pkg.a"] == {"pkg", "pkg.b"} and graph["pkg.b"] == {"pkg", "pkg.c"}
    assert find_cycle(graph) is None
