"""The house's own rules, checked over the source (docs/architecture.md, "Guards").

Functions stay short: every function and method under harness/ (nested ones
too, the vendored renderer in harness/_vendor left out) spans at most
MAX_FUNCTION_LINES lines, from its ``def`` line to its last line (decorators
not counted). A longer one is a sign that one function does several things;
split it into named parts. The modules are parsed with ``ast``, never
imported.

The README's "## Layout" block matches the tree: it has one entry (a line
that starts in the first column with a folder, ``scenes/``) per top-level
folder git tracks; the harness/ entry names every subpackage (``camera/``)
and every top-level module (``cli.py``); and every path it names (a word
ending in ``/`` or in a file suffix such as ``.py``) exists, relative to the
checkout, to its entry's folder or to a folder named before it in that entry.

No private issue numbers: the project's issues are not its users'; what the
harness ships and its tests (code, docs, campaign files, errors and generated
text) say what changed or why, never "issue 25" or "#25".
"""

from __future__ import annotations

import ast
import re
import subprocess
from pathlib import Path

import pytest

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


# -- the README's layout block ------------------------------------------------------------------------------

PATH_SUFFIXES = (".py", ".md", ".pt", ".toml")


def layout_block(readme: str) -> str:
    """The fenced block under the README's "## Layout" heading."""
    m = re.search(r"^## Layout\n+```\n(.*?)^```", readme, re.S | re.M)
    assert m, 'README.md has no "## Layout" section with a fenced block'
    return m.group(1)


def layout_entries(block: str) -> dict[str, list[str]]:
    """{entry folder: the paths named in its lines}, the entry's own first."""
    entries: dict[str, list[str]] = {}
    current = None
    for line in block.splitlines():
        if line and not line[0].isspace():
            current = line.split()[0]
            entries[current] = []
        if current is None:
            continue
        for word in line.split():
            token = word.strip("()[],;:\"'")
            if token.endswith("/") or token.endswith(PATH_SUFFIXES):
                entries[current].append(token)
    return entries


def tracked_top_folders(root: Path) -> set[str]:
    """The top-level folders of the checkout that hold a file git tracks."""
    try:
        out = subprocess.run(["git", "-C", str(root), "ls-files"], capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError) as e:
        pytest.skip(f"{root} is not a git checkout ({e})")
    return {f.split("/")[0] for f in out.splitlines() if "/" in f}


def layout_problems(block: str, root: Path, tracked: set[str]) -> list[str]:
    """What the layout block gets wrong about the tree under ``root`` (empty: nothing)."""
    entries = layout_entries(block)
    problems = []
    named: dict[str, set[Path]] = {}
    for entry, tokens in entries.items():
        if not entry.endswith("/"):
            problems.append(f"entry {entry!r} is not a folder (end it with '/')")
        bases = [root, root / entry.split("/")[0]]
        found = named.setdefault(entry.split("/")[0], set())
        for token in tokens:
            hit = next((b / token for b in bases if (b / token).exists()), None)
            if hit is None:
                problems.append(f"{entry} names {token}, which is not in the tree")
            else:
                found.add(hit.resolve())
                if hit.is_dir():
                    bases.append(hit)
    for folder in sorted(tracked - set(named)):
        problems.append(f"no entry for the tracked top-level folder {folder}/")
    package = root / "harness"
    in_harness = named.get("harness", set())
    for path in sorted(package.iterdir()):
        is_subpackage = path.is_dir() and (path / "__init__.py").is_file()
        is_module = path.suffix == ".py" and path.name != "__init__.py"
        if (is_subpackage or is_module) and not any(p == path.resolve() or path.resolve() in p.parents
                                                    for p in in_harness):
            problems.append(f"the harness/ entry does not name {path.name}{'/' if is_subpackage else ''}")
    return problems


def test_the_layout_check_finds_missing_entries_modules_and_stale_paths(tmp_path):
    for f in ("harness/__init__.py", "harness/cli.py", "harness/old.py", "harness/camera/__init__.py",
              "harness/search/__init__.py", "docs/a.md", "tests/x.py"):
        (tmp_path / f).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / f).write_text("")
    block = ("harness/   the package: cli.py, camera/ (and gone.py)\n"
             "  search/  the failure search\n"
             "docs/      a.md, gone/\n")
    assert layout_problems(block, tmp_path, {"harness", "docs", "tests"}) == [
        "harness/ names gone.py, which is not in the tree",
        "docs/ names gone/, which is not in the tree",
        "no entry for the tracked top-level folder tests/",
        "the harness/ entry does not name old.py",
    ]
    good = "harness/ cli.py old.py camera/ search/\ndocs/ a.md\ntests/\n"
    assert layout_problems(good, tmp_path, {"harness", "docs", "tests"}) == []


def test_the_readme_layout_block_matches_the_tree():
    block = layout_block((ROOT / "README.md").read_text(encoding="utf-8"))
    problems = layout_problems(block, ROOT, tracked_top_folders(ROOT))
    assert not problems, "README.md's Layout block is out of date:\n  " + "\n  ".join(problems)


#: An issue number as the tracker's text writes it: "issue 25", "issues 16 and", "issue #25", "#25" (a bare "#" with
#: two digits: a CSS colour such as #222 has three or six).
ISSUE_NUMBER = re.compile(r"\bissues? #?\d+|(?<![\w&])#\d{2}\b", re.IGNORECASE)


def issue_numbers(text: str) -> list[str]:
    """The issue numbers in ``text`` (ISSUE_NUMBER's matches)."""
    return [m.group(0) for m in ISSUE_NUMBER.finditer(text)]


def test_the_issue_number_pattern_finds_what_it_should():
    assert issue_numbers("built before issue #25; issue 13; Issues 16 and 24; see #26.") == \
        ["issue #25", "issue 13", "Issues 16", "#26"]
    assert issue_numbers("colour #1f77b4 and #222, ## heading, &#39; an entity, a7#x, 25 issues") == []


def test_nothing_shipped_names_a_private_issue_number():
    listed = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=ROOT, capture_output=True,
                            text=True, check=True).stdout.split()
    texts = [f for f in listed if f.endswith((".py", ".md", ".toml", ".txt", ".html", ".j2", ".yml", ".cfg"))
             and not f.startswith(("harness/_vendor/", "third_party/")) and (ROOT / f).is_file()
             and f != "tests/foundation/test_house.py"]  # this file's examples
    found = [f"{f}:{i}: {hit}" for f in texts
             for i, line in enumerate((ROOT / f).read_text(errors="replace").splitlines(), 1)
             for hit in issue_numbers(line)]
    assert not found, found[:20]
