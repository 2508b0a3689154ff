"""Where the pad is relative to the vehicle, in NED, and how wrong the
navigation's velocity is: a small Kalman filter a landing controller can
steer by when the camera no longer sees the pad's centre.

Why: the autopilot closes its velocity loop on the navigation's velocity,
whose error (GNSS-aided, harness.dynamics.navigation: about 0.1 m/s, slowly
varying) makes a vehicle commanded to stand still drift at minus that error;
the navigation's position is no better a reference over a few seconds (its
error wanders at up to 0.2 m/s: a smoothed random process of 1.5 m). While
the pad is in view, vision measures where the pad is relative to the
vehicle; the difference between the motion it sees and the motion the
navigation's velocity says is the velocity error. Once estimated, the
error is both fed forward (command the wanted ground velocity plus the
error) and used to dead-reckon the pad's offset through a blind final
descent or a vision loss.

State (NED horizontal, m and m/s): r = pad centre minus vehicle position
(north, east), b = navigation velocity minus true velocity (north, east).
On a moving carrier the same model holds with b = the pad's velocity plus
the navigation's error (r's rate is the pad's velocity minus the vehicle's):
``start_moving`` gives its prior, ``carrier_accel_sigma_mps2`` its changes.

    r[k+1] = r[k] - (v_nav - b[k]) dt        (the true motion moves r)
    b[k+1] = b[k] + w,  var w = sigma^2 (1 - phi^2),  phi = exp(-dt / tau)

b is a random walk with the increments of a first-order Gauss-Markov error of
spread sigma and correlation time tau: over the seconds of a descent that is
what such an error does, and a constant part (a bias) is not forgotten while
the pad is out of sight, as the Gauss-Markov mean's decay would.

Measurement: r from a detection (the pad centre's ray intersected with the
pad's plane, harness.guidance.controller.ImprovedController), with a noise
the caller gives (it grows with height and with a box the image edge cuts).
Only what a vehicle knows goes in: the navigation's velocity and the
camera's own detections.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from filterpy.kalman import KalmanFilter

from harness.config import spec_field

#: The 1-dof gate of ``update_along``: chi-square p = 0.001, as ``gate_chi2``'s default for 2 dof.
GATE_CHI2_1DOF = 10.83


class PadTracker:
    """The filter of the module docstring; ``predict`` once per control step,
    ``update`` with each fresh measurement of the pad's offset."""

    @dataclass(frozen=True)
    class Options:
        vel_error_sigma_mps: float = spec_field(0.3, lo=0.0, lo_open=True, doc="prior spread of the navigation's "
                                                "velocity error, m/s per axis. Chosen here: the EKFs' GNSS velocity "
                                                "noise floor (PX4 EKF2_GPS_V_NOISE 0.3 m/s); wide enough that the "
                                                "tracker follows an error that changes within a descent (0.1, PX4's "
                                                "EKF2_REQ_HDRIFT gate, landed farther off in oracle episodes)")
        vel_error_tau_s: float = spec_field(10.0, lo=0.0, lo_open=True, doc="its correlation time, s. Chosen "
                                            "here: GNSS velocity errors change over seconds to tens of seconds")
        motion_sigma_mps: float = spec_field(0.03, lo=0.0, lo_open=True, doc="white velocity noise on r, m/s: "
                                             "what the model leaves out (heading error, gusts between steps). "
                                             "Chosen here")
        gate_chi2: float = spec_field(13.8, lo=0.0, lo_open=True, doc="Mahalanobis gate, chi-square 2 dof. "
                                      "Chosen here: p = 0.001")
        carrier_accel_sigma_mps2: float = spec_field(0.0, lo=0.0, doc="white acceleration noise on b, m/s^2: "
                                                     "on a moving carrier b also holds the pad's velocity (module "
                                                     "docstring), which changes as the carrier speeds up, turns or "
                                                     "heaves; 0 on the ground. Ours: the caller chooses it")
        reinit_after: int = spec_field(10, lo=1, doc="re-initialise r after this many gated measurements in a row "
                                       "(the filter lost the pad; the velocity error is kept). Chosen here: half a "
                                       "second of detections at 20 Hz")

    def __init__(self, options: PadTracker.Options | None = None, dt_s: float = 0.05):
        self.opt = options or PadTracker.Options()
        self.dt_s = dt_s
        self.kf: KalmanFilter | None = None
        self.rejected = 0
        self.vel_error_frozen = False
        self._b0: tuple | None = None  # b's prior for the next track (start_moving)

    @property
    def ready(self) -> bool:
        return self.kf is not None

    @property
    def offset_m(self) -> np.ndarray:
        """r: the pad centre minus the vehicle, (north, east), m."""
        return self.kf.x[:2].copy()

    @property
    def vel_error_mps(self) -> np.ndarray:
        """b: the navigation's velocity error estimate (nav minus truth), (north, east), m/s."""
        return self.kf.x[2:].copy()

    def _new(self, z_m: np.ndarray, sigma_m: float, b: np.ndarray | None = None,
             P_b: np.ndarray | None = None) -> None:
        o, dt = self.opt, self.dt_s
        phi = math.exp(-dt / o.vel_error_tau_s)
        kf = KalmanFilter(dim_x=4, dim_z=2, dim_u=2)
        kf.F = np.eye(4)
        kf.F[:2, 2:] = dt * np.eye(2)
        kf.B = np.vstack([-dt * np.eye(2), np.zeros((2, 2))])
        kf.H = np.hstack([np.eye(2), np.zeros((2, 2))])
        q_b = o.vel_error_sigma_mps**2 * (1.0 - phi * phi) + o.carrier_accel_sigma_mps2**2 * dt
        kf.Q = np.diag([o.motion_sigma_mps**2 * dt] * 2 + [q_b] * 2)
        kf.x = np.concatenate([np.asarray(z_m, float), np.zeros(2) if b is None else b])
        kf.P = np.zeros((4, 4))
        kf.P[:2, :2] = sigma_m**2 * np.eye(2)
        kf.P[2:, 2:] = o.vel_error_sigma_mps**2 * np.eye(2) if P_b is None else P_b
        self.kf = kf
        self.rejected = 0

    def reset(self) -> None:
        self.kf, self.rejected = None, 0
        self.vel_error_frozen = False

    def turn_vel_error(self, angle_rad: float) -> None:
        """Turn b (and its covariance) by ``angle_rad`` about the vertical,
        clockwise seen from above (NED): a carrier turning at a steady rate
        turns its velocity so while b is frozen (``freeze_vel_error``)."""
        if self.kf is None or angle_rad == 0.0:
            return
        c, s = math.cos(angle_rad), math.sin(angle_rad)
        R = np.eye(4)
        R[2:, 2:] = [[c, -s], [s, c]]
        self.kf.x = R @ self.kf.x
        self.kf.P = R @ self.kf.P @ R.T

    def freeze_vel_error(self) -> None:
        """From now on measurements move r only; b keeps the value learned so far
        (a consider update: b's gain is zero, the covariance updated in Joseph
        form for that gain). Why: near the ground a detector's boxes on a pad
        that fills the view can drift across it, which the filter would read as
        velocity error and then steer by through the blind descent."""
        self.vel_error_frozen = True

    def _consider_update(self, H: np.ndarray, y: np.ndarray, R: np.ndarray) -> None:
        """The Kalman update of r alone (b's gain rows zero), Joseph form."""
        kf = self.kf
        S = H @ kf.P @ H.T + R
        K = kf.P @ H.T @ np.linalg.inv(S)
        K[2:] = 0.0
        kf.x = kf.x + K @ y
        I_KH = np.eye(4) - K @ H
        kf.P = I_KH @ kf.P @ I_KH.T + K @ R @ K.T

    def predict(self, vel_nav_ne_mps: np.ndarray) -> None:
        """Advance one control step with the navigation's (north, east) velocity, m/s."""
        if self.kf is not None:
            self.kf.predict(u=np.asarray(vel_nav_ne_mps, float)[:2])

    def start_moving(self, b_mps: np.ndarray, sigma_mps: float) -> None:
        """Begin the next track with b = ``b_mps`` (m/s, north, east) of spread
        ``sigma_mps``: on a moving carrier, the pad's velocity the vehicle
        believes it is flying with (module docstring)."""
        self._b0 = (np.asarray(b_mps, float)[:2].copy(), float(sigma_mps) ** 2 * np.eye(2))

    def update(self, z_m: np.ndarray, sigma_m: float) -> bool:
        """Fuse one measurement of r (m) with 1-sigma ``sigma_m`` (m, per axis);
        False when gated out."""
        z = np.asarray(z_m, float)
        if self.kf is None:
            self._new(z, sigma_m, *(self._b0 or ()))
            return True
        R = sigma_m**2 * np.eye(2)
        y = z - self.kf.x[:2]
        S = self.kf.P[:2, :2] + R
        if float(y @ np.linalg.solve(S, y)) > self.opt.gate_chi2:
            return self._rejected(z, sigma_m)
        self.rejected = 0
        if self.vel_error_frozen:
            self._consider_update(self.kf.H, y, R)
        else:
            self.kf.update(z, R=R)
        return True

    def update_along(self, z_m: float, u: np.ndarray, sigma_m: float) -> bool:
        """Fuse one component of r: ``z_m`` = u . r for the unit (north, east)
        direction ``u`` (a box cut by the image edge across u still locates
        the pad along it). Needs a filter already started; gated at the same
        p as ``update``; False when gated out or not started."""
        if self.kf is None:
            return False
        u = np.asarray(u, float)
        H = np.concatenate([u, np.zeros(2)])[None, :]
        y = float(z_m) - float(u @ self.kf.x[:2])
        s = float(u @ self.kf.P[:2, :2] @ u) + sigma_m**2
        if y * y / s > GATE_CHI2_1DOF:
            self.rejected += 1
            return False
        self.rejected = 0
        if self.vel_error_frozen:
            self._consider_update(H, np.array([y]), np.array([[sigma_m**2]]))
            return True
        kf = self.kf  # a scalar measurement: the Kalman update by hand (Joseph form, as filterpy's)
        K = (kf.P @ H.T) / s
        kf.x = kf.x + K[:, 0] * y
        I_KH = np.eye(4) - K @ H
        kf.P = I_KH @ kf.P @ I_KH.T + (K * sigma_m**2) @ K.T
        return True

    def _rejected(self, z: np.ndarray, sigma_m: float) -> bool:
        self.rejected += 1
        if self.rejected >= self.opt.reinit_after:
            self._new(z, sigma_m, b=self.kf.x[2:].copy(), P_b=self.kf.P[2:, 2:].copy())
            return True
        return False
