"""PX4's precision-landing mode, step by step on a scripted navigation estimate."""

from __future__ import annotations

import numpy as np

from harness.external.precland import PrecLandState, PX4PrecLand, PX4PrecLandParams, Target
from harness.types import NavState


def nav(t: float, n: float, e: float, z: float = -5.0) -> NavState:
    return NavState(t, np.array([n, e, z]), np.zeros(3), np.zeros(3), np.zeros(3), -z, False)


def test_approach_settles_then_descends_over_the_target():
    pl = PX4PrecLand(PX4PrecLandParams())
    pl.activate(0.0, nav(0.0, 3.0, 0.0))
    tgt = Target(0.0, np.array([0.0, 0.0, 0.0]))
    goal = pl.step(0.05, nav(0.05, 3.0, 0.0), tgt)
    assert pl.state is PrecLandState.HORIZONTAL_APPROACH and not goal.land
    assert goal.xy_ned_m.tolist() == [0.0, 0.0] and goal.z_ned_m == -5.0  # at the altitude it was entered at
    t = 0.1
    while t < 2.0:  # within PLD_HACC_RAD but not yet for 2 s
        goal = pl.step(t, nav(t, 0.1, 0.0), Target(t, tgt.pos_ned_m))
        t += 0.05
    assert pl.state is PrecLandState.HORIZONTAL_APPROACH
    goal = pl.step(2.2, nav(2.2, 0.1, 0.0), Target(2.2, tgt.pos_ned_m))
    assert pl.state is PrecLandState.DESCEND_ABOVE_TARGET and goal.land


def test_a_lost_target_searches_then_falls_back():
    p = PX4PrecLandParams()
    pl = PX4PrecLand(p)
    pl.activate(0.0, nav(0.0, 0.0, 0.0))
    pl.step(0.05, nav(0.05, 0.0, 0.0), Target(0.0, np.zeros(3)))
    pl.step(0.1, nav(0.1, 0.0, 0.0), Target(0.1, np.zeros(3)))  # above it: the 2 s start now
    pl.step(2.5, nav(2.5, 0.0, 0.0), Target(2.5, np.zeros(3)))
    assert pl.state is PrecLandState.DESCEND_ABOVE_TARGET
    last = Target(2.5, np.zeros(3))
    goal = pl.step(2.5 + p.btout_s + 0.1, nav(8.0, 0.0, 0.0, -3.0), last)  # nothing new for PLD_BTOUT
    assert pl.state is PrecLandState.SEARCH and goal.z_ned_m == -p.srch_alt_m and pl.searches == 1
    t = 8.0 + p.srch_tout_s + 0.1
    goal = pl.step(t, nav(t, 0.0, 0.0, -10.0), last)
    assert pl.state is PrecLandState.FALLBACK and goal.land
    assert pl.history == ["start", "horizontal_approach", "descend_above_target", "search", "fallback"]


def test_never_seen_in_required_mode_searches_first():
    pl = PX4PrecLand(required=True)
    pl.activate(0.0, nav(0.0, 1.0, 1.0))
    pl.step(0.05, nav(0.05, 1.0, 1.0), None)
    assert pl.state is PrecLandState.SEARCH
    opportunistic = PX4PrecLand(required=False)
    opportunistic.activate(0.0, nav(0.0, 1.0, 1.0))
    assert opportunistic.step(0.05, nav(0.05, 1.0, 1.0), None).land
    assert opportunistic.state is PrecLandState.FALLBACK


def test_a_landing_called_off_through_the_autopilot_is_an_abort():
    """MAV_CMD_DO_GO_AROUND in a landing, or a mode change out of one, calls the landing off (ABORTED);
    a go-around outside a landing is denied and leaves nothing aborted."""
    from harness.external.autopilot import ACCEPTED, CMD_DO_GO_AROUND, CMD_NAV_LAND, DENIED, Autopilot

    for kind in ("px4", "ardupilot"):
        pilot = Autopilot(kind, nav(0.0, 0.0, 0.0))
        assert pilot.command(CMD_DO_GO_AROUND, (0,) * 7, nav(0.1, 0.0, 0.0)) == DENIED and not pilot.aborted
        assert pilot.command(CMD_NAV_LAND, (0,) * 7, nav(0.2, 0.0, 0.0)) == ACCEPTED and not pilot.aborted
        assert pilot.command(CMD_DO_GO_AROUND, (0,) * 7, nav(0.3, 0.0, 0.0)) == ACCEPTED and pilot.aborted
        assert pilot.mode == "hold" and not pilot.setpoint(nav(0.35, 0.0, 0.0), False).land
    px4 = Autopilot("px4", nav(0.0, 0.0, 0.0))
    px4.command(CMD_NAV_LAND, (0,) * 7, nav(0.1, 0.0, 0.0))
    px4.command(176, (1, 4, 3, 0, 0, 0, 0), nav(0.2, 0.0, 0.0))  # DO_SET_MODE to AUTO.LOITER: out of landing
    assert px4.aborted and px4.mode == "hold"
