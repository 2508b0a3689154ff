"""Flying onto a moving carrier (harness.dynamics.carrier): real JSBSim in the
frame that translates with the pad. A vehicle at rest on a truck bed that
speeds up and turns moves with it; touchdown is measured relative to the bed;
the ground beside a moving truck and the sea beside a ship are crashes; EKF2
navigates in the moving frame as it does at rest."""

import math

import numpy as np
import pytest

from harness import frames
from harness.dynamics.carrier import make_carrier
from harness.dynamics.flight import Flight, FlightEnd, flight_end
from harness.dynamics.navigation import NavSpec, make_navigation
from harness.dynamics.platform_spec import PlatformSpec
from harness.seeding import Streams
from harness.types import FlightPhase, Setpoint


def _carrier(**kw):
    spec = PlatformSpec(**kw)
    return make_carrier(spec, (0.0, 0.0), 0.0, (1.2, 1.0), 0.02, np.random.default_rng(3))


def _fly_onto(carrier, offset_ne=(0.0, 0.0), nav=None, seed=1, steps=600, descent_mps=0.4):
    """Fly a vehicle started 4 m above the pad, moving with it, down onto the
    pad by a truth-fed tracking law (a test's yardstick, not a stack): velocity
    = the pad's velocity 0.6 s ahead plus a pull towards the pad (plus ``offset_ne``)."""
    streams = Streams.from_seed(seed)
    navigation = make_navigation(NavSpec(level=nav), streams) if nav else None
    p0 = carrier.pose0
    f = Flight(init_pos_ned_m=p0.pos_ned_m + np.array([0.0, 0.0, -4.0]), init_vel_ned_mps=p0.vel_ned_mps,
               streams=streams, carrier=carrier, navigation=navigation)
    for _ in range(steps):
        t = f.t_s
        ahead, now = carrier.pose(t + 0.6), carrier.pose(t)
        rel = now.pos_ned_m[:2] + np.asarray(offset_ne) - f.state.pos_ned_m[:2]
        v = ahead.vel_ned_mps[:2] + 0.8 * rel
        f.step(Setpoint(np.array([v[0], v[1], descent_mps]), 0.0, land=True))
        if flight_end(f, 120.0) is not None:
            break
    return f


def test_a_vehicle_at_rest_on_a_truck_bed_that_speeds_up_and_turns_moves_with_it():
    carrier = _carrier(kind="truck", speed_mps=4.0, accel_mps2=0.6, turn_rate_dps=3.0, max_speed_mps=12.0)
    f = _fly_onto(carrier)
    try:
        assert f.phase is FlightPhase.LANDED, f.status.reason
        td = f.status.touchdown
        # touchdown is measured against the bed: a gentle descent onto it, at the truck's speed over the road
        assert 0.1 < td.relative_vel_ned_mps[2] < 0.8
        assert np.linalg.norm(td.vel_ned_mps[:2]) > 4.0
        assert np.linalg.norm(td.relative_vel_ned_mps[:2]) < 0.5
        pose = carrier.pose(f.t_s)
        rest = np.linalg.norm(f.state.pos_ned_m[:2] - pose.pos_ned_m[:2])
        for _ in range(80):  # 4 s at rest while the truck speeds up (to ~12 m/s) and turns
            f.step(Setpoint(np.zeros(3), 0.0, land=True))
        pose = carrier.pose(f.t_s)
        s = f.state
        assert np.linalg.norm(s.vel_ned_mps[:2]) > 6.0  # it is carried along ...
        np.testing.assert_allclose(s.vel_ned_mps[:2], pose.vel_ned_mps[:2], atol=0.1)  # ... with the bed
        # its distance from the pad's centre is unchanged (the bed's turn, which the level frame does not
        # carry, only turns the pad under it: harness.dynamics.carrier)
        assert abs(np.linalg.norm(s.pos_ned_m[:2] - pose.pos_ned_m[:2]) - rest) < 0.01
        assert f.phase is FlightPhase.LANDED
    finally:
        f.close()


def test_without_the_frame_the_same_bed_would_leave_the_vehicle_behind():
    """The check above can fail: a vehicle that lands on the bed and is then
    held in place in the world (commanded to the truck's start point) is not on it."""
    carrier = _carrier(kind="truck", speed_mps=6.0)
    f = _fly_onto(carrier, steps=40, descent_mps=0.0)  # 2 s flying with the truck, 4 m above it
    try:
        for _ in range(40):
            f.step(Setpoint(np.zeros(3), 0.0))  # stop over the road
        rel = f.state.pos_ned_m[:2] - carrier.pose(f.t_s).pos_ned_m[:2]
        assert np.linalg.norm(rel) > 5.0
    finally:
        f.close()


def test_the_ground_beside_a_moving_truck_and_the_sea_beside_a_ship_are_crashes():
    for kw, word in ((dict(kind="truck", speed_mps=8.0), "ground beside the moving truck"),
                     (dict(kind="ship", speed_mps=2.0, sea_state=0), "in the sea")):
        carrier = _carrier(**kw)
        f = _fly_onto(carrier, offset_ne=(0.0, 12.0), descent_mps=0.8)  # 12 m to the side of the pad
        try:
            end = flight_end(f, 120.0)
            assert end is not None and end[0] is FlightEnd.CRASHED and word in end[1], end
        finally:
            f.close()


def test_ekf2_navigates_on_a_moving_carrier_as_at_rest():
    """The warm-up moves with the carrier and the IMU feels only real forces:
    EKF2's velocity error flying with a truck at 10 m/s is what it is hovering."""
    errs = {}
    for speed in (0.0, 10.0):
        kw = dict(kind="truck", speed_mps=speed) if speed else dict(kind="truck", speed_mps=0.0)
        carrier = _carrier(**kw)
        streams = Streams.from_seed(4)
        nav = make_navigation(NavSpec(level="ekf2"), streams)
        p0 = carrier.pose0
        f = Flight(init_pos_ned_m=p0.pos_ned_m + np.array([0.0, 0.0, -5.0]), init_vel_ned_mps=p0.vel_ned_mps,
                   streams=streams, carrier=carrier, navigation=nav)
        e = []
        try:
            for _ in range(200):
                v = carrier.pose(f.t_s + 0.5).vel_ned_mps
                f.step(Setpoint(np.array([v[0], v[1], 0.0]), 0.0))
                e.append(f.nav_state.vel_ned_mps - f.state.vel_ned_mps)
        finally:
            f.close()
        errs[speed] = float(np.sqrt(np.mean(np.sum(np.square(e), axis=1))))
    assert errs[10.0] < 0.2 and errs[10.0] < 2.0 * errs[0.0] + 0.05, errs


@pytest.mark.parametrize("sea_state", [5])
def test_a_heaving_deck_is_touched_at_the_speed_relative_to_it(sea_state):
    carrier = _carrier(kind="ship", speed_mps=3.0, sea_state=sea_state, wave_heading_deg=150.0)
    f = _fly_onto(carrier, descent_mps=0.3)
    try:
        td = f.status.touchdown
        assert td is not None
        pose = td.carrier_pose
        # relative = world minus the pad point's velocity at that instant, exactly
        np.testing.assert_allclose(td.relative_vel_ned_mps, td.vel_ned_mps - pose.vel_ned_mps, atol=1e-9)
        assert abs(pose.vel_ned_mps[2]) > 0.01 or math.hypot(*pose.euler_rad[:2]) > 0.005  # the deck was moving
    finally:
        f.close()


def test_a_vehicle_started_on_a_fast_truck_starts_trimmed_with_its_camera_on_the_start_point():
    """A matched approach leaves the vehicle tilted against the drag of 13 m/s of air (harness.dynamics.trim),
    not level and braking: held at the truck's velocity it keeps its speed and its tilt, and its downward
    camera's axis meets the bed where the start put it."""
    from harness.dynamics.wind import WindSpec

    carrier = _carrier(kind="truck", speed_mps=10.0, max_speed_mps=15.0)
    p0 = carrier.pose0
    start = p0.pos_ned_m + np.array([0.0, 0.0, -7.0])
    f = Flight(init_pos_ned_m=start, init_vel_ned_mps=p0.vel_ned_mps, streams=Streams.from_seed(1),
               carrier=carrier, wind=WindSpec(speed_mps=3.0, from_deg=0.0))  # a head wind: the truck drives north
    try:
        trim = f.start_trim
        assert trim is not None and math.degrees(-trim.euler_rad[1]) > 15.0  # nose down into 13 m/s of air
        s = f.state
        axis = frames.R_WB_from_euler(*s.euler_rad)[:, 2]  # the downward camera's axis (frames.R_BC_DOWN)
        hit = s.pos_ned_m[:2] + (p0.pos_ned_m[2] - s.pos_ned_m[2]) * axis[:2] / axis[2]
        assert np.linalg.norm(s.pos_ned_m[:2] - start[:2]) > 2.0  # it stands off the point ...
        assert np.linalg.norm(hit - p0.pos_ned_m[:2]) < 0.05  # ... and looks at it
        speeds, tilts = [], []
        for _ in range(20):  # 1 s holding the truck's velocity
            v = carrier.pose(f.t_s).vel_ned_mps
            f.step(Setpoint(np.array([v[0], v[1], 0.0]), 0.0))
            speeds.append(np.linalg.norm(f.state.vel_ned_mps[:2]))
            tilts.append(math.degrees(math.hypot(*f.state.euler_rad[:2])))
        assert min(speeds) > 9.6  # level and untrimmed, the drag brakes it below 9 m/s in the first second
        assert max(abs(t - math.degrees(math.hypot(*trim.euler_rad[:2]))) for t in tilts) < 5.0
    finally:
        f.close()
