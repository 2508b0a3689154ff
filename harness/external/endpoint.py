"""The vehicle's MAVLink endpoint: MAVLink 2 over UDP on localhost (pymavlink).

Like PX4 SITL's link for offboard APIs, the vehicle sends to the stack's
port (``port``: the stack listens there, ``udpin``) from a port of its own,
where it reads what the stack sends back. It speaks as system 1, component 1
(the autopilot), in simulated time: every ``time_boot_ms`` and ``time_usec``
is the episode's simulated time since boot, SYSTEM_TIME's Unix time is a
fixed epoch (``EPOCH_US``) plus it, and TIMESYNC is answered with it.

What it sends comes from the navigation estimate (NavState) and the
autopilot's own state, never from the truth: HEARTBEAT, SYS_STATUS,
ATTITUDE, ATTITUDE_QUATERNION, LOCAL_POSITION_NED, GLOBAL_POSITION_INT,
ALTITUDE, DISTANCE_SENSOR (a rangefinder fitted), EXTENDED_SYS_STATE,
HOME_POSITION, SYSTEM_TIME, STATUSTEXT, each at its interval (``STREAMS``,
changed by MAV_CMD_SET_MESSAGE_INTERVAL), at most once a control step; on
request (MAV_CMD_REQUEST_MESSAGE), AUTOPILOT_VERSION and, from the camera's
component (MAV_COMP_ID_CAMERA), CAMERA_INFORMATION.
"""

from __future__ import annotations

import math
import select
import socket

import numpy as np
from pymavlink.dialects.v20 import common as mavlink
from scipy.spatial.transform import Rotation

from harness.dynamics.vehicle import geodetic_of_ned
from harness.external import autopilot as ap
from harness.external.modes import heartbeat_fields
from harness.types import NavState

#: SYSTEM_TIME's Unix time at boot, us. Chosen here: a fixed instant
#: (2026-01-01T00:00:00Z), so that a rerun sends the same bytes.
EPOCH_US = 1_767_225_600_000_000

M = mavlink
#: Default interval of each stream, s (None: on request only). Chosen here:
#: near PX4's onboard-link rates, capped at the 20 Hz control rate, the
#: fastest the harness can say anything new.
STREAMS = {
    M.MAVLINK_MSG_ID_HEARTBEAT: 1.0, M.MAVLINK_MSG_ID_SYS_STATUS: 1.0, M.MAVLINK_MSG_ID_ATTITUDE: 0.05,
    M.MAVLINK_MSG_ID_ATTITUDE_QUATERNION: 0.05, M.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 0.05,
    M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 0.05, M.MAVLINK_MSG_ID_ALTITUDE: 0.1,
    M.MAVLINK_MSG_ID_DISTANCE_SENSOR: 0.05, M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 0.2,
    M.MAVLINK_MSG_ID_HOME_POSITION: 2.0, M.MAVLINK_MSG_ID_SYSTEM_TIME: 1.0,
}
_CMD_SET_INTERVAL, _CMD_REQUEST_MESSAGE, _CMD_REQUEST_CAPS, _CMD_GET_HOME = 511, 512, 520, 410
# SYS_STATUS sensor bits: gyro, accel, mag, baro, GPS, rate / attitude / yaw / z / xy control, motors, AHRS
_SENSORS = 1 | 2 | 4 | 8 | 32 | 1024 | 2048 | 4096 | 8192 | 16384 | 32768 | 0x200000
# AUTOPILOT_VERSION capabilities: MISSION_FLOAT, PARAM_FLOAT, COMMAND_INT, SET_POSITION_TARGET_LOCAL_NED, MAVLINK2
_CAPS = 1 | 2 | 8 | 128 | 8192
_REQUESTABLE = frozenset(STREAMS) | {M.MAVLINK_MSG_ID_AUTOPILOT_VERSION, M.MAVLINK_MSG_ID_CAMERA_INFORMATION}
_CMD_REQUEST_CAMERA_INFO = 521
#: The commands whose first N parameters the vehicle reads as whole numbers (a message id, an interval in
#: microseconds, mode flags and custom modes): a NaN, an infinity or one past 32 bits there is a malformed
#: command, DENIED and counted, never converted
_WHOLE_PARAMS = {_CMD_SET_INTERVAL: 2, _CMD_REQUEST_MESSAGE: 1, ap.CMD_DO_SET_MODE: 3}
#: CAMERA_INFORMATION's pixel pitch, mm. Chosen here: the camera is a pinhole
#: in pixels; a pitch only turns K's focal length into MAVLink's millimetres
#: (3 um, a small VGA sensor's). K itself is in HARNESS_CAMERA_INFO.
PIXEL_PITCH_MM = 0.003
_LANDED_STATE = {"ground": 1, "air": 2, "takeoff": 3, "landing": 4}
#: The harness's rangefinder range as DISTANCE_SENSOR gives it, cm (PX4's EKF2_RNG_A_HMAX 5 m, as fitted)
_RANGE_CM = (10, 500)


#: Chosen here: datagrams read per receive call (several calls a control step). A stack sends a few
#: messages a step; 1,000 is a flood's worth, at some 20 ms of the harness's reading
RECEIVE_BUDGET = 1000
#: Chosen here: datagrams of a flood dropped unread per call beyond the budget (a few ms); the socket's
#: buffer, and the kernel's own drops, take the rest
FLOOD_DRAIN = 10_000
#: Chosen here: the most MAVLink traffic an episode's tlog keeps (a stack that floods the link is not
#: worth more disk than this; what comes later is counted, not kept), bytes
TLOG_MAX_BYTES = 16 * 1024 * 1024


class Tlog:
    """The link's traffic, both ways, as QGroundControl's telemetry log (.tlog) holds it: each packet
    after its time as a big-endian u64 of microseconds. The times are simulated time since the episode's
    start (so a replay's tlog is the same file); pymavlink and QGroundControl read them as 1970 dates."""

    def __init__(self, max_bytes: int = TLOG_MAX_BYTES):
        self.parts: list[bytes] = []
        self.size, self.max_bytes, self.dropped = 0, max_bytes, 0
        self.now_s = 0.0

    def add(self, packet: bytes) -> None:
        if self.size + 8 + len(packet) > self.max_bytes:
            self.dropped += 1
            return
        self.parts.append(int(round(self.now_s * 1e6)).to_bytes(8, "big") + bytes(packet))
        self.size += 8 + len(packet)

    def data(self) -> bytes:
        return b"".join(self.parts)


class _Out:
    """The file pymavlink writes to: one datagram to the stack's port (and its copy in the tlog)."""

    def __init__(self, sock: socket.socket, addr: tuple[str, int], tlog: Tlog):
        self.sock, self.addr, self.tlog = sock, addr, tlog

    def write(self, buf: bytes) -> None:
        self.tlog.add(buf)
        try:
            self.sock.sendto(buf, self.addr)
        except OSError:  # nobody listening yet (ICMP port unreachable): the stack has not bound its port
            pass


class Endpoint:
    """The vehicle's side of the link. ``port``: the UDP port the stack
    listens on; ``kind``: the autopilot it speaks as ("px4" or "ardupilot").
    ``heard``: a message has come from the stack. ``bad_bytes``: what did not
    parse as MAVLink. The endpoint trusts only its stack: the address, port
    and system id of the first message it takes; messages from any other
    local sender (or the same socket under another system id) are counted in
    ``foreign`` and never reach the autopilot."""

    def __init__(self, port: int, kind: str, rangefinder: bool = False, camera=None, camera_uri: str = ""):
        self.kind, self.rangefinder = kind, rangefinder
        self.camera, self.camera_uri = camera, camera_uri
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setblocking(False)
        self.tlog = Tlog()
        self.mav = M.MAVLink(_Out(self.sock, ("127.0.0.1", int(port)), self.tlog), srcSystem=1, srcComponent=1)
        self.mav.robust_parsing = True
        self.camera_mav = M.MAVLink(self.mav.file, srcSystem=1, srcComponent=M.MAV_COMP_ID_CAMERA)
        self.heard = False
        self.bad_bytes = 0
        self.peer: tuple | None = None  # ((host, port), system id) of the stack, from its first message
        self.foreign = 0  # messages from another address, port or system id: ignored
        self.flooded = 0  # datagrams past a call's RECEIVE_BUDGET: dropped unread
        self.intervals = dict(STREAMS)
        if not rangefinder:
            self.intervals[M.MAVLINK_MSG_ID_DISTANCE_SENSOR] = None
        self._due: dict[int, float] = {}
        self._text_id = 0  # the id of the last STATUSTEXT sent in chunks

    def close(self) -> None:
        self.sock.close()

    def restart_streams(self) -> None:
        """Send every stream again at the next ``publish`` (while the stack is not yet listening)."""
        self._due.clear()

    # --- receiving ------------------------------------------------------------

    def receive(self, wait_s: float = 0.0) -> list:
        """Every message waiting, after waiting up to ``wait_s`` (wall clock) for the first; at most
        RECEIVE_BUDGET datagrams a call, and a flood beyond it drained (up to FLOOD_DRAIN more) and
        counted in ``flooded``, so a stack that sends faster than the harness reads cannot hold the loop."""
        if wait_s > 0.0:
            select.select([self.sock], [], [], wait_s)
        out = []
        for _ in range(RECEIVE_BUDGET):
            try:
                data, addr = self.sock.recvfrom(65535)
            except (BlockingIOError, InterruptedError):
                return out
            except ConnectionRefusedError:  # an ICMP error of an earlier send: the stack's port was closed
                continue
            for msg in self.mav.parse_buffer(data) or ():
                if msg.get_type() == "BAD_DATA":
                    self.bad_bytes += len(msg.get_msgbuf() or b"")
                    continue
                if self.peer is None:  # the first message decides who the stack is
                    self.peer = (addr, msg.get_srcSystem())
                if (addr, msg.get_srcSystem()) != self.peer:
                    self.foreign += 1
                    continue
                self.heard = True
                self.tlog.add(msg.get_msgbuf())
                out.append(msg)
        self._drain()
        return out

    def _drain(self) -> None:
        """Past the budget: read and drop what is waiting (up to FLOOD_DRAIN datagrams), counting it."""
        for _ in range(FLOOD_DRAIN):
            try:
                self.sock.recvfrom(65535)
            except (BlockingIOError, InterruptedError):
                return
            except ConnectionRefusedError:
                continue
            self.flooded += 1

    # --- sending --------------------------------------------------------------

    def publish(self, nav: NavState, pilot: ap.Autopilot) -> None:
        """The streams due at ``nav.t_s``, then any STATUSTEXT the autopilot has to say."""
        t = nav.t_s
        self.tlog.now_s = t
        for mid, interval in self.intervals.items():
            if interval is None or interval <= 0:
                continue
            due = self._due.get(mid, 0.0)
            if t + 1e-9 >= due:
                self.send(mid, nav, pilot)
                self._due[mid] = max(due + interval, t) if due else t + interval
        for text in pilot.statustext:
            self._text_id = self._text_id % 65535 + 1
            for chunk, text_id, seq in statustext_chunks(text, self._text_id):
                self.mav.statustext_send(4 if "lost" in text or "unsupported" in text else 6, chunk, text_id, seq)
        pilot.statustext.clear()

    def send(self, mid: int, nav: NavState, pilot: ap.Autopilot) -> bool:
        """Send message ``mid`` now; False: not one this vehicle sends."""
        t = nav.t_s
        ms, us = int(round(t * 1e3)), int(round(t * 1e6))
        mav, (roll, pitch, yaw) = self.mav, (float(a) for a in nav.euler_rad)
        p, v, w = (np.asarray(a, float) for a in (nav.pos_ned_m, nav.vel_ned_mps, nav.rates_frd_rps))
        if mid == M.MAVLINK_MSG_ID_HEARTBEAT:
            f = heartbeat_fields(self.kind, pilot.mode, pilot.armed)
            mav.heartbeat_send(f["type"], f["autopilot"], f["base_mode"], f["custom_mode"], f["system_status"])
        elif mid == M.MAVLINK_MSG_ID_SYS_STATUS:
            mav.sys_status_send(_SENSORS, _SENSORS, _SENSORS, 0, 65535, -1, -1, 0, 0, 0, 0, 0, 0)
        elif mid == M.MAVLINK_MSG_ID_ATTITUDE:
            mav.attitude_send(ms, roll, pitch, yaw, *w)
        elif mid == M.MAVLINK_MSG_ID_ATTITUDE_QUATERNION:
            mav.attitude_quaternion_send(ms, *_quaternion(roll, pitch, yaw), *w)
        elif mid == M.MAVLINK_MSG_ID_LOCAL_POSITION_NED:
            mav.local_position_ned_send(ms, *p, *v)
        elif mid == M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT:
            lat, lon, alt = geodetic_of_ned(p)
            mav.global_position_int_send(ms, int(round(lat * 1e7)), int(round(lon * 1e7)), int(round(alt * 1e3)),
                                         int(round(-p[2] * 1e3)), *(int(round(c * 100)) for c in v),
                                         int(round(math.degrees(yaw) % 360.0 * 100)) % 36000)
        elif mid == M.MAVLINK_MSG_ID_ALTITUDE:
            h = -float(p[2])
            mav.altitude_send(us, h, h, h, h, float(nav.alt_m), float(nav.alt_m))
        elif mid == M.MAVLINK_MSG_ID_DISTANCE_SENSOR and self.rangefinder:
            slant_cm = 100.0 * float(nav.alt_m) / max(math.cos(roll) * math.cos(pitch), 0.1)
            cur = int(min(round(slant_cm), _RANGE_CM[1] + 1))
            mav.distance_sensor_send(ms, _RANGE_CM[0], _RANGE_CM[1], cur, 0, 0, 25, 255)  # laser, pointing down
        elif mid == M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE:
            state = "ground" if pilot.landed else ("landing" if pilot.mode in ("land", "precland") else "air")
            mav.extended_sys_state_send(0, _LANDED_STATE[state])
        elif mid == M.MAVLINK_MSG_ID_HOME_POSITION:
            lat, lon, alt = geodetic_of_ned(np.zeros(3))
            mav.home_position_send(int(round(lat * 1e7)), int(round(lon * 1e7)), 0, 0.0, 0.0, 0.0,
                                   [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, us)
        elif mid == M.MAVLINK_MSG_ID_SYSTEM_TIME:
            mav.system_time_send(EPOCH_US + us, ms)
        elif mid == M.MAVLINK_MSG_ID_CAMERA_INFORMATION and self.camera is not None:
            self._camera_information(ms)
        elif mid == M.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            mav.autopilot_version_send(_CAPS, 0, 0, 0, 0, b"\0" * 8, b"\0" * 8, b"\0" * 8, 0, 0, 0)
        else:
            return False
        return True

    def _camera_information(self, ms: int) -> None:
        cam = self.camera
        w, h, fx = int(cam.width_px), int(cam.height_px), float(cam.K[0][0])
        name = lambda text: list(text.encode()[:32].ljust(32, b"\0"))  # noqa: E731
        self.camera_mav.camera_information_send(
            ms, name("harness"), name(f"pinhole {w}x{h}"), 0, fx * PIXEL_PITCH_MM, w * PIXEL_PITCH_MM,
            h * PIXEL_PITCH_MM, w, h, 0, 0, 0, self.camera_uri.encode()[:140])

    # --- what the stack asks --------------------------------------------------

    def handle(self, msg, nav: NavState, pilot: ap.Autopilot) -> None:
        """Act on one message from the stack: commands answered with COMMAND_ACK, setpoints and
        landing targets to the autopilot, TIMESYNC answered; anything else is not for the autopilot."""
        self.tlog.now_s = nav.t_s
        kind = msg.get_type()
        if kind in ("COMMAND_LONG", "COMMAND_INT"):
            if msg.target_system not in (0, 1) or msg.target_component not in (0, 1, M.MAV_COMP_ID_CAMERA):
                return
            params = ((msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7)
                      if kind == "COMMAND_LONG" else
                      (msg.param1, msg.param2, msg.param3, msg.param4, msg.x, msg.y, msg.z))
            cmd = int(msg.command)
            whole = _WHOLE_PARAMS.get(cmd, 0)
            if not all(math.isfinite(v) and abs(v) < 2 ** 31 for v in params[:whole]):
                pilot.counters.ignore("command", f"MAV_CMD {cmd} with a parameter that is no whole number")
                self.mav.command_ack_send(cmd, ap.DENIED, 0, 0, msg.get_srcSystem(), msg.get_srcComponent())
                return
            requested = self._requested(cmd, params)
            if requested is not None:  # acknowledged, then sent, as PX4 does
                result = ap.ACCEPTED if requested in _REQUESTABLE else ap.UNSUPPORTED
            else:
                result = self._stream_command(cmd, params)
                if result is None:
                    result = pilot.command(cmd, params, nav)
            self.mav.command_ack_send(cmd, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent())
            if requested is not None and result == ap.ACCEPTED:
                self.send(requested, nav, pilot)
        elif kind == "SET_POSITION_TARGET_LOCAL_NED":
            if msg.target_system in (0, 1):
                pilot.offboard_setpoint(msg, nav)
        elif kind == "LANDING_TARGET":
            pilot.landing_target(msg, nav)
        elif kind == "TIMESYNC" and msg.tc1 == 0:
            self.mav.timesync_send(int(round(nav.t_s * 1e9)), msg.ts1)

    @staticmethod
    def _requested(cmd: int, p: tuple) -> int | None:
        """The message id a request command asks for; None: not a request."""
        if cmd == _CMD_REQUEST_MESSAGE:
            return int(p[0])
        return {_CMD_REQUEST_CAPS: M.MAVLINK_MSG_ID_AUTOPILOT_VERSION, _CMD_GET_HOME: M.MAVLINK_MSG_ID_HOME_POSITION,
                _CMD_REQUEST_CAMERA_INFO: M.MAVLINK_MSG_ID_CAMERA_INFORMATION}.get(cmd)

    def _stream_command(self, cmd: int, p: tuple) -> int | None:
        """The MAV_RESULT of MAV_CMD_SET_MESSAGE_INTERVAL; None: another command."""
        if cmd == _CMD_SET_INTERVAL:
            mid, us = int(p[0]), float(p[1])
            if mid not in STREAMS:
                return ap.UNSUPPORTED
            if mid == M.MAVLINK_MSG_ID_DISTANCE_SENSOR and not self.rangefinder:
                return ap.DENIED
            self.intervals[mid] = STREAMS[mid] if us == 0 else (None if us < 0 else us / 1e6)
            self._due.pop(mid, None)
            return ap.ACCEPTED
        return None


#: STATUSTEXT's text field, bytes (MAVLink common.xml)
STATUSTEXT_BYTES = 50


def statustext_chunks(text: str, text_id: int) -> list[tuple[bytes, int, int]]:
    """(text bytes, id, chunk_seq) of each STATUSTEXT that carries ``text``, as
    MAVLink 2 sends a long one: chunks of 50 bytes under one non-zero ``id``,
    numbered from 0, the last shorter than 50 (an empty one after a text whose
    length is a multiple of 50), which is how a receiver knows the text ended;
    a text that fits one message goes alone with id 0."""
    data = text.encode()
    if len(data) <= STATUSTEXT_BYTES:
        return [(data, 0, 0)]
    chunks = [data[i:i + STATUSTEXT_BYTES] for i in range(0, len(data), STATUSTEXT_BYTES)]
    if len(chunks[-1]) == STATUSTEXT_BYTES:
        chunks.append(b"")
    return [(c, text_id, k) for k, c in enumerate(chunks)]


def _quaternion(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """(w, x, y, z) of the body-to-NED rotation (ATTITUDE_QUATERNION's order)."""
    return tuple(float(c) for c in Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_quat(scalar_first=True))
