"""The CI gate as CI runs it: the small ci campaign, then `harness regress` against
the committed baseline (reports/baselines/ci.toml)."""

import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[2]


@pytest.mark.slow
def test_ci_campaign_passes_the_committed_baseline(tmp_path):
    env = dict(os.environ, PYOPENGL_PLATFORM="osmesa")
    run = tmp_path / "ci"
    h = [sys.executable, "-m", "harness.cli"]
    res = subprocess.run(h + ["campaign", str(ROOT / "scenes/campaigns/ci.toml"), "--out", str(run), "--workers", "2",
                              "--quiet"], env=env, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    assert (run / "report.html").is_file()
    res = subprocess.run(h + ["regress", str(run), "--baseline", str(ROOT / "reports/baselines/ci.toml")],
                         env=env, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "0 regression(s)" in res.stdout
    header = res.stdout.splitlines()[0].split()
    assert header == ["group", "metric", "baseline", "now", "delta", "threshold", "verdict"]
    suite = ET.parse(run / "regress.xml").getroot()
    assert suite.get("failures") == "0" and int(suite.get("tests")) >= 6
