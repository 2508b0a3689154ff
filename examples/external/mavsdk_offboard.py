"""External landing stack written with MAVSDK only (the native `mavsdk>=4` binding).

It connects to the vehicle as an onboard companion computer, flies it over the pad
with offboard velocity setpoints, then hands over to the autopilot's land action.

Environment:
    HARNESS_MAVLINK_URL   MAVSDK connection URL (default udpin://127.0.0.1:14540)
    HARNESS_PAD_NORTH_M   pad position in the vehicle's local NED frame, metres (default 0)
    HARNESS_PAD_EAST_M    (default 0)

Exit status: 0 once landed, 1 on a MAVSDK error or a timeout.
"""

import math
import os
import sys
import time

from mavsdk import ComponentType, Configuration, ConnectionResult, LogLevel, Mavsdk, MavsdkError, log_subscribe
from mavsdk.plugins.action import Action
from mavsdk.plugins.offboard import Offboard, VelocityNedYaw
from mavsdk.plugins.telemetry import LandedState, Telemetry

GAIN = 0.8  # proportional gain, 1/s
MAX_SPEED = 2.0  # m/s
RATE_HZ = 20.0  # setpoint rate, wall clock
ARRIVED_M = 0.3  # horizontal distance that counts as "over the pad"
CONNECT_TIMEOUT_S = 30.0
POSITION_TIMEOUT_S = 30.0
APPROACH_TIMEOUT_S = 60.0
LAND_TIMEOUT_S = 60.0


def say(message: str) -> None:
    print(f"mavsdk_offboard: {message}", file=sys.stderr, flush=True)


def mavsdk_log(level: LogLevel, message: str, _file, _line) -> bool:
    """Send MAVSDK's own log lines to stderr too, so stdout stays clean."""
    if level >= LogLevel.INFO:
        print(f"mavsdk [{level.name}] {message}", file=sys.stderr, flush=True)
    return True  # True: suppress MAVSDK's default print to stdout


def wait_for(condition, timeout_s: float) -> bool:
    """Poll `condition` at RATE_HZ until it holds or `timeout_s` of wall time passes."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(1.0 / RATE_HZ)
    return condition()


def fly(mavsdk: Mavsdk, url: str, pad_north: float, pad_east: float) -> int:
    result = mavsdk.add_any_connection(url)
    if result != ConnectionResult.SUCCESS:
        say(f"cannot open {url}: {result.name}")
        return 1

    say(f"waiting up to {CONNECT_TIMEOUT_S:.0f} s for an autopilot on {url}")
    system = mavsdk.first_autopilot(CONNECT_TIMEOUT_S)
    if system is None:
        say(f"no autopilot heartbeat on {url} within {CONNECT_TIMEOUT_S:.0f} s")
        return 1
    say(f"connected to system {system.get_system_id()} ({system.autopilot_type().name})")

    telemetry = Telemetry(system)
    action = Action(system)
    offboard = Offboard(system)

    # position_velocity_ned() reads NaN until a LOCAL_POSITION_NED has arrived.
    say("waiting for a local position")
    if not wait_for(lambda: math.isfinite(telemetry.position_velocity_ned().position.north_m), POSITION_TIMEOUT_S):
        say(f"no local position within {POSITION_TIMEOUT_S:.0f} s")
        return 1
    start = telemetry.position_velocity_ned().position
    hold_down = start.down_m  # altitude to hold while flying to the pad
    # Keep the current heading; NaN (no ATTITUDE seen) tells PX4 not to control yaw.
    yaw_deg = telemetry.attitude_euler().yaw_deg
    say(f"local position n={start.north_m:.2f} e={start.east_m:.2f} d={start.down_m:.2f}")

    # The vehicle is already armed and flying: this only has to be accepted.
    say("arming")
    action.arm()
    was_armed = telemetry.armed()

    # PX4 refuses offboard without a setpoint stream, so send one before starting.
    # From here MAVSDK also repeats the last setpoint on its own.
    say("starting offboard")
    offboard.set_velocity_ned(VelocityNedYaw(0.0, 0.0, 0.0, yaw_deg))
    offboard.start()

    say(f"flying to pad n={pad_north:.2f} e={pad_east:.2f}")
    arrived = False
    deadline = time.monotonic() + APPROACH_TIMEOUT_S
    next_tick = time.monotonic()
    while time.monotonic() < deadline:
        position = telemetry.position_velocity_ned().position
        d_north = pad_north - position.north_m
        d_east = pad_east - position.east_m
        if math.hypot(d_north, d_east) <= ARRIVED_M:
            arrived = True
            break
        # Proportional law toward the pad (and back to the start altitude), speed limited.
        velocity = [GAIN * d_north, GAIN * d_east, GAIN * (hold_down - position.down_m)]
        speed = math.sqrt(sum(v * v for v in velocity))
        if speed > MAX_SPEED:
            velocity = [v * MAX_SPEED / speed for v in velocity]
        offboard.set_velocity_ned(VelocityNedYaw(*velocity, yaw_deg))

        next_tick += 1.0 / RATE_HZ
        time.sleep(max(0.0, next_tick - time.monotonic()))

    # Stop moving; land straight from offboard. MAVSDK needs no offboard.stop() for that
    # (stop() would switch to Hold first); it stops streaming once the mode has changed.
    offboard.set_velocity_ned(VelocityNedYaw(0.0, 0.0, 0.0, yaw_deg))
    if arrived:
        say("over the pad, landing")
    else:
        say(f"pad not reached within {APPROACH_TIMEOUT_S:.0f} s, landing where it is")
    action.land()

    # landed_state is UNKNOWN (and in_air() reads False) until an EXTENDED_SYS_STATE
    # arrives, so only trust ON_GROUND, or a disarm once it was seen armed.
    def landed() -> bool:
        return telemetry.landed_state() == LandedState.ON_GROUND or (was_armed and not telemetry.armed())

    if not wait_for(landed, LAND_TIMEOUT_S):
        say(f"not landed within {LAND_TIMEOUT_S:.0f} s")
        return 1
    say("landed" if telemetry.landed_state() == LandedState.ON_GROUND else "disarmed")
    return 0 if arrived else 1


def main() -> int:
    url = os.environ.get("HARNESS_MAVLINK_URL", "udpin://127.0.0.1:14540")
    pad_north = float(os.environ.get("HARNESS_PAD_NORTH_M", "0"))
    pad_east = float(os.environ.get("HARNESS_PAD_EAST_M", "0"))

    log_subscribe(mavsdk_log)
    # An onboard companion computer (MAVSDK's default: system 1, component 195).
    configuration = Configuration.create_with_component_type(ComponentType.COMPANION_COMPUTER)
    try:
        with Mavsdk(configuration) as mavsdk:
            return fly(mavsdk, url, pad_north, pad_east)
    except MavsdkError as error:
        say(f"MAVSDK error: {error}")
        return 1


if __name__ == "__main__":
    sys.exit(main())
