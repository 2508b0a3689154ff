"""What the stack knows, in closed loop: the navigation estimate instead of the
truth, processing latency, and faults in flight (PX4's vision-loss test)."""

import numpy as np
import pytest

from harness.dynamics.navigation import NavSpec
from harness.episode.loop import run_episode
from harness.episode.result import comparable
from harness.episode.spec import EpisodeSpec, StartSpec
from harness.faults import FaultSpec
from harness.perception.timing import LatencySpec


def _spec(**kw):
    return EpisodeSpec(site="L3", detector="oracle", root_seed=4, start=StartSpec(alt_m=8.0, north_m=0.6), **kw)


def test_ideal_navigation_and_no_latency_give_the_truth():
    out = run_episode(_spec(nav=NavSpec(level="ideal")))
    t = out.telemetry
    # the truth exactly: the height above what lies below (the pad's top when over it)
    assert np.array_equal(t["nav_alt_m"], t["alt_m"] - t["ground_m"]) and np.array_equal(t["nav_pos_n_m"], t["pos_n_m"])
    assert t["ground_m"].max() > 0.0  # it did fly over the pad
    assert (t["det_age_s"].dropna() == 0).all() and out.row["frames_dropped"] == 0
    again = run_episode(_spec(nav=NavSpec(level="ideal"), latency=LatencySpec(latency_ms=0.0)))
    assert comparable(again.row) == comparable(out.row)
    assert all(out.row[k] == 0.0 for k in ("nav_pos_err_rms_m", "nav_vel_err_rms_mps", "nav_alt_err_rms_m",
                                           "nav_heading_err_rms_deg"))


def test_the_default_navigation_is_ekf2():
    out = run_episode(_spec())
    r = out.row
    assert r["nav"] == "ekf2" and r["gnss"] == "m8n"
    # estimate minus truth, every control step: centimetres to a metre, never the truth
    assert 0.01 < r["nav_pos_err_rms_m"] < 3.0 and 0.001 < r["nav_vel_err_rms_mps"] < 0.3
    assert 0.0 < r["nav_alt_err_rms_m"] < 2.0 and 0.0 < r["nav_heading_err_rms_deg"] < 10.0
    t = out.telemetry
    assert t["ekf2_eph_m"].notna().all() and (t["ekf2_ratio_vel"].dropna() < 1.0).all()


def test_typical_navigation_is_what_the_stack_gets():
    """The stack flies on the typical level's height, whose error (estimate
    minus truth) is the documented model: barometric drift, a Gauss-Markov
    process (sigma_d, tau), plus white noise (sigma_n). Its step-to-step change
    then has variance 2 sigma_d^2 (1 - exp(-dt / tau)) + 2 sigma_n^2, worked out
    from the level's figures, not read from a run; a wrong step (no
    sqrt(1 - phi^2), tau in other units, the truth itself) is far from it."""
    from harness.dynamics.navigation import LEVELS

    out = run_episode(_spec(nav=NavSpec(level="typical")))
    t = out.telemetry
    assert out.row["nav"] == "typical"
    err = (t["nav_alt_m"] - t["alt_m"]).to_numpy()
    dt = np.diff(t["t_s"].to_numpy())
    assert np.allclose(dt, 0.05) and len(err) > 400
    fig = LEVELS["typical"]
    sd, sn = fig["baro_drift_m"], fig["baro_noise_m"]
    expect = np.sqrt(2.0 * sd**2 * (1.0 - np.exp(-0.05 / fig["baro_drift_tau_s"])) + 2.0 * sn**2)
    # some 580 steps: the sample std is within a few % of its law; 10 % is well outside the seeds' spread
    assert np.diff(err).std() == pytest.approx(expect, rel=0.1), (np.diff(err).std(), expect)
    assert np.abs(err).min() > 0.0  # never the truth


def test_latency_delays_detections_and_drops_frames():
    out = run_episode(_spec(latency=LatencySpec(device="i3-4010u")))
    t, r = out.telemetry, out.row
    assert r["latency_ms"] == pytest.approx(67.21, abs=0.01)
    ages = t["det_age_s"].dropna()
    assert len(ages) and (ages >= 0.067).all()  # every detection reaches the estimator a frame or two late
    assert r["frames_dropped"] > 0.3 * r["frames"]  # the detector is busy for more than one frame period


def test_px4_vision_loss_test_can_be_posed():
    """8 s of camera blackout from the first step below 4 m (estimated)."""
    fault = FaultSpec(kind="camera_blackout", start_below_m=4.0, duration_s=8.0)
    out = run_episode(_spec(faults=(fault,), controller="improved"))
    t, r = out.telemetry, out.row
    dark = t[t["camera_fault"] == "camera_blackout"]
    assert len(dark) > 0 and dark["t_s"].iloc[0] > 0 and t.loc[dark.index[0] - 1, "nav_alt_m"] >= 4.0
    assert not dark["detected"].any()
    assert r["fault"] == "camera_blackout" and r["fault_start_below_m"] == 4.0
    assert r["est_age_max_s"] is not None  # the row records how stale the estimate became


def test_poor_navigation_and_latency_land_worse_than_ideal():
    starts = [StartSpec(alt_m=8.0, north_m=n, east_m=e) for n, e in ((0.8, -0.5), (-0.6, 0.7), (0.3, 0.9))]
    def errors(**kw):
        rows = [run_episode(EpisodeSpec(site="L3", detector="oracle", root_seed=20 + i, start=s, timeout_s=90,
                                        **kw)).row for i, s in enumerate(starts)]
        return [r["landing_error_m"] if r["landing_error_m"] is not None else 10.0 for r in rows], rows
    ideal, _ = errors(nav=NavSpec(level="ideal"))
    poor, rows = errors(nav=NavSpec(level="poor"), latency=LatencySpec(latency_ms=300.0))
    # poor: the fast model fitted to EKF2 on a degraded receiver (velocity error about 0.06 m/s rms), and
    # detections 300 ms late: the landings are at least twice as far off, by at least 0.1 m
    assert np.mean(poor) > max(2.0 * np.mean(ideal), np.mean(ideal) + 0.1)


def test_improved_holds_the_last_seen_pad_through_a_2_s_vision_loss():
    """Under a typical navigation whose velocity is off by a further 0.2 m/s
    north (the velocity loop flies on it: told to stand still, the vehicle
    drifts 0.4 m south in 2 s), the improved controller's pad tracker learns
    the error while it sees the pad, holds over the pad through a 2 s camera
    blackout and lands within 0.3 m."""
    fault = FaultSpec(kind="camera_blackout", start_below_m=4.0, duration_s=2.0)
    spec = EpisodeSpec(site="L3", detector="oracle", controller="improved", root_seed=6,
                       start=StartSpec(alt_m=8.0, north_m=0.6, east_m=-0.4),
                       nav=NavSpec(level="typical", vel_bias_n_mps=0.2), faults=(fault,))
    out = run_episode(spec)
    t, r = out.telemetry, out.row
    dark = t[t["camera_fault"] == "camera_blackout"]
    assert len(dark) == 41 and not dark["detected"].any()
    assert np.hypot(dark["pos_n_m"], dark["pos_e_m"]).max() < 0.2  # held over the pad, blind
    assert r["outcome"] == "LANDED_ON_PAD" and r["landing_error_m"] < 0.3
