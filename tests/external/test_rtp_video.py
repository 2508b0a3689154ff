"""H.264 over RTP with an SDP file (harness/external/rtp_video.py), received
as a stack written for PX4's simulation receives it: FFmpeg's SDP demuxer in
another process, from the SDP file the harness writes, the frames decoded."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

pytest.importorskip("av")

from harness.external.rtp_video import RTP_CLOCK_HZ, RtpCamera, sdp_text  # noqa: E402
from harness.external.session import free_udp_port  # noqa: E402

RECEIVER = textwrap.dedent("""
    import json, sys
    import av
    import numpy as np
    c = av.open(sys.argv[1], format="sdp", options={"protocol_whitelist": "file,udp,rtp"}, timeout=(20, 1))
    from harness.external.rtp_video import capture_time_us
    pts, stamps, frames = [], [], []
    try:
        for packet in c.demux(video=0):
            for fr in packet.decode():
                pts.append(None if fr.pts is None else int(fr.pts))
                sei = fr.side_data.get(av.sidedata.sidedata.Type.SEI_UNREGISTERED)
                stamps.append(None if sei is None else capture_time_us(bytes(sei)))
                frames.append(fr.to_ndarray(format="rgb24"))
    except av.error.ExitError:  # the stream stopped: the timeout ends the read
        pass
    np.save(sys.argv[2], np.array(frames))
    print(json.dumps([pts, stamps]))
""")


def _scene(i: int) -> np.ndarray:
    """A textured frame with a bright square that moves 2 px a frame (an image a camera could give)."""
    yy, xx = np.indices((480, 640))
    img = np.stack([(xx // 3) % 256, (yy // 2) % 256, ((xx + yy) // 5) % 256], axis=-1).astype(np.uint8)
    img[100 + 2 * i:200 + 2 * i, 300:400] = 245
    return img


def test_the_sdp_describes_an_h264_stream_on_the_port():
    text = sdp_text(5600)
    assert "m=video 5600 RTP/AVP 96" in text and "a=rtpmap:96 H264/90000" in text
    assert "packetization-mode=1" in text and text.startswith("v=0\r\n")


def test_frames_arrive_decodable_close_to_what_was_sent_stepping_as_their_capture_times(tmp_path):
    port = free_udp_port()
    camera = RtpCamera(port, 640, 480, 20.0)
    sdp = camera.write_sdp(tmp_path / "camera.sdp")
    receiver = subprocess.Popen([sys.executable, "-c", RECEIVER, str(sdp), str(tmp_path / "got.npy")],
                                stdout=subprocess.PIPE, text=True)
    sent = {}
    try:
        for i in range(60):  # 3 s at the camera's 20 Hz: the receiver joins a live stream, as a stack does
            t_s = 2.0 + 0.05 * i  # the vehicle's boot clock
            sent[round(t_s * RTP_CLOCK_HZ)] = _scene(i)
            camera.send(t_s, _scene(i))
            time.sleep(0.05)
        camera.close()
        pts, stamps = json.loads(receiver.communicate(timeout=30)[0].strip().splitlines()[-1])
    finally:
        receiver.kill()
    got = np.load(tmp_path / "got.npy")
    stamped = [(p, img) for p, img in zip(pts, got) if p is not None]
    assert len(got) >= 30 and len(stamped) >= len(got) - 1, (len(got), len(stamped))
    steps = np.diff([p for p, _ in stamped])
    assert set(steps.tolist()) == {RTP_CLOCK_HZ // 20}  # the capture times' steps; once joined, none lost
    # the demuxer counts from where it joined the stream; zerolatency holds no frame back, so the last
    # frame received is the last sent, and that fixes the offset for all
    offset = max(sent) - stamped[-1][0]
    for p, img in stamped:
        psnr = 10 * math.log10(255.0**2 / max(float(np.mean((img.astype(float) - sent[p + offset]) ** 2)), 1e-9))
        assert psnr > 30.0, psnr  # lossy, but the frame of that capture time
    # each frame carries its capture time on the vehicle's clock (the SEI), exactly, whenever the receiver joined
    ticks = [None if t is None else t * RTP_CLOCK_HZ // 1_000_000 for t in stamps]  # us to the 90 kHz clock
    assert len(ticks) == len(got) and all(t in sent for t in ticks), stamps[:3]
    assert all(t == p + offset for t, p in zip(ticks, pts) if p is not None)


OPENCV_RECEIVER = textwrap.dedent("""
    import os, sys
    os.environ["OPENCV_FFMPEG_CAPTURE_OPTIONS"] = "protocol_whitelist;file,rtp,udp"
    import cv2
    import numpy as np
    cap = cv2.VideoCapture(sys.argv[1], cv2.CAP_FFMPEG,
                           [cv2.CAP_PROP_OPEN_TIMEOUT_MSEC, 20000, cv2.CAP_PROP_READ_TIMEOUT_MSEC, 2000])
    frames = []
    while cap.isOpened():
        ok, bgr = cap.read()
        if not ok:
            break
        frames.append(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB))
    np.save(sys.argv[2], np.array(frames))
""")


def test_opencv_s_ffmpeg_reader_decodes_the_stream_from_the_sdp_file(tmp_path):
    """How a stack written with PyPI's OpenCV reads PX4's camera: VideoCapture on the SDP file through FFmpeg,
    with the protocol whitelist set. It joins the live stream, decodes every frame after its first keyframe,
    and the last frame it gives is the last one sent (nothing held back)."""
    pytest.importorskip("cv2")
    port = free_udp_port()
    camera = RtpCamera(port, 640, 480, 20.0)
    sdp = camera.write_sdp(tmp_path / "camera.sdp")
    receiver = subprocess.Popen([sys.executable, "-c", OPENCV_RECEIVER, str(sdp), str(tmp_path / "got.npy")])
    sent = []
    try:
        for i in range(60):
            sent.append(_scene(i))
            camera.send(2.0 + 0.05 * i, sent[-1])
            time.sleep(0.05)
        camera.close()
        assert receiver.wait(timeout=60) == 0
    finally:
        receiver.kill()
    got = np.load(tmp_path / "got.npy")
    assert len(got) >= 30, len(got)
    for k, img in enumerate(got[::-1]):  # aligned at the end: the k-th last received is the k-th last sent
        psnr = 10 * math.log10(255.0**2 / max(float(np.mean((img.astype(float) - sent[-1 - k]) ** 2)), 1e-9))
        assert psnr > 30.0, (k, psnr)
