"""Hover in calm air: position hold and thrust against weight."""

import numpy as np

from harness import frames
from harness.types import FlightPhase, Setpoint


def test_hover_10m_10s_drifts_under_5cm(make_flight):
    f = make_flight(alt_m=10.0, control_hz=20)
    start = f.state.pos_ned_m.copy()
    worst = 0.0
    for _ in range(200):  # 10 s at 20 Hz
        s = f.step(Setpoint.hold())
        worst = max(worst, float(np.linalg.norm(s.pos_ned_m - start)))
    assert f.t_s == 10.0
    assert worst < 0.05
    assert f.status.phase == FlightPhase.FLYING


def test_hover_motor_command_matches_weight(make_flight):
    f = make_flight(alt_m=10.0, control_hz=20)
    for _ in range(100):
        f.step(Setpoint.hold())
    v = f.vehicle
    cmds = v.motor_commands()
    ge = v.fdm["fcs/ground-effect"]
    thrust_from_cmds_n = sum(cmds) * v.motor_max_thrust_n * ge
    weight_n = frames.slug_to_kg(v.fdm["inertia/mass-slugs"]) * frames.G_MPS2
    assert abs(thrust_from_cmds_n - weight_n) / weight_n < 0.01
    # and the same figure from the forces JSBSim actually applied (external reactions, body z, lbf)
    applied_n = -frames.lbf_to_n(v.fdm["forces/fbz-external-lbs"])
    assert abs(applied_n - weight_n) / weight_n < 0.01
    # the F450 class: thrust-to-weight about 2, so the hover command is about one half
    assert 0.45 < np.mean(cmds) < 0.55
    assert abs(v.mass_kg - 1.5) < 1e-6


def test_ground_effect_raises_thrust_near_ground(make_flight):
    high = make_flight(alt_m=10.0)
    low = make_flight(alt_m=0.25)
    assert abs(high.vehicle.fdm["fcs/ground-effect"] - 1.0) < 1e-3
    # Cheeseman-Bennett at the rotor height (CG + 0.03 m), rotor radius 0.127 m
    z_m = 0.25 + 0.03
    expected = 1.0 / (1.0 - (0.127 / (4.0 * z_m)) ** 2)
    assert abs(low.vehicle.fdm["fcs/ground-effect"] - expected) < 1e-4
    assert expected > 1.01
    # a vehicle that starts low hovers with less command than one high up
    assert low.vehicle.hover_cmd < high.vehicle.hover_cmd
