"""The motion of a landing pad on its carrier: fixed ground, a truck bed, a ship's helideck.

Frames and units: SI throughout; world NED (north, east, down; origin at the
site centre on the ground or on the mean sea level, so a height h is z = -h);
Euler angles roll, pitch, yaw with R_WB = Rz(yaw) Ry(pitch) Rx(roll)
(``harness.frames.R_WB_from_euler``). A pose is the pad's: its centre on the
carrier's surface (the top of the bed or the deck) and the attitude of that
surface with the pad's own yaw, so ``R_WB_from_euler(*pose.euler_rad)`` maps
the pad's axes (x along the pad, z down into the surface) to the world.

Kinds (``make_platform_motion``):

- ``static``: a pad on the ground or a roof, never moving.
- ``truck``: a pad on a truck bed driving a path of linearly changing heading
  (a constant turn rate) at a speed that ramps linearly until it reaches the
  cap or zero. The position is the path integral in closed form.
- ``ship``: a pad on the helideck of a generic 40 m patrol vessel
  (``PATROL_VESSEL``) under way in a JONSWAP sea, its six-degree-of-freedom
  motion the sum of linear responses to N wave components.

Sea states (WMO code table 3700, significant wave height bands; the harness
takes each band's middle): 0 calm (glassy) 0 m; 1 calm (rippled) 0-0.1 m;
2 smooth 0.1-0.5 m; 3 slight 0.5-1.25 m; 4 moderate 1.25-2.5 m; 5 rough
2.5-4 m; 6 very rough 4-6 m. Given only a sea state, the peak period comes
from the Pierson-Moskowitz fully developed sea (Pierson & Moskowitz 1964):
Hs = 0.21 U^2 / g and omega_p = 0.877 g / U for the wind speed U at 19.5 m,
so Tp = 2 pi U / (0.877 g) with U = sqrt(g Hs / 0.21), about 5.0 sqrt(Hs) s.

The vessel's significant amplitudes (twice the standard deviation: half of
the significant double amplitude) at zero speed in head seas (wave heading
180 deg, cos^2 spreading), from ``response_table()``; "pad" is the vertical
motion of the pad point 15 m aft (heave less 15 m times pitch):

    sea state   Hs m    Tp s   heave m   roll deg   pitch deg   pad m
            1  0.050    1.12     0.000       0.00        0.00   0.000
            2  0.300    2.73     0.006       0.02        0.04   0.011
            3  0.875    4.67     0.101       0.60        1.11   0.290
            4  1.875    6.84     0.549       4.96        3.25   0.941
            5  3.250    9.00     1.283       6.35        4.59   1.667

(tests/dynamics/test_platform_motion.py checks the table against the function.)
"""

from __future__ import annotations

import cmath
import math
from dataclasses import dataclass

import numpy as np

from harness.errors import HarnessError
from harness.frames import G_MPS2, R_WB_from_euler, euler_from_R_WB, rot_z, wrap_pi

KINDS = ("static", "truck", "ship")

# --- limits (the brief's ranges; HarnessError outside them) -----------------
TRUCK_SPEED_LIMIT_MPS = 30.0  # chosen here: a truck on a closed test road, 108 km/h
TRUCK_TURN_RATE_LIMIT_DPS = 20.0  # chosen here: a tight turn at walking speed
SHIP_SPEED_LIMIT_MPS = 15.0  # chosen here: 29 kn, a patrol vessel's top speed
WAVE_HEIGHT_LIMIT_M = 14.0  # the top of WMO 3700's "very high" band (code 8)
WAVE_PERIOD_RANGE_S = (2.0, 20.0)  # chosen here: ripples below, long swell above
SURFACE_HEIGHT_RANGE_M = (0.0, 100.0)  # chosen here: a roof or a frigate's hangar deck at most
SEA_STATE_MAX = 6

#: WMO code table 3700: significant wave height bands (m) of the sea state codes used here.
WMO_3700_BANDS_M = {0: (0.0, 0.0), 1: (0.0, 0.1), 2: (0.1, 0.5), 3: (0.5, 1.25),
                    4: (1.25, 2.5), 5: (2.5, 4.0), 6: (4.0, 6.0)}

# --- the sea's realisation ----------------------------------------------------
JONSWAP_GAMMA = 3.3  # DNV-RP-C205's standard peak enhancement (sigma 0.07 / 0.09 below / above the peak)
# chosen here: 200 equal-frequency bins keep a sum under ~10 us and the record
# free of visible repetition (with the jitter below) over an hour
N_WAVE_COMPONENTS = 200
# chosen here: below 0.5 omega_p JONSWAP holds < 1e-8 of the energy, above
# 4 omega_p < 0.5 % (the realisation is rescaled to carry Hs exactly)
OMEGA_BAND_FACTORS = (0.5, 4.0)
# chosen here: each bin's frequency moves by up to +-0.2 bin widths (a golden-ratio
# sequence: deterministic, no shared period), so the record does not repeat after 2 pi / d_omega
FREQ_JITTER_BINS = 0.2
_GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0
# chosen here: short-crested seas, cos^n spreading about the mean heading with
# n = 2, the widest of DNV-RP-C205's n = 2..4 for wind sea (without spreading
# a ship in head seas would not roll at all)
SPREADING_EXPONENT = 2


@dataclass(frozen=True)
class Vessel:
    """A generic vessel for linear seakeeping, its modes decoupled (Fossen,
    "Handbook of Marine Craft Hydrodynamics and Motion Control", 2011, ch. 5:
    each of heave, roll and pitch a mass-damper-spring m x'' + d x' + k x = k x_eq).

    The wave excitation of each mode is the Froude-Krylov (hydrostatic) one of
    a rectangular waterplane length_m x beam_m at draft_m: heave follows the
    surface averaged over the waterplane, pitch and roll the surface's slope
    (k a) fitted over the length and the beam, all attenuated by exp(-k draft).
    Waves long compared with the ship give a heave RAO of 1 and a deck that
    follows the slope; short ones average out. Surge and sway follow the water's
    orbital displacement and yaw its gradient along the length (no restoring
    force: a free body of the water's density moves with the water, G. I.
    Taylor's argument); the autopilot and the hull's lateral resistance would
    make them smaller, so these are upper bounds.
    """

    length_m: float = 40.0  # chosen here: a 40 m patrol vessel (8 m beam, as carrier.py's hull)
    beam_m: float = 8.0
    draft_m: float = 2.0  # chosen here: typical of a 40 m planing-displacement hull
    # chosen here: heave omega^2 = g C_wp / ((1 + a33) C_b T) with waterplane coefficient
    # C_wp 0.75, block coefficient C_b 0.45, T 2 m and added mass a33 = the ship's: T = 3.1 s
    heave_period_s: float = 3.1
    heave_damping: float = 0.3  # chosen here: heave is strongly damped by wave radiation (0.2-0.5)
    # chosen here: T = 2 pi k_xx / sqrt(g GM) with k_xx = 0.4 B = 3.2 m and GM 0.85 m: 6.96 s
    roll_period_s: float = 7.0
    roll_damping: float = 0.1  # chosen here: bilge keels, no active fins (0.05-0.1 is usual)
    # chosen here: pitch omega^2 = g (16/12) C_IL / ((1 + a55) C_b T) with C_IL 0.6 and
    # added inertia a55 = 1..2.5 times the ship's gives 3.0-3.7 s; 4 s with a deeper hull aft
    pitch_period_s: float = 4.0
    pitch_damping: float = 0.3  # chosen here: like heave, strongly radiation-damped
    pad_aft_m: float = 15.0  # chosen here: the helideck 15 m aft of the centre of motion, on the centreline


PATROL_VESSEL = Vessel()


@dataclass(frozen=True)
class PlatformPose:
    """The pad's pose at one time: the pad centre on the carrier's surface (its top), world NED.

    t_s: time, s. pos_ned_m, vel_ned_mps, acc_ned_mps2: the pad centre's
    position (m), velocity (m/s) and acceleration (m/s^2), world NED.
    euler_rad: roll, pitch, yaw of the pad's frame on the surface (R_WB
    convention), rad; yaw is continuous (not wrapped). rates_rps: the time
    derivatives of those three angles, rad/s (Euler rates, not body rates).
    """

    t_s: float
    pos_ned_m: np.ndarray
    vel_ned_mps: np.ndarray
    acc_ned_mps2: np.ndarray
    euler_rad: np.ndarray
    rates_rps: np.ndarray


class PlatformMotion:
    """The pad's motion: ``pose(t_s)`` for any finite time t_s (s, from the episode's start)."""

    kind: str = ""

    def pose(self, t_s: float) -> PlatformPose:
        raise NotImplementedError


def _check_time(t_s) -> float:
    t = float(t_s)
    if not math.isfinite(t):
        raise HarnessError(f"platform pose time t_s = {t_s!r} is not finite")
    return t


# ---------------------------------------------------------------------------
# static
# ---------------------------------------------------------------------------
class StaticMotion(PlatformMotion):
    """A pad that never moves: centre (n0, e0, -surface_height_m), level, yawed pad_yaw_rad."""

    kind = "static"

    def __init__(self, pos_ned_m: np.ndarray, pad_yaw_rad: float):
        self._pos = np.array(pos_ned_m, float)
        self._yaw = float(pad_yaw_rad)

    def pose(self, t_s: float) -> PlatformPose:
        t = _check_time(t_s)
        return PlatformPose(t, self._pos.copy(), np.zeros(3), np.zeros(3),
                            np.array([0.0, 0.0, self._yaw]), np.zeros(3))


# ---------------------------------------------------------------------------
# truck
# ---------------------------------------------------------------------------
def _phase_moments(x: float) -> tuple[complex, complex]:
    """I0 = int_0^1 exp(i x s) ds and I1 = int_0^1 s exp(i x s) ds, accurate to
    round-off for every x (a power series where the closed form cancels)."""
    if abs(x) < 1.0:
        i0 = i1 = 0j
        term = 1.0 + 0j  # (i x)^k / k!
        for k in range(24):  # |x|^24 / 24! < 2e-24
            i0 += term / (k + 1)
            i1 += term / (k + 2)
            term *= 1j * x / (k + 1)
        return i0, i1
    e = cmath.exp(1j * x)
    i0 = (e - 1.0) / (1j * x)
    return i0, (e - i0) / (1j * x)


class TruckMotion(PlatformMotion):
    """A pad on a truck bed driving a path of constant turn rate.

    Heading psi(t) = psi0 + r t (rad, clockwise from north), along-path speed
    v(t) = clip(v0 + a t, 0, v_max) (m/s), position the exact integral of
    v(t) (cos psi, sin psi) dt from (n0, e0): on each piece where v is linear
    the integral of (alpha + a u) exp(i (psi + r u)) du is closed-form
    (``_phase_moments``). The bed stays level (roll = pitch = 0); the pad's yaw
    turns with the truck: pad_yaw_rad + r t.
    """

    kind = "truck"

    def __init__(self, pos_ned_m, pad_yaw_rad, speed_mps, heading_rad, turn_rate_rps, accel_mps2, max_speed_mps):
        self._p0 = np.array(pos_ned_m, float)
        self._pad_yaw = float(pad_yaw_rad)
        self._v0, self._psi0, self._r = float(speed_mps), float(heading_rad), float(turn_rate_rps)
        self._a, self._vmax = float(accel_mps2), float(max_speed_mps)
        # the times at which the speed reaches zero or the cap (where v(t) has its kinks)
        self._kinks = sorted((-self._v0 / self._a, (self._vmax - self._v0) / self._a)) if self._a else []

    def speed_mps(self, t_s: float) -> float:
        """Along-path speed at t_s, m/s."""
        return min(max(self._v0 + self._a * t_s, 0.0), self._vmax)

    def _slope(self, t_s: float) -> float:
        """dv/dt at t_s, m/s^2: the acceleration while the speed is strictly between 0 and the cap."""
        return self._a if 0.0 < self._v0 + self._a * t_s < self._vmax else 0.0

    def _displacement(self, t: float) -> complex:
        """int_0^t v(s) exp(i psi(s)) ds, m, as north + i east."""
        inner = [k for k in self._kinks if min(0.0, t) < k < max(0.0, t)]
        knots = [0.0, *(inner if t >= 0.0 else inner[::-1]), t]
        z = 0j
        for u0, u1 in zip(knots[:-1], knots[1:]):
            du = u1 - u0
            i0, i1 = _phase_moments(self._r * du)
            slope = self._slope(0.5 * (u0 + u1))
            z += cmath.exp(1j * (self._psi0 + self._r * u0)) * du * (self.speed_mps(u0) * i0 + slope * du * i1)
        return z

    def pose(self, t_s: float) -> PlatformPose:
        t = _check_time(t_s)
        z = self._displacement(t)
        psi = self._psi0 + self._r * t
        c, s = math.cos(psi), math.sin(psi)
        v, dv = self.speed_mps(t), self._slope(t)
        pos = np.array([self._p0[0] + z.real, self._p0[1] + z.imag, self._p0[2]])
        vel = np.array([v * c, v * s, 0.0])
        # along-path acceleration plus the centripetal v r across the path
        acc = np.array([dv * c - v * self._r * s, dv * s + v * self._r * c, 0.0])
        return PlatformPose(t, pos, vel, acc, np.array([0.0, 0.0, self._pad_yaw + self._r * t]),
                            np.array([0.0, 0.0, self._r]))


# ---------------------------------------------------------------------------
# ship: the sea
# ---------------------------------------------------------------------------
def sea_state_height_m(sea_state: int) -> float:
    """Significant wave height of a WMO code 3700 sea state: its band's middle, m."""
    lo, hi = WMO_3700_BANDS_M[sea_state]
    return 0.5 * (lo + hi)


def pm_peak_period_s(hs_m: float) -> float:
    """Peak period (s) of the Pierson-Moskowitz (1964) fully developed sea of
    significant height hs_m (m): U = sqrt(g Hs / 0.21), omega_p = 0.877 g / U."""
    wind_mps = math.sqrt(G_MPS2 * hs_m / 0.21)
    return 2.0 * math.pi * wind_mps / (0.877 * G_MPS2)


def jonswap_spectrum(omega_rps: np.ndarray, hs_m: float, tp_s: float) -> np.ndarray:
    """JONSWAP wave spectrum S(omega), m^2 s / rad, at omega_rps (rad/s): gamma 3.3,
    sigma 0.07 / 0.09 (DNV-RP-C205 3.5.5), from the waveresponse package (its
    ``JONSWAP``: the Pierson-Moskowitz form times gamma^b, normalised by 1 - 0.287 ln gamma)."""
    import waveresponse  # imported here: it pulls in pandas and scipy.integrate (~1 s)

    return waveresponse.JONSWAP(np.asarray(omega_rps, float))(hs_m, tp_s, gamma=JONSWAP_GAMMA)[1]


def _component_frequencies(tp_s: float, n: int) -> tuple[np.ndarray, float]:
    """n equal-width bins over OMEGA_BAND_FACTORS x omega_p, each frequency
    jittered deterministically inside its bin; returns (omega_rps, d_omega_rps)."""
    omega_p = 2.0 * math.pi / tp_s
    lo, hi = OMEGA_BAND_FACTORS[0] * omega_p, OMEGA_BAND_FACTORS[1] * omega_p
    d_omega = (hi - lo) / n
    i = np.arange(n)
    jitter = (np.mod((i + 1) * _GOLDEN, 1.0) - 0.5) * 2.0 * FREQ_JITTER_BINS
    return lo + (i + 0.5 + jitter) * d_omega, d_omega


def _component_amplitudes_m(omega_rps: np.ndarray, d_omega: float, hs_m: float, tp_s: float) -> np.ndarray:
    """a_i = sqrt(2 S(omega_i) d_omega), rescaled so that sum a_i^2 / 2 = Hs^2 / 16
    exactly (the band's truncation and JONSWAP's approximate normaliser lose ~1 %)."""
    a = np.sqrt(2.0 * jonswap_spectrum(omega_rps, hs_m, tp_s) * d_omega)
    return a * math.sqrt(hs_m**2 / 16.0 / (0.5 * np.sum(a**2)))


def _spreading_angles_rad(u: np.ndarray) -> np.ndarray:
    """Directions (rad, about the mean) with density ~ cos^n on [-pi/2, pi/2]
    at the quantiles u (uniform 0..1): the inverse of its CDF, tabulated."""
    grid = np.linspace(-0.5 * math.pi, 0.5 * math.pi, 4001)
    cdf = np.cumsum(np.cos(grid) ** SPREADING_EXPONENT)
    cdf = (cdf - cdf[0]) / (cdf[-1] - cdf[0])
    return np.interp(u, cdf, grid)


def _resonator(omega_e: np.ndarray, period_s: float, damping: float) -> np.ndarray:
    """Second-order response w_n^2 / (w_n^2 - w^2 + 2 i zeta w_n w) at omega_e (rad/s, >= 0)."""
    wn = 2.0 * math.pi / period_s
    return wn**2 / (wn**2 - omega_e**2 + 2j * damping * wn * omega_e)


def _slope_fit(x: np.ndarray) -> np.ndarray:
    """3 (sin X - X cos X) / X^3: the least-squares slope of sin(2 X s) over s in
    [-1/2, 1/2], relative to its slope at the centre (1 for long waves)."""
    x = np.asarray(x, float)
    small = np.abs(x) < 1e-3
    xs = np.where(small, 1.0, x)
    return np.where(small, 1.0 - x**2 / 10.0, 3.0 * (np.sin(xs) - xs * np.cos(xs)) / xs**3)


def _excitation(k: np.ndarray, beta_rad: np.ndarray, vessel: Vessel) -> np.ndarray:
    """Equilibrium motions (6, N) per unit complex wave amplitude at the ship's centre:
    surge (m, forward), sway (m, starboard), heave (m, up), roll (rad, starboard down),
    pitch (rad, bow up), yaw (rad, bow to starboard). beta_rad: the direction each
    component travels to, relative to the bow (pi: head seas)."""
    kx, ky = k * np.cos(beta_rad), k * np.sin(beta_rad)
    xl, xb = 0.5 * kx * vessel.length_m, 0.5 * ky * vessel.beam_m
    mean_l, mean_b = np.sinc(xl / math.pi), np.sinc(xb / math.pi)  # averages over length, beam
    smith = np.exp(-k * vessel.draft_m)  # Froude-Krylov pressure at the keel
    heave = mean_l * mean_b * smith
    surge = -1j * np.cos(beta_rad) * heave  # horizontal orbital displacement: -i eta along the travel
    sway = -1j * np.sin(beta_rad) * heave
    pitch = -1j * kx * _slope_fit(xl) * mean_b * smith  # the slope d eta / dx fitted over the length
    roll = 1j * ky * _slope_fit(xb) * mean_l * smith  # starboard down where the surface falls to starboard
    yaw = -kx * np.sin(beta_rad) * _slope_fit(xl) * mean_b * smith  # d(sway)/dx fitted over the length
    return np.array([surge, sway, heave, roll, pitch, yaw])


def _mode_coefficients(omega, amp, beta_rad, speed_mps, vessel):
    """(|omega_e| (N,), C (7, N)): mode m's motion is Re sum_i C[m, i] exp(i |omega_e,i| t);
    rows surge, sway, heave, roll, pitch, yaw (as ``_excitation``), then the surface
    elevation at the ship's centre (m, up). amp: complex wave amplitudes a_i exp(i phi_i), m.

    Encounter frequency (deep water): omega_e = omega - omega^2 U cos(beta) / g. A
    component overtaking the ship from astern has omega_e < 0; Re X exp(i omega_e t)
    = Re conj(X) exp(i |omega_e| t), so it is written with |omega_e| and the
    conjugate excitation, and the resonators see |omega_e| (exact, not a guard)."""
    k = omega**2 / G_MPS2
    omega_e = omega - k * speed_mps * np.cos(beta_rad)
    x = np.vstack([_excitation(k, beta_rad, vessel) * amp, amp[None, :]])
    x = np.where(omega_e < 0.0, np.conj(x), x)
    w = np.abs(omega_e)
    gains = np.ones((7, omega.size), complex)
    gains[2] = _resonator(w, vessel.heave_period_s, vessel.heave_damping)
    gains[3] = _resonator(w, vessel.roll_period_s, vessel.roll_damping)
    gains[4] = _resonator(w, vessel.pitch_period_s, vessel.pitch_damping)
    return w, x * gains


# ---------------------------------------------------------------------------
# ship: rigid-body kinematics
# ---------------------------------------------------------------------------
def _body_rates(euler, rates, accs) -> tuple[tuple, tuple]:
    """Body angular velocity (p, q, r) (rad/s, FRD) and its time derivative (rad/s^2)
    from ZYX Euler angles (rad), their rates and accelerations: omega = E(roll, pitch)
    (roll', pitch', yaw') (Fossen 2011, eq. 2.41's inverse) and its derivative."""
    sf, cf = math.sin(euler[0]), math.cos(euler[0])
    st, ct = math.sin(euler[1]), math.cos(euler[1])
    df, dt, dp = rates
    af, at, ap = accs
    p = df - dp * st
    q = dt * cf + dp * ct * sf
    r = -dt * sf + dp * ct * cf
    dp_ = af - ap * st - dp * dt * ct
    dq = at * cf - dt * df * sf + ap * ct * sf - dp * dt * st * sf + dp * df * ct * cf
    dr = -at * sf - dt * df * cf + ap * ct * cf - dp * dt * st * cf - dp * df * ct * sf
    return (p, q, r), (dp_, dq, dr)


def _cross(a, b) -> tuple[float, float, float]:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _euler_rates(euler, omega) -> np.ndarray:
    """Euler angle rates (rad/s) of a frame at ``euler`` (rad) turning at body rates
    ``omega`` (rad/s): the ZYX kinematics, singular only at pitch = +-90 deg."""
    sf, cf = math.sin(euler[0]), math.cos(euler[0])
    ct, tt = math.cos(euler[1]), math.tan(euler[1])
    p, q, r = omega
    return np.array([p + (q * sf + r * cf) * tt, q * cf - r * sf, (q * sf + r * cf) / ct])


class ShipMotion(PlatformMotion):
    """A pad on the helideck of ``vessel`` under way at speed_mps along heading_rad
    in a sea of significant height hs_m and peak period tp_s (JONSWAP, gamma 3.3),
    the waves travelling towards wave_heading_rad relative to the bow (pi: head seas).

    The ship's centre of motion (on the mean sea level) moves as c(t) = c0 +
    U t (cos psi0, sin psi0, 0) + Rz(psi0) (surge, sway, -heave); its attitude is
    (roll, pitch, psi0 + yaw). The pad centre is c(t) + R(t) r_pad with r_pad =
    (-pad_aft_m, 0, -surface_height_m) in the ship's body axes, so at t = 0 on a
    flat sea it is (n0, e0, -surface_height_m). Velocity and acceleration are
    exact derivatives of the harmonic sums and of the rigid-body kinematics. The pad's frame is the
    deck's turned by the fixed pad_yaw_rad - psi0, so its yaw is pad_yaw_rad +
    yaw oscillation when the pad is aligned with the ship.
    """

    kind = "ship"

    def __init__(self, pos_ned_m, pad_yaw_rad, speed_mps, heading_rad, hs_m, tp_s, wave_heading_rad,
                 rng: np.random.Generator | None, vessel: Vessel = PATROL_VESSEL, n_components=N_WAVE_COMPONENTS):
        self.vessel, self.hs_m, self.tp_s = vessel, float(hs_m), float(tp_s)
        self._speed, self._psi0, self._pad_yaw = float(speed_mps), float(heading_rad), float(pad_yaw_rad)
        self._r_pad = np.array([-vessel.pad_aft_m, 0.0, float(pos_ned_m[2])])  # body axes, m
        self._rz0 = rot_z(self._psi0)
        self._dir = np.array([math.cos(self._psi0), math.sin(self._psi0), 0.0])
        self._c0 = np.array([pos_ned_m[0], pos_ned_m[1], 0.0]) - np.dot(self._rz0, self._r_pad * [1, 1, 0])
        self._r_pad_yaw = rot_z(self._pad_yaw - self._psi0)
        self._coef = self._realise(wave_heading_rad, rng, n_components)

    def _realise(self, wave_heading_rad, rng, n):
        """Coefficients (21, N) of exp(i |omega_e| t) giving the 7 rows of
        ``_mode_coefficients`` and their first and second time derivatives."""
        if self.hs_m <= 0.0:
            return np.zeros((21, 0), complex), np.zeros(0)
        omega, d_omega = _component_frequencies(self.tp_s, n)
        amp = _component_amplitudes_m(omega, d_omega, self.hs_m, self.tp_s)
        phase = rng.uniform(0.0, 2.0 * math.pi, n)
        beta = wave_heading_rad + _spreading_angles_rad(rng.uniform(0.0, 1.0, n))
        w, c = _mode_coefficients(omega, amp * np.exp(1j * phase), beta, self._speed, self.vessel)
        return np.vstack([c, c * (1j * w), c * -(w**2)]), w

    def motions(self, t_s: float) -> np.ndarray:
        """(3, 7): rows the value, rate and acceleration of surge, sway (m), heave (m, up),
        roll, pitch, yaw (rad) and the surface elevation at the ship's centre (m, up)."""
        c, w = self._coef
        return np.dot(c, np.exp(1j * w * _check_time(t_s))).real.reshape(3, 7)

    def wave_elevation_m(self, t_s: float) -> float:
        """Sea surface elevation at the (moving) ship's centre of motion, m, up."""
        return float(self.motions(t_s)[0, 6])

    def heave_m(self, t_s: float) -> float:
        """Heave of the ship's centre of motion above the mean sea level, m, up."""
        return float(self.motions(t_s)[0, 2])

    def pose(self, t_s: float) -> PlatformPose:
        t = _check_time(t_s)
        q, dq, ddq = self.motions(t)
        lin = [np.dot(self._rz0, np.array([d[0], d[1], -d[2]])) for d in (q, dq, ddq)]
        euler = (q[3], q[4], self._psi0 + q[5])
        R = R_WB_from_euler(*euler)
        # the pad point r (body axes) of a rigid body: d/dt R r = R (w x r), d2/dt2 R r = R (w' x r + w x (w x r))
        w, dw = _body_rates(euler, dq[3:6], ddq[3:6])
        r = self._r_pad
        w_r = _cross(w, r)
        pos = self._c0 + self._speed * t * self._dir + lin[0] + np.dot(R, r)
        vel = self._speed * self._dir + lin[1] + np.dot(R, w_r)
        acc = lin[2] + np.dot(R, np.add(_cross(dw, r), _cross(w, w_r)))
        pad_euler = euler_from_R_WB(np.dot(R, self._r_pad_yaw))
        yaw_ref = self._pad_yaw + q[5]  # keep the yaw continuous about pad_yaw + the yaw oscillation
        pad_euler[2] = yaw_ref + wrap_pi(pad_euler[2] - yaw_ref)
        # the pad turns with the deck: its body rates are the deck's in the pad's axes
        rates = _euler_rates(pad_euler, np.dot(self._r_pad_yaw.T, w))
        return PlatformPose(t, pos, vel, acc, pad_euler, rates)


def response_table(speed_mps: float = 0.0, wave_heading_deg: float = 180.0, vessel: Vessel = PATROL_VESSEL,
                   sea_states=(1, 2, 3, 4, 5)) -> list[dict]:
    """The vessel's significant amplitudes (2 standard deviations) per sea state,
    the cos^n spreading integrated over 181 directions: rows of sea_state, hs_m,
    tp_s, heave_m, roll_deg, pitch_deg and pad_m (the pad point's vertical
    motion, heave - pad_aft_m pitch, linearised). Deterministic: no phases needed."""
    theta = np.linspace(-0.5 * math.pi, 0.5 * math.pi, 181)
    weight = np.cos(theta) ** SPREADING_EXPONENT
    weight /= weight.sum()
    rows = []
    for state in sea_states:
        hs = sea_state_height_m(state)
        tp = pm_peak_period_s(hs)
        omega, d_omega = _component_frequencies(tp, N_WAVE_COMPONENTS)
        amp = _component_amplitudes_m(omega, d_omega, hs, tp).astype(complex)
        var = np.zeros(4)
        for th, wt in zip(theta, weight):
            beta = np.full(omega.size, math.radians(wave_heading_deg) + th)
            c = _mode_coefficients(omega, amp, beta, speed_mps, vessel)[1]
            pad = c[2] - vessel.pad_aft_m * c[4]
            var += wt * 0.5 * np.sum(np.abs(np.vstack([c[2], c[3], c[4], pad])) ** 2, axis=1)
        sig = 2.0 * np.sqrt(var)
        rows.append({"sea_state": state, "hs_m": hs, "tp_s": tp, "heave_m": sig[0],
                     "roll_deg": math.degrees(sig[1]), "pitch_deg": math.degrees(sig[2]), "pad_m": sig[3]})
    return rows


# ---------------------------------------------------------------------------
# the factory and its checks
# ---------------------------------------------------------------------------
def _check_range(name: str, value, lo: float, hi: float) -> float:
    """value as a float, or a HarnessError naming the parameter, its value and the range."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise HarnessError(f"{name} = {value!r} is not a number (allowed: {lo} <= {name} <= {hi})") from None
    if not (math.isfinite(x) and lo <= x <= hi):
        raise HarnessError(f"{name} = {value!r} is out of range (allowed: {lo} <= {name} <= {hi})")
    return x


def _check_finite(name: str, value) -> float:
    return _check_range(name, value, -math.inf, math.inf)


def _check_unused(kind: str, **values) -> None:
    """Parameters another kind of carrier takes must be left at their defaults (0 / None)."""
    for name, value in values.items():
        if value is not None and value != 0.0:
            raise HarnessError(f"{name} = {value!r} does not apply to a {kind!r} platform (leave it unset)")


def _sea(sea_state, wave_height_m, wave_period_s) -> tuple[float, float]:
    """(Hs m, Tp s) from either a WMO 3700 sea state or an explicit Hs (with Tp, or
    the Pierson-Moskowitz Tp of that Hs). Hs = 0 is a flat sea (Tp then unused)."""
    if sea_state is not None and wave_height_m is not None:
        raise HarnessError(f"give sea_state or wave_height_m, not both (sea_state = {sea_state!r}, "
                           f"wave_height_m = {wave_height_m!r})")
    if sea_state is not None:
        if isinstance(sea_state, bool) or not isinstance(sea_state, (int, np.integer)) \
                or not 0 <= sea_state <= SEA_STATE_MAX:
            raise HarnessError(f"sea_state = {sea_state!r} is not a WMO 3700 code "
                               f"(allowed: integer 0..{SEA_STATE_MAX})")
        if wave_period_s is not None:
            raise HarnessError(f"wave_period_s = {wave_period_s!r} goes with wave_height_m, not with sea_state")
        hs = sea_state_height_m(int(sea_state))
        return hs, (pm_peak_period_s(hs) if hs > 0.0 else 0.0)
    if wave_height_m is None:
        if wave_period_s is not None:
            raise HarnessError(f"wave_period_s = {wave_period_s!r} needs wave_height_m")
        raise HarnessError("a 'ship' platform needs sea_state (WMO 3700 code 0..6) "
                           "or wave_height_m (with wave_period_s)")
    hs = _check_range("wave_height_m", wave_height_m, 0.0, WAVE_HEIGHT_LIMIT_M)
    if wave_period_s is None:
        return hs, (pm_peak_period_s(hs) if hs > 0.0 else 0.0)
    return hs, _check_range("wave_period_s", wave_period_s, *WAVE_PERIOD_RANGE_S)


def _make_truck(pos, pad_yaw, speed_mps, heading_rad, turn_rate_dps, accel_mps2, max_speed_mps) -> TruckMotion:
    vmax = _check_range("max_speed_mps", max_speed_mps, 0.0, TRUCK_SPEED_LIMIT_MPS)
    speed = _check_range("speed_mps", speed_mps, 0.0, vmax)
    turn = _check_range("turn_rate_dps", turn_rate_dps, -TRUCK_TURN_RATE_LIMIT_DPS, TRUCK_TURN_RATE_LIMIT_DPS)
    accel = _check_finite("accel_mps2", accel_mps2)
    return TruckMotion(pos, pad_yaw, speed, heading_rad, math.radians(turn), accel, vmax)


def make_platform_motion(kind: str, *, pad_pos_ned_m, pad_yaw_rad: float, surface_height_m: float,
                         speed_mps=0.0, heading_deg=0.0, turn_rate_dps=0.0, accel_mps2=0.0, max_speed_mps=15.0,
                         sea_state: int | None = None, wave_height_m: float | None = None,
                         wave_period_s: float | None = None, wave_heading_deg: float = 180.0,
                         rng: np.random.Generator | None = None) -> PlatformMotion:
    """The pad's motion on a carrier of ``kind`` ("static", "truck" or "ship").

    pad_pos_ned_m: the pad centre's north and east at t = 0, m (a down component is
    ignored); surface_height_m: the carrier's surface (the ground or roof, the
    truck's bed, the deck) above the ground or the mean sea level, m. pad_yaw_rad:
    the pad's yaw at t = 0, rad. heading_deg: the carrier's course, deg clockwise
    from north. Truck: speed_mps, accel_mps2, max_speed_mps, turn_rate_dps (deg/s,
    positive clockwise). Ship: speed_mps, sea_state or wave_height_m (with
    wave_period_s; without it the Pierson-Moskowitz Tp of that Hs),
    wave_heading_deg (the waves' travel relative to the bow, 180 = head seas)
    and rng, the only source of randomness (the waves' phases and directions).
    Bad values raise HarnessError naming the parameter, its value and its range.
    """
    if kind not in KINDS:
        raise HarnessError(f"kind = {kind!r} is not a platform motion (allowed: {', '.join(KINDS)})")
    p = np.asarray(pad_pos_ned_m, float).ravel()
    if p.size not in (2, 3) or not np.all(np.isfinite(p)):
        raise HarnessError(f"pad_pos_ned_m = {pad_pos_ned_m!r} is not a finite (north, east[, down]) position, m")
    height = _check_range("surface_height_m", surface_height_m, *SURFACE_HEIGHT_RANGE_M)
    pos = np.array([p[0], p[1], -height])
    pad_yaw = _check_finite("pad_yaw_rad", pad_yaw_rad)
    heading = math.radians(_check_finite("heading_deg", heading_deg))
    if kind != "ship":
        _check_unused(kind, sea_state=sea_state, wave_height_m=wave_height_m, wave_period_s=wave_period_s)
    if kind == "static":
        _check_unused(kind, speed_mps=speed_mps, turn_rate_dps=turn_rate_dps, accel_mps2=accel_mps2)
        return StaticMotion(pos, pad_yaw)
    if kind == "truck":
        return _make_truck(pos, pad_yaw, speed_mps, heading, turn_rate_dps, accel_mps2, max_speed_mps)
    _check_unused(kind, turn_rate_dps=turn_rate_dps, accel_mps2=accel_mps2)
    speed = _check_range("speed_mps", speed_mps, 0.0, SHIP_SPEED_LIMIT_MPS)
    hs, tp = _sea(sea_state, wave_height_m, wave_period_s)
    beta = math.radians(_check_finite("wave_heading_deg", wave_heading_deg))
    if hs > 0.0 and not isinstance(rng, np.random.Generator):
        raise HarnessError(f"rng = {rng!r}: a 'ship' platform in waves needs a numpy.random.Generator")
    return ShipMotion(pos, pad_yaw, speed, heading, hs, tp, beta, rng)
