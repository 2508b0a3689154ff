"""Precision landing on a stack's LANDING_TARGET, as each autopilot does it.

What reaches a precision landing is a target position in the local NED frame
(m) stamped with its measurement time (s, the vehicle's boot clock: the
harness's simulated time). How a LANDING_TARGET becomes one, and which are
ignored, is each autopilot's own rule (``px4_target`` and ``ardupilot_target``):

- PX4 (mavlink_receiver.cpp, handle_message_landing_target): only a message
  with ``position_valid`` in MAV_FRAME_LOCAL_NED is used, its x, y, z the
  target's absolute position; a valid position in any other frame is
  refused with "landing target: coordinate frame unsupported", and a message
  without a position (the angle fields only) is dropped silently.
- ArduPilot (AC_PrecLand, the companion backend): a position must be in
  MAV_FRAME_BODY_FRD with ``distance > 0`` (it is divided by it into a line
  of sight); another frame is refused ("Plnd: Frame not supported"); a
  message without a position is read from its angles (angle_x, angle_y, in
  the image's axes). The line of sight, rotated to NED by the attitude
  estimate, meets the ground at the distance given, or, with a rangefinder
  fitted, at the height above the ground it measures (without one, angles
  without a distance are not used: LANDING_TARGET_TIMEOUT_MS then ends the
  landing on the target).

``PX4PrecLand`` is PX4's precision-landing mode (navigator/precland.cpp,
v1.12): start, horizontal approach at the altitude it was entered at,
descent over the target, final approach below PLD_FAPPR_ALT, search at
PLD_SRCH_ALT when the target is lost, fallback to a plain landing; its
parameters are PLD_*'s defaults (precland_params.c, cited per field).
``ArduPrecLand`` is ArduPilot's LAND with PLND_ENABLED: it lands on the
target while it is acquired and where it is otherwise (no retry: PLND_STRICT
and PLND_RET_MAX, ArduPilot 4.1's retries, are not modelled).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from harness.frames import R_BC_DOWN, R_WB_from_euler
from harness.types import NavState

MAV_FRAME_LOCAL_NED = 1
MAV_FRAME_BODY_FRD = 12

#: AC_PrecLand's target timeout: a target is no longer acquired 2 s after its
#: last measurement (LANDING_TARGET_TIMEOUT_MS in AC_PrecLand.cpp)
ARDU_TARGET_TIMEOUT_S = 2.0


@dataclass(frozen=True)
class Target:
    """A landing target as the autopilot holds it: measured at ``t_s`` (s), at
    ``pos_ned_m`` (local NED, m: the world frame; its down the ground's)."""

    t_s: float
    pos_ned_m: np.ndarray


def px4_target(msg, t_s: float) -> tuple[Target | None, str]:
    """(the Target, "") of a LANDING_TARGET PX4 uses, or (None, why it is ignored)."""
    if not getattr(msg, "position_valid", 0):
        return None, "no position (position_valid = 0): PX4 uses only positions"
    if msg.frame != MAV_FRAME_LOCAL_NED:
        return None, f"coordinate frame {msg.frame} unsupported (PX4 takes MAV_FRAME_LOCAL_NED)"
    pos = np.array([msg.x, msg.y, msg.z], float)
    if not np.isfinite(pos).all():
        return None, "non-finite position"
    return Target(_stamp_s(msg.time_usec, t_s), pos), ""


def ardupilot_target(msg, t_s: float, nav: NavState, rangefinder: bool = False) -> tuple[Target | None, str]:
    """(the Target, "") of a LANDING_TARGET ArduPilot uses, or (None, why it is ignored). Angles without a
    distance need a rangefinder (AC_PrecLand's construct_pos_meas_using_rangefinder): ``rangefinder``."""
    if not getattr(msg, "position_valid", 0) and not msg.distance > 0 and not rangefinder:
        return None, "angles without a distance need a rangefinder"
    if getattr(msg, "position_valid", 0):
        if msg.frame != MAV_FRAME_BODY_FRD:
            return None, f"frame {msg.frame} not supported (ArduPilot takes MAV_FRAME_BODY_FRD)"
        if not msg.distance > 0:
            return None, "a body-frame position needs distance > 0"
        los_b = np.array([msg.x, msg.y, msg.z], float) / float(msg.distance)
    else:
        # the image's angles, x right and y down: ArduPilot takes the camera to look down with image-up forward
        los_b = R_BC_DOWN @ np.array([math.tan(msg.angle_x), math.tan(msg.angle_y), 1.0])
    if not np.isfinite(los_b).all() or np.linalg.norm(los_b) == 0.0:
        return None, "non-finite line of sight"
    los_n = R_WB_from_euler(*nav.euler_rad) @ (los_b / np.linalg.norm(los_b))
    if los_n[2] <= 1e-3:
        return None, "the line of sight does not point down"
    dist = float(msg.distance) if msg.distance > 0 else float(nav.alt_m) / los_n[2]
    rel = los_n * dist
    if not np.isfinite(rel).all():
        return None, "non-finite distance"
    return Target(_stamp_s(msg.time_usec, t_s), np.asarray(nav.pos_ned_m, float) + rel), ""


def _stamp_s(time_usec: int, t_s: float) -> float:
    """A message's time as the vehicle's clock, s. The harness's clock is the
    simulated time since boot; a stamp of the Unix epoch (MAVLink lets either
    be used, told apart by magnitude) or none is taken as received now."""
    if not time_usec or time_usec > 1e15:
        return t_s
    return min(time_usec / 1e6, t_s)


class PrecLandState(enum.StrEnum):
    START = "start"
    HORIZONTAL_APPROACH = "horizontal_approach"
    DESCEND_ABOVE_TARGET = "descend_above_target"
    FINAL_APPROACH = "final_approach"
    SEARCH = "search"
    FALLBACK = "fallback"


@dataclass(frozen=True)
class PX4PrecLandParams:
    """PX4's precision-landing parameters, defaults of precland_params.c."""

    btout_s: float = 5.0  # PLD_BTOUT: the target is lost this long after its last measurement
    hacc_rad_m: float = 0.2  # PLD_HACC_RAD: start descending when closer above the target
    fappr_alt_m: float = 0.1  # PLD_FAPPR_ALT: below this, a lost target no longer stops the landing
    srch_alt_m: float = 10.0  # PLD_SRCH_ALT: the search climbs to this height above home
    srch_tout_s: float = 10.0  # PLD_SRCH_TOUT: search this long, then land normally
    max_srch: int = 3  # PLD_MAX_SRCH: searches allowed before a normal landing
    #: held within PLD_HACC_RAD this long before the descent starts (precland.cpp's 2 s)
    settle_s: float = 2.0


@dataclass(frozen=True)
class Goal:
    """What a landing mode asks of the position controller this step:
    hold ``xy_ned_m`` (m, local NED) and either the height ``z_ned_m`` (m,
    down) or, with ``land``, descend at the landing speed."""

    xy_ned_m: np.ndarray
    z_ned_m: float | None
    land: bool


class PX4PrecLand:
    """PX4's AUTO.PRECLAND, one decision per control step (``step``).
    ``required``: the landing searches for a target it does not see at the
    start (PLD mode "required", MAV_CMD_NAV_LAND param2 = 2); otherwise
    (opportunistic) it lands normally. ``state`` and ``searches`` are for
    telemetry; ``history`` the states entered, in order."""

    def __init__(self, params: PX4PrecLandParams | None = None, required: bool = True):
        self.p = params or PX4PrecLandParams()
        self.required = required
        self.state = PrecLandState.START
        self.history: list[str] = []
        self.searches = 0
        self._entered_s = 0.0
        self._approach_z = 0.0
        self._hold_xy = np.zeros(2)
        self._reached_s: float | None = None

    def _go(self, state: PrecLandState, t_s: float, nav: NavState) -> None:
        self.state, self._entered_s, self._reached_s = state, t_s, None
        self._hold_xy = np.asarray(nav.pos_ned_m[:2], float).copy()
        self.history.append(str(state))
        if state is PrecLandState.SEARCH:
            self.searches += 1

    def _valid(self, target: Target | None, t_s: float) -> bool:
        return target is not None and t_s - target.t_s < self.p.btout_s

    def activate(self, t_s: float, nav: NavState) -> None:
        self._approach_z = float(nav.pos_ned_m[2])
        self._go(PrecLandState.START, t_s, nav)

    def _search_or_fallback(self, t_s: float, nav: NavState) -> None:
        if self.required and self.searches < self.p.max_srch:
            self._go(PrecLandState.SEARCH, t_s, nav)
        else:
            self._go(PrecLandState.FALLBACK, t_s, nav)

    def step(self, t_s: float, nav: NavState, target: Target | None) -> Goal:
        """The Goal at ``t_s`` given the latest target (None: never seen)."""
        valid = self._valid(target, t_s)
        s = self.state
        if s is PrecLandState.START:
            if valid:
                self._go(PrecLandState.HORIZONTAL_APPROACH, t_s, nav)
            else:
                self._search_or_fallback(t_s, nav)
        elif s is PrecLandState.HORIZONTAL_APPROACH:
            if not valid:
                self._go(PrecLandState.START, t_s, nav)
                return self.step(t_s, nav, target)
            off = np.abs(target.pos_ned_m[:2] - nav.pos_ned_m[:2])
            if (off < self.p.hacc_rad_m).all():
                self._reached_s = t_s if self._reached_s is None else self._reached_s
                if t_s - self._reached_s >= self.p.settle_s - 1e-9:
                    self._go(PrecLandState.DESCEND_ABOVE_TARGET, t_s, nav)
            else:
                self._reached_s = None
        elif s is PrecLandState.DESCEND_ABOVE_TARGET and not valid:
            self._search_or_fallback(t_s, nav)
        elif s is PrecLandState.DESCEND_ABOVE_TARGET and target.pos_ned_m[2] - nav.pos_ned_m[2] < self.p.fappr_alt_m:
            self._go(PrecLandState.FINAL_APPROACH, t_s, nav)
        elif s is PrecLandState.SEARCH:
            if valid and target.t_s >= self._entered_s:
                self._go(PrecLandState.HORIZONTAL_APPROACH, t_s, nav)
            elif t_s - self._entered_s >= self.p.srch_tout_s:
                self._go(PrecLandState.FALLBACK, t_s, nav)
        return self._goal(target)

    def _goal(self, target: Target | None) -> Goal:
        s = self.state
        if s is PrecLandState.HORIZONTAL_APPROACH:
            return Goal(target.pos_ned_m[:2].copy(), self._approach_z, False)
        if s is PrecLandState.DESCEND_ABOVE_TARGET:
            return Goal(target.pos_ned_m[:2].copy(), None, True)
        if s is PrecLandState.SEARCH:
            return Goal(self._hold_xy, -self.p.srch_alt_m, False)
        if s is PrecLandState.START:
            return Goal(self._hold_xy, self._approach_z, False)
        return Goal(self._hold_xy, None, True)  # final approach, fallback: land where it is


class ArduPrecLand:
    """ArduPilot's LAND with precision landing (PLND_ENABLED = 1): over the
    target while it is acquired (a measurement in the last
    ARDU_TARGET_TIMEOUT_S), descending all the while; where it last was
    otherwise. ``state`` for telemetry."""

    def __init__(self):
        self.state = PrecLandState.START
        self.history: list[str] = []
        self._hold_xy = np.zeros(2)

    def activate(self, t_s: float, nav: NavState) -> None:
        self._hold_xy = np.asarray(nav.pos_ned_m[:2], float).copy()
        self.state = PrecLandState.START
        self.history.append(str(self.state))

    def step(self, t_s: float, nav: NavState, target: Target | None) -> Goal:
        acquired = target is not None and t_s - target.t_s < ARDU_TARGET_TIMEOUT_S
        state = PrecLandState.DESCEND_ABOVE_TARGET if acquired else PrecLandState.FALLBACK
        if state is not self.state:
            self.state = state
            self.history.append(str(state))
        if acquired:
            self._hold_xy = target.pos_ned_m[:2].copy()
        return Goal(self._hold_xy, None, True)
