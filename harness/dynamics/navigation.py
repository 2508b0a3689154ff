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

Error model (levels ``typical`` and ``poor``; their figures are fitted to
EKF2's own errors, harness/dynamics/nav_fit.py, and read from nav_fit.json):

- horizontal, per axis, coupled: the velocity error is a fast Gauss-Markov
  part (``vel_h_mps``, ``vel_h_tau_s``) plus a slow one (the receiver's drift
  the filter follows: ``drift_h_mps``, ``drift_h_tau_s``); the GNSS fix's
  error is that drift integrated and bounded (``gnss_pull_tau_s``), and the
  position error is the velocity error's integral, pulled towards the fix
  with time constant ``pos_h_tau_s``; stepped exactly (the linear system's
  transition and noise over the step) and started from its stationary law
  (the vehicle has flown before the episode starts);
- vertical velocity, height (barometric drift), tilt and heading: first-order
  Gauss-Markov (GM) processes, e[k+1] = phi e[k] + sqrt(1 - phi^2) sigma w,
  phi = exp(-dt / tau), started from their stationary law; the height has a
  white part too (``baro_noise_m``); the gyro a white noise.

Heights: the barometric height is the height above the origin's ground level
(a barometer cannot know the terrain below); the rangefinder, where fitted,
measures the height above the ground below (``ground_height_m``) while its
slant range is within ``rangefinder_max_m`` and the tilt within
RANGEFINDER_MAX_TILT_DEG, and then gives ``alt_m`` (PX4's conditional range
aid); ``pos_ned_m[2]`` stays barometric. The land detector and ``on_ground``
keep the truth (skid contact).

Not modelled at these levels (EKF2 models them, harness/dynamics/ekf2.py):
heading and attitude errors are not fed into the FCS's own attitude and
heading-frame loops; baro errors in ground effect (PX4's EKF2_GND_EFF_DZ).

    nav = Navigation(NavSpec(level="typical"), streams.rng("sensor"), faults=spec.faults)
    flight = Flight(..., navigation=nav)
    ns = flight.nav_state          # NavState, what the stack may see
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from harness import frames
from harness.config import check_value, spec_field
from harness.dynamics import ekf2_params, nav_fit
from harness.dynamics.sensors import GNSS_CHOICES, IMU_PARTS
from harness.errors import HarnessError
from harness.faults import NAV_FAULTS, FaultClock, FaultSpec
from harness.types import NavState, VehicleState

#: ``ekf2``: PX4's EKF2 on simulated sensors (harness/dynamics/ekf2.py), the default; the others are this
#: module's error processes: ``ideal`` (the truth, for debugging), ``typical`` and ``poor`` (fast approximations).
NAV_LEVELS = ("ekf2", "ideal", "typical", "poor")

#: PX4 EKF2 stops fusing the rangefinder beyond this tilt (its
#: range_cos_max_tilt default 0.7071, i.e. 45 deg).
RANGEFINDER_MAX_TILT_DEG = 45.0
#: The figures of the fast levels that are not fitted to EKF2 (the rangefinder of an error-process level
#: and the gyro's white noise); see NavSpec for the sources.
_FIXED = {
    "rangefinder": False,
    "rangefinder_max_m": 5.0,
    "rangefinder_noise_m": 0.1,
    "rangefinder_noise_per_m": 0.05,
    "gyro_noise_dps": 0.86,
}
#: The figures fitted to EKF2 (nav_fit.json, ``harness nav fit``).
_FITTED = ("baro_noise_m", "baro_drift_m", "baro_drift_tau_s", "vel_h_mps", "vel_h_tau_s", "drift_h_mps",
           "drift_h_tau_s", "gnss_pull_tau_s", "pos_h_tau_s", "vel_v_mps", "vel_v_tau_s", "tilt_deg", "tilt_tau_s",
           "heading_deg", "heading_tau_s")
#: The spread figures (the ideal level zeroes them).
_SIGMAS = ("baro_noise_m", "baro_drift_m", "rangefinder_noise_m", "rangefinder_noise_per_m", "vel_h_mps",
           "drift_h_mps", "vel_v_mps", "tilt_deg", "heading_deg", "gyro_noise_dps")
_FIGURES = (*_FITTED, *_FIXED)


def _fitted_levels() -> dict[str, dict[str, float | bool]] | None:
    """The typical and poor figures from nav_fit.json; None where the file is
    missing or older than the model (``harness nav fit`` writes it; it flies
    EKF2 only, so it needs none of this)."""
    try:
        fit = nav_fit.load_fit()["levels"]
        return {level: {**_FIXED, **{k: float(fit[level]["figures"][k]) for k in _FITTED}}
                for level in ("typical", "poor")}
    except (OSError, KeyError, ValueError):
        return None


_FIT = _fitted_levels()
#: A fast level's figures where the fit cannot be read: NaN, refused by Navigation.
_UNFITTED = {**_FIXED, **dict.fromkeys(_FITTED, math.nan)}
LEVELS: dict[str, dict[str, float | bool | None]] = {
    # under EKF2 the error processes do not exist (None in rows); a rangefinder is fitted only when named
    "ekf2": {**{k: None for k in _FIGURES}, "rangefinder": False},
    "ideal": {**(_FIT or {}).get("typical", _UNFITTED), **{k: 0.0 for k in _SIGMAS}},
    "typical": (_FIT or {}).get("typical", _UNFITTED),
    "poor": (_FIT or {}).get("poor", _UNFITTED),
}


def _sigma(doc: str):
    return spec_field(None, lo=0.0, hi=1000.0, doc=doc)


def _tau(doc: str):
    return spec_field(None, lo=0.0, lo_open=True, hi=1e6, doc=doc)


@dataclass(frozen=True)
class _NavSpecBase:
    """How good the vehicle's navigation is: a level, and any figure of it
    overridden (None: the level's value). All spreads are 1-sigma, per axis.

    Levels:

    - ``ekf2`` (the default): see below.
    - ``typical`` and ``poor``: fast approximations of EKF2, the coupled
      error model of the module docstring with the figures
      ``harness nav fit`` fitted to EKF2 in hover with the m8n receiver and
      with a degraded one (harness/dynamics/nav_fit.py; nav_fit.json holds
      the figures, the statistics they were fitted to and the command that
      wrote them). What the fit does not cover is the same at both levels:
      a rangefinder is not fitted unless named (``rangefinder = true``: PX4
      EKF2_RNG_NOISE 0.1 m plus EKF2_RNG_SFE 0.05 m per m of range, in
      quadrature, up to ``rangefinder_max_m`` 5 m, PX4's EKF2_RNG_A_HMAX), and
      the gyro's white noise is 0.86 deg/s (0.015 rad/s: PX4's EKF2_GYR_NOISE).
    - ``ideal``: every spread 0: the estimate is the truth exactly and nothing
      is drawn from the random stream.

    ``ekf2`` (the default): PX4's EKF2 on simulated sensors
    (harness/dynamics/ekf2.py); the figures above do not apply (None), the
    sensors are chosen by ``gnss``, ``imu``, ``rangefinder`` and
    ``optical_flow``, and every EKF2 parameter is PX4 v1.12's default unless a
    field ``ekf2_<name>`` sets it (harness/dynamics/ekf2_params.py).

    vel_bias_n/e/d_mps: a constant velocity error added at every level
    (default 0), for tests and what-if studies (the vehicle drifts at minus it).
    """

    level: str = spec_field("ekf2", choices=NAV_LEVELS,
                            doc="navigation: ekf2 (PX4's EKF2 on simulated sensors) | ideal | typical | poor")
    gnss: str = spec_field("m8n", choices=GNSS_CHOICES, doc=f"GNSS receiver class (ekf2): {' | '.join(GNSS_CHOICES)}")
    imu: str = spec_field("icm20602", choices=tuple(IMU_PARTS), doc="IMU part (ekf2): icm20602 | bmi088")
    optical_flow: bool = spec_field(False, doc="an optical flow sensor with its rangefinder is fitted (ekf2)")
    baro_noise_m: float | None = _sigma("barometric height white noise, m")
    baro_drift_m: float | None = _sigma("barometric height drift (GM), m")
    baro_drift_tau_s: float | None = _tau("correlation time of the baro drift, s")
    rangefinder: bool | None = spec_field(None, doc="a downward rangefinder is fitted")
    rangefinder_max_m: float | None = spec_field(None, lo=0.0, lo_open=True, hi=1000.0,
                                                 doc="largest slant range used, m")
    rangefinder_noise_m: float | None = _sigma("rangefinder white noise, m")
    rangefinder_noise_per_m: float | None = _sigma("rangefinder noise growth with range, m/m")
    vel_h_mps: float | None = _sigma("fast part of the horizontal velocity error (GM), m/s per axis")
    vel_h_tau_s: float | None = _tau("correlation time of the fast part, s")
    vel_v_mps: float | None = _sigma("vertical velocity error (GM), m/s")
    vel_v_tau_s: float | None = _tau("correlation time of the vertical velocity error, s")
    tilt_deg: float | None = _sigma("roll and pitch error (GM), deg per axis")
    tilt_tau_s: float | None = _tau("correlation time of the roll/pitch error, s")
    heading_deg: float | None = _sigma("heading error (GM), deg")
    heading_tau_s: float | None = _tau("correlation time of the heading error, s")
    drift_h_mps: float | None = _sigma("slow part of the horizontal velocity error (GM), m/s per axis")
    drift_h_tau_s: float | None = _tau("correlation time of the slow part, s")
    gnss_pull_tau_s: float | None = _tau("time constant bounding the GNSS fix's error (the drift integrated), s")
    pos_h_tau_s: float | None = _tau("time constant of the position error's pull towards the GNSS fix, s")
    gyro_noise_dps: float | None = _sigma("gyro white noise, deg/s per axis")
    vel_bias_n_mps: float = spec_field(0.0, lo=-20.0, hi=20.0, doc="constant north velocity error, m/s")
    vel_bias_e_mps: float = spec_field(0.0, lo=-20.0, hi=20.0, doc="constant east velocity error, m/s")
    vel_bias_d_mps: float = spec_field(0.0, lo=-20.0, hi=20.0, doc="constant down velocity error, m/s")

    def __post_init__(self):
        for f in dataclasses.fields(self):  # direct construction is checked like a TOML table
            check_value(NavSpec, f.name, getattr(self, f.name))

    def figure(self, name: str) -> float | bool | str | None:
        """One figure: the override if given, else the level's value (an EKF2
        parameter: PX4's default; a sensor choice: itself)."""
        v = getattr(self, name)
        if v is not None:
            return v
        if name == "ekf2_aid_mask":
            return float(ekf2_params.default_aid_mask(self.gnss, self.optical_flow))
        if name in ekf2_params.CAMPAIGN_NAMES:
            return float(ekf2_params.PX4_V112[ekf2_params.CAMPAIGN_NAMES[name]][0])
        return LEVELS[self.level][name]

    def ekf2_overrides(self) -> dict[str, float]:
        """The EKF2 parameters this spec sets (campaign name -> value)."""
        return {k: float(getattr(self, k)) for k in ekf2_params.CAMPAIGN_NAMES if getattr(self, k) is not None}

    def resolved(self) -> dict[str, float | bool]:
        """Every level figure, overrides applied."""
        return {k: self.figure(k) for k in _FIGURES}




def _ekf2_field(px4_name: str):
    default, _, unit, meaning = ekf2_params.PX4_V112[px4_name]
    lo = -1e7 if px4_name in ("EKF2_RNG_PITCH", "EKF2_MAG_DECL") else 0.0
    unset = ("what the sensors fitted ask for: 1 with a GNSS receiver, 0 without, +2 with optical flow"
             if px4_name == "EKF2_AID_MASK" else f"PX4's {default:g}")
    return spec_field(None, lo=lo, hi=1e7, doc=f"{px4_name} ({unit}): {meaning}; unset: {unset}")


#: NavSpec: the fields above and one ``ekf2_<name>`` field per PX4 EKF2 parameter
#: (harness/dynamics/ekf2_params.py), generated so the table stays the one list of them.
NavSpec = dataclasses.make_dataclass(
    "NavSpec",
    [(name, Optional[float], _ekf2_field(px4))  # noqa: UP045 (a runtime type for the dataclass)
     for name, px4 in ekf2_params.CAMPAIGN_NAMES.items()],
    bases=(_NavSpecBase,), frozen=True,
)
NavSpec.__doc__ = _NavSpecBase.__doc__
NavSpec.__qualname__ = "NavSpec"
NavSpec.__module__ = __name__


class _Process:
    """``n`` independent components of one error: white (tau None) or
    first-order Gauss-Markov. Draws from its own generator only when
    advanced, and never when sigma is 0."""

    def __init__(self, sigma: float, tau_s: float | None, n: int, rng: np.random.Generator | None):
        self.sigma, self.tau_s, self.n, self.rng = float(sigma), tau_s, n, rng
        self.on = self.sigma > 0.0
        self.value = np.zeros(n)
        if self.on:
            self.value = self.sigma * rng.standard_normal(n)

    def advance(self, dt_s: float) -> np.ndarray:
        if not self.on:
            return self.value
        w = self.rng.standard_normal(self.n)
        if self.tau_s is None:
            self.value = self.sigma * w
            return self.value
        phi = math.exp(-dt_s / self.tau_s)
        self.value = phi * self.value + math.sqrt(1.0 - phi * phi) * self.sigma * w
        return self.value


def _sqrt_psd(Q: np.ndarray) -> np.ndarray:
    """L with L L^T = Q for a symmetric positive semi-definite Q (its eigenvalues clipped at 0)."""
    w, V = np.linalg.eigh(0.5 * (Q + Q.T))
    return V * np.sqrt(np.clip(w, 0.0, None))


class _Coupled:
    """The horizontal errors of both axes (module docstring): state rows (fast
    velocity, slow velocity, the fix's error, position), one column per axis (north, east);
    stepped by the linear system's exact transition (cached per step
    length), started from its stationary law."""

    def __init__(self, model: nav_fit.Coupled, rng: np.random.Generator | None):
        self.model, self.rng = model, rng
        self.on = model.vel_h_mps > 0.0 or model.drift_h_mps > 0.0
        self.x = np.zeros((model.N, 2))
        self._steps: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        if self.on:
            self.x = _sqrt_psd(model.stationary()) @ rng.standard_normal((model.N, 2))

    def advance(self, dt_s: float) -> None:
        if not self.on:
            return
        step = self._steps.get(dt_s)
        if step is None:
            Phi, Qd = self.model.discrete(dt_s)
            step = self._steps[dt_s] = (Phi, _sqrt_psd(Qd))
        self.x = step[0] @ self.x + step[1] @ self.rng.standard_normal((self.model.N, 2))

    @property
    def velocity(self) -> np.ndarray:
        return self.x[0] + self.x[1]

    @property
    def position(self) -> np.ndarray:
        return self.x[3]


#: The error processes, in the fixed order their generators are seeded.
_PROCESSES = ("baro_noise", "baro_drift", "rangefinder", "horizontal", "vel_v", "tilt", "heading", "gyro")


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
        if any(isinstance(v, float) and math.isnan(v) for v in f.values()):
            raise HarnessError(f"the {self.spec.level} navigation level's fit ({nav_fit.FIT_PATH}) is missing or "
                               "stale: run `harness nav fit`")
        self.figures = f
        sig = {
            "baro_noise": f["baro_noise_m"], "baro_drift": f["baro_drift_m"],
            "rangefinder": max(f["rangefinder_noise_m"], f["rangefinder_noise_per_m"]) if f["rangefinder"] else 0.0,
            "horizontal": max(f["vel_h_mps"], f["drift_h_mps"]), "vel_v": f["vel_v_mps"],
            "tilt": math.radians(f["tilt_deg"]), "heading": math.radians(f["heading_deg"]),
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
            "horizontal": _Coupled(nav_fit.Coupled(f["vel_h_mps"], f["vel_h_tau_s"], f["drift_h_mps"],
                                                   f["drift_h_tau_s"], f["gnss_pull_tau_s"], f["pos_h_tau_s"]),
                                   gens["horizontal"]),
            "vel_v": _Process(sig["vel_v"], f["vel_v_tau_s"], 1, gens["vel_v"]),
            "tilt": _Process(sig["tilt"], f["tilt_tau_s"], 2, gens["tilt"]),
            "heading": _Process(sig["heading"], f["heading_tau_s"], 1, gens["heading"]),
            "gyro": _Process(sig["gyro"], None, 3, gens["gyro"]),
        }
        self._random = random
        self._bias = np.array([self.spec.vel_bias_n_mps, self.spec.vel_bias_e_mps, self.spec.vel_bias_d_mps])
        # without random processes the velocity error is the bias, every step (read-only: shared)
        self._constant_vel_error = None
        if not random and not self._p["horizontal"].on and not self._p["vel_v"].on:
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
    def status(self) -> dict:
        """No filter, so no status flags (harness.dynamics.nav_interface)."""
        return {}

    #: Not timed apart: its few microseconds a step stay in the physics stage.
    host_s = 0.0
    clock_reads = 0

    def bind(self, vehicle, steps_per_control: int) -> None:
        """No per-physics-step hook: this navigation's velocity error is
        written by the Flight before each control step."""
        return None

    def start_moving(self, velocity_ned_mps: np.ndarray, thrust_accel_ned_mps2: np.ndarray) -> None:
        """Nothing to do on a moving carrier: the error processes are the same
        in a frame moving at a constant velocity, and there is no warm-up."""

    @property
    def velocity_error_ned_mps(self) -> np.ndarray:
        """The current velocity error (estimate minus truth), NED, m/s: what
        the autopilot's velocity loop adds to the truth."""
        if self._constant_vel_error is not None:
            return self._constant_vel_error
        vh, vv = self._p["horizontal"].velocity, self._p["vel_v"].value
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
        pos[:2] += p["horizontal"].position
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


def make_navigation(spec: NavSpec, streams, faults=()):
    """The navigation of ``spec``: EKF2 on simulated sensors for level ``ekf2``
    (harness/dynamics/ekf2.py), this module's error processes otherwise
    (from the episode's ``"sensor"`` stream, as before)."""
    if spec.level == "ekf2":
        from harness.dynamics.ekf2 import Ekf2Navigation

        return Ekf2Navigation(spec, streams, faults)
    return Navigation(spec, streams.rng("sensor"), faults=faults)
