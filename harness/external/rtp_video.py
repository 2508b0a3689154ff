"""The camera to an external stack as PX4's simulation sends it: H.264 over
RTP on UDP, described by an SDP file.

PX4's Gazebo camera plugin (``gz_camera`` / ``gstreamer`` in PX4-SITL_gazebo)
encodes the downward camera as H.264 and sends it as RTP to UDP port 5600 on
localhost, where QGroundControl and the precision-landing stacks written for
PX4 SITL listen (a GStreamer ``udpsrc port=5600 ! application/x-rtp ...
! rtph264depay ! avdec_h264`` pipeline, or OpenCV's and FFmpeg's readers of an
SDP file). ``RtpCamera`` does the same with FFmpeg's libx264 encoder and RTP
muxer through PyAV, so such a stack runs unchanged (``video = "rtp-paced"`` in its
``stack`` options, ``video_port = 5600``).

What differs from the raw stream (harness.external.video), and why:

- Lossy: H.264 at x264's constant-quality default (CRF 23), the ``ultrafast``
  preset and ``zerolatency`` tuning (no B-frames, no look-ahead: each frame is
  on the wire when it is encoded), as the Gazebo plugin's x264enc settings
  aim for. A stack sees compression artefacts as it would in SITL.
- Not lockstep: UDP has no answer, so an episode with RTP video is paced by
  the wall clock (``realtime_factor``), as one without video is; its rows
  are as repeatable as its timing is.
- The RTP timestamps (90 kHz, from RTP's random base) step as the frames'
  capture times on the vehicle's boot clock do, 50 ms a frame at 20 Hz:
  a receiver (FFmpeg's demuxer counts from where it joined) sees the time
  between captures, not the host's encoding jitter.
- Each frame's capture time itself rides in the frame: an H.264 SEI message
  of type 5 (user data unregistered, ITU-T H.264 D.2.7) with the UUID
  ``CAPTURE_TIME_UUID`` and the time in microseconds of the vehicle's boot
  clock (u64 little-endian), the clock of the MAVLink messages the stack
  gets. FFmpeg hands it to a receiver as the frame's
  ``SEI_UNREGISTERED`` side data (PyAV: ``frame.side_data``), so a stack can
  stamp its LANDING_TARGET with its frame's capture time, as on the raw
  stream. A receiver that does not read it (OpenCV's VideoCapture) takes
  the arrival, as with Gazebo, whose plugin stamps the wall clock.
- A keyframe each second (GOP of ``KEYFRAME_INTERVAL_S``) with its SPS and
  PPS in band: a stack that starts listening late decodes within a second.
  Chosen here, as a receiver joining a live RTP stream needs.
"""

from __future__ import annotations

import fractions
import struct
from pathlib import Path

import numpy as np

from harness.errors import require_extra

#: RTP's clock for video (RFC 6184), Hz
RTP_CLOCK_HZ = 90_000
#: the dynamic payload type of the SDP's H.264 stream (RFC 3551 leaves 96-127 to the session)
PAYLOAD_TYPE = 96
#: PX4's simulation sends its camera here (QGroundControl's default video port)
PX4_VIDEO_PORT = 5600
#: Chosen here (module docstring)
KEYFRAME_INTERVAL_S = 1.0
#: RTP packets within a 1500-byte Ethernet MTU with room for IP, UDP and RTP headers (FFmpeg's default is 1472)
PACKET_BYTES = 1200
#: The SEI user-data UUID of a frame's capture time (module docstring). Chosen here: any fixed UUID serves
CAPTURE_TIME_UUID = bytes.fromhex("6861726e657373206361707475726531")  # b"harness capture1"


def capture_time_sei(t_us: int) -> bytes:
    """The SEI NAL unit (Annex B, with its start code) that carries a capture time of ``t_us`` microseconds:
    payload type 5, user data unregistered, CAPTURE_TIME_UUID then the time as u64 little-endian."""
    payload = CAPTURE_TIME_UUID + struct.pack("<Q", int(t_us))
    rbsp, zeros = bytearray(), 0
    for b in bytes([5, len(payload)]) + payload:  # emulation prevention (H.264 7.4.1): no 00 00 0x in a NAL
        if zeros >= 2 and b <= 3:
            rbsp.append(3)
            zeros = 0
        rbsp.append(b)
        zeros = zeros + 1 if b == 0 else 0
    return b"\x00\x00\x00\x01\x06" + bytes(rbsp) + b"\x80"


def with_capture_time(access_unit: bytes, t_us: int) -> bytes:
    """An encoded frame (Annex B) with the capture-time SEI before its first slice, after the
    encoder's own SEI (so a receiver that keeps one SEI of a kind per frame keeps this one)."""
    i = 0
    while (j := access_unit.find(b"\x00\x00\x01", i)) >= 0 and j + 3 < len(access_unit):
        if access_unit[j + 3] & 0x1F in (1, 5):  # a coded slice: non-IDR or IDR
            start = j - 1 if j > 0 and access_unit[j - 1] == 0 else j
            return access_unit[:start] + capture_time_sei(t_us) + access_unit[start:]
        i = j + 3
    return access_unit + capture_time_sei(t_us)


def capture_time_us(sei_payload: bytes) -> int | None:
    """The capture time (us) in a user-data-unregistered SEI payload (UUID then data), or None for another UUID."""
    if len(sei_payload) < 24 or sei_payload[:16] != CAPTURE_TIME_UUID:
        return None
    return int(struct.unpack_from("<Q", sei_payload, 16)[0])


def sdp_text(port: int, host: str = "127.0.0.1") -> str:
    """The session description of the stream (RFC 4566, H.264 payload per RFC 6184):
    what ``ffplay``, OpenCV, FFmpeg or GStreamer's ``sdpdemux`` open to receive it."""
    return "\r\n".join([
        "v=0", f"o=- 0 0 IN IP4 {host}", "s=harness downward camera", f"c=IN IP4 {host}", "t=0 0",
        f"m=video {int(port)} RTP/AVP {PAYLOAD_TYPE}", f"a=rtpmap:{PAYLOAD_TYPE} H264/{RTP_CLOCK_HZ}",
        f"a=fmtp:{PAYLOAD_TYPE} packetization-mode=1", ""])


class RtpCamera:
    """Encodes frames (RGB8, ``width_px`` x ``height_px``) as H.264 and sends
    them as RTP to ``host:port`` over UDP; ``send`` per frame, ``close`` at
    the end. ``rate_hz``: the camera's frame rate (the encoder's rate control
    and keyframe interval)."""

    def __init__(self, port: int, width_px: int, height_px: int, rate_hz: float, host: str = "127.0.0.1"):
        av = require_extra("av", "external", 'video = "rtp-paced" (H.264 over RTP)')
        self.port, self.host = int(port), host
        self._av = av
        self._out = av.open(f"rtp://{host}:{self.port}", mode="w", format="rtp",
                            options={"pkt_size": str(PACKET_BYTES)})
        gop = max(1, int(round(KEYFRAME_INTERVAL_S * rate_hz)))
        self._stream = self._out.add_stream("libx264", rate=fractions.Fraction(rate_hz).limit_denominator(1000),
                                            options={"preset": "ultrafast", "tune": "zerolatency", "g": str(gop)})
        self._stream.width, self._stream.height, self._stream.pix_fmt = int(width_px), int(height_px), "yuv420p"
        self._stream.codec_context.time_base = fractions.Fraction(1, RTP_CLOCK_HZ)
        self._last_pts = -1
        self.frames_sent = 0

    def write_sdp(self, path: Path) -> Path:
        """Write the stream's SDP file to ``path``; returns it."""
        path.write_text(sdp_text(self.port, self.host))
        return path

    def send(self, t_s: float, image: np.ndarray) -> None:
        """Encode and send the frame captured at ``t_s`` (s on the vehicle's boot clock)."""
        frame = self._av.VideoFrame.from_ndarray(np.ascontiguousarray(image, dtype=np.uint8), format="rgb24")
        pts = max(int(round(t_s * RTP_CLOCK_HZ)), self._last_pts + 1)  # strictly increasing, as the muxer needs
        frame.pts, frame.time_base = pts, fractions.Fraction(1, RTP_CLOCK_HZ)
        self._last_pts = pts
        t_us = int(round(t_s * 1e6))
        for packet in self._stream.encode(frame):  # zerolatency: this frame's access unit, at once
            stamped = self._av.Packet(with_capture_time(bytes(packet), t_us))
            stamped.pts, stamped.dts, stamped.time_base = packet.pts, packet.dts, packet.time_base
            stamped.stream, stamped.is_keyframe = packet.stream, packet.is_keyframe
            self._out.mux(stamped)
        self.frames_sent += 1

    def close(self) -> None:
        """Flush the encoder and close the socket (a stack still listening sees the stream stop)."""
        if self._out is None:
            return
        try:
            for packet in self._stream.encode(None):
                self._out.mux(packet)
        finally:
            self._out.close()
            self._out = None
