"""An episode as a PX4 ULog (harness.episode.ulog), read back with pyulog as
Flight Review and PlotJuggler read one: PX4's topic and field names, the
navigation's estimate beside the truth, simulated time in microseconds."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pyulog import ULog

from harness import frames
from harness.campaign.cli import write_failed_ulogs
from harness.campaign.store import RunStore
from harness.cli import main
from harness.dynamics.navigation import NavSpec
from harness.episode.loop import run_episode
from harness.episode.spec import EpisodeSpec
from harness.episode.ulog import NAV_STATE_AUTO_LAND, NAV_STATE_OFFBOARD, write_ulog

TOPICS = {"vehicle_local_position", "vehicle_local_position_groundtruth", "vehicle_attitude",
          "vehicle_attitude_groundtruth", "vehicle_local_position_setpoint", "vehicle_global_position",
          "vehicle_land_detected", "vehicle_status", "estimator_status", "harness_target_image"}


@pytest.fixture(scope="module")
def ekf2_episode():
    return run_episode(EpisodeSpec(site="L3", detector="oracle", root_seed=5, nav=NavSpec(level="ekf2")))


def test_an_ekf2_episode_reads_back_in_pyulog_with_px4_topics(ekf2_episode, tmp_path):
    out = ekf2_episode
    t = out.telemetry
    log = ULog(str(write_ulog(t, out.row, tmp_path / "e.ulg")))
    assert {d.name for d in log.data_list} == TOPICS
    assert log.msg_info_dict["sys_name"] == "harness"
    assert log.msg_info_dict["harness_episode_id"] == out.row["episode_id"]
    assert log.initial_parameters["EKF2_GPS_DELAY"] == pytest.approx(out.row["ekf2_gps_delay"])
    lp = log.get_dataset("vehicle_local_position").data
    assert np.array_equal(lp["timestamp"], np.round(t["t_s"].to_numpy() * 1e6).astype(np.int64) + 1)
    assert np.allclose(lp["x"], t["nav_pos_n_m"], atol=1e-5)
    assert np.allclose(lp["z"], -t["nav_alt_m"], atol=1e-5)
    gt = log.get_dataset("vehicle_local_position_groundtruth").data
    assert np.allclose(gt["y"], t["pos_e_m"], atol=1e-5)
    q = log.get_dataset("vehicle_attitude").data
    k = len(t) // 2
    w, x, y, z = (float(q[f"q[{i}]"][k]) for i in range(4))
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                  [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                  [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    expect = frames.R_WB_from_euler(t["nav_roll_rad"][k], t["nav_pitch_rad"][k], t["nav_yaw_rad"][k])
    assert np.allclose(R, expect, atol=1e-5)
    nav_state = log.get_dataset("vehicle_status").data["nav_state"]
    assert nav_state[0] == NAV_STATE_OFFBOARD and nav_state[-1] == NAV_STATE_AUTO_LAND
    assert np.all(np.diff(nav_state.astype(int)) >= 0)  # once landing, it stays landing
    es = log.get_dataset("estimator_status").data
    assert np.allclose(es["pos_horiz_accuracy"], t["ekf2_eph_m"], atol=1e-5, equal_nan=True)
    gp = log.get_dataset("vehicle_global_position").data
    assert all(math.isfinite(v) for v in gp["lat"]) and gp["lat"].dtype == np.float64


def test_harness_run_writes_a_ulog_and_a_navigation_without_ekf2_has_no_estimator_status(tmp_path):
    path = tmp_path / "run.ulg"
    assert main(["run", "L3", "--detector", "oracle", "--set", "nav=typical", "--seed", "2", "--ulog", str(path)]) == 0
    names = {d.name for d in ULog(str(path)).data_list}
    assert main(["run", "L3", "--ulog", "/proc/no-such-folder/run.ulg"]) == 2  # before anything flies
    assert "estimator_status" not in names and "vehicle_local_position" in names


def test_a_campaign_writes_ulogs_of_its_failed_episodes_only(ekf2_episode, tmp_path):
    store = RunStore(tmp_path)
    store.create({"campaign": "test"})
    ok = dict(ekf2_episode.row, episode_id="5-00000", index=0, success=True)
    bad = dict(ekf2_episode.row, episode_id="5-00001", index=1, success=False)
    store.put(ok, ekf2_episode.telemetry)
    store.put(bad, ekf2_episode.telemetry)
    written = write_failed_ulogs(tmp_path)
    assert [p.name for p in written] == ["5-00001.ulg"]
    assert ULog(str(written[0])).msg_info_dict["harness_episode_id"] == "5-00001"
