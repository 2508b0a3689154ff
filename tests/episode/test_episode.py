"""The closed loop with real JSBSim dynamics and the real camera model."""

import json
import subprocess
import sys

import numpy as np
import pytest

from harness.dynamics.navigation import NavSpec
from harness.episode.loop import run_episode
from harness.episode.result import COLUMNS, comparable
from harness.episode.spec import EpisodeSpec, StartSpec

#: The loop's own accuracy is judged with the truth for navigation (nav "ideal", named: the default is
#: EKF2): a landing error here is the loop's and the controller's, not the navigation's.
IDEAL = NavSpec(level="ideal")


def test_same_seed_same_row_and_telemetry():
    spec = EpisodeSpec(site="L3", detector="oracle", root_seed=3, start=StartSpec(alt_m=6.0, north_m=0.8, east_m=-0.6))
    a, b = run_episode(spec), run_episode(spec)
    assert list(a.row) == list(COLUMNS)
    assert comparable(a.row) == comparable(b.row)
    assert a.telemetry.drop(columns=["frame_ms"]).equals(b.telemetry.drop(columns=["frame_ms"]))
    c = run_episode(spec.replace(root_seed=4))
    assert comparable(c.row) != comparable(a.row)


def test_oracle_lands_on_l3_and_telemetry_has_truth_and_estimates():
    out = run_episode(EpisodeSpec(site="L3", detector="oracle", root_seed=1, nav=IDEAL,
                                  start=StartSpec(alt_m=10.0, north_m=1.0, east_m=1.0, yaw_deg=20)))
    r = out.row
    assert r["outcome"] == "LANDED_ON_PAD" and r["success"], r["reason"]
    assert r["landing_error_m"] < 0.15 and r["on_pad"] is True
    assert 0 < r["touchdown_speed_mps"] < 0.6
    assert r["landing_time_s"] < 60
    t = out.telemetry
    for col in ("t_s", "alt_m", "truth_xc_px", "est_xc_px", "det_xc_px", "sp_vel_n_mps"):
        assert col in t
    assert np.all(np.diff(t["t_s"]) > 0)


def test_tracks_through_a_detection_dropout():
    """An oracle that drops 50% of frames still lands (the filter coasts)."""
    spec = EpisodeSpec(site="L3", detector="oracle", detector_options={"dropout": 0.5}, root_seed=2, nav=IDEAL,
                       start=StartSpec(alt_m=8.0, north_m=1.0))
    r = run_episode(spec).row
    assert r["outcome"] == "LANDED_ON_PAD" and r["success"], r["reason"]
    assert r["landing_error_m"] < 0.2


def test_target_lost_when_pad_never_seen():
    spec = EpisodeSpec(site="L3", detector="oracle", root_seed=2, timeout_s=60,
                       start=StartSpec(alt_m=5.0, north_m=15.0, east_m=15.0))
    r = run_episode(spec).row
    assert r["outcome"] == "TARGET_LOST"
    assert r["landing_error_m"] is None


def test_run_cli_json_and_one_line_errors(tmp_path):
    cmd = [sys.executable, "-m", "harness.cli", "run", "L3", "--detector", "oracle", "--seed", "5", "--json",
           "--out", str(tmp_path / "ep")]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    row = json.loads(out.stdout.strip().splitlines()[-1])
    for k in ("outcome", "landing_error_m", "landing_time_s", "mean_descent_speed_mps", "sim_time_s", "wall_time_s"):
        assert k in row
    assert (tmp_path / "ep" / "telemetry.parquet").is_file()
    bad = tmp_path / "bad.toml"
    bad.write_text('[episode]\nsite = "L3"\n[episode.wind]\nsped = 3\n')
    out = subprocess.run([sys.executable, "-m", "harness.cli", "run", str(bad)], capture_output=True, text=True)
    assert out.returncode == 2
    assert out.stderr.strip() == "error: bad.toml: episode.wind.sped: unknown key (did you mean 'speed_mps'?)"
    out = subprocess.run([sys.executable, "-m", "harness.cli", "run", "L3", "--detector", "nope.mod:Cls"],
                         capture_output=True, text=True)
    assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1
    assert "nope.mod:Cls" in out.stderr


@pytest.mark.slow
def test_oracle_l3_calm_mean_error_over_20_seeds():
    """The oracle detector, calm air, L3: mean landing error <= 0.10 m over 20 seeds (the loop's
    accuracy, with the truth for navigation)."""
    errs = []
    for seed in range(20):
        rng = np.random.default_rng(seed)
        start = StartSpec(alt_m=float(rng.uniform(8, 12)), north_m=float(rng.uniform(-1.5, 1.5)),
                          east_m=float(rng.uniform(-1.5, 1.5)), yaw_deg=float(rng.uniform(-40, 40)))
        r = run_episode(EpisodeSpec(site="L3", detector="oracle", root_seed=seed, start=start, nav=IDEAL)).row
        assert r["outcome"] == "LANDED_ON_PAD" and r["success"], (seed, r["reason"])
        errs.append(r["landing_error_m"])
    print(f"oracle L3 calm, 20 seeds: mean {np.mean(errs):.4f} m, max {np.max(errs):.4f} m")
    assert np.mean(errs) <= 0.10
