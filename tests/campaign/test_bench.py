"""`harness bench campaign --json` prints one JSON object with the speedup (no timing asserted:
only how its figures follow from one another and from the episodes asked for)."""

import json
import os
import subprocess
import sys

import pytest


def test_bench_campaign_json():
    res = subprocess.run([sys.executable, "-m", "harness.cli", "bench", "campaign", "--json", "--episodes", "2",
                          "--repeat", "1"], capture_output=True, text=True, timeout=300,
                         env=dict(os.environ, PYOPENGL_PLATFORM="osmesa"))
    assert res.returncode == 0, res.stderr
    lines = res.stdout.strip().splitlines()
    assert len(lines) == 1
    out = json.loads(lines[0])
    assert out["episodes"] == 2 and out["speedup_2_workers"] > 0
    # each rate is the episodes that came back over the timed batch's own wall time (a rate over
    # another span, or over fewer episodes than were asked for, breaks this), and with one repeat
    # the best rate is the only one
    for w, key in ((1, "1_worker"), (2, "2_workers")):
        rate, wall = out[f"episodes_per_min_{key}"], out[f"wall_s_{key}"]
        assert rate * wall / 60.0 == pytest.approx(2, rel=1e-9), (w, rate, wall)
        assert out[f"all_episodes_per_min_{key}"] == [rate]
        assert 0.0 < wall and 0.0 < out[f"pool_startup_s_{key}"]
    assert out["speedup_2_workers"] == out["episodes_per_min_2_workers"] / out["episodes_per_min_1_worker"]
    assert out["speedup_2_workers"] == pytest.approx(out["wall_s_1_worker"] / out["wall_s_2_workers"], rel=1e-9)
    assert out["outcomes"] and "HARNESS_ERROR" not in out["outcomes"]
