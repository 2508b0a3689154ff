"""ruff, with pyproject.toml's [tool.ruff] configuration, over the harness, the tests and the examples.

The whole selected rule set holds (the redesign's branches were merged and
``ruff check --fix`` run with a few hand edits); new code cannot add a finding.
ruff comes with the ``test`` extra; under CI a missing ruff is a failure, not a skip.
"""

import importlib.util
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
TARGETS = ("harness", "tests", "examples")


def ruff_command() -> list[str]:
    if importlib.util.find_spec("ruff") is not None:
        return [sys.executable, "-m", "ruff"]
    exe = shutil.which("ruff")
    if exe is not None:
        return [exe]
    if os.environ.get("CI"):
        pytest.fail("ruff is not installed (pip install -e '.[test]'), and CI must lint")
    pytest.skip("ruff is not installed (pip install -e '.[test]')")


def test_ruff_finds_nothing():
    cmd = [*ruff_command(), "check", "--no-cache", "--output-format", "concise", *TARGETS]
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_the_vendored_renderer_is_not_linted():
    """harness/_vendor keeps the release's code byte for byte; ruff must not ask to change it."""
    proc = subprocess.run([*ruff_command(), "check", "--no-cache", "--show-files", "harness"], cwd=REPO,
                          capture_output=True, text=True, timeout=300)
    files = proc.stdout.splitlines()
    assert any(f.endswith("harness/paths.py") for f in files)
    assert not any("_vendor" in f for f in files)
