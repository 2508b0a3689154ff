"""The vehicle adapter's public stepping API: start-up, run_one and the contact code (real JSBSim)."""

import math

import pytest

from harness import frames
from harness.dynamics.vehicle import N_SKIDS, JSBSimVehicle, crash_contact, skid_contact, skids_touching
from harness.errors import HarnessError


def test_contact_code_decoding():
    # skid feet touching + 10 x crash points touching (aircraft/f450/Systems, ap/contact-code)
    assert (skid_contact(0.0), skids_touching(0.0), crash_contact(0.0)) == (False, 0, False)
    assert (skid_contact(3.0), skids_touching(3.0), crash_contact(3.0)) == (True, 3, False)
    assert (skid_contact(12.0), skids_touching(12.0), crash_contact(12.0)) == (True, 2, True)
    assert (skid_contact(10.0), skids_touching(10.0), crash_contact(10.0)) == (False, 0, True)


def test_start_up_trims_to_hover_and_steps_in_the_air():
    v = JSBSimVehicle("f450", 240.0, (1.0, -2.0, -5.0), init_yaw_rad=0.5, init_vel_ned_mps=(0.5, 0.0, 0.0))
    try:
        assert v.dt_s == pytest.approx(1 / 240)
        n, e, d = v.pos_ned_m()
        assert (n, e, d) == pytest.approx((1.0, -2.0, -5.0), abs=1e-6)
        assert v.vel_ned_mps() == pytest.approx((0.5, 0.0, 0.0), abs=1e-9)
        assert v.euler_rad()[2] == pytest.approx(0.5)
        # trimmed: four motors at the command that carries the weight
        thrust_n = 4 * v.hover_cmd * v.motor_max_thrust_n
        assert thrust_n == pytest.approx(v.mass_kg * frames.G_MPS2, rel=0.02)
        codes = [v.run_one() for _ in range(24)]
        assert codes == [0.0] * 24 and v.contact_code() == 0.0
        assert v.t_s == pytest.approx(24 / 240)
        assert not v.state().on_ground
    finally:
        v.close()


def test_resting_on_its_skids_reports_every_skid():
    probe = JSBSimVehicle("f450", 240.0, (0.0, 0.0, -1.0))
    rest_m = probe.cg_height_on_ground_m()
    probe.close()
    v = JSBSimVehicle("f450", 240.0, (0.0, 0.0, -rest_m))
    try:
        v.set_armed(False)
        for _ in range(240):
            code = v.run_one()
        assert skids_touching(code) == N_SKIDS and not crash_contact(code)
        assert v.state().on_ground
        assert -v.pos_ned_m()[2] == pytest.approx(rest_m, abs=0.01)
    finally:
        v.close()


@pytest.mark.parametrize("kw", [dict(init_pos_ned_m=(0.0, 0.0, math.nan)), dict(init_yaw_rad=math.inf),
                                dict(init_vel_ned_mps=(0.0, math.nan, 0.0))])
def test_start_must_be_finite(kw):
    args = dict(aircraft="f450", physics_hz=240.0, init_pos_ned_m=(0.0, 0.0, -5.0)) | kw
    with pytest.raises(HarnessError, match="must be finite"):
        JSBSimVehicle(**args)

