"""The vehicle's navigation: what its autopilot believes, not the truth.

A real landing stack never sees the simulator's state: it is given the
autopilot's estimate (PX4's EKF2, ArduPilot's EKF3), with a barometric height
that drifts, a GNSS-aided velocity and position that wander, and attitude and
heading a little off. ``Navigation`` turns each truth ``VehicleState`` into
such a ``NavState`` (harness/types.py), once per control step, with every
error a random process drawn from the episode's ``"sensor"`` stream, and
gives the autopilot's velocity loop its velocity error
(``velocity_error_ned_mps``, written into the FCS by harness/dynamics/flight.py)
so that a velocity bias makes the vehicle drift as a real one would.

Frames and units: NED world frame, CG positions in m, velocities in m/s,
angles in rad inside, deg in the spec (as autopilot parameters and data
sheets give them), times in s. An error is estimate minus truth.

Error model, per component and independent of each other:

- white noise: a fresh N(0, sigma^2) draw each step (barometer, rangefinder,
  gyro);
- first-order Gauss-Markov (GM): e[k+1] = phi e[k] + sqrt(1 - phi^2) sigma w,
  phi = exp(-dt / tau), w ~ N(0, 1), started from its stationary law (the
  vehicle has flown before the episode starts, so its drift is already there);
- the horizontal position error is a GM low-passed with POS_SMOOTHING_S (the
  EKF's output is smooth: raw GM increments of ~9 cm per 20 Hz step would be
  metres per second of apparent motion), its input scaled so the output has
  the stated sigma.

Heights: the barometric height is the height above the origin's ground level
(a barometer cannot know the terrain below); the rangefinder, where fitted,
measures the height above the ground below (``ground_height_m``) while its
slant range is within ``rangefinder_max_m`` and the tilt within
RANGEFINDER_MAX_TILT_DEG, and then gives ``alt_m`` (PX4's conditional range
aid); ``pos_ned_m[2]`` stays barometric. The land detector and ``on_ground``
keep the truth (skid contact).

Not modelled (yet): heading and attitude errors are not fed into the FCS's
own attitude and heading-frame loops (the velocity loop's integrator absorbs
a tilt error; a heading error would only rotate its transients); position and
velocity errors are not kinematically coupled; baro errors in ground effect
(PX4's EKF2_GND_EFF_DZ) are not modelled.

    nav = Navigation(NavSpec(level="typical"), streams.rng("sensor"), faults=spec.faults)
    flight = Flight(..., navigation=nav)
    ns = flight.nav_state          # NavState, what the stack may see
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from harness import frames
from harness.config import check_value, spec_field
from harness.errors import HarnessError
from harness.faults import NAV_FAULTS, FaultClock, FaultSpec
from harness.types import NavState, VehicleState

NAV_LEVELS = ("ideal", "typical", "poor")

#: PX4 EKF2 stops fusing the rangefinder beyond this tilt (its
#: range_cos_max_tilt default 0.7071, i.e. 45 deg).
RANGEFINDER_MAX_TILT_DEG = 45.0
#: Time constant of the EKF's smoothing of the GNSS position error, s. Chosen
#: here, the same as the GPS baseline's ``smoothing_s``
#: (harness/perception/baselines.py): GNSS fixes come at 5-10 Hz and the EKF
#: blends them with the IMU over a few seconds.
POS_SMOOTHING_S = 2.0

#: What each level sets (spec field -> value); see NavSpec for the sources.
_TYPICAL = {
    "baro_noise_m": 0.03,
    "baro_drift_m": 0.5,
    "baro_drift_tau_s": 60.0,
    "rangefinder": False,
    "rangefinder_max_m": 5.0,
    "rangefinder_noise_m": 0.1,
    "rangefinder_noise_per_m": 0.05,
    "vel_h_mps": 0.1,
    "vel_h_tau_s": 10.0,
    "vel_v_mps": 0.1,
    "vel_v_tau_s": 5.0,
    "tilt_deg": 0.5,
    "tilt_tau_s": 30.0,
    "heading_deg": 3.0,
    "heading_tau_s": 60.0,
    "pos_h_m": 1.5,
    "pos_h_tau_s": 30.0,
    "gyro_noise_dps": 0.86,
}
#: The spread figures (everything the poor level scales and the ideal level zeroes).
_SIGMAS = ("baro_noise_m", "baro_drift_m", "rangefinder_noise_m", "rangefinder_noise_per_m", "vel_h_mps",
           "vel_v_mps", "tilt_deg", "heading_deg", "pos_h_m", "gyro_noise_dps")
#: The poor level: every spread of the typical level times this (chosen here; see NavSpec).
POOR_FACTOR = 3.0
LEVELS: dict[str, dict[str, float | bool]] = {
    "ideal": {**_TYPICAL, **{k: 0.0 for k in _SIGMAS}},
    "typical": dict(_TYPICAL),
    "poor": {**_TYPICAL, **{k: POOR_FACTOR * _TYPICAL[k] for k in _SIGMAS}},
}


def _sigma(doc: str):
    return spec_field(None, lo=0.0, hi=1000.0, doc=doc)


def _tau(doc: str):
    return spec_field(None, lo=0.0, lo_open=True, hi=1e6, doc=doc)


@dataclass(frozen=True)
class NavSpec:
    """How good the vehicle's navigation is: a level, and any figure of it
    overridden (None: the level's value). All spreads are 1-sigma, per axis.

    Levels (``ideal`` / ``typical`` / ``poor``; ``poor`` = typical x 3):

    ============================  =========  ========  =========================
    figure                        ideal      typical   poor
    ============================  =========  ========  =========================
    baro_noise_m (white)          0          0.03      0.09
    baro_drift_m / _tau_s (GM)    0 / 60     0.5 / 60  1.5 / 60
    rangefinder (fitted)          no         no        no
    rangefinder_max_m             5          5         5
    rangefinder_noise_m           0          0.1       0.3
    rangefinder_noise_per_m       0          0.05      0.15
    vel_h_mps / _tau_s (GM)       0 / 10     0.1 / 10  0.3 / 10
    vel_v_mps / _tau_s (GM)       0 / 5      0.1 / 5   0.3 / 5
    tilt_deg / _tau_s (GM)        0 / 30     0.5 / 30  1.5 / 30
    heading_deg / _tau_s (GM)     0 / 60     3 / 60    9 / 60
    pos_h_m / _tau_s (GM)         0 / 30     1.5 / 30  4.5 / 30
    gyro_noise_dps (white)        0          0.86      2.6
    ============================  =========  ========  =========================

    Where the typical figures come from. PX4 and ArduPilot document the noise
    their EKFs *assume* for each sensor (parameter defaults, PX4
    src/modules/ekf2/params_*.yaml, ArduPilot libraries/AP_NavEKF3/AP_NavEKF3.cpp
    copter defaults) and the quality gates a sensor must pass; the error of
    the fused estimate lies between a sensor's own error and those assumed
    figures, which are deliberately conservative floors.

    - Barometer noise 0.03 m (white, on the estimate): the raw barometer is
      noisier, about 0.1 m (ArduPilot SITL's SIM_BARO_RND defaults to 0.2 m,
      uniform, so sigma 0.12 m; the MS5611 of Pixhawk-class boards resolves
      about 0.1 m, 0.012 mbar at its highest oversampling), but the EKF's
      height is that barometer fused with the accelerometers, which smooths
      its white part; chosen here 0.1 / sqrt(10), about 0.03 m: the filter
      averaging some ten 20 Hz samples.
    - Barometer drift 0.5 m, tau 60 s: drone altimeters are quoted at
      +/-0.5 m in ordinary conditions and about +/-2 m in gusts (SiteSee's
      drone-inspection notes); an MS5611 warming from cold drifts about 1.5 m
      in ten minutes (MultiWii forum) and a cold-weather PX4 flight ended 4 m
      off (PX4 discuss, "Altitude issue with PixRacer"). The EKFs assume
      3.5 m (PX4 EKF2_BARO_NOISE) and 2.0 m (ArduPilot EK3_ALT_M_NSE, copter),
      bounds that cover those cases. tau chosen here: longer than an approach
      (30-60 s), so over an episode the drift acts mostly as a bias, as the
      thermal and weather drifts reported do (minutes).
    - Rangefinder: not fitted at typical (chosen here: the paper's F450, like
      most of its class, has none); where fitted (``rangefinder = true``):
      PX4 EKF2_RNG_NOISE 0.1 m plus EKF2_RNG_SFE 0.05 m per m of range (added
      in quadrature), used up to EKF2_RNG_A_HMAX 5 m (PX4's conditional range
      aid, EKF2_RNG_CTRL = 1 by default).
    - Horizontal velocity 0.1 m/s, tau 10 s: PX4 refuses GNSS that drifts
      faster than EKF2_REQ_HDRIFT = 0.1 m/s while still, and assumes a GNSS
      velocity noise of at least EKF2_GPS_V_NOISE = 0.3 m/s (ArduPilot
      EK3_VELNE_M_NSE 0.3 m/s): the fused estimate is taken at the gate, a
      third of the assumed floor. tau chosen here: GNSS velocity errors come
      from multipath and satellite geometry that change over seconds to tens
      of seconds.
    - Vertical velocity 0.1 m/s, tau 5 s: GNSS alone is about twice as bad
      vertically (PX4 EKF2_REQ_VDRIFT 0.2 against EKF2_REQ_HDRIFT 0.1 m/s;
      ArduPilot EK3_VELD_M_NSE 0.5 against EK3_VELNE_M_NSE 0.3 m/s), but the
      barometric height (fused at EKF2_BARO_RATE 20 Hz) bounds it; chosen here
      equal to the horizontal figure with half its tau.
    - Roll/pitch 0.5 deg, tau 30 s: chosen here. No published in-flight figure
      was found; PX4's initial tilt uncertainty EKF2_ANGERR_INIT is 0.1 rad
      (5.7 deg) before alignment, and a GNSS-aided EKF aligns well inside it;
      0.5 deg is the residual of an accelerometer offset of about 9 mg.
    - Heading 3 deg, tau 60 s: chosen here, for a calibrated compass on a
      small multirotor. The EKFs assume far more for one magnetometer heading
      (PX4 EKF2_HEAD_NOISE 0.3 rad, ArduPilot EK3_YAW_M_NSE 0.5 rad) because
      they fuse it at every sample; the fused heading is much better.
    - Horizontal position 1.5 m, tau 30 s: the figures of the harness's GPS
      baseline (harness/perception/baselines.py: 1-3 m, the paper's range),
      between the EKFs' GNSS position-noise floors (PX4 EKF2_GPS_P_NOISE 0.5 m,
      ArduPilot EK3_POSNE_M_NSE 0.5 m) and PX4's gate EKF2_REQ_EPH (3 m).
    - Gyro 0.86 deg/s (0.015 rad/s): PX4's rate-gyro noise for covariance
      prediction, EKF2_GYR_NOISE (ArduPilot EK3_GYRO_P_NSE, the same 0.015 rad/s).

    ``poor`` (chosen here): every spread x 3 (POOR_FACTOR), the taus kept: a
    degraded GNSS (few satellites, multipath), a disturbed compass, a
    barometer in thermal drift. It meets published figures where they exist:
    baro drift 1.5 m (the MS5611's ten-minute warm-up drift), horizontal
    velocity 0.3 m/s (the EKFs' GNSS velocity-noise floor), position 4.5 m
    (beyond PX4's 3 m EKF2_REQ_EPH gate, a fix it would have warned of).

    ``ideal``: every spread 0: the estimate is the truth exactly and nothing
    is drawn from the random stream.

    vel_bias_n/e/d_mps: a constant velocity error added at every level
    (default 0), for tests and what-if studies (the vehicle drifts at minus it).
    """

    level: str = spec_field("ideal", choices=NAV_LEVELS, doc="navigation quality level")
    baro_noise_m: float | None = _sigma("barometric height white noise, m")
    baro_drift_m: float | None = _sigma("barometric height drift (GM), m")
    baro_drift_tau_s: float | None = _tau("correlation time of the baro drift, s")
    rangefinder: bool | None = spec_field(None, doc="a downward rangefinder is fitted")
    rangefinder_max_m: float | None = spec_field(None, lo=0.0, lo_open=True, hi=1000.0,
                                                 doc="largest slant range used, m")
    rangefinder_noise_m: float | None = _sigma("rangefinder white noise, m")
    rangefinder_noise_per_m: float | None = _sigma("rangefinder noise growth with range, m/m")
    vel_h_mps: float | None = _sigma("horizontal velocity error (GM), m/s per axis")
    vel_h_tau_s: float | None = _tau("correlation time of the horizontal velocity error, s")
    vel_v_mps: float | None = _sigma("vertical velocity error (GM), m/s")
    vel_v_tau_s: float | None = _tau("correlation time of the vertical velocity error, s")
    tilt_deg: float | None = _sigma("roll and pitch error (GM), deg per axis")
    tilt_tau_s: float | None = _tau("correlation time of the roll/pitch error, s")
    heading_deg: float | None = _sigma("heading error (GM), deg")
    heading_tau_s: float | None = _tau("correlation time of the heading error, s")
    pos_h_m: float | None = _sigma("horizontal position error (smoothed GM), m per axis")
    pos_h_tau_s: float | None = _tau("correlation time of the horizontal position error, s")
    gyro_noise_dps: float | None = _sigma("gyro white noise, deg/s per axis")
    vel_bias_n_mps: float = spec_field(0.0, lo=-20.0, hi=20.0, doc="constant north velocity error, m/s")
    vel_bias_e_mps: float = spec_field(0.0, lo=-20.0, hi=20.0, doc="constant east velocity error, m/s")
    vel_bias_d_mps: float = spec_field(0.0, lo=-20.0, hi=20.0, doc="constant down velocity error, m/s")

    def __post_init__(self):
        for f in dataclasses.fields(self):  # direct construction is checked like a TOML table
            check_value(NavSpec, f.name, getattr(self, f.name))

    def figure(self, name: str) -> float | bool:
        """One figure: the override if given, else the level's value."""
        v = getattr(self, name)
        return LEVELS[self.level][name] if v is None else v

    def resolved(self) -> dict[str, float | bool]:
        """Every level figure, overrides applied."""
        return {k: self.figure(k) for k in _TYPICAL}


class _Process:
    """``n`` independent components of one error: white (tau None) or
    first-order Gauss-Markov, optionally low-passed (``smoothing_s``). Draws
    from its own generator only when advanced, and never when sigma is 0."""

    def __init__(self, sigma: float, tau_s: float | None, n: int, rng: np.random.Generator | None,
                 smoothing_s: float = 0.0):
        self.sigma, self.tau_s, self.n, self.rng = float(sigma), tau_s, n, rng
        self.on = self.sigma > 0.0
        self.value = np.zeros(n)
        self._smoothing_s = smoothing_s if tau_s is not None else 0.0
        if not self.on:
            return
        if tau_s is None:
            self.value = self.sigma * rng.standard_normal(n)
        elif self._smoothing_s > 0.0:
            # stationary law of x (GM, tau1) and its low-pass y (tau2): var y = var x tau1 / (tau1 + tau2)
            t1, t2 = tau_s, self._smoothing_s
            self._sigma_in = self.sigma * math.sqrt((t1 + t2) / t1)
            self._x = self._sigma_in * rng.standard_normal(n)
            c = t1 / (t1 + t2)
            rest = self._sigma_in * math.sqrt(t1 * t2) / (t1 + t2)
            self.value = c * self._x + rest * rng.standard_normal(n)
        else:
            self.value = self.sigma * rng.standard_normal(n)

    def advance(self, dt_s: float) -> np.ndarray:
        if not self.on:
            return self.value
        w = self.rng.standard_normal(self.n)
        if self.tau_s is None:
            self.value = self.sigma * w
            return self.value
        phi = math.exp(-dt_s / self.tau_s)
        kick = math.sqrt(1.0 - phi * phi)
        if self._smoothing_s > 0.0:
            self._x = phi * self._x + kick * self._sigma_in * w
            self.value = self.value + (1.0 - math.exp(-dt_s / self._smoothing_s)) * (self._x - self.value)
        else:
            self.value = phi * self.value + kick * self.sigma * w
        return self.value


#: The error processes, in the fixed order their generators are seeded.
_PROCESSES = ("baro_noise", "baro_drift", "rangefinder", "vel_h", "vel_v", "tilt", "heading", "pos_h", "gyro")


class Navigation:
    """The autopilot's estimate of the vehicle state (see the module docstring).

    spec: NavSpec. rng: the episode's ``"sensor"`` stream
    (``Streams.rng("sensor")``); each error process gets its own generator
    seeded from it at construction, so changing one figure leaves the draws
    of the others as they were, and a spec with every spread 0 draws nothing.
    faults: FaultSpec objects; those of kinds in NAV_FAULTS are applied
    (nav_alt_step: ``alt_m`` and the height read ``magnitude`` m higher;
    nav_heading_jump: yaw off by ``magnitude`` deg; gnss_jump: position
    ``magnitude`` m further north), the others (camera faults) are ignored.
    A height trigger sees the estimated height before the faults.

    ``estimate(state)`` is called once per control step in time order; a call
    at the same time as the last returns the same estimate.
    """

    def __init__(self, spec: NavSpec | None = None, rng: np.random.Generator | None = None, faults=()):
        self.spec = spec if spec is not None else NavSpec()
        f = self.spec.resolved()
        self.figures = f
        sig = {
            "baro_noise": f["baro_noise_m"], "baro_drift": f["baro_drift_m"],
            "rangefinder": max(f["rangefinder_noise_m"], f["rangefinder_noise_per_m"]) if f["rangefinder"] else 0.0,
            "vel_h": f["vel_h_mps"], "vel_v": f["vel_v_mps"], "tilt": math.radians(f["tilt_deg"]),
            "heading": math.radians(f["heading_deg"]), "pos_h": f["pos_h_m"],
            "gyro": math.radians(f["gyro_noise_dps"]),
        }
        random = any(s > 0.0 for s in sig.values())
        if random and rng is None:
            raise HarnessError("Navigation needs the episode's 'sensor' stream (rng=...) for a non-ideal spec")
        seeds = rng.integers(0, 2**63 - 1, size=len(_PROCESSES), dtype=np.int64) if random else [0] * len(_PROCESSES)
        gens = {name: np.random.Generator(np.random.PCG64(int(seed))) if sig[name] > 0.0 else None
                for name, seed in zip(_PROCESSES, seeds)}
        self._p = {
            "baro_noise": _Process(sig["baro_noise"], None, 1, gens["baro_noise"]),
            "baro_drift": _Process(sig["baro_drift"], f["baro_drift_tau_s"], 1, gens["baro_drift"]),
            # unit white noise, scaled by the range-dependent sigma when used
            "rangefinder": _Process(1.0 if sig["rangefinder"] > 0.0 else 0.0, None, 1, gens["rangefinder"]),
            "vel_h": _Process(sig["vel_h"], f["vel_h_tau_s"], 2, gens["vel_h"]),
            "vel_v": _Process(sig["vel_v"], f["vel_v_tau_s"], 1, gens["vel_v"]),
            "tilt": _Process(sig["tilt"], f["tilt_tau_s"], 2, gens["tilt"]),
            "heading": _Process(sig["heading"], f["heading_tau_s"], 1, gens["heading"]),
            "pos_h": _Process(sig["pos_h"], f["pos_h_tau_s"], 2, gens["pos_h"], smoothing_s=POS_SMOOTHING_S),
            "gyro": _Process(sig["gyro"], None, 3, gens["gyro"]),
        }
        self._random = random
        self._bias = np.array([self.spec.vel_bias_n_mps, self.spec.vel_bias_e_mps, self.spec.vel_bias_d_mps])
        # without random processes the velocity error is the bias, every step (read-only: shared)
        self._constant_vel_error = None
        if not random and not self._p["vel_h"].on and not self._p["vel_v"].on:
            err = self.velocity_error_ned_mps
            err.flags.writeable = False
            self._constant_vel_error = err
        for fs in faults:
            if not isinstance(fs, FaultSpec):
                raise HarnessError(f"Navigation faults must be FaultSpec objects, got {type(fs).__name__}")
        self._clocks = [FaultClock(fs) for fs in faults if fs.kind in NAV_FAULTS]
        self._t_prev: float | None = None
        self._last: NavState | None = None

    @property
    def velocity_error_ned_mps(self) -> np.ndarray:
        """The current velocity error (estimate minus truth), NED, m/s: what
        the autopilot's velocity loop adds to the truth."""
        if self._constant_vel_error is not None:
            return self._constant_vel_error
        vh, vv = self._p["vel_h"].value, self._p["vel_v"].value
        return np.array([vh[0], vh[1], vv[0]]) + self._bias

    def estimate(self, state: VehicleState, ground_height_m: float = 0.0) -> NavState:
        """The navigation's estimate at ``state.t_s``, advancing every error by
        the time since the last call. ``ground_height_m``: height of the
        ground below the vehicle above the origin's ground level, m (up), seen
        only by the rangefinder."""
        t = float(state.t_s)
        if self._t_prev is not None:
            dt = t - self._t_prev
            if dt < 0.0:
                raise HarnessError(f"navigation estimates must go forward in time: t={t} after {self._t_prev}")
            if dt == 0.0 and self._last is not None:
                return self._last
            if self._random:  # an ideal navigation's processes are all off: advancing them changes nothing
                for p in self._p.values():
                    p.advance(dt)
        self._t_prev = t
        self._last = self._estimate(state, float(ground_height_m))
        return self._last

    def _estimate(self, state: VehicleState, ground_height_m: float) -> NavState:
        p, fig = self._p, self.figures
        h_baro = state.alt_m + float(p["baro_noise"].value[0] + p["baro_drift"].value[0])
        alt = h_baro
        roll, pitch = float(state.euler_rad[0]), float(state.euler_rad[1])
        if fig["rangefinder"]:
            cos_tilt = math.cos(roll) * math.cos(pitch)
            agl = state.alt_m - ground_height_m
            if cos_tilt >= math.cos(math.radians(RANGEFINDER_MAX_TILT_DEG)) and 0.0 <= agl / cos_tilt <= fig["rangefinder_max_m"]:
                slant = agl / cos_tilt
                s = math.hypot(fig["rangefinder_noise_m"], fig["rangefinder_noise_per_m"] * slant)
                alt = agl + s * float(p["rangefinder"].value[0])
        # faults, triggered by the estimated height before them; JSBSim's clock
        # sums its time steps, so a window is judged on the time to the nanosecond
        # (a fault from 1 s starts at the step of 1 s, not one later)
        d_alt = d_yaw = d_north = 0.0
        t_fault = round(state.t_s, 9)
        for clock in self._clocks:
            if clock.active(t_fault, alt):
                kind, m = clock.spec.kind, clock.spec.magnitude
                if kind == "nav_alt_step":
                    d_alt += m
                elif kind == "nav_heading_jump":
                    d_yaw += math.radians(m)
                else:  # gnss_jump
                    d_north += m
        if not self._random and not self._bias.any() and d_alt == d_yaw == d_north == 0.0 and not fig["rangefinder"]:
            # exactly the truth: the height above what is below
            return NavState.from_truth(state, None if ground_height_m == 0.0 else state.alt_m - ground_height_m)
        pos = np.array(state.pos_ned_m, dtype=float)
        pos[:2] += p["pos_h"].value
        pos[0] += d_north
        pos[2] = -(h_baro + d_alt)
        euler = np.array(state.euler_rad, dtype=float)
        euler[:2] += p["tilt"].value
        euler[2] = frames.wrap_pi(euler[2] + float(p["heading"].value[0]) + d_yaw)
        return NavState(
            t_s=state.t_s,
            pos_ned_m=pos,
            vel_ned_mps=np.asarray(state.vel_ned_mps, dtype=float) + self.velocity_error_ned_mps,
            euler_rad=euler,
            rates_frd_rps=np.asarray(state.rates_frd_rps, dtype=float) + p["gyro"].value,
            alt_m=float(alt + d_alt),
            on_ground=state.on_ground,
        )
