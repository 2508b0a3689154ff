"""Data contracts shared by every role of the closed loop.

Frames and units follow docs/architecture.md: SI everywhere; world frame NED with its
origin at the landing-site centre on the ground (altitude h is z = -h); body
frame FRD; camera frame OpenCV (x right, y down, z along the optical axis);
image coordinates in pixels with pixel centres at integers.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class VehicleState:
    """Truth state of the vehicle at time ``t_s``.

    pos_ned_m: position of the body origin (centre of gravity) in NED, metres.
    vel_ned_mps: inertial velocity in NED, m/s (ground speed, not airspeed).
    euler_rad: (roll, pitch, yaw), rad, with R_WB = Rz(yaw) Ry(pitch) Rx(roll).
    rates_frd_rps: body rates (p, q, r) about FRD axes, rad/s.
    on_ground: any skid contact is compressed.
    """

    t_s: float
    pos_ned_m: np.ndarray
    vel_ned_mps: np.ndarray
    euler_rad: np.ndarray
    rates_frd_rps: np.ndarray
    on_ground: bool = False

    @property
    def alt_m(self) -> float:
        """Height of the centre of gravity above the ground plane, m."""
        return float(-self.pos_ned_m[2])

    @property
    def yaw_rad(self) -> float:
        return float(self.euler_rad[2])


@dataclass(frozen=True)
class NavState:
    """What the vehicle's navigation (the autopilot's EKF) believes at ``t_s``:
    what a real landing stack is given, where VehicleState is the truth
    (harness/dynamics/navigation.py makes it).

    The attribute names are VehicleState's where they mean the same, so code
    written against VehicleState keeps working; VehicleState.alt_m is a
    property of the position, NavState.alt_m is a field of its own.

    pos_ned_m: estimated CG position, NED, m: north/east from the EKF's
    GNSS-aided solution, down = minus its (barometric) height above the origin.
    vel_ned_mps: estimated ground velocity, NED, m/s.
    euler_rad: estimated (roll, pitch, yaw), rad, yaw wrapped to [-pi, pi).
    rates_frd_rps: body rates as the gyro reads them, FRD, rad/s.
    alt_m: estimated height of the CG above the ground below, m: the
    barometric height, or the rangefinder's where one is fitted and in range.
    on_ground: any skid contact is compressed.
    """

    t_s: float
    pos_ned_m: np.ndarray
    vel_ned_mps: np.ndarray
    euler_rad: np.ndarray
    rates_frd_rps: np.ndarray
    alt_m: float
    on_ground: bool = False

    @property
    def yaw_rad(self) -> float:
        return float(self.euler_rad[2])

    @staticmethod
    def from_truth(state: VehicleState, alt_m: float | None = None) -> NavState:
        """A perfect navigation: the truth, in copies (so a stack that writes
        into its arrays cannot change the truth); ``alt_m``: the height above
        what is below, where that is not the ground (default: the truth's)."""
        return NavState(
            t_s=state.t_s,
            pos_ned_m=np.array(state.pos_ned_m, dtype=float),
            vel_ned_mps=np.array(state.vel_ned_mps, dtype=float),
            euler_rad=np.array(state.euler_rad, dtype=float),
            rates_frd_rps=np.array(state.rates_frd_rps, dtype=float),
            alt_m=state.alt_m if alt_m is None else alt_m,
            on_ground=state.on_ground,
        )


@dataclass(frozen=True)
class Setpoint:
    """A command to the autopilot (PX4 offboard velocity mode).

    vel_ned_mps: velocity setpoint in NED, m/s (z positive down).
    yaw_rate_rps: yaw-rate setpoint about NED down, rad/s.
    land: hand over to the autopilot's own landing (descend at its landing
    speed, hold horizontal velocity at zero, disarm on touchdown).
    abort: call the landing off (the pad is blocked, say): the episode ends
    ABORTED, which the verdict counts right only where the pad was blocked.
    """

    vel_ned_mps: np.ndarray
    yaw_rate_rps: float = 0.0
    land: bool = False
    abort: bool = False

    @staticmethod
    def hold() -> Setpoint:
        return Setpoint(np.zeros(3), 0.0, False)


@dataclass(frozen=True)
class FrameTruth:
    """Exact ground truth of one camera frame.

    corners_px: (4, 2) projected pad corners (x, y) in pixels, in the pad's
    own corner order (front-left, front-right, back-right, back-left in the
    pad frame); may lie outside the image.
    bbox_xyxy: axis-aligned box of the projected corners, pixels (unclipped).
    bbox_clipped_xyxy: the same box clipped to the image, or None when the
    pad is wholly out of frame.
    in_frame_fraction: share of the pad's area that projects inside the image.
    visible_fraction: share of the pad's area that is in frame and not hidden
    by occluders.
    """

    corners_px: np.ndarray
    bbox_xyxy: np.ndarray
    bbox_clipped_xyxy: np.ndarray | None
    in_frame_fraction: float
    visible_fraction: float

    @property
    def visible(self) -> bool:
        return self.bbox_clipped_xyxy is not None and self.visible_fraction > 0.0


@dataclass(frozen=True)
class CameraModel:
    """A pinhole camera rigidly mounted on the body.

    K: 3x3 intrinsics (docs/architecture.md convention: cx = (W-1)/2, cy = (H-1)/2).
    R_BC: 3x3 rotation, columns are the camera axes in body axes.
    t_BC_m: camera origin in the body frame (FRD), metres.
    dist_k: radial distortion (k1, k2), OpenCV's model on normalised
    coordinates (harness.camera.distortion); (0, 0) is a perfect pinhole.
    """

    width_px: int
    height_px: int
    K: np.ndarray
    R_BC: np.ndarray
    t_BC_m: np.ndarray
    rate_hz: float = 20.0
    dist_k: tuple[float, float] = (0.0, 0.0)


@dataclass(frozen=True, slots=True)
class Frame:
    """What a detector receives: one camera image, when it was captured and the
    camera model. Nothing else: the vehicle's state and the pad's ground truth
    are the harness's (RenderedFrame), never a plug-in's.

    t_s: capture time, s. image: (H, W, 3) uint8 RGB, or None for a detector
    that declares needs_image = False. depth_m: the downward depth camera's
    image of the same instant where the episode flies one (``depth_camera``;
    harness.camera.depth: (48, 64) float32, depth along the optical axis, m,
    0 for no return), else None.
    """

    t_s: float
    image: np.ndarray | None
    camera: CameraModel
    depth_m: np.ndarray | None = None

    def __getattr__(self, name: str):
        raise AttributeError(f"a detector's Frame has only t_s, image, camera and depth_m; {name!r} is the harness's "
                             "(the truth and the vehicle state are never given to a plug-in)")


@dataclass(frozen=True)
class RenderedFrame:
    """A rendered frame as the harness keeps it: the image, the truth state it
    was taken from and its exact ground truth (for metrics, datasets and
    telemetry; a detector is given only ``frame``).

    image: (H, W, 3) uint8 RGB, or None when not rendered.
    state: the vehicle's truth state at the time of exposure.
    """

    t_s: float
    image: np.ndarray | None
    state: VehicleState
    camera: CameraModel
    truth: FrameTruth
    exposure: object = None  # harness.camera.sensor.Exposure of the frame, if rendered

    @property
    def frame(self) -> Frame:
        return Frame(self.t_s, self.image, self.camera)


@dataclass(frozen=True)
class Detection:
    """A landing-site detection in one image.

    corners_px: (4, 2) pad corners in pixels. A plain-box detector gives the
    box's own corners (x0,y0), (x1,y0), (x1,y1), (x0,y1); an oriented one the
    pad's corners, in order around the pad.
    bbox_xyxy: axis-aligned box, pixels.
    score: confidence in [0, 1].
    capture_t_s: when its frame was captured, s: set by the harness when the
    detection reaches the estimator, which may be later (processing latency);
    None where unknown.
    zone_clear: whether the pad's area looked clear of hazards (a detector
    with a depth image: harness.perception.zone); None where unjudged.
    """

    corners_px: np.ndarray
    bbox_xyxy: np.ndarray
    score: float = 1.0
    capture_t_s: float | None = None
    zone_clear: bool | None = None

    @staticmethod
    def from_box(bbox_xyxy, score: float = 1.0) -> Detection:
        x0, y0, x1, y1 = (float(v) for v in bbox_xyxy)
        corners = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=float)
        return Detection(corners, np.array([x0, y0, x1, y1], dtype=float), float(score))


@dataclass(frozen=True)
class ImageStates:
    """The paper's image states of the landing site.

    xc_px, yc_px: centroid, pixels. theta_rad: angle of the pad's edge to the
    image horizontal, folded into [-pi/4, pi/4). w_px, h_px: mean lengths of
    the parallel edges, pixels.
    """

    xc_px: float
    yc_px: float
    theta_rad: float
    w_px: float
    h_px: float

    def as_array(self) -> np.ndarray:
        return np.array([self.xc_px, self.yc_px, self.theta_rad, self.w_px, self.h_px])


@dataclass(frozen=True)
class Estimate:
    """The estimator's belief about the landing site's image states.

    states: filtered ImageStates, or None before the first detection.
    rates: d/dt of (xc, yc, theta, w, h) per second.
    age_s: time since the last accepted measurement, s.
    accepted: whether this step's measurement was accepted (not gated).
    zone_clear: the latest accepted detection's judgement of the pad's area
    (Detection.zone_clear); None where none was made.
    """

    states: ImageStates | None
    rates: np.ndarray = field(default_factory=lambda: np.zeros(5))
    age_s: float = float("inf")
    accepted: bool = False
    zone_clear: bool | None = None

    @property
    def valid(self) -> bool:
        return self.states is not None


class Outcome(enum.StrEnum):
    """How an episode ended: what happened, not whether it passed (the row's
    ``success`` column is the verdict, harness.verdict).

    A StrEnum: each member equals its name as a string, which is what the
    row's ``outcome`` column stores, so stored rows, CSV and Parquet compare
    with the members directly (``df["outcome"] == Outcome.CRASHED``).

    LANDED_ON_PAD / LANDED_OFF_PAD: at rest on the skids, the CG over the
    pad's footprint or not. CRASHED: as the dynamics judge it. TARGET_LOST: no
    accepted detection for the episode's lost timeout. TIMEOUT: not landed in
    the episode's simulated time limit (a truncation). FLEW_AWAY: beyond the
    fly-away distance or height. CRASHED_OBSTACLE: the airframe touched a
    solid obstacle in flight (harness.dynamics.obstacles; the episode ends
    at that control step), or the vehicle tipped off an obstacle's top. LANDED_ON_OBSTACLE: at rest on an obstacle's top.
    ABORTED: the stack called the landing off (``Setpoint.abort``): right
    for a blocked pad, a failure otherwise (harness.verdict). STACK_ERROR: the detector, estimator or
    controller under test raised (its traceback is stored): a failure of that
    stack, counted in every rate. HARNESS_ERROR: the harness itself failed;
    kept out of the rates, and a campaign with one exits non-zero.
    """

    LANDED_ON_PAD = "LANDED_ON_PAD"
    LANDED_OFF_PAD = "LANDED_OFF_PAD"
    CRASHED = "CRASHED"
    TARGET_LOST = "TARGET_LOST"
    TIMEOUT = "TIMEOUT"
    FLEW_AWAY = "FLEW_AWAY"
    CRASHED_OBSTACLE = "CRASHED_OBSTACLE"
    LANDED_ON_OBSTACLE = "LANDED_ON_OBSTACLE"
    ABORTED = "ABORTED"
    STACK_ERROR = "STACK_ERROR"
    HARNESS_ERROR = "HARNESS_ERROR"

    @property
    def landed(self) -> bool:
        """At rest on the skids, on the pad or off it."""
        return self in (Outcome.LANDED_ON_PAD, Outcome.LANDED_OFF_PAD)

    @property
    def flown(self) -> bool:
        """Counts in the rates: everything but a harness error."""
        return self is not Outcome.HARNESS_ERROR


class FlightPhase(enum.StrEnum):
    """The phase of a flight (harness.dynamics.flight.FlightStatus.phase).

    FLYING: airborne, or touching down and not yet at rest. LANDED: at rest on
    its skids (disarmed or spooling down). CRASHED: as the dynamics judge it
    (too fast a contact, a tip-over). Final once LANDED or CRASHED. A StrEnum
    whose values are the lower-case words the flight has always reported.
    """

    FLYING = "flying"
    LANDED = "landed"
    CRASHED = "crashed"
