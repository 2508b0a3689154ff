"""Solid obstacles against the airframe (harness.dynamics.obstacles): the
clearance against hand-computed cases, and a flight into (and past) a pole
judged at the physics step of the first touch."""

import math

import numpy as np
import pytest

from harness.dynamics.flight import Flight
from harness.dynamics.obstacles import (
    ROTOR_RADIUS_M,
    ObstacleField,
    ObstaclePlacement,
    airframe_points_frd_m,
    footprint_overlaps,
    make_obstacle,
    placed_obstacles,
)
from harness.seeding import Streams
from harness.types import FlightPhase, Setpoint

#: The F450's rotor hubs (aircraft/f450/f450.xml), FRD, m.
HUBS = np.array([[0.1591, 0.1591, -0.03], [-0.1591, -0.1591, -0.03], [0.1591, -0.1591, -0.03],
                 [-0.1591, 0.1591, -0.03]])
PAD = np.array([[0.6, -0.5], [0.6, 0.5], [-0.6, 0.5], [-0.6, -0.5]])


def test_clearance_against_hand_computed_cases():
    field = ObstacleField([make_obstacle("pole0", "pole", (1.0, 0.0), width_m=0.15, length_m=0.15)],
                          airframe_points_frd_m(HUBS))
    # level at 2 m, the pole 1 m north: the nearest rotor disk's rim toward the pole's axis
    c, name = field.clearance_m((0.0, 0.0, -2.0), np.eye(3))
    exact = math.hypot(1.0 - 0.1591, 0.1591) - ROTOR_RADIUS_M - 0.075
    assert name == "pole0" and exact <= c <= exact + 1.1e-3
    # above a box: the body's underside (0.05 m below the CG) over its top
    box = ObstacleField([make_obstacle("box0", "box", (0.0, 0.0), height_m=0.4)], airframe_points_frd_m(HUBS))
    assert box.clearance_m((0.0, 0.0, -1.0), np.eye(3))[0] == pytest.approx(1.0 - 0.05 - 0.4, abs=1e-9)
    # yawed 45 deg, a hub points north: the rim's northmost point is 0.225 + 0.127 m ahead of the CG
    c45, s45 = math.cos(math.pi / 4), math.sin(math.pi / 4)
    R = np.array([[c45, -s45, 0.0], [s45, c45, 0.0], [0.0, 0.0, 1.0]])
    c, _ = field.clearance_m((0.0, 0.0, -2.0), R)
    assert c == pytest.approx(1.0 - math.hypot(0.1591, 0.1591) - ROTOR_RADIUS_M - 0.075, abs=1e-4)
    # the bound the flight skips with never exceeds the clearance
    for p in [(0.0, 0.0, -2.0), (0.5, 0.2, -6.5), (3.0, -1.0, -0.3)]:
        assert field.lower_bound_m(p) <= field.clearance_m(p, np.eye(3))[0]


def test_placement_gap_and_blocked_pad():
    (pole,) = placed_obstacles(ObstaclePlacement(kind="pole", distance_m=0.5, bearing_deg=90.0), (0.0, 0.0),
                               (1.2, 1.0), 0.0, 0.02)
    assert pole.solids[0].centre_ne == pytest.approx((0.0, 0.5 + 0.5 + 0.075))
    assert not footprint_overlaps(pole, PAD)
    (box,) = placed_obstacles(ObstaclePlacement(kind="box", on_pad=True), (0.0, 0.0), (1.2, 1.0), 0.0, 0.02)
    assert footprint_overlaps(box, PAD) and box.solids[0].base_m == 0.02
    # a tree beside the pad whose canopy overhangs it blocks it; one at a gap does not
    over = make_obstacle("tree0", "tree", (0.0, 1.9))
    assert footprint_overlaps(over, PAD) and not footprint_overlaps(make_obstacle("tree1", "tree", (0.0, 2.1)), PAD)


def _flight(obstacle, east_m=0.0):
    return Flight("f450", init_pos_ned_m=(0.0, east_m, -3.0), streams=Streams.from_seed(1), obstacles=(obstacle,))


def test_a_flight_into_a_pole_crashes_at_the_first_touch():
    flight = _flight(make_obstacle("pole0", "pole", (3.0, 0.0), width_m=0.1, length_m=0.1, height_m=10.0))
    flight.obstacle_trace = []
    for _ in range(200):
        flight.step(Setpoint(np.array([2.0, 0.0, 0.0])))
        if flight.phase is not FlightPhase.FLYING:
            break
    hit = flight.obstacle_contact
    assert hit is not None and hit.name == "pole0" and flight.phase is FlightPhase.CRASHED
    steps = [k for k, _ in flight.obstacle_trace]
    first = next(k for k, c in flight.obstacle_trace if c <= 0.0)
    assert steps == list(range(1, first + 1))  # every physics step checked, none after the touch
    assert hit.t_s == pytest.approx(first / 240.0) and all(c > 0.0 for _, c in flight.obstacle_trace[:-1])
    assert flight.t_s - hit.t_s < 1.0 / 20.0  # the control step of the touch is the last
    assert "hit pole0 (a pole)" in flight.status.reason


def test_a_pass_five_centimetres_from_a_pole_is_no_touch():
    reach_east = 0.1591 + ROTOR_RADIUS_M  # the east rotors' rim, level and heading north
    pole = make_obstacle("pole0", "pole", (3.0, reach_east + 0.05 + 0.05), width_m=0.1, length_m=0.1, height_m=10.0)
    flight = _flight(pole)
    for _ in range(100):
        flight.step(Setpoint(np.array([2.0, 0.0, 0.0])))
    assert flight.obstacle_contact is None and flight.phase is FlightPhase.FLYING
    assert flight.state.pos_ned_m[0] > 4.0  # it went past
    assert 0.03 < flight.obstacle_clearance_m < 0.07 and flight.obstacle_nearest == "pole0"
