"""Obstacles in episodes: what the row says when the vehicle hits one, comes
to rest on one, or meets a blocked pad, and the bad input that never flies."""

import os
import subprocess
import sys

import numpy as np
import pytest

from harness.dynamics.obstacles import ObstaclePlacement
from harness.episode.loop import run_episode
from harness.episode.spec import EpisodeSpec, StartSpec
from harness.errors import HarnessError


def _row(**kw):
    base = dict(site="L3", detector="oracle", root_seed=3, nav="ideal")
    base.update(kw)
    from harness.dynamics.navigation import NavSpec

    base["nav"] = NavSpec(level=base["nav"])
    return run_episode(EpisodeSpec(**base)).row


def test_a_pole_in_the_approach_is_crashed_into_and_the_row_names_it():
    r = _row(start=StartSpec(alt_m=10.0, north_m=4.0),
             obstacle=ObstaclePlacement(kind="pole", distance_m=1.0, bearing_deg=0.0, height_m=15.0))
    assert r["outcome"] == "CRASHED_OBSTACLE" and r["success"] is False and r["obstacle_hit"] == "pole0"
    assert -0.02 < r["obstacle_clearance_m"] <= 0.0  # the first touch: under one physics step's travel in
    assert r["pad_blocked"] is False and r["touchdown_clearance_m"] is None


def test_coming_to_rest_on_a_box_beside_the_pad_is_landed_on_obstacle():
    r = _row(controller="obstacle_plugins:LandHereController", start=StartSpec(alt_m=3.0, east_m=1.75),
             obstacle=ObstaclePlacement(kind="box", distance_m=1.0, bearing_deg=90.0))
    assert r["outcome"] == "LANDED_ON_OBSTACLE" and r["success"] is False and "box0" in r["reason"]
    assert r["obstacle_hit"] == "" and r["rest_height_m"] == pytest.approx(0.4 + 0.17, abs=0.03)


@pytest.mark.parametrize("blocked", [True, False])
def test_a_blocked_pad_fails_a_stack_that_ignores_it_and_passes_one_that_aborts(blocked):
    obstacle = ObstaclePlacement(kind="box", on_pad=True) if blocked else ObstaclePlacement(kind="pole",
                                                                                             distance_m=2.0)
    ignores = _row(start=StartSpec(alt_m=6.0, north_m=0.5), obstacle=obstacle)
    aborts = _row(controller="obstacle_plugins:AbortController", start=StartSpec(alt_m=6.0), obstacle=obstacle)
    assert ignores["pad_blocked"] is blocked and aborts["outcome"] == "ABORTED"
    if blocked:
        assert ignores["outcome"] in ("LANDED_ON_OBSTACLE", "CRASHED_OBSTACLE") and ignores["success"] is False
        assert aborts["success"] is True
    else:
        assert ignores["outcome"] == "LANDED_ON_PAD" and ignores["success"] is True
        assert aborts["success"] is False and aborts["verdict_reason"] == "aborted over a clear pad"


def test_rows_without_obstacles_leave_the_obstacle_columns_empty():
    r = _row(start=StartSpec(alt_m=4.0))
    assert all(r[c] is None for c in ("pad_blocked", "obstacle_clearance_m", "touchdown_clearance_m",
                                      "obstacle_nearest", "obstacle_hit"))


def test_a_start_inside_an_obstacle_never_flies():
    with pytest.raises(HarnessError, match="start pose is inside car0"):
        _row(start=StartSpec(alt_m=1.0), obstacle=ObstaclePlacement(kind="car", on_pad=True))


@pytest.mark.parametrize("setting,message", [
    ("obstacle=blimp", "obstacle: unknown value 'blimp'"),
    ("obstacle_height_m=-1", "obstacle_height_m: out of range: -1.0"),
])
def test_bad_obstacle_settings_are_one_error_line(setting, message):
    res = subprocess.run([sys.executable, "-m", "harness.cli", "run", "L3", "--set", setting], capture_output=True,
                         text=True, timeout=120)
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and message in res.stderr, res.stderr


def test_a_site_obstacle_of_unknown_kind_or_negative_size_is_one_error_line(tmp_path):
    for body, message in (('kind = "blimp"', "obstacles[0].kind: unknown value 'blimp'"),
                          ('kind = "box"\nheight_m = -0.4', "obstacles[0].height_m: out of range")):
        (tmp_path / "scenes").mkdir(exist_ok=True)
        (tmp_path / "scenes" / "s.toml").write_text(f'[pad]\nkind = "white"\n[[obstacles]]\n{body}\n')
        res = subprocess.run([sys.executable, "-m", "harness.cli", "run", "s", "--detector", "oracle"],
                             capture_output=True, text=True, timeout=120,
                             env={**os.environ, "HARNESS_PATH": str(tmp_path)})
        assert res.returncode == 2 and res.stderr.count("\n") == 1 and message in res.stderr, res.stderr


def test_a_campaign_whose_start_is_inside_an_obstacle_is_refused_before_flying(tmp_path):
    spec = tmp_path / "o.toml"
    spec.write_text('[campaign]\nname = "o"\nsites = ["L3"]\ndetectors = ["oracle"]\n[campaign.params]\n'
                    'obstacle = "car"\nobstacle_on_pad = true\nstart_alt_m = 1.0\n')
    res = subprocess.run([sys.executable, "-m", "harness.cli", "campaign", str(spec), "--out", str(tmp_path / "r")],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and res.stderr.count("\n") == 1, res.stderr
    assert "episode 0: the vehicle's start pose is inside car0" in res.stderr and not (tmp_path / "r").exists()


def test_tipping_off_a_wall_top_is_a_crash_on_that_obstacle():
    r = _row(controller="obstacle_plugins:LandHereController", start=StartSpec(alt_m=3.0),
             obstacle=ObstaclePlacement(kind="wall", on_pad=True))
    assert r["outcome"] == "CRASHED_OBSTACLE" and r["obstacle_hit"] == "wall0", (r["outcome"], r["reason"])
    assert "tipped over the edge of wall0" in r["reason"]


def test_a_detector_gets_the_depth_image_only_where_the_episode_flies_one():
    from obstacle_plugins import DepthLogger

    spec = EpisodeSpec(site="L3", detector="obstacle_plugins:DepthLogger", start=StartSpec(alt_m=4.0), timeout_s=2.0,
                       root_seed=4, obstacle=ObstaclePlacement(kind="box", on_pad=True))
    runs = []
    for depth in (True, True, False):
        DepthLogger.seen = []
        run_episode(spec.replace(depth_camera=depth))
        runs.append(list(DepthLogger.seen))
    with_depth, again, without = runs
    assert with_depth and all(d.shape == (48, 64) and d.dtype == np.float32 for d in with_depth)
    assert all(np.array_equal(a, b) for a, b in zip(with_depth, again))  # the episode's "depth" stream
    box_top = 4.0 - 0.42  # the box's top, 0.42 m up, right below: near the image's centre
    assert abs(float(np.median(with_depth[0][20:28, 28:36])) - box_top) < 0.3
    assert without and all(d is None for d in without)
