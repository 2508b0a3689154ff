"""Episodes on a moving carrier: the stack is told nothing of the carrier's
motion (asking is the stack's failure), the verdict is judged in the
carrier's frame and the rows carry the carrier's speed, the touchdown's
speed relative to the deck and the deck's attitude."""

import pytest

from harness.episode.loop import build_episode, run_episode
from harness.episode.spec import EpisodeSpec, StartSpec
from harness.verdict import SuccessCriteria

TRUCK = EpisodeSpec(site="truck", detector="oracle", controller="improved", root_seed=3, timeout_s=60.0,
                    start=StartSpec(alt_m=6.0, north_m=0.5, east_m=-0.5), platform={"speed_mps": 5.0})


def test_a_plugin_that_asks_for_the_platforms_motion_is_a_stack_error():
    r = run_episode(TRUCK.replace(controller="faulty_plugins:PlatformPeekingController")).row
    assert r["outcome"] == "STACK_ERROR" and r["success"] is False
    assert "EpisodeContext has no 'platform'" in r["reason"] and "carrier's motion" in r["reason"]
    r = run_episode(TRUCK.replace(controller="faulty_plugins:WavePeekingController")).row
    assert r["outcome"] == "STACK_ERROR" and "stream 'platform' is the harness's own" in r["reason"]


def test_the_stack_is_told_the_carriers_kind_height_and_speed_bound_only():
    ep = build_episode(TRUCK)
    try:
        p = ep.ctx.priors
        assert (p.carrier_kind, p.carrier_surface_height_m, p.carrier_max_speed_mps) == ("truck", 1.2, 15.0)
        with pytest.raises(AttributeError):
            _ = p.carrier_speed_mps
    finally:
        ep.flight.close()


def test_improved_stack_lands_on_a_moving_truck_judged_on_its_bed():
    r = run_episode(TRUCK).row
    assert r["outcome"] == "LANDED_ON_PAD", r["reason"]
    assert r["carrier_speed_mps"] == pytest.approx(5.0, abs=1e-9)
    assert r["landing_error_m"] < 0.45  # from the pad where it is at the end (its half-width is 0.5 m)
    assert 0.0 < r["touchdown_speed_mps"] <= r["relative_touchdown_mps"] < 1.0
    assert r["deck_roll_deg"] == 0.0 and r["deck_pitch_deg"] == 0.0
    assert r["platform"] == "truck" and r["platform_speed_mps"] == 5.0
    # the same landing under a relative-touchdown limit below what it touched down at fails, saying why
    tight = TRUCK.replace(success=SuccessCriteria(max_relative_touchdown_mps=0.5 * r["relative_touchdown_mps"]))
    r2 = run_episode(tight).row
    assert r2["outcome"] == "LANDED_ON_PAD" and r2["success"] is False
    assert "relative to the surface" in r2["verdict_reason"]


def test_the_papers_stack_is_flown_as_it_is_on_a_moving_truck():
    """It steers by the image alone, with no notion of the pad's motion: at 5 m/s the pad leaves it."""
    r = run_episode(TRUCK.replace(controller="paper")).row
    assert r["outcome"] in ("TARGET_LOST", "LANDED_OFF_PAD", "CRASHED", "TIMEOUT"), r["reason"]


def test_improved_stack_follows_a_turning_truck_through_its_final_landing():
    """The tracked pad velocity is frozen for the final landing and turned at
    the rate it turned on the approach: a 3 deg/s turn does not carry it off."""
    r = run_episode(TRUCK.replace(platform={"speed_mps": 5.0, "turn_rate_dps": 3.0})).row
    assert r["outcome"] == "LANDED_ON_PAD", r["reason"]
    assert r["landing_error_m"] < 0.45


def _release_lag_steps(tel, det_x: str = "det_xc_px", det_y: str = "det_yc_px"):
    """(steps, error px) per lag: the median distance of each released detection's centre from the true pad
    centre that many control steps before, over steps where the pad was wholly in view then."""
    import numpy as np

    d, dy = tel[det_x].to_numpy(), tel[det_y].to_numpy()
    out = {}
    for lag in range(4):
        tx, ty = (np.roll(tel[c].to_numpy(), lag) for c in ("truth_xc_px", "truth_yc_px"))
        ok = ~np.isnan(d) & (np.roll(tel["in_frame_fraction"].to_numpy(), lag) > 0.99)
        ok[:lag] = False
        out[lag] = (int(ok.sum()), float(np.median(np.hypot(d - tx, dy - ty)[ok])) if ok.any() else np.nan)
    return out


@pytest.mark.parametrize("detector", ["oracle", "frcnn"])
def test_a_late_detection_on_a_heaving_deck_shows_the_pad_where_it_was_at_capture(detector):
    """The paper's latency (67 ms: each result 100 ms after its frame, at 20 Hz with drop) on a ship moving at
    5 m/s at sea state 3: each released detection shows the pad where it was two control steps before (the
    frame's capture), not where it is at release, whether the frame was rendered and detected (frcnn) or is
    the truth itself (the oracle without its pixel noise: exactly)."""
    from harness.perception.timing import LatencySpec

    options = {"noise_px": 0.0} if detector == "oracle" else {}
    spec = EpisodeSpec(site="ship", detector=detector, detector_options=options, controller="improved",
                       root_seed=11, timeout_s=4.0,
                       start=StartSpec(alt_m=7.0), latency=LatencySpec(device="i3-4010u"),
                       platform={"speed_mps": 5.0, "sea_state": 3})
    out = run_episode(spec)
    tel = out.telemetry
    lags = _release_lag_steps(tel)
    assert (tel["det_age_s"].dropna().round(9) == 0.1).all()
    n, err = lags[2]
    assert n >= 10, lags
    if detector == "oracle":
        assert err == 0.0, lags
    else:
        assert err < 3.0, lags
    assert min(lags[0][1], lags[1][1], lags[3][1]) > max(3.0 * err, 2.0), lags  # the pad moves: another lag is off
