"""The search space (bounds, nominal values, the sampler's own episodes), the
robustness margin against the verdict, and shrinking toward nominal."""

import json
import math

import numpy as np
import pytest

from harness.campaign.sampler import episode_spec
from harness.campaign.spec import campaign_from_dict
from harness.errors import HarnessError
from harness.search.shrink import Shrinker, distinct_failures, failure_kind
from harness.search.space import STACK, SearchSpace
from harness.types import Outcome
from harness.verdict import NOT_LANDED_MARGIN, SuccessCriteria, judge, robustness_margin


def _spec(**params):
    return campaign_from_dict({"campaign": {
        "name": "sp", "root_seed": 3, "episodes": 4, "sites": ["L3", "L4"], "detectors": ["oracle"],
        "controllers": ["paper", "improved"], "params": params}})


def test_space_bounds_nominal_and_episodes_match_the_sampler():
    spec = _spec(wind_speed_mps={"uniform": [1, 5]}, start_north_m={"normal": [0.5, 1], "clip": [-2, 3]},
                 nav={"grid": ["ideal", "typical"]}, gust_mps={"choice": [0, 2]}, start_alt_m=8.0)
    space = SearchSpace(spec)
    dims = {d.name: d for d in space.dims}
    assert set(dims) == {STACK, "wind_speed_mps", "start_north_m", "nav", "gust_mps"}  # start_alt_m is fixed
    assert (dims["wind_speed_mps"].lo, dims["wind_speed_mps"].hi, dims["wind_speed_mps"].nominal) == (1, 5, 3)
    assert (dims["start_north_m"].lo, dims["start_north_m"].hi, dims["start_north_m"].nominal) == (-2, 3, 0.5)
    assert dims["nav"].kind == "categorical" and dims["nav"].nominal == "ideal"
    assert dims[STACK].choices == ("L3 oracle/kalman/paper", "L3 oracle/kalman/improved",
                                   "L4 oracle/kalman/paper", "L4 oracle/kalman/improved")
    # the space builds exactly the episode the campaign sampler builds from the same values
    for i in (0, 5, 13, 30):
        ep = episode_spec(spec, i)
        values = {STACK: f"{ep.site} oracle/kalman/{ep.controller}", "wind_speed_mps": ep.wind.speed_mps,
                  "start_north_m": ep.start.north_m, "nav": ep.nav.level, "gust_mps": ep.wind.gust_mps}
        assert space.episode(values, i) == ep
    with pytest.raises(HarnessError, match="nothing to search"):
        SearchSpace(campaign_from_dict({"campaign": {"name": "f", "detectors": ["oracle"], "params": {"start_alt_m": 5.0}}}))


def test_margin_is_negative_exactly_on_a_failure():
    rng = np.random.default_rng(0)
    crit = [SuccessCriteria(), SuccessCriteria(max_error_m=0.3, max_heading_deg=10.0, max_touchdown_mps=0.6),
            SuccessCriteria(on_pad=False)]
    outcomes = list(Outcome)
    outcomes.remove(Outcome.HARNESS_ERROR)
    seen = set()
    for _ in range(3000):
        c = crit[rng.integers(len(crit))]
        out = outcomes[rng.integers(len(outcomes))]
        pad = float(rng.uniform(0.0, 0.6)) * (1 if out is Outcome.LANDED_ON_PAD else -1)
        row = {"outcome": out.value, "pad_margin_m": pad, "landing_error_m": float(rng.uniform(0, 0.8)),
               "touchdown_speed_mps": float(rng.uniform(0.1, 1.2)), "heading_error_rad": float(rng.uniform(-0.4, 0.4))}
        ok, _ = judge(out, c, row["landing_error_m"], row["touchdown_speed_mps"], row["heading_error_rad"])
        m = robustness_margin(row, c)
        assert (m < 0) == (not ok), (row, c, m)
        seen.add(ok)
    assert seen == {True, False}
    assert robustness_margin({"outcome": "CRASHED"}, SuccessCriteria()) == NOT_LANDED_MARGIN
    assert math.isnan(robustness_margin({"outcome": "HARNESS_ERROR"}, SuccessCriteria()))
    # farther inside the pad is a larger margin, until the touchdown's margin binds
    base = {"outcome": "LANDED_ON_PAD", "pad_margin_m": 0.1, "touchdown_speed_mps": 0.5}
    assert robustness_margin({**base, "pad_margin_m": 0.2}, SuccessCriteria()) > robustness_margin(base, SuccessCriteria())
    assert robustness_margin({**base, "touchdown_speed_mps": 0.95}, SuccessCriteria()) == pytest.approx(0.05)


def _row(space, values, margin, kind="landed off the pad", index=0):
    return {"episode_id": f"3-{index:05d}", "index": index, "outcome": "LANDED_OFF_PAD" if margin < 0 else "LANDED_ON_PAD",
            "verdict_reason": kind if margin < 0 else "", "robustness_margin": margin,
            "search_values": json.dumps(values)}


def test_shrink_moves_to_nominal_while_it_still_fails():
    spec = _spec(wind_speed_mps={"uniform": [0, 10]}, start_north_m={"uniform": [-2, 2]}, nav={"choice": ["ideal", "poor"]})
    space = SearchSpace(spec)

    def fly(v, i):  # fails when the wind is over 6 m/s, whatever else
        return _row(space, v, 6.0 - v["wind_speed_mps"], index=i)

    start = {STACK: "L4 oracle/kalman/improved", "wind_speed_mps": 9.0, "start_north_m": 1.5, "nav": "poor"}
    s = Shrinker(space, fly(start, 0), steps=4)
    i = 1
    while (v := s.next()) is not None:
        s.tell(fly(v, i))
        i += 1
    assert s.done and s.episodes == i - 1 <= 1 + 1 + 4 + 1
    assert s.current[STACK] == "L3 oracle/kalman/paper" and s.current["nav"] == "ideal" and s.current["start_north_m"] == 0.0
    # bisected between nominal 5 (passes) and 9 (fails): 3 halvings after the jump end within 0.5 m/s above 6
    assert 6.0 < s.current["wind_speed_mps"] <= 6.5
    assert set(s.changed()) == {"wind_speed_mps"} and s.current_row["robustness_margin"] < 0
    # a step that fails another way is not kept
    s2 = Shrinker(space, fly(start, 0), steps=2)
    while (v := s2.next()) is not None:
        s2.tell(_row(space, v, -1.0, kind="touchdown at 1.20 m/s, over the 1 m/s limit"))
    assert s2.current == start and s2.current_row is s2.original


def test_distinct_failures():
    spec = _spec(wind_speed_mps={"uniform": [0, 10]}, start_north_m={"uniform": [-2, 2]})
    space = SearchSpace(spec)
    st = "L3 oracle/kalman/paper"
    rows = [_row(space, {STACK: st, "wind_speed_mps": 9.0, "start_north_m": 1.5}, -0.2, index=0),
            _row(space, {STACK: st, "wind_speed_mps": 8.5, "start_north_m": 1.2}, -0.3, index=1),  # same corner
            _row(space, {STACK: st, "wind_speed_mps": 9.0, "start_north_m": -1.5}, -0.1, index=2),  # other corner
            _row(space, {STACK: st, "wind_speed_mps": 9.0, "start_north_m": 1.5}, -0.1, index=3,
                 kind="touchdown at 1.10 m/s, over the 1 m/s limit")]  # same place, another failure
    kept = distinct_failures(space, rows)
    assert [r["index"] for r in kept] == [1, 2, 3]
    assert failure_kind(rows[3]) == "touchdown at # m/s, over the # m/s limit"


def test_a_trial_whose_start_is_inside_an_obstacle_is_one_no_episode_can_fly():
    """The search spans the obstacle parameters like any other; a trial that would start inside one is
    refused as invalid (told failed, never flown), not flown into a harness error."""
    spec = campaign_from_dict({"campaign": {"name": "o", "detectors": ["oracle"], "params": {
        "obstacle": {"choice": ["car", "pole"]}, "obstacle_on_pad": True, "start_alt_m": {"uniform": [1.0, 10.0]}}}})
    space = SearchSpace(spec)
    assert {"obstacle", "start_alt_m"} <= set(space.names)
    assert space.episode({"obstacle": "car", "start_alt_m": 8.0}, 0).obstacle.kind == "car"
    with pytest.raises(ValueError, match="start pose is inside car0"):
        space.episode({"obstacle": "car", "start_alt_m": 1.0}, 1)
