"""The house's own rules, checked over the source (docs/architecture.md, "Guards").

Functions stay short: every function and method under harness/ (nested ones
too, the vendored renderer in harness/_vendor left out) spans at most
MAX_FUNCTION_LINES lines, from its ``def`` line to its last line (decorators
not counted). A longer one is a sign that one function does several things;
split it into named parts. The modules are parsed with ``ast``, never
imported.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "harness"
MAX_FUNCTION_LINES = 60


def harness_modules() -> list[Path]:
    """Every .py file of the harness package, harness/_vendor left out."""
    return [p for p in sorted(PACKAGE.rglob("*.py")) if "_vendor" not in p.relative_to(PACKAGE).parts]


def long_functions(source: str, limit: int = MAX_FUNCTION_LINES) -> list[tuple[str, int, int]]:
    """(qualified name, first line, length in lines) of every function in
    ``source`` longer than ``limit`` lines."""
    out = []

    def visit(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                name = f"{prefix}{child.name}"
                if not isinstance(child, ast.ClassDef):
                    n_lines = child.end_lineno - child.lineno + 1
                    if n_lines > limit:
                        out.append((name, child.lineno, n_lines))
                visit(child, name + ".")
            else:
                visit(child, prefix)

    visit(ast.parse(source), "")
    return out


def test_the_length_check_finds_a_long_function_a_nested_one_and_a_method():
    body = "".join(f"    x{i} = {i}\n" for i in range(60))
    source = (f"def long():\n{body}\n"
              f"def short():\n    return 1\n\n"
              f"def outer():\n    def inner():\n{''.join('    ' + line for line in body.splitlines(True))}"
              f"    return inner\n\n"
              f"class C:\n    def method(self):\n{''.join('    ' + line for line in body.splitlines(True))}")
    found = {name: n for name, _, n in long_functions(source)}
    assert found == {"long": 61, "outer": 63, "outer.inner": 61, "C.method": 61}
    assert long_functions("def f():\n" + "".join(f"    x{i} = {i}\n" for i in range(59))) == []


def test_the_module_walk_sees_the_whole_package_but_the_vendored_renderer():
    mods = harness_modules()
    names = {p.relative_to(PACKAGE).as_posix() for p in mods}
    assert {"cli.py", "config.py", "episode/loop.py", "camera/scene.py", "campaign/runner.py"} <= names
    assert not any(n.startswith("_vendor/") for n in names)
    assert len(mods) > 50


def test_no_function_in_the_harness_passes_the_length_limit():
    too_long = [f"{p.relative_to(ROOT).as_posix()}:{line} {name} ({n} lines)"
                for p in harness_modules() for name, line, n in long_functions(p.read_text(encoding="utf-8"))]
    assert not too_long, (f"functions longer than {MAX_FUNCTION_LINES} lines (split them into named parts):\n  "
                          + "\n  ".join(too_long))

