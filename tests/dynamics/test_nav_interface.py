"""One contract over the harness's four navigations (ideal, typical, poor,
ekf2): each is a ``NavigationModel`` (harness/dynamics/nav_interface.py) and
behaves as the Flight and the loop rely on, with no getattr defaults."""

from __future__ import annotations

import math

import numpy as np
import pytest

from harness.dynamics.flight import Flight
from harness.dynamics.nav_interface import NavigationModel
from harness.dynamics.navigation import NavSpec, make_navigation
from harness.seeding import Streams
from harness.types import NavState, Setpoint

LEVELS = ("ideal", "typical", "poor", "ekf2")


def _fly(level: str, seed: int, steps: int = 40):
    streams = Streams.from_seed(seed)
    nav = make_navigation(NavSpec(level=level), streams)
    flight = Flight("f450", init_pos_ned_m=np.array([0.0, 0.0, -8.0]), streams=streams, navigation=nav)
    out = []
    try:
        for _ in range(steps):
            truth = flight.step(Setpoint(np.array([0.5, 0.0, 0.2])))
            out.append((truth, flight.nav_state))
    finally:
        flight.close()
    return nav, flight, out


@pytest.fixture(scope="module", params=LEVELS)
def flown(request):
    return request.param, *_fly(request.param, seed=4242)


def test_each_navigation_is_a_navigation_model(flown):
    _, nav, _, _ = flown
    assert isinstance(nav, NavigationModel)


def test_estimates_are_nav_states_that_go_forward_once_per_control_step(flown):
    level, nav, flight, out = flown
    times = [n.t_s for _, n in out]
    assert all(isinstance(n, NavState) for _, n in out)
    assert np.allclose(np.diff(times), flight.control_dt_s)
    truth, last = out[-1]
    assert nav.estimate(truth) is last or nav.estimate(truth) == last  # the same time: the same estimate
    err = float(np.linalg.norm(last.pos_ned_m - truth.pos_ned_m))
    assert (err == 0.0) == (level == "ideal"), err  # only the ideal level is the truth
    assert err < 5.0


def test_timing_members_are_numbers_and_the_status_a_dict(flown):
    level, nav, _, _ = flown
    assert isinstance(nav.status, dict) and isinstance(nav.host_s, float) and isinstance(nav.clock_reads, int)
    if level == "ekf2":  # EKF2 times its filter apart from the physics and reports ECL's flags
        assert nav.host_s > 0.0 and nav.clock_reads > 0 and len(nav.status) > 0
    else:
        assert nav.host_s == 0.0 and nav.clock_reads == 0 and nav.status == {}


def test_the_velocity_error_is_written_before_a_step_or_by_the_hook(flown):
    level, nav, _, _ = flown
    err = nav.velocity_error_ned_mps
    if level == "ekf2":
        assert err is None  # its per-physics-step hook writes EKF2's own error
    else:
        assert np.shape(err) == (3,) and all(math.isfinite(float(e)) for e in err)


@pytest.mark.parametrize("level", LEVELS)
def test_the_same_seed_gives_the_same_estimates(level):
    a = [n.pos_ned_m.tolist() + [n.alt_m] for _, n in _fly(level, seed=77, steps=12)[2]]
    b = [n.pos_ned_m.tolist() + [n.alt_m] for _, n in _fly(level, seed=77, steps=12)[2]]
    assert a == b
