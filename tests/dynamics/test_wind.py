"""Steady wind, 1-cos gust and turbulence acting on the vehicle."""

import math

import numpy as np
import pytest

from harness import frames
from harness.dynamics.atmosphere import wind_to_ned
from harness.dynamics.wind import WindSpec
from harness.errors import HarnessError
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
