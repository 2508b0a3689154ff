"""The ``modules`` block of docs/architecture.md: every module of the package,
one line each, from the module's own docstring.

It reads the source with ``ast`` (nothing is imported), so the design page
cannot name a module that is gone or miss one that was added: ``harness docs
check`` fails until ``harness docs write`` lists it. The vendored renderer
(harness/_vendor) is left out; its FORK.md says what it is.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

#: The package whose modules are listed.
PACKAGE = Path(__file__).resolve().parents[1]
#: Chosen here: long enough for a docstring's first sentence, short enough for one table row.
SUMMARY_CHARS = 150


def summary(path: Path) -> str:
    """The first paragraph of ``path``'s module docstring, on one line, cut at a word
    before SUMMARY_CHARS; "(no docstring)" where it has none."""
    doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8")))
    if not doc:
        return "(no docstring)"
    text = re.sub(r"\s+", " ", doc.strip().split("\n\n")[0]).strip()
    if len(text) > SUMMARY_CHARS:
        text = text[:SUMMARY_CHARS].rsplit(" ", 1)[0] + " ..."
    return text.replace("|", "\\|")


def module_paths(package: Path | None = None) -> list[Path]:
    """Every .py file of ``package`` (PACKAGE where None) but the vendored renderer's, subpackages after
    the top level."""
    package = PACKAGE if package is None else package
    files = [p for p in package.rglob("*.py") if "_vendor" not in p.relative_to(package).parts]
    return sorted(files, key=lambda p: (len(p.relative_to(package).parts), str(p.relative_to(package))))


def render_modules(_sources=None) -> str:
    """The table of the package's modules and what each says it is."""
    lines = ["Every module of `harness/`, with the first paragraph of its docstring (generated from the source "
             "by `harness docs write`; `harness docs check` fails when a module is added or removed and this "
             "list is not rewritten).", "", "| module | what it says it is |", "|---|---|"]
    for path in module_paths():
        rel = path.relative_to(PACKAGE.parent).as_posix()
        lines.append(f"| `{rel}` | {summary(path)} |")
    return "\n".join(lines) + "\n"


#: The block this module renders, name -> renderer of a Sources.
BLOCKS = {"modules": render_modules}
