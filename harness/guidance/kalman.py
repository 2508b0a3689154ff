"""Estimators: the paper's Kalman filter over the image states, and a passthrough.

KalmanEstimator (filterpy): state x = [Xc, Yc, theta, W, H, dXc, dYc, dtheta, dW, dH]
(px, px, rad, px, px and their rates per second), a constant-velocity model
at the control period dt, measurement z = [Xc, Yc, theta, W, H] from the
detection's corners (harness.guidance.states).

- A missed detection (None) is a predict-only step: the estimate coasts on its
  rates and its covariance grows.
- An outlier is gated: a measurement whose squared Mahalanobis distance to the
  prediction exceeds ``gate_chi2`` (chi-square, 5 dof; 20.5 is p = 0.001) is
  rejected, so a distractor that appears for a few frames cannot yank the
  estimate. Only when no measurement has been accepted for ``reacquire_s``
  does the filter re-initialise on a new one.
- theta's innovation is folded into [-pi/4, pi/4) (a box has 90 deg symmetry).
- A late detection (its frame captured ``capture_t_s``, some processing
  latency before now) is brought up to now before it is gated and fused:
  moved by the camera's rotation since the capture (the attitudes of the
  navigation estimates the filter was given) and by the filter's image
  rates times its age. Ours, not the paper's (the paper applies each
  detection as it arrives); ``latency_compensation = false`` turns it off.
- The vehicle's own rotation is predicted, not left to the process noise:
  given the navigation estimate (``update(t, detection, nav)``: the attitude
  the autopilot's navigation believes), the predicted centroid and theta are moved
  by the rotation of the camera since the previous step, exactly for a pure
  rotation (p' = K R_now^T R_prev K^-1 p). Tilting 10 deg moves the pad about
  100 px whatever its size; without this, white-acceleration noise either
  gates those correct detections out or must be so loose that the gate stops
  nothing. The constant-velocity states then carry only the motion that
  translation causes. With ``nav`` None the rotation is not predicted.

Noise values (defaults, documented in Options): measurement sigma 3 px for the
centroid, 0.05 rad for theta, 4 px for W and H; process noise as white
acceleration with sigma 150 px/s^2 (centroid: the vehicle's own motion moves
the pad across the image), 0.5 rad/s^2 (theta) and 40 px/s^2 (size). These
hold for a pad of ``ref_size_px`` (100 px); pixel noise, both measurement and
process, scales with the pad's apparent size (a pad twice as large in the
image moves and jitters twice as many pixels for the same motion of the
vehicle), so the pixel sigmas are multiplied by k = max(1, size / ref_size_px)
before each step, and the size's process noise by k^2 (W ~ 1/h, so its rate
grows as W^2). Without that, the fast growth of W and H in the last metres
of the descent would be gated as outliers.
"""

from __future__ import annotations

import collections
from dataclasses import dataclass

import numpy as np
from filterpy.kalman import KalmanFilter

from harness import frames
from harness.config import spec_field
from harness.guidance.states import fold_quarter, states_from_corners
from harness.plugins import EpisodeContext
from harness.types import Detection, Estimate, ImageStates, NavState

N_STATES = 5
#: Attitudes kept for latency compensation: 2 s at 20 Hz (chosen here: far
#: beyond any processing latency a landing stack can live with).
HISTORY_STEPS = 40


class KalmanEstimator:
    """The paper's Kalman filter over (Xc, Yc, theta, W, H)."""

    @dataclass(frozen=True)
    class Options:
        meas_sigma_xy_px: float = spec_field(3.0, lo=0.0, lo_open=True, doc="centroid noise, px. Chosen here (the "
                                             "paper gives no noise levels): a box detector's corner error")
        meas_sigma_theta_rad: float = spec_field(0.05, lo=0.0, lo_open=True, doc="theta noise, rad. Chosen here (3 deg)")
        meas_sigma_size_px: float = spec_field(4.0, lo=0.0, lo_open=True, doc="W and H noise, px. Chosen here")
        accel_sigma_xy_pxps2: float = spec_field(150.0, lo=0.0, lo_open=True, doc="centroid process noise, px/s^2. "
                                                 "Chosen here: the vehicle's own motion moves the pad across the image")
        accel_sigma_theta_radps2: float = spec_field(0.5, lo=0.0, lo_open=True, doc="theta process noise, rad/s^2. "
                                                     "Chosen here")
        accel_sigma_size_pxps2: float = spec_field(40.0, lo=0.0, lo_open=True, doc="size process noise, px/s^2. "
                                                   "Chosen here")
        gate_chi2: float = spec_field(20.5, lo=0.0, lo_open=True, doc="Mahalanobis gate, chi-square 5 dof. Chosen "
                                      "here: p = 0.001, so a correct detection is rarely rejected")
        reacquire_s: float = spec_field(3.0, lo=0.0, doc="re-initialise after this long without an accepted "
                                        "measurement, s. Chosen here")
        carrier_reinit_after: int = spec_field(6, lo=0, doc="on a moving carrier (the site's carrier_kind prior), "
                                               "re-initialise after this many gated detections in a row (0: never). "
                                               "Chosen here: 0.6 s of detections at the paper's latency (10 Hz); "
                                               "a filter that diverged on a moving pad (a first box cut by the "
                                               "image edge, the pad's own motion) gated every later detection of "
                                               "it until the pad left the view, 2 s before reacquire_s")
        ref_size_px: float = spec_field(100.0, lo=0.0, lo_open=True, doc="pad size at which the pixel sigmas hold, "
                                        "px. Chosen here (module docstring)")
        rotation_compensation: bool = spec_field(True, doc="predict the image motion of the camera's own rotation "
                                                 "(needs nav). Ours, not the paper's (module docstring)")
        latency_compensation: bool = spec_field(True, doc="bring a late detection (processing latency) up to now. "
                                                "Ours, not the paper's (module docstring)")

    def __init__(self, options: KalmanEstimator.Options | None = None):
        self.opt = options or KalmanEstimator.Options()
        self.kf: KalmanFilter | None = None
        self.dt_s = 0.05
        self.last_accept_t_s = -np.inf
        self.t_s = 0.0
        self.camera = None
        self.K_inv: np.ndarray | None = None
        self.R_WC_prev: np.ndarray | None = None
        self.history: collections.deque = collections.deque(maxlen=HISTORY_STEPS)
        self.gated_in_a_row = 0
        self.moving = False
        self.zone_clear = self._det_zone = None

    def reset(self, ctx: EpisodeContext) -> None:
        self.dt_s = ctx.control_dt_s
        self.kf = None
        self.last_accept_t_s = -np.inf
        self.gated_in_a_row = 0
        priors = ctx.priors
        self.moving = "carrier_kind" in priors and priors.carrier_kind != "static"
        self.camera = ctx.camera
        self.K_inv = np.linalg.inv(ctx.camera.K)
        self.R_WC_prev = None
        self.history = collections.deque(maxlen=HISTORY_STEPS)
        self.zone_clear = self._det_zone = None  # the pad's area as the detections last judged it

    def _rotate_prediction(self, R_prev: np.ndarray, R_now: np.ndarray) -> None:
        """Move the state's centroid and theta by the camera rotation from
        R_prev to R_now (camera-to-world rotations, OpenCV camera axes)."""
        x = self.kf.x
        moved = self._rotated(R_prev, R_now, x[0], x[1], x[2])
        if moved is not None:
            x[0], x[1], x[2] = moved

    def _rotated(self, R_from: np.ndarray, R_to: np.ndarray, xc: float, yc: float, theta: float):
        """(xc, yc, theta) of an image point and direction seen from camera
        orientation R_from, as seen from R_to (a pure rotation); None when the
        point leaves the half-space in front of the camera."""
        dot = np.dot  # the same products as ``@``, bit for bit, with less call overhead
        H = dot(dot(dot(self.camera.K, R_to.T), R_from), self.K_inv)  # pixel homography of a pure rotation
        ct, st = np.cos(theta), np.sin(theta)
        # the point and one 10 px along theta, as columns (c, c + 10 d): the same float operations
        pts = dot(H, np.array([[xc, xc + 10.0 * ct], [yc, yc + 10.0 * st], [1.0, 1.0 + 10.0 * 0.0]]))
        if pts[2, 0] <= 1e-6 or pts[2, 1] <= 1e-6:
            return None
        pts = pts[:2] / pts[2]
        e = pts[:, 1] - pts[:, 0]
        return float(pts[0, 0]), float(pts[1, 0]), fold_quarter(float(np.arctan2(e[1], e[0])))

    def _bring_up_to_now(self, z: np.ndarray, capture_t_s: float, R_now: np.ndarray | None) -> np.ndarray:
        """A measurement from a frame captured ``age`` ago, moved to now: by the
        camera's rotation since the capture (the attitudes this filter was
        given at both times) and by the image rates the filter has for the
        rest (the motion translation causes)."""
        age = self.t_s - capture_t_s
        z = z.copy()
        if R_now is not None and self.history:
            t_cap, R_cap = min(self.history, key=lambda h: abs(h[0] - capture_t_s))
            if abs(t_cap - capture_t_s) <= self.dt_s:
                moved = self._rotated(R_cap, R_now, z[0], z[1], z[2])
                if moved is not None:
                    z[0], z[1], z[2] = moved
        if self.kf is not None:
            z += self.kf.x[N_STATES:] * age * np.array([1.0, 1.0, 0.0, 1.0, 1.0])
        return z

    def _make_filter(self, z: np.ndarray) -> KalmanFilter:
        o, dt = self.opt, self.dt_s
        kf = KalmanFilter(dim_x=2 * N_STATES, dim_z=N_STATES)
        kf.F = np.eye(2 * N_STATES)
        kf.F[:N_STATES, N_STATES:] = dt * np.eye(N_STATES)
        kf.H = np.hstack([np.eye(N_STATES), np.zeros((N_STATES, N_STATES))])
        kf.harness_selects = N_STATES  # H picks the first N_STATES states: _update's products with H are slices
        meas = np.array([o.meas_sigma_xy_px, o.meas_sigma_xy_px, o.meas_sigma_theta_rad,
                         o.meas_sigma_size_px, o.meas_sigma_size_px])
        kf.R = np.diag(meas**2)
        acc = np.array([o.accel_sigma_xy_pxps2, o.accel_sigma_xy_pxps2, o.accel_sigma_theta_radps2,
                        o.accel_sigma_size_pxps2, o.accel_sigma_size_pxps2])
        # white-acceleration (piecewise constant) process noise per axis
        q = np.zeros((2 * N_STATES, 2 * N_STATES))
        for i, a in enumerate(acc):
            q[i, i] = a**2 * dt**4 / 4
            q[i, i + N_STATES] = q[i + N_STATES, i] = a**2 * dt**3 / 2
            q[i + N_STATES, i + N_STATES] = a**2 * dt**2
        self.Q0, self.R0 = q, kf.R.copy()
        kf.Q = q
        kf.x = np.concatenate([z, np.zeros(N_STATES)])
        kf.P = np.diag(np.concatenate([meas**2, (acc * 0.5) ** 2]))
        return kf

    def _scale_noise(self) -> None:
        size = 0.5 * (abs(self.kf.x[3]) + abs(self.kf.x[4]))
        k = max(1.0, size / self.opt.ref_size_px)
        if k == getattr(self, "_k_scaled", None) and self.kf is getattr(self, "_kf_scaled", None):
            return  # R and Q as last step's (k stays 1 while the pad is small): skip recomputing them
        self._k_scaled, self._kf_scaled = k, self.kf
        d = np.array([k, k, 1.0, k, k])
        self.kf.R = self.R0 * np.outer(d, d)
        # the size's acceleration grows as size^2 (W ~ 1/h, so dW/dt ~ W^2 dh/dt)
        q = np.array([k, k, 1.0, k * k, k * k])
        dd = np.concatenate([q, q])
        self.kf.Q = self.Q0 * np.outer(dd, dd)

    def _estimate(self, accepted: bool) -> Estimate:
        x = self.kf.x
        states = ImageStates(float(x[0]), float(x[1]), fold_quarter(float(x[2])), float(x[3]), float(x[4]))
        if accepted and self._det_zone is not None:
            self.zone_clear = self._det_zone
        return Estimate(states, x[N_STATES:].copy(), self.t_s - self.last_accept_t_s, accepted, self.zone_clear)

    def _pinhole(self, corners_px: np.ndarray) -> np.ndarray:
        """The detection's corners in pinhole pixels: a calibrated camera's
        distortion removed (harness.camera.distortion), so the states and the
        rotation homography hold."""
        if self.camera is None or not (self.camera.dist_k[0] or self.camera.dist_k[1]):
            return corners_px
        from harness.camera.distortion import undistort_px

        return undistort_px(corners_px, self.camera)

    def update(self, t_s: float, detection: Detection | None, nav: NavState | None = None) -> Estimate:
        """One step at ``t_s``; ``nav`` is the navigation estimate of the frame's
        time (its attitude is used for rotation compensation)."""
        self.t_s = t_s
        self._det_zone = None if detection is None else detection.zone_clear
        R_WC = None
        if nav is not None and self.opt.rotation_compensation and self.camera is not None:
            R_WC = frames.camera_pose_world(nav.pos_ned_m, nav.euler_rad, self.camera.R_BC, self.camera.t_BC_m)[0]
        R_prev, self.R_WC_prev = self.R_WC_prev, R_WC
        z = None if detection is None else states_from_corners(self._pinhole(detection.corners_px)).as_array()
        if R_WC is not None:
            self.history.append((t_s, R_WC))
        if self.kf is None:
            if z is None:
                return Estimate(None)
            self.kf = self._make_filter(z)
            self.last_accept_t_s = t_s
            return self._estimate(True)
        self._scale_noise()
        _predict(self.kf)
        if R_WC is not None and R_prev is not None:
            self._rotate_prediction(R_prev, R_WC)
        self.kf.x[2] = fold_quarter(self.kf.x[2])
        if z is None:
            return self._estimate(False)
        late = detection.capture_t_s is not None and detection.capture_t_s < t_s - 1e-9
        if late and self.opt.latency_compensation:
            z = self._bring_up_to_now(z, detection.capture_t_s, R_WC)
        kf = self.kf
        y = z - _h_x(kf)
        y[2] = fold_quarter(y[2])
        S = _h_p_ht(kf) + kf.R
        d2 = float(np.dot(y, np.linalg.solve(S, y)))
        if d2 > self.opt.gate_chi2:
            self.gated_in_a_row += 1
            n = self.opt.carrier_reinit_after
            if t_s - self.last_accept_t_s >= self.opt.reacquire_s or (self.moving and 0 < n <= self.gated_in_a_row):
                self.kf = self._make_filter(z)
                self.last_accept_t_s = t_s
                self.gated_in_a_row = 0
                return self._estimate(True)
            return self._estimate(False)
        self.gated_in_a_row = 0
        # feed the folded innovation through filterpy's update
        _update(self.kf, _h_x(self.kf) + y)
        self.kf.x[2] = fold_quarter(self.kf.x[2])
        self.last_accept_t_s = t_s
        return self._estimate(True)


class PassthroughEstimator:
    """No filter: the last detection's states, held while detections are missing."""

    def __init__(self):
        self.last: ImageStates | None = None
        self.last_t_s = -np.inf

    def reset(self, ctx: EpisodeContext) -> None:
        self.last, self.last_t_s = None, -np.inf

    def update(self, t_s: float, detection: Detection | None, nav: NavState | None = None) -> Estimate:
        if detection is not None:
            self.last, self.last_t_s = states_from_corners(detection.corners_px), t_s
            return Estimate(self.last, np.zeros(N_STATES), 0.0, True)
        return Estimate(self.last, np.zeros(N_STATES), t_s - self.last_t_s, False)


def _predict(kf: KalmanFilter) -> None:
    """filterpy's ``KalmanFilter.predict()`` without control input and fading
    memory (alpha 1, as this filter has them), in the same numpy operations
    in the same order, so the state is bit for bit filterpy's; it leaves out
    the prior copies (x_prior, P_prior) this filter never reads. Why: at
    20 Hz per episode filterpy's bookkeeping was a tenth of the estimator."""
    if kf.B is not None or kf._alpha_sq != 1.0:  # not this filter's: filterpy's own
        kf.predict()
        return
    F = kf.F
    kf.x = np.dot(F, kf.x)
    kf.P = np.dot(np.dot(F, kf.P), F.T) + kf.Q  # filterpy: 1.0 * (F P F') + Q; times 1.0 is exact


def _h_x(kf: KalmanFilter) -> np.ndarray:
    """H x. For this filter's H, which picks the first N states, the slice:
    a product whose other terms are exact zeros is that state exactly (for finite states), so
    the slice is bit for bit what the product gives, without the product."""
    n = getattr(kf, "harness_selects", None)
    return kf.x[:n] if n is not None else kf.H @ kf.x  # a view: both callers compute a new array from it


def _h_p_ht(kf: KalmanFilter) -> np.ndarray:
    """H P H^T: for a picking H, P's top-left block exactly (see _h_x)."""
    n = getattr(kf, "harness_selects", None)
    return kf.P[:n, :n] if n is not None else kf.H @ kf.P @ kf.H.T  # a view, as _h_x


def _update(kf: KalmanFilter, z: np.ndarray) -> None:
    """filterpy's ``KalmanFilter.update(z)`` for a 1-D state and measurement,
    the same numpy operations in the same order (Joseph form), without its
    copies of z, x_post and P_post, which this filter never reads; with this
    filter's picking H, its products with H are slices (_h_x), exactly."""
    if kf.x.ndim != 1 or kf.inv is not np.linalg.inv:
        kf.update(z)
        return
    kf._log_likelihood = kf._likelihood = kf._mahalanobis = None
    R, H, dot = kf.R, kf.H, np.dot
    n = getattr(kf, "harness_selects", None)
    kf.y = z - _h_x(kf)
    PHT = kf.P[:, :n].copy() if n is not None else dot(kf.P, H.T)  # contiguous, as the product was, for dot
    kf.S = (PHT[:n] if n is not None else dot(H, PHT)) + R
    kf.SI = np.linalg.inv(kf.S)
    kf.K = dot(PHT, kf.SI)
    kf.x = kf.x + dot(kf.K, kf.y)
    if n is not None:
        KH = np.zeros_like(kf._I)
        KH[:, :n] = kf.K
    else:
        KH = dot(kf.K, H)
    I_KH = kf._I - KH
    kf.P = dot(dot(I_KH, kf.P), I_KH.T) + dot(dot(kf.K, R), kf.K.T)
