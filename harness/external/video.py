"""The camera to an external stack: a lossless raw-frame stream over TCP on localhost.

The harness listens on ``127.0.0.1:port``; the stack connects once. Each
frame is a header (``HEADER``, little-endian: magic ``b"HFRM"``, sequence
number u32, capture time u64 in microseconds of the vehicle's boot clock,
width u16, height u16, channels u8, pixel format u8 (0: RGB8, rows top to
bottom)) and then width x height x channels bytes. When the stack has sent
everything it sends about a frame (its LANDING_TARGET, a setpoint, a mode
change, or nothing) it answers ``b"HACK"`` and the sequence number (u32):
that answer is what lockstep waits for (harness.external.session).

Where the episode flies a depth camera (``depth_camera``), each colour frame
is followed by its depth image under the same sequence number and capture
time: one channel, pixel format 1 (Z16: u16 little-endian, millimetres along
the optical axis, 0 where the sensor has no return), the convention of
RealSense's Z16 and ROS's 16UC1 depth images. The stack answers once, after
both. Millimetres, chosen here: the sensor's 18 m range fits u16 with room,
and a millimetre is far below its noise (harness.camera.depth).

The camera's intrinsics, lens and mount are a JSON file (``camera_info``)
whose path the stack gets in HARNESS_CAMERA_INFO; with a depth camera it has
a ``depth`` object too.
"""

from __future__ import annotations

import json
import select
import socket
import struct
import time
from pathlib import Path

import numpy as np

from harness.camera.depth import MAX_RANGE_M, MIN_RANGE_M, NOISE_PER_M, DepthCamera
from harness.types import CameraModel

HEADER = struct.Struct("<4sIQHHBB")
ACK = struct.Struct("<4sI")
MAGIC, ACK_MAGIC = b"HFRM", b"HACK"
#: the header's pixel formats: 8-bit RGB, and depth in millimetres (u16, 0 = no return)
FORMAT_RGB8, FORMAT_Z16_MM = 0, 1


def depth_z16_mm(depth_m: np.ndarray) -> np.ndarray:
    """A depth image in metres (0: no return) as the stream's Z16: u16 millimetres, rounded."""
    return np.clip(np.rint(np.asarray(depth_m, float) * 1000.0), 0, 65535).astype("<u2")


class StreamClosed(Exception):
    """The stack closed the video connection (or sent what is not an answer)."""


class FrameServer:
    """The harness's end of the raw-frame stream: ``port`` to give the stack,
    ``accept`` once, then ``send`` a frame and ``wait_ack`` for its answer."""

    def __init__(self, port: int = 0, send_timeout_s: float = 20.0):
        self.send_timeout_s = float(send_timeout_s)
        self._listen = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self._listen.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self._listen.bind(("127.0.0.1", int(port)))
        self._listen.listen(1)
        self.port = self._listen.getsockname()[1]
        self.conn: socket.socket | None = None
        self.seq = 0
        self._buf = b""

    def accept(self, timeout_s: float) -> bool:
        """Wait up to ``timeout_s`` (wall clock) for the stack to connect."""
        if self.conn is not None:
            return True
        ready, _, _ = select.select([self._listen], [], [], max(0.0, timeout_s))
        if not ready:
            return False
        self.conn, _ = self._listen.accept()
        self.conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.conn.settimeout(self.send_timeout_s)  # a stack that stops reading cannot hold sendall for ever
        return True

    def send(self, t_s: float, image: np.ndarray, depth_m: np.ndarray | None = None) -> int:
        """Send one frame captured at ``t_s`` (s), and after it its depth image (m) where given;
        returns its sequence number."""
        img = np.ascontiguousarray(image, dtype=np.uint8)
        self.seq += 1
        t_us = int(round(t_s * 1e6))
        data = self._packed(t_us, img, FORMAT_RGB8)
        if depth_m is not None:
            data += self._packed(t_us, depth_z16_mm(depth_m), FORMAT_Z16_MM)
        try:
            self.conn.sendall(data)
        except TimeoutError:
            raise StreamClosed(f"the stack stopped reading its frames: frame {self.seq} could not be sent within "
                               f"{self.send_timeout_s:g} s (wall clock)") from None
        except OSError as e:
            raise StreamClosed(f"the video connection broke: {e}") from None
        return self.seq

    def _packed(self, t_us: int, pixels: np.ndarray, fmt: int) -> bytes:
        h, w = pixels.shape[:2]
        ch = 1 if pixels.ndim == 2 else pixels.shape[2]
        return HEADER.pack(MAGIC, self.seq, t_us, w, h, ch, fmt) + pixels.tobytes()

    def wait_ack(self, seq: int, deadline: float, poll) -> bool:
        """Wait for the answer to frame ``seq`` until ``deadline`` (time.monotonic()),
        calling ``poll()`` between reads (the MAVLink side is drained meanwhile).
        False: the deadline passed."""
        while True:
            while len(self._buf) >= ACK.size:
                magic, got = ACK.unpack_from(self._buf)
                if magic != ACK_MAGIC:
                    raise StreamClosed(f"the stack sent {magic!r} on the video connection, not an answer b'HACK'")
                self._buf = self._buf[ACK.size:]
                if got > self.seq:
                    raise StreamClosed(f"the stack answered frame {got}, which was never sent (the last was {self.seq})")
                if got >= seq:
                    return True
            left = deadline - time.monotonic()
            if left <= 0:
                return False
            ready, _, _ = select.select([self.conn], [], [], min(left, 0.02))
            poll()
            if ready:
                try:
                    data = self.conn.recv(4096)
                except OSError as e:  # reset by a stack that exited with unread frames in its socket
                    raise StreamClosed(f"the video connection broke: {e}") from None
                if not data:
                    raise StreamClosed("the stack closed the video connection")
                self._buf += data

    def close(self) -> None:
        for s in (self.conn, self._listen):
            if s is not None:
                s.close()


#: Every key of the camera JSON a stack is given (``HARNESS_CAMERA_INFO``): (JSON type, unit, meaning).
#: The guide's table of it is generated from here (harness.guide.render_camera_json).
CAMERA_INFO_FIELDS: dict[str, tuple[str, str, str]] = {
    "width_px": ("integer", "px", "image width"),
    "height_px": ("integer", "px", "image height"),
    "K": ("3x3 array", "px", "the pinhole intrinsic matrix [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]; pixel centres at "
          "integers (the first pixel's centre is (0, 0))"),
    "dist_k": ("2 numbers", "-", "radial distortion k1, k2 of OpenCV's model (cv2.undistortPoints with "
               "(k1, k2, 0, 0)); zeros for a pinhole camera"),
    "R_BC": ("3x3 array", "-", "the rotation from camera axes to body FRD axes (body-from-camera): "
             "v_body = R_BC @ v_camera"),
    "t_BC_m": ("3 numbers", "m", "the camera's optical centre from the vehicle's centre of gravity, body FRD axes"),
    "rate_hz": ("number", "Hz", "the camera's frame rate"),
    "axes": ("string", "-", "the camera axes' convention (OpenCV: x right, y down, z along the optical axis)"),
    "stream": ("object", "-", "the raw stream's wire format: `header` (the struct of each frame's header before its "
               "pixels) and `answer` (the struct a stack sends back for each frame)"),
    "depth": ("object", "-", "only where the episode flies a depth camera (`depth_camera`): its `width_px`, "
              "`height_px` and `K` (same centre and axes as the colour camera), `range_m` (nearest and farthest "
              "return), `noise_per_m` (the standard deviation is noise_per_m z^2) and `format` (its frames' pixel "
              "format: 1, u16 millimetres, 0 = no return)"),
}


def camera_info(camera: CameraModel, path: Path, depth: DepthCamera | None = None) -> Path:
    """Write the camera model a stack needs to ``path`` (JSON): image size
    (px), intrinsic matrix K (px), radial distortion (k1, k2; OpenCV's
    model), the mount (R_BC: camera axes to body FRD; t_BC_m: the camera's
    offset from the CG in body axes, m), the frame rate (Hz), the stream's
    wire format and, where ``depth`` is given, the depth camera's."""
    info = {
        "width_px": int(camera.width_px), "height_px": int(camera.height_px),
        "K": np.asarray(camera.K, float).tolist(), "dist_k": [float(k) for k in (camera.dist_k or (0.0, 0.0))],
        "R_BC": np.asarray(camera.R_BC, float).tolist(), "t_BC_m": np.asarray(camera.t_BC_m, float).tolist(),
        "rate_hz": float(camera.rate_hz), "axes": "OpenCV: x right, y down, z along the optical axis",
        "stream": {"header": "<4sIQHHBB: b'HFRM', seq, capture time us, width, height, channels, format 0 = RGB8",
                   "answer": "<4sI: b'HACK', seq"},
    }
    if depth is not None:
        info["depth"] = {"width_px": int(depth.width_px), "height_px": int(depth.height_px),
                         "K": np.asarray(depth.K, float).tolist(), "range_m": [MIN_RANGE_M, MAX_RANGE_M],
                         "noise_per_m": NOISE_PER_M, "format": FORMAT_Z16_MM}
    path.write_text(json.dumps(info, indent=1))
    return path
