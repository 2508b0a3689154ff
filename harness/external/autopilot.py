"""The autopilot an external stack talks to: its modes, commands and position loop.

The harness's FCS flies velocity setpoints (harness.types.Setpoint); this
module is the layer PX4's commander, navigator and position controller (or
ArduPilot's mode logic) are above it, as far as a landing stack sees them:

- Commands (COMMAND_LONG or COMMAND_INT, ``command``): arm (the vehicle is
  armed and flying at the start: accepted), disarm (only on the ground:
  PX4 and ArduPilot deny it in flight; the forced disarm is not modelled),
  take-off, land (PX4: AUTO.LAND, a plain landing; ArduPilot: LAND, its
  precision landing), set mode (``harness.external.modes``; PX4's precision
  landing is AUTO.PRECLAND, entered in its "required" mode as PX4's
  navigator does). Each returns a MAV_RESULT.
- Offboard (``offboard_setpoint``): SET_POSITION_TARGET_LOCAL_NED, position
  and/or velocity and yaw or yaw rate, in the frames each autopilot takes
  (PX4: LOCAL_NED and BODY_NED; ArduPilot: LOCAL_NED, LOCAL_OFFSET_NED,
  BODY_NED, BODY_OFFSET_NED); another frame or an acceleration-only target
  is ignored and counted. PX4 enters OFFBOARD only while setpoints arrive
  and lands when they stop for COM_OF_LOSS_T (COM_OBL_ACT's default);
  ArduPilot's GUIDED stops after GUID_TIMEOUT.
- Landing targets (``landing_target``): each autopilot's own rules
  (harness.external.precland), ignored ones counted with the reason.
- ``setpoint``: the mode's goal through a P position loop with each
  autopilot's default gains and limits (``LOOP``), the landing descent at
  its landing speeds.

Frames: the local NED frame is the harness's world frame (origin at the site
centre, on the ground); the stack knows it as LOCAL_POSITION_NED's and
HOME_POSITION's frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from harness.external.modes import Mode, mode_of, px4_custom
from harness.external.precland import ArduPrecLand, PX4PrecLand, Target, ardupilot_target, px4_target
from harness.frames import wrap_pi
from harness.types import NavState, Setpoint

# MAV_RESULT
ACCEPTED, TEMPORARILY_REJECTED, DENIED, UNSUPPORTED, FAILED = 0, 1, 2, 3, 4
# MAV_CMD
CMD_NAV_TAKEOFF, CMD_NAV_LAND, CMD_DO_SET_MODE, CMD_ARM_DISARM, CMD_DO_GO_AROUND = 22, 21, 176, 400, 191
#: The modes that are a landing: leaving one for another before touchdown is the landing aborted.
_LANDING = frozenset({"land", "precland"})
# SET_POSITION_TARGET type_mask bits (POSITION_TARGET_TYPEMASK)
_IGNORE_POS, _IGNORE_VEL, _IGNORE_ACC, _IGNORE_YAW, _IGNORE_YAW_RATE = 0b111, 0b111000, 0b111000000, 1024, 2048
_FRAMES = {"px4": (1, 8), "ardupilot": (1, 7, 8, 9)}  # MAV_FRAME_LOCAL_NED, LOCAL_OFFSET_NED, BODY_NED, BODY_OFFSET_NED


@dataclass(frozen=True)
class Loop:
    """An autopilot's position loop and landing speeds (its parameter
    defaults, named per field)."""

    xy_p: float  # 1/s: PX4 MPC_XY_P 0.95; ArduPilot PSC_POSXY_P 1.0
    z_p: float  # 1/s: PX4 MPC_Z_P 1.0; ArduPilot PSC_POSZ_P 1.0
    xy_max_mps: float  # auto modes' horizontal speed: PX4 MPC_XY_CRUISE 5; ArduPilot WPNAV_SPEED 10
    up_max_mps: float  # PX4 MPC_Z_VEL_MAX_UP 3; ArduPilot WPNAV_SPEED_UP 2.5
    down_max_mps: float  # PX4 MPC_Z_VEL_MAX_DN 1; ArduPilot WPNAV_SPEED_DN 1.5
    land_mps: float  # PX4 MPC_LAND_SPEED 0.7; ArduPilot LAND_SPEED 0.5
    land_slow_below_m: float  # PX4 MPC_LAND_ALT2 5 (MPC_LAND_ALT1 10 above); ArduPilot LAND_ALT_LOW 10
    land_fast_above_m: float
    yaw_p: float  # 1/s: PX4 MC_YAW_P 2.8; ArduPilot ATC_ANG_YAW_P 4.5
    yaw_rate_max_rps: float  # PX4 MPC_YAWRAUTO_MAX 45 deg/s; ArduPilot ATC_RATE_Y_MAX 0 -> 60 deg/s chosen
    takeoff_alt_m: float  # PX4 MIS_TAKEOFF_ALT 2.5; ArduPilot: the command's altitude, 2.5 m chosen without
    setpoint_timeout_s: float  # PX4 COM_OF_LOSS_T 1.0 (then COM_OBL_ACT 0: land); ArduPilot GUID_TIMEOUT 3 (stop)


LOOP = {
    "px4": Loop(0.95, 1.0, 5.0, 3.0, 1.0, 0.7, 5.0, 10.0, 2.8, math.radians(45.0), 2.5, 1.0),
    "ardupilot": Loop(1.0, 1.0, 10.0, 2.5, 1.5, 0.5, 10.0, 10.0, 4.5, math.radians(60.0), 2.5, 3.0),
}


@dataclass(frozen=True)
class OffboardSetpoint:
    """A SET_POSITION_TARGET_LOCAL_NED as the autopilot keeps it, in the
    local NED frame: position (m), velocity (m/s), yaw (rad), yaw rate
    (rad/s), each None where the type mask ignores it; received at ``t_s``."""

    t_s: float
    pos_ned_m: np.ndarray | None
    vel_ned_mps: np.ndarray | None
    yaw_rad: float | None
    yaw_rate_rps: float | None


@dataclass
class Counters:
    """What the stack sent that the autopilot used or ignored (for the row)."""

    landing_targets: int = 0
    landing_targets_ignored: int = 0
    setpoints: int = 0
    ignored: int = 0  # setpoints and commands refused: a frame or mask it does not take, an unknown command
    ignored_why: dict = field(default_factory=dict)

    def ignore(self, what: str, why: str) -> None:
        if what == "landing_target":
            self.landing_targets_ignored += 1
        else:
            self.ignored += 1
        key = f"{what}: {why}"
        self.ignored_why[key] = self.ignored_why.get(key, 0) + 1


class Autopilot:
    """One episode's autopilot (``kind``: "px4" or "ardupilot"), starting
    armed, in the air, holding ``nav0``'s position and heading (PX4
    AUTO.LOITER, ArduPilot LOITER), as a vehicle handed to the stack.
    ``rangefinder``: one is fitted (ArduPilot's angle-only targets need it)."""

    def __init__(self, kind: str, nav0: NavState, rangefinder: bool = False):
        self.kind, self.loop, self.rangefinder = kind, LOOP[kind], rangefinder
        self.armed, self.landed = True, False
        self.aborted = False  # a landing called off: a mode change out of it, or MAV_CMD_DO_GO_AROUND
        self.counters = Counters()
        self.modes: list[str] = []
        self.target: Target | None = None
        self.statustext: list[str] = []  # what the autopilot would tell a ground station (STATUSTEXT)
        self._sp: OffboardSetpoint | None = None
        self._precland = None
        self._set_mode(Mode.HOLD, nav0)

    # --- modes ----------------------------------------------------------------

    def _set_mode(self, mode: Mode, nav: NavState, precland_required: bool = True) -> None:
        self.mode = mode
        self._hold_pos = np.asarray(nav.pos_ned_m, float).copy()
        self._hold_yaw = float(nav.euler_rad[2])
        if mode is Mode.TAKEOFF:
            self._hold_pos[2] = min(self._hold_pos[2], -self.loop.takeoff_alt_m)
        if mode is Mode.PRECLAND:
            self._precland = PX4PrecLand(required=precland_required) if self.kind == "px4" else ArduPrecLand()
            self._precland.activate(nav.t_s, nav)
        if not self.modes or self.modes[-1] != str(mode):
            self.modes.append(str(mode))

    def _want_mode(self, mode: Mode | None, nav: NavState) -> int:
        if mode is None:
            return DENIED
        if mode is Mode.OFFBOARD and self.kind == "px4" and not self._sp_fresh(nav.t_s):
            self.statustext.append("Switching to Offboard is currently not available")
            return TEMPORARILY_REJECTED  # PX4's commander: offboard needs a setpoint stream first
        if self.landed and mode is not Mode.TAKEOFF:
            return DENIED
        if mode is not self.mode:
            if str(self.mode) in _LANDING and str(mode) not in _LANDING:
                self.aborted = True
            self._set_mode(mode, nav)
        return ACCEPTED

    # --- what the stack sends -------------------------------------------------

    def command(self, cmd: int, p: tuple, nav: NavState) -> int:
        """The MAV_RESULT of a COMMAND_LONG / COMMAND_INT (``p``: its seven params)."""
        if cmd == CMD_ARM_DISARM:
            if p[0] >= 0.5:
                return ACCEPTED if self.armed else DENIED  # re-arming after a landing is not modelled
            if self.landed:
                self.armed = False
                return ACCEPTED
            return DENIED  # disarm in flight: denied (forced disarm, param2 21196, not modelled)
        if cmd == CMD_NAV_LAND:
            # PX4's commander lands plainly (AUTO.LAND: param2's precision mode is a mission item's); its
            # precision landing is the mode AUTO.PRECLAND. ArduPilot's LAND is its precision landing.
            return self._want_mode(Mode.LAND if self.kind == "px4" else Mode.PRECLAND, nav)
        if cmd == CMD_NAV_TAKEOFF:
            if self.landed:
                return DENIED  # a take-off after the landing: the episode is over
            return self._want_mode(Mode.TAKEOFF, nav)
        if cmd == CMD_DO_GO_AROUND:  # abort the landing: hold where it is (PX4 and ArduPilot alike here)
            if str(self.mode) not in _LANDING or self.landed:
                return DENIED
            return self._want_mode(Mode.HOLD, nav)
        if cmd == CMD_DO_SET_MODE:
            if not int(p[0]) & 1:  # MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
                return DENIED
            custom = px4_custom(p[1], p[2]) if self.kind == "px4" else int(p[1])
            return self._want_mode(mode_of(self.kind, custom), nav)
        self.counters.ignore("command", f"MAV_CMD {cmd} unsupported")
        return UNSUPPORTED

    def offboard_setpoint(self, msg, nav: NavState) -> None:
        """A SET_POSITION_TARGET_LOCAL_NED, kept if this autopilot takes its frame and mask."""
        mask, frame = int(msg.type_mask), int(msg.coordinate_frame)
        if frame not in _FRAMES[self.kind]:
            self.counters.ignore("setpoint", f"frame {frame} unsupported")
            return
        pos = None if mask & _IGNORE_POS == _IGNORE_POS else np.array([msg.x, msg.y, msg.z], float)
        vel = None if mask & _IGNORE_VEL == _IGNORE_VEL else np.array([msg.vx, msg.vy, msg.vz], float)
        if pos is None and vel is None:
            self.counters.ignore("setpoint", "neither position nor velocity (acceleration targets unsupported)")
            return
        yaw_sp = None if mask & _IGNORE_YAW else float(msg.yaw)
        yaw_rate_sp = None if mask & _IGNORE_YAW_RATE else float(msg.yaw_rate)
        if any(v is not None and not np.isfinite(v).all() for v in (pos, vel, yaw_sp, yaw_rate_sp)):
            self.counters.ignore("setpoint", "non-finite target")
            return
        yaw = float(nav.euler_rad[2])
        rot = np.array([[math.cos(yaw), -math.sin(yaw), 0.0], [math.sin(yaw), math.cos(yaw), 0.0], [0.0, 0.0, 1.0]])
        if frame in (8, 9):  # body-aligned: rotated by the heading
            vel = None if vel is None else rot @ vel
            pos = None if pos is None else rot @ pos
        if pos is not None and frame in (7, 8, 9):  # offsets from the vehicle (BODY_NED's position too, ArduPilot)
            pos = pos + np.asarray(nav.pos_ned_m, float)
        self._sp = OffboardSetpoint(nav.t_s, pos, vel, yaw_sp, yaw_rate_sp)
        self.counters.setpoints += 1

    def landing_target(self, msg, nav: NavState) -> None:
        """A LANDING_TARGET: kept as the target if this autopilot takes it."""
        if self.kind == "px4":
            target, why = px4_target(msg, nav.t_s)
        else:
            target, why = ardupilot_target(msg, nav.t_s, nav, self.rangefinder)
        if target is None:
            self.counters.ignore("landing_target", why)
            if "frame" in why:
                self.statustext.append(f"landing target: {why}")
            return
        self.target = target
        self.counters.landing_targets += 1

    # --- what the vehicle flies -----------------------------------------------

    def _sp_fresh(self, t_s: float) -> bool:
        return self._sp is not None and t_s - self._sp.t_s <= self.loop.setpoint_timeout_s

    def setpoint(self, nav: NavState, landed: bool) -> Setpoint:
        """The velocity setpoint of this control step in the current mode.
        ``landed``: the land detector has fired (the autopilot then disarms)."""
        if landed and not self.landed:
            self.landed, self.armed = True, False  # PX4 COM_DISARM_LAND, ArduPilot's auto-disarm
        lp, t = self.loop, nav.t_s
        if self.mode is Mode.OFFBOARD and not self._sp_fresh(t):
            if self.kind == "px4":
                self.statustext.append("Offboard connection lost: landing")
                self._set_mode(Mode.LAND, nav)  # COM_OBL_ACT 0
            else:
                self._set_mode(Mode.HOLD, nav)  # GUIDED stops at GUID_TIMEOUT
        if self.mode is Mode.OFFBOARD:
            return self._follow(nav)
        if self.mode is Mode.PRECLAND:
            goal = self._precland.step(t, nav, self.target)
            xy, z, land = goal.xy_ned_m, goal.z_ned_m, goal.land
        else:
            xy, z, land = self._hold_pos[:2], self._hold_pos[2], self.mode is Mode.LAND
            if self.mode is Mode.TAKEOFF and abs(nav.pos_ned_m[2] - z) < 0.1:
                self._set_mode(Mode.HOLD, nav)
        vel = np.zeros(3)
        vel[:2] = _limit(lp.xy_p * (np.asarray(xy) - nav.pos_ned_m[:2]), lp.xy_max_mps)
        if land:
            vel[2] = self._land_speed(nav.alt_m)
        else:
            vel[2] = float(np.clip(lp.z_p * (z - nav.pos_ned_m[2]), -lp.up_max_mps, lp.down_max_mps))
        return Setpoint(vel, self._yaw_rate(self._hold_yaw, nav), land)

    def _follow(self, nav: NavState) -> Setpoint:
        sp, lp = self._sp, self.loop
        vel = np.zeros(3) if sp.vel_ned_mps is None else sp.vel_ned_mps.copy()
        if sp.pos_ned_m is not None:
            err = sp.pos_ned_m - nav.pos_ned_m
            vel[:2] += lp.xy_p * err[:2]
            vel[2] += lp.z_p * err[2]
            vel[:2] = _limit(vel[:2], lp.xy_max_mps)
            vel[2] = float(np.clip(vel[2], -lp.up_max_mps, lp.down_max_mps))
        if sp.yaw_rate_rps is not None:
            rate = float(np.clip(sp.yaw_rate_rps, -lp.yaw_rate_max_rps, lp.yaw_rate_max_rps))
        elif sp.yaw_rad is not None:
            rate = self._yaw_rate(sp.yaw_rad, nav)
        else:
            rate = 0.0
        return Setpoint(vel, rate, False)

    def _yaw_rate(self, yaw_rad: float, nav: NavState) -> float:
        lp = self.loop
        return float(np.clip(lp.yaw_p * wrap_pi(yaw_rad - float(nav.euler_rad[2])), -lp.yaw_rate_max_rps,
                             lp.yaw_rate_max_rps))

    def _land_speed(self, height_m: float) -> float:
        """The landing descent at ``height_m`` above the ground: fast above
        ``land_fast_above_m``, the landing speed below ``land_slow_below_m``, linear between."""
        lp = self.loop
        if height_m <= lp.land_slow_below_m:
            return lp.land_mps
        if height_m >= lp.land_fast_above_m:
            return lp.down_max_mps
        f = (height_m - lp.land_slow_below_m) / (lp.land_fast_above_m - lp.land_slow_below_m)
        return lp.land_mps + f * (lp.down_max_mps - lp.land_mps)


def _limit(v: np.ndarray, vmax: float) -> np.ndarray:
    n = float(np.hypot(*v))
    return v * (vmax / n) if n > vmax else v
