"""Steady wind, 1-cos gust and turbulence acting on the vehicle."""

import math

import numpy as np
import pytest

from harness import frames
from harness.dynamics.atmosphere import wind_to_ned
from harness.dynamics.wind import WindSpec
from harness.types import Setpoint


def test_velocity_hold_rejects_3mps_wind_within_3s(make_flight):
    # the wind acts from t = 0 on a vehicle at rest: drag pushes it off, the velocity loop recovers
    f = make_flight(alt_m=10.0, control_hz=240, wind=WindSpec(speed_mps=3.0, from_deg=90.0))
    t, err = [], []
    for _ in range(240 * 6):
        s = f.step(Setpoint.hold())
        t.append(s.t_s)
        err.append(math.hypot(s.vel_ned_mps[0], s.vel_ned_mps[1]))
    t, err = np.array(t), np.array(err)
    assert err.max() > 0.1  # the wind does act on the vehicle
    assert np.all(err[t >= 3.0] < 0.1)
    # holding against the wind takes a tilt into it (wind from the east: roll right)
    assert f.state.euler_rad[0] > 0.01


def test_wind_direction_is_meteorological():
    vn, ve = wind_to_ned(WindSpec(speed_mps=2.0, from_deg=270.0))
    assert abs(vn) < 1e-12 and abs(ve - 2.0) < 1e-12  # from the west blows towards the east


def test_one_minus_cos_gust(make_flight):
    w = WindSpec(speed_mps=0.0, from_deg=0.0, gust_mps=2.0, gust_start_s=0.5, gust_duration_s=2.0)
    f = make_flight(alt_m=10.0, control_hz=240, wind=w)
    fdm = f.vehicle.fdm
    t, gn = [], []
    for _ in range(240 * 3):
        s = f.step(Setpoint.hold())
        t.append(s.t_s)
        gn.append(frames.ft_to_m(fdm["atmosphere/total-wind-north-fps"]))
    t, gn = np.array(t), np.array(gn)
    expected = np.where((t >= 0.5) & (t <= 2.5), -2.0 * (1 - np.cos(2 * np.pi * (t - 0.5) / 2.0)) / 2, 0.0)
    assert np.abs(gn - expected).max() < 0.02  # blows towards the south, peak 2 m/s at mid-gust
    assert abs(gn.min() + 2.0) < 0.01


def test_turbulence_moves_the_vehicle_and_needs_mean_wind(make_flight):
    calm = make_flight(control_hz=20, wind=WindSpec(speed_mps=3.0, turbulence="none"))
    turb = make_flight(control_hz=20, wind=WindSpec(speed_mps=3.0, turbulence="moderate"))
    a, b = [], []
    for _ in range(20 * 10):
        a.append(calm.step(Setpoint.hold()).vel_ned_mps.copy())
        b.append(turb.step(Setpoint.hold()).vel_ned_mps.copy())
    late = slice(20 * 5, None)  # after the velocity loop has taken up the mean wind
    assert np.std(np.array(b)[late], axis=0).max() > 3 * np.std(np.array(a)[late], axis=0).max()
    with pytest.raises(ValueError, match="needs a mean wind"):
        WindSpec(speed_mps=0.0, turbulence="light")


def test_wind_falls_towards_the_ground_on_its_profile():
    from harness.dynamics.wind import profile_factor

    log = WindSpec(speed_mps=5.0)
    assert profile_factor(log, 10.0) == pytest.approx(1.0)
    assert profile_factor(log, 1.0) < 0.7 * profile_factor(log, 10.0)
    assert profile_factor(log, 0.2) < profile_factor(log, 1.0)
    power = WindSpec(speed_mps=5.0, profile="power")
    assert profile_factor(power, 1.0) == pytest.approx(0.1 ** (1.0 / 7.0))
    assert profile_factor(WindSpec(speed_mps=5.0, profile="uniform"), 0.5) == 1.0


def test_the_vehicle_feels_the_wind_of_its_height(make_flight):
    # JSBSim's mean wind is set each step to the wind at the vehicle's height:
    # at 1 m it is weaker than at 10 m, and descending lowers it
    def felt_mps(flight):
        flight.step(Setpoint.hold())
        return math.hypot(frames.ft_to_m(flight.vehicle.fdm["atmosphere/wind-north-fps"]),
                          frames.ft_to_m(flight.vehicle.fdm["atmosphere/wind-east-fps"]))

    wind = WindSpec(speed_mps=4.0, from_deg=90.0)
    high, low = felt_mps(make_flight(alt_m=10.0, wind=wind)), felt_mps(make_flight(alt_m=1.0, wind=wind))
    assert high == pytest.approx(4.0, abs=0.1)
    assert low < 0.7 * high
    uniform = felt_mps(make_flight(alt_m=1.0, wind=WindSpec(speed_mps=4.0, from_deg=90.0, profile="uniform")))
    assert uniform == pytest.approx(4.0, abs=0.01)
