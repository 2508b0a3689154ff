"""Quad-X mixer: roll/pitch keep priority when the collective saturates."""

import numpy as np

from harness.types import FlightPhase, Setpoint


def test_roll_pitch_priority_under_full_thrust(make_flight):
    f = make_flight(alt_m=10.0, control_hz=240)
    fdm = f.vehicle.fdm
    saturated = 0
    for _ in range(240 * 2):
        # climb far faster than the motors allow while pushing sideways: the collective saturates
        f.step(Setpoint(np.array([2.0, -3.0, -8.0]), yaw_rate_rps=0.8))
        if fdm["ap/u-thrust"] < 1.0:
            continue
        saturated += 1
        m = np.array([fdm[f"ap/motor-cmd[{i}]"] for i in range(4)])
        u_roll, u_pitch = fdm["ap/u-roll"], fdm["ap/u-pitch"]
        assert m.max() <= 1.0 + 1e-12 and m.min() >= -1e-12
        # motors 1 FR, 2 RL, 3 FL, 4 RR: the differentials are exactly the roll and pitch demands
        assert abs(((m[1] + m[2]) - (m[0] + m[3])) / 4.0 - u_roll) < 1e-9
        assert abs(((m[0] + m[2]) - (m[1] + m[3])) / 4.0 - u_pitch) < 1e-9
        # the collective gave way (shifted below 1) rather than roll or pitch
        assert fdm["ap/t-mix"] <= 1.0 - max(abs(u_roll), abs(u_pitch)) + 1e-9
    assert saturated > 100
    assert f.state.vel_ned_mps[2] < -3.0  # it does climb hard
    assert f.status.phase == FlightPhase.FLYING


def test_first_order_motor_lag(make_flight):
    f = make_flight(alt_m=10.0, control_hz=240)
    fdm = f.vehicle.fdm
    tau_s = fdm["ap/param/motor-tau-s"]
    hover = f.vehicle.motor_commands()[0]
    f.vehicle.set_armed(False)  # commands drop to 0: each motor decays with the lag
    n = round(tau_s * 240)  # 0.04 s = 9.6 steps -> 10 steps
    for _ in range(n):
        f.step(Setpoint.hold())
    expected = hover * (1.0 - (1.0 / 240) / tau_s) ** n  # forward-Euler first-order lag
    assert abs(f.vehicle.motor_commands()[0] - expected) < 1e-9
    assert 0.30 < f.vehicle.motor_commands()[0] / hover < 0.40  # about e^-1 after one time constant
