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
