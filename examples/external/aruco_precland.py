"""An external precision-landing stack: ArUco on the camera stream, LANDING_TARGET over MAVLink.

It runs as its own process, as a stack on a companion computer would, and
knows the vehicle only through what the harness gives any external stack
(docs/external.md): the MAVLink port (HARNESS_MAVLINK_PORT), the camera
(HARNESS_VIDEO: "raw", the raw-frame stream on HARNESS_VIDEO_PORT, answered
per frame; or "rtp-paced", H.264 over RTP described by the SDP file HARNESS_VIDEO_SDP,
as PX4's simulation sends it), the camera's model (HARNESS_CAMERA_INFO) and
which autopilot it talks to (HARNESS_AUTOPILOT).

For each frame: read the latest attitude, position and height the vehicle
sent, find the marker (OpenCV ArUco), cast the ray through its centre to the
ground below, and send the target as each autopilot takes it
(PX4: MAV_FRAME_LOCAL_NED with position_valid, the target's absolute
position; ArduPilot: MAV_FRAME_BODY_FRD with distance > 0), stamped with the
frame's capture time (over RTP, the time the frame carries in its SEI user
data; failing that, the vehicle's time of its latest ATTITUDE, as a stack
in PX4's simulation stamps its arrival). On the first sighting it switches the vehicle to its
precision landing (PX4 AUTO.PRECLAND, ArduPilot LAND); then it answers the
frame. ``--frame body_ned`` sends PX4 a frame it ignores (a test of that rule).

Run by a campaign (scenes/campaigns/external.toml):
    stack = {process = ["python", "examples/external/aruco_precland.py"], autopilot = "px4"}
"""

from __future__ import annotations

import argparse
import json
import math
import os
import socket
import struct
import sys

os.environ.setdefault("MAVLINK20", "1")  # before pymavlink is imported: speak MAVLink 2

import cv2  # noqa: E402
import numpy as np  # noqa: E402
from pymavlink import mavutil  # noqa: E402

HEADER = struct.Struct("<4sIQHHBB")  # b"HFRM", seq, capture time us, width, height, channels, format
ACK = struct.Struct("<4sI")  # b"HACK", seq
MAV_FRAME = {"local_ned": 1, "body_ned": 8, "body_frd": 12}


def recv_exact(sock: socket.socket, n: int) -> bytes:
    buf = bytearray()
    while len(buf) < n:
        chunk = sock.recv(n - len(buf))
        if not chunk:
            raise EOFError("the video stream closed")
        buf += chunk
    return bytes(buf)


def rot_world_from_body(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Body FRD to local NED: Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch), math.cos(yaw),
                              math.sin(yaw))
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


class Stack:
    def __init__(self, autopilot: str, frame: str):
        self.autopilot = autopilot
        self.frame = MAV_FRAME[frame or ("local_ned" if autopilot == "px4" else "body_frd")]
        cam = json.loads(open(os.environ["HARNESS_CAMERA_INFO"]).read())
        self.K, self.dist = np.array(cam["K"]), np.array([*cam["dist_k"], 0.0, 0.0])
        self.R_BC, self.t_BC = np.array(cam["R_BC"]), np.array(cam["t_BC_m"])
        self.depth_follows = "depth" in cam  # a depth_camera episode: each frame's depth image comes after it
        port = int(os.environ["HARNESS_MAVLINK_PORT"])
        self.link = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=1, source_component=191)
        params = cv2.aruco.DetectorParameters()
        params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
        params.minDistanceToBorder = 0
        self.aruco = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50), params)
        self.att = self.pos = self.height_m = None
        self.vehicle_us = 0  # the vehicle's boot clock at its latest ATTITUDE, us
        self.landing = False

    def hello(self) -> None:
        if self.link.wait_heartbeat(timeout=30) is None:
            sys.exit("no heartbeat from the vehicle")
        self.link.mav.heartbeat_send(18, 8, 0, 0, 4)  # an onboard controller, no autopilot, active

    def connect(self) -> socket.socket:
        self.hello()
        return socket.create_connection(("127.0.0.1", int(os.environ["HARNESS_VIDEO_PORT"])))

    def drain(self) -> None:
        while (msg := self.link.recv_match(blocking=False)) is not None:
            kind = msg.get_type()
            if kind == "ATTITUDE":
                self.att = (msg.roll, msg.pitch, msg.yaw)
                self.vehicle_us = int(msg.time_boot_ms) * 1000
            elif kind == "LOCAL_POSITION_NED":
                self.pos = np.array([msg.x, msg.y, msg.z])
            elif kind == "ALTITUDE":
                self.height_m = msg.bottom_clearance

    def target(self, image: np.ndarray):
        """(ray in camera axes, target in NED, target in body FRD) of the marker's centre, or None."""
        gray = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
        corners, ids, _ = self.aruco.detectMarkers(gray)
        if ids is None or len(ids) == 0 or self.att is None or self.pos is None or self.height_m is None:
            return None
        areas = [abs(cv2.contourArea(c.reshape(4, 2))) for c in corners]
        centre = corners[int(np.argmax(areas))].reshape(4, 2).mean(axis=0)
        xn, yn = cv2.undistortPoints(centre.reshape(1, 1, 2), self.K, self.dist).reshape(2)
        ray_c = np.array([xn, yn, 1.0])
        R_WB = rot_world_from_body(*self.att)
        cam = self.pos + R_WB @ self.t_BC
        d = R_WB @ self.R_BC @ ray_c
        ground_z = self.pos[2] + self.height_m  # the surface below, as the vehicle's height above it says
        if d[2] <= 1e-3:
            return None
        target = cam + d * (ground_z - cam[2]) / d[2]
        return ray_c, target, R_WB.T @ (target - self.pos)

    def answer(self, capture_us: int, image: np.ndarray) -> None:
        self.drain()
        found = self.target(image)
        if found is None:
            return
        ray_c, target, body = found
        x, y, z = target if self.frame != MAV_FRAME["body_frd"] else body
        self.link.mav.landing_target_send(capture_us, 0, self.frame, math.atan(ray_c[0]), math.atan(ray_c[1]),
                                          float(np.linalg.norm(body)), 0.0, 0.0, float(x), float(y), float(z),
                                          [1.0, 0.0, 0.0, 0.0], 2, 1)  # vision marker, position valid
        if not self.landing:  # PX4: AUTO (4) . PRECLAND (9); ArduPilot: LAND (9)
            main, sub = (4, 9) if self.autopilot == "px4" else (9, 0)
            self.link.mav.command_long_send(1, 1, 176, 0, 1, main, sub, 0, 0, 0, 0)
            self.landing = True


#: The UUID of the SEI user data that carries a frame's capture time (docs/external.md)
CAPTURE_TIME_UUID = bytes.fromhex("6861726e657373206361707475726531")


def rtp_frames(sdp_path: str):
    """(image RGB rows top to bottom, capture time us or None) of each frame of the H.264/RTP stream the SDP
    file describes, until it stops (FFmpeg's demuxer through PyAV); the time from the frame's SEI user data."""
    import av

    stream = av.open(sdp_path, format="sdp", options={"protocol_whitelist": "file,udp,rtp"}, timeout=(30, 5))
    try:
        for packet in stream.demux(video=0):
            for frame in packet.decode():
                sei = frame.side_data.get(av.sidedata.sidedata.Type.SEI_UNREGISTERED)
                data = bytes(sei) if sei is not None else b""
                t_us = struct.unpack_from("<Q", data, 16)[0] if data[:16] == CAPTURE_TIME_UUID else None
                yield frame.to_ndarray(format="rgb24"), t_us
    except av.error.ExitError:  # no packet for the read timeout: the episode is over
        return
    finally:
        stream.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frame", choices=sorted(MAV_FRAME), default=None,
                    help="LANDING_TARGET's frame (default: the one the autopilot takes)")
    args = ap.parse_args()
    stack = Stack(os.environ.get("HARNESS_AUTOPILOT", "px4"), args.frame)
    if os.environ.get("HARNESS_VIDEO") == "rtp-paced":
        stack.hello()
        for image, capture_us in rtp_frames(os.environ["HARNESS_VIDEO_SDP"]):
            stack.drain()
            stack.answer(capture_us if capture_us is not None else stack.vehicle_us, image)
        return
    video = stack.connect()
    while True:
        try:
            magic, seq, capture_us, w, h, ch, _ = HEADER.unpack(recv_exact(video, HEADER.size))
            image = np.frombuffer(recv_exact(video, w * h * ch), np.uint8).reshape(h, w, ch)
            if stack.depth_follows:  # Z16: u16 millimetres, 0 = no return; read (and unused by this stack)
                _, _, _, dw, dh, dch, _ = HEADER.unpack(recv_exact(video, HEADER.size))
                recv_exact(video, dw * dh * dch * 2)
        except EOFError:
            return  # the episode is over
        stack.answer(capture_us, image)
        video.sendall(ACK.pack(b"HACK", seq))


if __name__ == "__main__":
    main()
