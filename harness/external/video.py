"""The camera to an external stack: a lossless raw-frame stream over TCP on localhost.

The harness listens on ``127.0.0.1:port``; the stack connects once. Each
frame is a header (``HEADER``, little-endian: magic ``b"HFRM"``, sequence
number u32, capture time u64 in microseconds of the vehicle's boot clock,
width u16, height u16, channels u8, pixel format u8 (0: RGB8, rows top to
bottom)) and then width x height x channels bytes. When the stack has sent
everything it sends about a frame (its LANDING_TARGET, a setpoint, a mode
change, or nothing) it answers ``b"HACK"`` and the sequence number (u32):
that answer is what lockstep waits for (harness.external.session).

The camera's intrinsics, lens and mount are a JSON file (``camera_info``)
whose path the stack gets in HARNESS_CAMERA_INFO.
"""

from __future__ import annotations

import json
import select
import socket
import struct
import time
from pathlib import Path

import numpy as np

from harness.types import CameraModel

HEADER = struct.Struct("<4sIQHHBB")
ACK = struct.Struct("<4sI")
MAGIC, ACK_MAGIC = b"HFRM", b"HACK"


class StreamClosed(Exception):
    """The stack closed the video connection (or sent what is not an answer)."""


class FrameServer:
    """The harness's end of the raw-frame stream: ``port`` to give the stack,
    ``accept`` once, then ``send`` a frame and ``wait_ack`` for its answer."""

    def __init__(self, port: int = 0):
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
        return True

    def send(self, t_s: float, image: np.ndarray) -> int:
        """Send one frame captured at ``t_s`` (s); returns its sequence number."""
        img = np.ascontiguousarray(image, dtype=np.uint8)
        h, w = img.shape[:2]
        ch = 1 if img.ndim == 2 else img.shape[2]
        self.seq += 1
        try:
            self.conn.sendall(HEADER.pack(MAGIC, self.seq, int(round(t_s * 1e6)), w, h, ch, 0) + img.tobytes())
        except OSError as e:
            raise StreamClosed(f"the video connection broke: {e}") from None
        return self.seq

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
}


def camera_info(camera: CameraModel, path: Path) -> Path:
    """Write the camera model a stack needs to ``path`` (JSON): image size
    (px), intrinsic matrix K (px), radial distortion (k1, k2; OpenCV's
    model), the mount (R_BC: camera axes to body FRD; t_BC_m: the camera's
    offset from the CG in body axes, m), the frame rate (Hz) and the stream's
    wire format."""
    info = {
        "width_px": int(camera.width_px), "height_px": int(camera.height_px),
        "K": np.asarray(camera.K, float).tolist(), "dist_k": [float(k) for k in (camera.dist_k or (0.0, 0.0))],
        "R_BC": np.asarray(camera.R_BC, float).tolist(), "t_BC_m": np.asarray(camera.t_BC_m, float).tolist(),
        "rate_hz": float(camera.rate_hz), "axes": "OpenCV: x right, y down, z along the optical axis",
        "stream": {"header": "<4sIQHHBB: b'HFRM', seq, capture time us, width, height, channels, format 0 = RGB8",
                   "answer": "<4sI: b'HACK', seq"},
    }
    path.write_text(json.dumps(info, indent=1))
    return path
