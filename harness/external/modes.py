"""The flight modes an external stack can see and ask for, as each autopilot encodes them.

The harness's autopilot (harness.external.autopilot) has one set of modes
(``Mode``); a HEARTBEAT reports them, and MAV_CMD_DO_SET_MODE asks for them,
in the autopilot's own numbers:

- PX4: ``custom_mode = main_mode << 16 | sub_mode << 24`` (px4_custom_mode.h):
  main modes POSCTL 3, AUTO 4, OFFBOARD 6; AUTO's sub modes LOITER 3, LAND 6,
  PRECLAND 9 (and TAKEOFF 2).
- ArduPilot Copter: ``custom_mode`` is the mode number (GUIDED 4, LOITER 5,
  LAND 9; precision landing is LAND with PLND_ENABLED).
"""

from __future__ import annotations

import enum

AUTOPILOTS = ("px4", "ardupilot")

# MAVLink enums used here (common.xml), named as there
MAV_AUTOPILOT_ARDUPILOTMEGA = 3
MAV_AUTOPILOT_PX4 = 12
MAV_TYPE_QUADROTOR = 2
MAV_MODE_FLAG_CUSTOM_MODE_ENABLED = 1
MAV_MODE_FLAG_GUIDED_ENABLED = 8
MAV_MODE_FLAG_STABILIZE_ENABLED = 16
MAV_MODE_FLAG_SAFETY_ARMED = 128
MAV_STATE_STANDBY = 3
MAV_STATE_ACTIVE = 4


class Mode(enum.StrEnum):
    """The harness autopilot's modes. HOLD: hold the position where entered
    (PX4 AUTO.LOITER, ArduPilot LOITER). OFFBOARD: follow the stack's
    SET_POSITION_TARGET_LOCAL_NED (PX4 OFFBOARD, ArduPilot GUIDED). LAND:
    descend where entered. PRECLAND: land on the LANDING_TARGET
    (PX4 AUTO.PRECLAND; ArduPilot LAND with its precision landing).
    TAKEOFF: climb to the take-off height and hold."""

    HOLD = "hold"
    OFFBOARD = "offboard"
    LAND = "land"
    PRECLAND = "precland"
    TAKEOFF = "takeoff"


_PX4_MAIN_AUTO, _PX4_MAIN_OFFBOARD, _PX4_MAIN_POSCTL = 4, 6, 3
_PX4_AUTO_SUB = {Mode.TAKEOFF: 2, Mode.HOLD: 3, Mode.LAND: 6, Mode.PRECLAND: 9}
_ARDU = {Mode.OFFBOARD: 4, Mode.HOLD: 5, Mode.LAND: 9, Mode.TAKEOFF: 4}
# ArduPilot's LAND is a precision landing when PLND_ENABLED; the harness's ArduPilot always has it enabled
_ARDU_BACK = {4: Mode.OFFBOARD, 5: Mode.HOLD, 9: Mode.PRECLAND, 16: Mode.HOLD}  # 16: POSHOLD


def custom_mode(autopilot: str, mode: Mode) -> int:
    """HEARTBEAT.custom_mode of ``mode``."""
    if autopilot == "px4":
        if mode is Mode.OFFBOARD:
            return _PX4_MAIN_OFFBOARD << 16
        return _PX4_MAIN_AUTO << 16 | _PX4_AUTO_SUB[mode] << 24
    return 9 if mode is Mode.PRECLAND else _ARDU[mode]


def mode_of(autopilot: str, custom: int) -> Mode | None:
    """The Mode a DO_SET_MODE's custom mode asks for (param2 and param3 for
    PX4's main and sub mode; param2 ArduPilot's number); None: a mode this
    autopilot model does not fly (manual modes: no pilot here)."""
    if autopilot == "ardupilot":
        return _ARDU_BACK.get(int(custom))
    main, sub = int(custom) >> 16 & 0xFF, int(custom) >> 24 & 0xFF
    if main == _PX4_MAIN_OFFBOARD:
        return Mode.OFFBOARD
    if main == _PX4_MAIN_POSCTL:
        return Mode.HOLD  # position control with the sticks centred: no pilot here
    if main == _PX4_MAIN_AUTO:
        return {v: k for k, v in _PX4_AUTO_SUB.items()}.get(sub)
    return None


def px4_custom(main: float, sub: float) -> int:
    """DO_SET_MODE's (param2, param3) for PX4 as one custom_mode."""
    return int(main) << 16 | int(sub) << 24


def heartbeat_fields(autopilot: str, mode: Mode, armed: bool) -> dict:
    """(type, autopilot, base_mode, custom_mode, system_status) of the vehicle's HEARTBEAT."""
    base = MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | MAV_MODE_FLAG_STABILIZE_ENABLED | MAV_MODE_FLAG_GUIDED_ENABLED
    if armed:
        base |= MAV_MODE_FLAG_SAFETY_ARMED
    return {"type": MAV_TYPE_QUADROTOR,
            "autopilot": MAV_AUTOPILOT_PX4 if autopilot == "px4" else MAV_AUTOPILOT_ARDUPILOTMEGA,
            "base_mode": base, "custom_mode": custom_mode(autopilot, mode),
            "system_status": MAV_STATE_ACTIVE if armed else MAV_STATE_STANDBY}
