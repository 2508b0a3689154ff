"""A rendered (frcnn) episode is the same in two fresh processes.

Each process is a new interpreter (its own heap, object ids and GL context),
as two runs of a campaign or a replay are. The episode has an occluder whose
texture is 71 texels wide (71 * 3 bytes a row, not a multiple of 4): with
GL's default 4-byte row alignment the upload read past the array's end, and
the frames, detections and rows differed from run to run
(harness.camera.gl_compat item 8). Slow: two processes load the detector."""

import json
import subprocess
import sys

import pytest

pytestmark = pytest.mark.slow

# the generalisation campaign's episode 4242-00005 (site L1, a plank occluder
# over the pad), cut to a few seconds of flight
SPEC = dict(site="L1", detector="frcnn", root_seed=4242, index=5, illumination=6.0,
            occlusion=0.3834753591164994, timeout_s=3.0)

SCRIPT = """
import hashlib, json, sys
import numpy as np
from harness.episode.loop import episode_scene, run_episode
from harness.episode.result import comparable
from harness.episode.spec import EpisodeSpec, StartSpec
spec = EpisodeSpec(start=StartSpec(alt_m=10.0, north_m=-0.234016102258086, east_m=0.8432847711770686,
                                   yaw_deg=-10.356477637762108), **json.loads(sys.argv[1]))
widths = [m.image().shape[1] for m in episode_scene(spec)[1].meshes]
out = run_episode(spec)
tel = out.telemetry.drop(columns=["frame_ms"])  # the detector's host time: machine-dependent
print(json.dumps({"row": comparable(out.row), "widths": widths, "steps": len(tel),
                  "det_score": tel["det_score"].tolist(),
                  "telemetry_sha": hashlib.sha256(tel.to_csv(index=False).encode()).hexdigest()}, default=str))
"""


def _run_fresh() -> dict:
    out = subprocess.run([sys.executable, "-c", SCRIPT, json.dumps(SPEC)], capture_output=True, text=True,
                         timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


def _same(a: dict, b: dict, key: str) -> bool:
    """a[key] == b[key] with NaN equal to NaN (compared as their JSON text)."""
    return json.dumps(a[key], sort_keys=True) == json.dumps(b[key], sort_keys=True)


def test_rendered_episode_rows_and_telemetry_match_across_processes():
    a, b = _run_fresh(), _run_fresh()
    # the case that broke: a texture whose rows are not a whole number of 4-byte words
    assert any(w * 3 % 4 for w in a["widths"]), a["widths"]
    assert a["steps"] > 20 and any(s == s for s in a["det_score"])  # the detector saw the pad
    assert _same(a, b, "det_score")
    assert a["telemetry_sha"] == b["telemetry_sha"]
    assert _same(a, b, "row")  # less its timing columns (harness.episode.result.TIMING_COLUMNS)
