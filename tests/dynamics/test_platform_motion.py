"""The pad's motion on its carrier (harness.dynamics.platform_motion): static, truck, ship."""

import math
import re

import numpy as np
import pytest
from scipy import integrate, signal

from harness.dynamics import platform_motion as pm
from harness.dynamics.platform_motion import make_platform_motion
from harness.errors import HarnessError


def truck(**kw):
    args = dict(pad_pos_ned_m=[5.0, -3.0, 0.0], pad_yaw_rad=0.2, surface_height_m=1.2)
    return make_platform_motion("truck", **{**args, **kw})


def ship(seed=1, **kw):
    args = dict(pad_pos_ned_m=[10.0, 20.0], pad_yaw_rad=0.0, surface_height_m=5.0,
                rng=np.random.default_rng(seed))
    return make_platform_motion("ship", **{**args, **kw})


def series(motion, row, col, duration_s, fs_hz):
    """One row/column of ShipMotion.motions sampled over [0, duration_s)."""
    return np.array([motion.motions(t)[row, col] for t in np.arange(0.0, duration_s, 1.0 / fs_hz)])


def fd_check(motion, times, h=1e-3):
    """Largest gaps between velocity, acceleration and Euler rates and central
    differences (step h, s) of position, velocity and Euler angles."""
    gaps = np.zeros(3)
    for t in times:
        p0, p1, p2 = motion.pose(t - h), motion.pose(t), motion.pose(t + h)
        gaps = np.maximum(gaps, [
            np.max(np.abs((p2.pos_ned_m - p0.pos_ned_m) / (2 * h) - p1.vel_ned_mps)),
            np.max(np.abs((p2.vel_ned_mps - p0.vel_ned_mps) / (2 * h) - p1.acc_ned_mps2)),
            np.max(np.abs((p2.euler_rad - p0.euler_rad) / (2 * h) - p1.rates_rps))])
    return gaps


# --- static ------------------------------------------------------------------
def test_static_pad_never_moves():
    m = make_platform_motion("static", pad_pos_ned_m=[3.0, 4.0, -99.0], pad_yaw_rad=0.5, surface_height_m=2.0)
    for t in (0.0, 7.3, 1e4):
        p = m.pose(t)
        assert p.t_s == t and m.kind == "static"
        np.testing.assert_array_equal(p.pos_ned_m, [3.0, 4.0, -2.0])  # the given down is ignored
        np.testing.assert_array_equal(p.euler_rad, [0.0, 0.0, 0.5])
        assert not p.vel_ned_mps.any() and not p.acc_ned_mps2.any() and not p.rates_rps.any()


# --- truck -------------------------------------------------------------------
def test_truck_straight_line_covers_speed_times_time():
    m = truck(speed_mps=10.0, heading_deg=30.0)
    p = m.pose(10.0)
    psi = math.radians(30.0)
    np.testing.assert_allclose(p.pos_ned_m, [5.0 + 100.0 * math.cos(psi), -3.0 + 100.0 * math.sin(psi), -1.2],
                               rtol=0, atol=1e-6)
    np.testing.assert_allclose(p.vel_ned_mps, [10.0 * math.cos(psi), 10.0 * math.sin(psi), 0.0], atol=1e-12)
    np.testing.assert_array_equal(p.acc_ned_mps2, np.zeros(3))
    assert p.euler_rad[2] == pytest.approx(0.2)


def test_truck_constant_turn_keeps_radius_and_closes_the_circle():
    v, rate_dps = 8.0, 10.0
    m = truck(speed_mps=v, heading_deg=45.0, turn_rate_dps=rate_dps)
    radius = v / math.radians(rate_dps)
    psi0 = math.radians(45.0)
    # a right (clockwise) turn: the centre is to the right of the heading
    centre = np.array([5.0, -3.0]) + radius * np.array([-math.sin(psi0), math.cos(psi0)])
    for t in np.linspace(0.0, 36.0, 37):
        p = m.pose(t)
        assert np.hypot(*(p.pos_ned_m[:2] - centre)) == pytest.approx(radius, abs=1e-6)
        assert np.linalg.norm(p.acc_ned_mps2) == pytest.approx(v**2 / radius, rel=1e-9)  # centripetal v r
    end = m.pose(360.0 / rate_dps)
    np.testing.assert_allclose(end.pos_ned_m, [5.0, -3.0, -1.2], atol=1e-6)
    assert end.euler_rad[2] == pytest.approx(0.2 + 2 * math.pi)
    assert end.rates_rps[2] == pytest.approx(math.radians(rate_dps))


def test_truck_speed_ramps_and_stops_at_the_cap_and_at_zero():
    m = truck(speed_mps=2.0, accel_mps2=1.5, max_speed_mps=12.0)
    assert np.linalg.norm(m.pose(4.0).vel_ned_mps) == pytest.approx(8.0)
    assert np.linalg.norm(m.pose(4.0).acc_ned_mps2) == pytest.approx(1.5)
    for t in (7.0, 20.0, 100.0):  # the cap is reached at 6.67 s
        assert np.linalg.norm(m.pose(t).vel_ned_mps) == pytest.approx(12.0)
        assert not m.pose(t).acc_ned_mps2.any()
    # distance: the ramp 2 -> 12 over 20/3 s, then 12 m/s
    t_cap = 10.0 / 1.5
    assert m.pose(20.0).pos_ned_m[0] - 5.0 == pytest.approx(7.0 * t_cap + 12.0 * (20.0 - t_cap), abs=1e-9)
    braking = truck(speed_mps=10.0, accel_mps2=-2.0)
    assert braking.pose(5.0).pos_ned_m[0] == pytest.approx(5.0 + 25.0, abs=1e-9)
    np.testing.assert_array_equal(braking.pose(9.0).pos_ned_m, braking.pose(50.0).pos_ned_m)
    assert not braking.pose(9.0).vel_ned_mps.any()


def test_truck_closed_form_matches_quadrature_over_120_s():
    v0, a, vmax, psi0, r = 1.0, 0.2, 14.0, 0.3, math.radians(-7.0)
    m = truck(speed_mps=v0, accel_mps2=a, max_speed_mps=vmax, heading_deg=math.degrees(psi0), turn_rate_dps=-7.0)
    speed = lambda s: min(v0 + a * s, vmax)
    for t in (0.37, 30.0, 65.0, 120.0):
        kinks = [65.0] if t > 65.0 else None
        n = integrate.quad(lambda s: speed(s) * math.cos(psi0 + r * s), 0, t, points=kinks, epsabs=1e-12, limit=200)[0]
        e = integrate.quad(lambda s: speed(s) * math.sin(psi0 + r * s), 0, t, points=kinks, epsabs=1e-12, limit=200)[0]
        np.testing.assert_allclose(m.pose(t).pos_ned_m[:2], [5.0 + n, -3.0 + e], rtol=0, atol=1e-6)
    # tiny turn rates go through the series branch: close to the straight line
    slow = truck(speed_mps=10.0, turn_rate_dps=1e-9)
    assert slow.pose(120.0).pos_ned_m[0] == pytest.approx(5.0 + 1200.0, abs=1e-6)


def test_truck_velocity_and_acceleration_are_the_derivatives():
    m = truck(speed_mps=3.0, accel_mps2=0.8, max_speed_mps=15.0, heading_deg=-60.0, turn_rate_dps=12.0)
    gaps = fd_check(m, [0.5, 4.0, 9.7, 20.0, 60.0])  # away from the cap at 15 s
    assert gaps[0] < 1e-4 and gaps[1] < 1e-4 and gaps[2] < 1e-9


# --- ship: the sea -----------------------------------------------------------
@pytest.mark.parametrize("sea", [dict(sea_state=3), dict(sea_state=5), dict(wave_height_m=2.0, wave_period_s=7.0)])
def test_realised_significant_wave_height_and_peak(sea):
    m = ship(**sea)
    eta = series(m, 0, 6, 1800.0, 2.0)
    hs = pm.sea_state_height_m(sea["sea_state"]) if "sea_state" in sea else sea["wave_height_m"]
    assert 4.0 * np.std(eta) == pytest.approx(hs, rel=0.10)
    f, psd = signal.welch(eta, fs=2.0, nperseg=512)
    assert f[np.argmax(psd)] == pytest.approx(1.0 / m.tp_s, rel=0.15)


def test_sea_state_tables_and_pierson_moskowitz_period():
    assert [pm.sea_state_height_m(s) for s in range(7)] == [0.0, 0.05, 0.3, 0.875, 1.875, 3.25, 5.0]
    # Hs = 0.21 U^2 / g, omega_p = 0.877 g / U: U = 10 m/s gives Hs 2.14 m, Tp 7.30 s
    hs = 0.21 * 100.0 / 9.80665
    assert pm.pm_peak_period_s(hs) == pytest.approx(2 * math.pi * 10.0 / (0.877 * 9.80665))
    assert ship(sea_state=4).tp_s == pytest.approx(pm.pm_peak_period_s(1.875))
    assert ship(wave_height_m=1.875).tp_s == pytest.approx(pm.pm_peak_period_s(1.875))


def test_heave_follows_long_waves_and_ignores_short_ones():
    long_ = ship(wave_height_m=2.0, wave_period_s=20.0)
    ratio = np.std(series(long_, 0, 2, 1200.0, 1.0)) / np.std(series(long_, 0, 6, 1200.0, 1.0))
    assert ratio == pytest.approx(1.0, abs=0.1)
    short = ship(wave_height_m=0.5, wave_period_s=2.0)
    ratio = np.std(series(short, 0, 2, 300.0, 5.0)) / np.std(series(short, 0, 6, 300.0, 5.0))
    assert ratio < 0.05


def test_encounter_frequency_with_forward_speed():
    # head seas at 10 m/s: omega_e = omega + omega^2 U / g moves the peak from 0.143 Hz towards 0.274 Hz
    m = ship(wave_height_m=2.0, wave_period_s=7.0, speed_mps=10.0, wave_heading_deg=180.0)
    f, psd = signal.welch(series(m, 0, 6, 1800.0, 4.0), fs=4.0, nperseg=1024)
    wp = 2 * math.pi / 7.0
    f_e = (wp + wp**2 * 10.0 / 9.80665) / (2 * math.pi)
    assert 1.5 / 7.0 < f[np.argmax(psd)] < 1.1 * f_e
    # following seas at 15 m/s: most components are overtaken (omega_e < 0); heave still
    # follows the elevation it sees (the conjugate written for |omega_e| in every row alike)
    m = ship(wave_height_m=1.0, wave_period_s=6.0, speed_mps=15.0, wave_heading_deg=0.0)
    q = np.array([m.motions(t)[0] for t in np.arange(0.0, 600.0, 0.5)])
    assert np.corrcoef(q[:, 2], q[:, 6])[0, 1] > 0.6


# --- ship: the pad -----------------------------------------------------------
def test_ship_velocity_acceleration_and_rates_are_the_derivatives():
    m = ship(sea_state=5, speed_mps=6.0, heading_deg=30.0, pad_yaw_rad=0.9, wave_heading_deg=150.0)
    gaps = fd_check(m, [0.0, 13.1, 77.7, 400.0])
    assert gaps[0] < 1e-4 and gaps[1] < 1e-3 and gaps[2] < 1e-5


def test_roll_and_pitch_grow_with_sea_state():
    rows = pm.response_table()
    for key in ("heave_m", "roll_deg", "pitch_deg", "pad_m"):
        assert all(a[key] < b[key] for a, b in zip(rows[:-1], rows[1:])), key
    roll, pitch = [], []
    for state in range(1, 6):
        m = ship(sea_state=state, seed=7)
        e = np.array([m.pose(t).euler_rad for t in np.arange(0.0, 600.0, 0.5)])
        roll.append(np.std(e[:, 0]))
        pitch.append(np.std(e[:, 1]))
    assert np.all(np.diff(roll) > 0) and np.all(np.diff(pitch) > 0)
    assert math.degrees(2 * pitch[-1]) > 1.0 and math.degrees(2 * roll[-1]) > 1.0  # sea state 5 moves the deck


def test_the_docstring_table_is_response_table():
    table = re.findall(r"^\s+(\d)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)$",
                       pm.__doc__, re.M)
    assert len(table) == 5
    for row, got in zip(pm.response_table(), table):
        want = [row["sea_state"], row["hs_m"], row["tp_s"], row["heave_m"], row["roll_deg"], row["pitch_deg"],
                row["pad_m"]]
        np.testing.assert_allclose([float(x) for x in got], want, atol=0.006)


@pytest.mark.parametrize("sea", [dict(sea_state=0), dict(wave_height_m=0.0)])
def test_flat_sea_moves_the_pad_only_forward(sea):
    m = ship(speed_mps=5.0, heading_deg=90.0, pad_yaw_rad=0.4, rng=None, **sea)
    for t in (0.0, 3.3, 100.0):
        p = m.pose(t)
        np.testing.assert_allclose(p.pos_ned_m, [10.0, 20.0 + 5.0 * t, -5.0], atol=1e-9)
        np.testing.assert_allclose(p.vel_ned_mps, [0.0, 5.0, 0.0], atol=1e-12)
        np.testing.assert_allclose(p.euler_rad, [0.0, 0.0, 0.4], atol=1e-12)
        assert not p.acc_ned_mps2.any() and not p.rates_rps.any()
    assert m.wave_elevation_m(3.0) == 0.0 and m.heave_m(3.0) == 0.0


def test_pad_sits_aft_and_pitch_moves_it_vertically():
    m = ship(sea_state=4, speed_mps=0.0, heading_deg=0.0)
    z, q = [], []
    for t in np.arange(0.0, 300.0, 0.5):
        z.append(m.pose(t).pos_ned_m[2])
        q.append(m.motions(t)[0])
    z, q = np.array(z), np.array(q)
    heave, roll, pitch = q[:, 2], q[:, 3], q[:, 4]
    # the pad point (-15, 0, -5) in the deck's axes: z = -heave + 15 sin(pitch) - 5 cos(pitch) cos(roll)
    np.testing.assert_allclose(z, -heave + 15.0 * np.sin(pitch) - 5.0 * np.cos(pitch) * np.cos(roll), atol=1e-9)
    # bow up lowers the pad: pitch makes the pad move more than the ship heaves
    assert np.std(z) > 1.3 * np.std(heave)


def test_same_seed_same_poses_other_seed_other_poses():
    a, b, c = ship(sea_state=4, seed=11), ship(sea_state=4, seed=11), ship(sea_state=4, seed=12)
    for t in (0.0, 1.25, 33.0):
        pa, pb, pc = a.pose(t), b.pose(t), c.pose(t)
        for f in ("pos_ned_m", "vel_ned_mps", "acc_ned_mps2", "euler_rad", "rates_rps"):
            np.testing.assert_array_equal(getattr(pa, f), getattr(pb, f))
        assert not np.array_equal(pa.pos_ned_m, pc.pos_ned_m)


# --- bad values --------------------------------------------------------------
BASE = dict(pad_pos_ned_m=[0.0, 0.0], pad_yaw_rad=0.0, surface_height_m=1.0)


@pytest.mark.parametrize("kind, kw, name", [
    ("truck", dict(speed_mps=16.0), "speed_mps"),  # above the default cap of 15
    ("truck", dict(speed_mps=-1.0), "speed_mps"),
    ("truck", dict(max_speed_mps=31.0), "max_speed_mps"),
    ("truck", dict(turn_rate_dps=-25.0), "turn_rate_dps"),
    ("truck", dict(accel_mps2=float("nan")), "accel_mps2"),
    ("truck", dict(heading_deg=float("inf")), "heading_deg"),
    ("truck", dict(sea_state=3), "sea_state"),
    ("static", dict(speed_mps=2.0), "speed_mps"),
    ("ship", dict(sea_state=7), "sea_state"),
    ("ship", dict(sea_state=2.5), "sea_state"),
    ("ship", dict(sea_state=3, wave_height_m=1.0), "sea_state"),
    ("ship", dict(wave_height_m=15.0, wave_period_s=8.0), "wave_height_m"),
    ("ship", dict(wave_height_m=1.0, wave_period_s=1.0), "wave_period_s"),
    ("ship", dict(wave_height_m=1.0, wave_period_s=25.0), "wave_period_s"),
    ("ship", dict(sea_state=3, speed_mps=16.0), "speed_mps"),
    ("ship", dict(sea_state=3, turn_rate_dps=3.0), "turn_rate_dps"),
    ("ship", dict(sea_state=3, rng=None), "rng"),
    ("ship", dict(), "sea_state"),
    ("static", dict(surface_height_m=-1.0), "surface_height_m"),
    ("boat", dict(), "kind"),
])
def test_bad_values_raise_naming_the_parameter(kind, kw, name):
    args = {**BASE, "rng": np.random.default_rng(0), **kw}
    with pytest.raises(HarnessError, match=re.escape(name)) as err:
        make_platform_motion(kind, **args)
    if name in kw and isinstance(kw[name], float) and math.isfinite(kw[name]):
        assert repr(kw[name]) in str(err.value)  # the value is named too
    if "range" in str(err.value):
        assert "allowed" in str(err.value)


def test_bad_time_raises():
    with pytest.raises(HarnessError, match="t_s"):
        truck(speed_mps=1.0).pose(float("nan"))
