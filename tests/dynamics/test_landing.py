"""Touchdown, land detector, spool-down and crash handling."""

import math

import numpy as np
import pytest

from harness.dynamics.flight import CRASH_TOUCHDOWN_SPEED_MPS, FlightEnd, flight_end
from harness.dynamics.wind import WindSpec
from harness.types import FlightPhase, Setpoint


def _land(f, descent_mps=0.25, max_s=20.0):
    """Land at ``descent_mps``; returns per-physics-step (t, alt, pos) after the flight landed + 5 s."""
    sp = Setpoint(np.array([0.0, 0.0, descent_mps]), land=True)
    rows = []
    landed_at = None
    while f.t_s < max_s:
        s = f.step(sp)
        rows.append((s.t_s, s.alt_m, s.pos_ned_m[0], s.pos_ned_m[1], s.vel_ned_mps[2]))
        if landed_at is None and f.status.phase == FlightPhase.LANDED:
            landed_at = f.t_s
        if landed_at is not None and f.t_s > landed_at + 5.0:
            break
    return np.array(rows), landed_at


@pytest.mark.parametrize("descent_cmd_mps, min_touchdown_mps", [(0.25, 0.12), (0.35, 0.25)])
def test_touchdown_comes_to_rest_without_liftoff(make_flight, descent_cmd_mps, min_touchdown_mps):
    # ground effect slows the last few centimetres of a 0.25 m/s descent to about 0.16 m/s;
    # a 0.35 m/s command touches down at over 0.25 m/s
    f = make_flight(alt_m=1.2, control_hz=240)
    rows, landed_at = _land(f, descent_cmd_mps)
    st = f.status
    assert st.phase == FlightPhase.LANDED and landed_at is not None
    td = st.touchdown
    assert td is not None
    assert min_touchdown_mps <= td.vel_ned_mps[2] <= descent_cmd_mps
    after = rows[rows[:, 0] >= td.t_s]
    alt_at_contact = -td.pos_ned_m[2]
    assert after[:, 1].max() - alt_at_contact < 0.01  # no lift-off over 1 cm
    # at rest on the skids, disarmed, CG at the documented resting height
    assert abs(f.state.alt_m - f.cg_height_on_ground_m) < 1e-3
    assert f.state.on_ground
    assert max(f.vehicle.motor_commands()) < 1e-9  # the motor lag has decayed to nothing
    assert f.vehicle.fdm["ap/armed"] == 0.0
    assert flight_end(f, timeout_s=60.0)[0] is FlightEnd.LANDED


def test_landed_vehicle_stays_put_in_3mps_wind(make_flight):
    f = make_flight(alt_m=1.2, control_hz=20, wind=WindSpec(speed_mps=3.0, from_deg=250.0))
    rows, landed_at = _land(f, 0.25)
    assert f.status.phase == FlightPhase.LANDED
    sitting = rows[rows[:, 0] >= landed_at + 1.5]  # spooled down and disarmed
    creep_m = math.hypot(sitting[-1, 2] - sitting[0, 2], sitting[-1, 3] - sitting[0, 3])
    assert len(sitting) > 50
    assert creep_m < 1e-3
    # status is final: more steps do not change it back
    for _ in range(20):
        f.step(Setpoint(np.array([0.0, 0.0, -1.0])))
    assert f.status.phase == FlightPhase.LANDED


def test_hard_touchdown_is_a_crash(make_flight):
    # started just above the ground, falling at 2.5 m/s: too fast for the autopilot to brake
    f = make_flight(alt_m=0.35, control_hz=240, vel=(0.0, 0.0, 2.5))
    for _ in range(240):
        f.step(Setpoint(np.array([0.0, 0.0, 0.3]), land=True))
    st = f.status
    assert st.phase == FlightPhase.CRASHED
    assert st.touchdown.vel_ned_mps[2] > CRASH_TOUCHDOWN_SPEED_MPS
    assert "touchdown" in st.reason
    assert flight_end(f, timeout_s=60.0)[0] is FlightEnd.CRASHED


def test_flipped_vehicle_crashes_and_rests_on_crash_contacts(make_flight):
    f = make_flight(alt_m=1.0, control_hz=20)
    f.vehicle.fdm["ap/param/rate-p"] = -18.0  # a sign error in the rate loop: the vehicle flips
    low = np.inf
    for _ in range(20 * 6):
        s = f.step(Setpoint.hold())
        low = min(low, s.alt_m)
    st = f.status
    assert st.phase == FlightPhase.CRASHED
    assert "tilt" in st.reason or "crash contact" in st.reason
    assert low > 0.0  # the crash contacts stop it from sinking through the ground
    assert max(f.vehicle.motor_commands()) < 1e-3


def test_timeout_and_fly_away(make_flight):
    f = make_flight(alt_m=10.0, control_hz=20)
    for _ in range(20):
        f.step(Setpoint.hold())
    assert flight_end(f, timeout_s=5.0) is None
    out, reason = flight_end(f, timeout_s=1.0)
    assert out is FlightEnd.TIMEOUT and "1 s" in reason
    out, reason = flight_end(f, timeout_s=60.0, fly_away_m=5.0)
    assert out is FlightEnd.FLEW_AWAY and "flew away" in reason


def test_touch_and_go_before_land_detector(make_flight):
    f = make_flight(alt_m=0.6, control_hz=20)
    while f.status.touchdown is None and f.t_s < 10.0:
        f.step(Setpoint(np.array([0.0, 0.0, 0.3])))  # a plain descent, not the landing mode
    assert f.status.touchdown is not None
    f.step(Setpoint(np.array([0.0, 0.0, 0.3])))
    for _ in range(40):
        s = f.step(Setpoint(np.array([0.0, 0.0, -0.5])))
    assert f.status.phase == FlightPhase.FLYING
    assert s.alt_m > 0.6 and not s.on_ground


def _box(north_lo, north_hi, east_half=1.0, top_m=0.3):
    from harness.dynamics.flight import Surface

    return Surface(np.array([[north_hi, -east_half], [north_hi, east_half], [north_lo, east_half],
                             [north_lo, -east_half]]), top_m)


def _flight_over(surface, alt_m=1.2):
    from harness.dynamics.flight import Flight
    from harness.seeding import Streams

    return Flight("f450", physics_hz=240, control_hz=20, init_pos_ned_m=np.array([0.0, 0.0, -alt_m]),
                  streams=Streams.from_seed(1), surfaces=(surface,))


def test_a_box_pad_is_solid_the_vehicle_rests_on_its_top():
    f = _flight_over(_box(-0.5, 0.5))
    try:
        assert f.nav_state.alt_m == pytest.approx(1.2 - 0.3, abs=1e-6)  # the height above what is below
        _land(f)
        st = f.status
        assert st.phase == FlightPhase.LANDED, st.reason
        cg_height = -f.state.pos_ned_m[2]
        assert cg_height == pytest.approx(0.3 + f.cg_height_on_ground_m, abs=0.01)  # on the top, not through it
        assert -st.touchdown.pos_ned_m[2] == pytest.approx(0.3 + 0.17, abs=0.03)  # touched down on the top
    finally:
        f.close()


@pytest.mark.parametrize("north_lo, north_hi, why", [
    (-0.05, 0.5, "tipped over the edge"),     # CG on the box, the rear skid feet (0.10 m aft) off it
    (0.05, 0.5, "came down on the edge"),     # CG beside the box, the front feet over its top
])
def test_a_vehicle_astride_a_box_edge_tips(north_lo, north_hi, why):
    f = _flight_over(_box(north_lo, north_hi))
    try:
        _land(f)
        st = f.status
        assert st.phase == FlightPhase.CRASHED and why in st.reason, st.reason
        assert flight_end(f, 60.0)[0] is FlightEnd.CRASHED
    finally:
        f.close()


def test_a_mat_under_one_skid_only_tilts_the_vehicle():
    f = _flight_over(_box(0.05, 0.5, top_m=0.02))  # the front feet on a 2 cm mat, the CG beside it
    try:
        _land(f)
        assert f.status.phase == FlightPhase.LANDED, f.status.reason
    finally:
        f.close()
