"""External stacks flown in campaigns: the example ArUco stack beside the built-in one at the
same conditions, its replay, a LANDING_TARGET in PX4's wrong frame, a stack that hangs or dies,
MAVSDK's offboard landing, a killed campaign, and bad specs."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pandas as pd
import psutil
import pytest

from harness.campaign.runner import run_campaign
from harness.campaign.spec import campaign_from_dict, load_campaign
from harness.config import ConfigError
from harness.episode.result import TIMING_COLUMNS

ROOT = Path(__file__).resolve().parents[2]
ARUCO_STACK = str(ROOT / "examples" / "external" / "aruco_precland.py")
MAVSDK_STACK = str(ROOT / "examples" / "external" / "mavsdk_offboard.py")
pytestmark = pytest.mark.slow


def campaign(stack: dict, *, episodes: int = 1, timeout_s: float = 60.0, beside_aruco: bool = False,
             params: dict | None = None, root_seed: int = 27) -> dict:
    c = {"name": "ext", "root_seed": root_seed, "episodes": episodes, "sites": ["aruco"], "timeout_s": timeout_s,
         "params": params or {"start_north_m": {"uniform": [-1.5, 1.5]}, "start_east_m": {"uniform": [-1.5, 1.5]},
                              "start_alt_m": 5.0, "wind_speed_mps": {"choice": [0, 2]},
                              "wind_from_deg": {"uniform": [0, 360]}}}
    if beside_aruco:  # the built-in ArUco stack instead, at the same seed: the same conditions episode by episode
        c.update(detectors=["aruco"], controllers=["paper"])
    else:
        c["stack"] = stack
    return {"campaign": c}


def fly(tmp_path: Path, doc: dict, name: str = "run") -> pd.DataFrame:
    run = run_campaign(campaign_from_dict(doc, "test.toml"), tmp_path / name, executor="serial", progress=False)
    return run.table.sort_values("index").reset_index(drop=True)


@pytest.fixture(scope="module")
def beside(tmp_path_factory):
    """An episode of the built-in ArUco stack and the same conditions for the external one."""
    out = tmp_path_factory.mktemp("beside")
    ext = fly(out, campaign({"process": ["python", ARUCO_STACK]}), "external")
    builtin = fly(out, campaign({}, beside_aruco=True), "builtin")
    return out, pd.concat([ext, builtin], ignore_index=True)


def test_the_external_stack_lands_where_the_builtin_one_does(beside):
    _, df = beside
    ext, builtin = df[df.detector == "external"], df[df.detector == "aruco"]
    assert len(ext) == len(builtin) == 1
    for col in ("start_north_m", "start_east_m", "wind_speed_mps", "wind_from_deg"):  # the same conditions
        assert ext[col].tolist() == builtin[col].tolist()
    assert ext.success.all() and builtin.success.all(), df[["detector", "outcome", "reason"]]
    assert (ext.landing_targets > 20).all() and (ext.landing_targets_ignored == 0).all()
    assert ext.autopilot_modes.tolist() == ["hold>precland"]
    assert (ext.landing_target_error_m < 0.3).all()  # its targets, scored against the truth by the harness
    assert builtin.landing_targets.isna().all()  # not an external stack's column
    # what the harness cannot see inside the process is not reported as if it could
    assert ext.detection_accuracy.isna().all() and ext.cpu_percent.isna().all() and (ext.frames > 0).all()
    assert builtin.detection_accuracy.notna().all()


def test_the_run_keeps_the_stack_s_output_and_its_mavlink_traffic_as_a_tlog(beside):
    """RUN/stack/<episode_id>/: what the stack printed, and the link both ways as a tlog that pymavlink
    reads as QGroundControl's (each packet after its simulated time in microseconds)."""
    from pymavlink import mavutil

    out, df = beside
    eid = df[df.detector == "external"].episode_id.iloc[0]
    kept = out / "external" / "stack" / eid
    assert (kept / "stack.log").is_file()
    log = mavutil.mavlink_connection(str(kept / "mavlink.tlog"))
    kinds: dict[tuple[int, str], int] = {}
    times = []
    while (msg := log.recv_match()) is not None:
        if msg.get_type() == "BAD_DATA":
            raise AssertionError(f"the tlog holds what is not MAVLink: {msg}")
        kinds[msg.get_srcSystem(), msg.get_type()] = kinds.get((msg.get_srcSystem(), msg.get_type()), 0) + 1
        times.append(msg._timestamp)
    row = df[df.detector == "external"].iloc[0]
    # the vehicle's streams (system 1) and the stack's messages, its targets as many as the row counts
    assert {(1, "HEARTBEAT"), (1, "ATTITUDE"), (1, "LOCAL_POSITION_NED")} <= set(kinds)
    stack_targets = sum(n for (sysid, kind), n in kinds.items() if kind == "LANDING_TARGET")
    assert stack_targets >= row.landing_targets > 20
    assert (1, "COMMAND_ACK") in kinds  # the answer to its mode change
    assert times == sorted(times) and 0.0 <= times[0] and times[-1] <= row.sim_time_s + 0.05


def test_the_report_names_the_external_stack_and_counts_its_targets(beside, tmp_path):
    import shutil

    from harness.report.build import write_report

    out, df = beside
    run = tmp_path / "external"
    shutil.copytree(out / "external", run)
    page = write_report(run).read_text()
    summary = pd.read_csv(run / "summary.csv")
    (row,) = summary.to_dict("records")
    ext = df[df.detector == "external"].iloc[0]
    assert row["detector"] == "external:aruco_precland.py" and "external:aruco_precland.py / external" in page
    assert (row["landing_targets"], row["landing_targets_ignored"]) == (ext.landing_targets, 0)
    assert row["landing_target_error_median_m"] == pytest.approx(ext.landing_target_error_m)
    assert "the autopilot ignored" not in page
    # a name of the user's own, in place of the program's
    from harness.report.metrics import external_stack_name

    assert external_stack_name({"process": ["python3", "-u", "stacks/mine.py", "--fast"]}) == "mine.py"
    assert external_stack_name({"process": ["./lander"], "name": "vision v2"}) == "vision v2"
    assert external_stack_name({"process": []}) == "running"


def test_a_rerun_gives_the_same_rows(beside, tmp_path):
    out, df = beside
    ext = df[df.detector == "external"].iloc[:1]
    doc = campaign({"process": ["python", ARUCO_STACK]})
    spec = campaign_from_dict(doc, "test.toml")
    from harness.campaign.sampler import sample_episodes
    from harness.episode.loop import run_episode

    again = run_episode(next(e for e in sample_episodes(spec) if e.index == int(ext["index"].iloc[0]))).row
    stored = ext.iloc[0].to_dict()
    for col, v in again.items():
        if col in TIMING_COLUMNS:
            continue
        assert stored[col] == v or (pd.isna(stored[col]) and v is None), col


def test_px4_ignores_a_landing_target_in_body_ned_and_counts_it(tmp_path):
    doc = campaign({"process": ["python", ARUCO_STACK, "--frame", "body_ned"]}, timeout_s=12.0)
    row = fly(tmp_path, doc).iloc[0]
    assert row.landing_targets == 0 and row.landing_targets_ignored > 20
    assert row.autopilot_modes == "hold>precland"  # the mode switch went through; no target ever did
    assert not row.success
    # the report says so in a line of its own, naming the stack by its program
    from harness.report.build import write_report

    page = write_report(tmp_path / "run").read_text()
    assert (f"external:aruco_precland.py / external / external: the autopilot ignored "
            f"{row.landing_targets_ignored} of its {row.landing_targets_ignored} LANDING_TARGET") in page


def test_a_stack_that_hangs_is_a_stack_error_with_its_last_words(tmp_path):
    hang = tmp_path / "hang.py"
    hang.write_text(textwrap.dedent("""\
        import os, socket, sys, time
        os.environ["MAVLINK20"] = "1"
        from pymavlink import mavutil
        link = mavutil.mavlink_connection("udpin:127.0.0.1:" + os.environ["HARNESS_MAVLINK_PORT"])
        link.wait_heartbeat(timeout=30)
        link.mav.heartbeat_send(18, 8, 0, 0, 4)
        video = socket.create_connection(("127.0.0.1", int(os.environ["HARNESS_VIDEO_PORT"])))
        print("stuck in my detector", file=sys.stderr, flush=True)
        time.sleep(600)
        """))
    doc = campaign({"process": ["python", str(hang)], "answer_timeout_s": 1.0})
    t0 = time.monotonic()
    row = fly(tmp_path, doc).iloc[0]
    assert time.monotonic() - t0 < 30
    assert row.outcome == "STACK_ERROR" and "did not answer the frame" in row.reason
    assert "stuck in my detector" in row.traceback
    assert not _stacks_running(str(hang))


def test_a_stack_that_waits_for_a_frame_before_it_speaks_gets_its_frame(tmp_path):
    """Frames start on the video connection as well as on the first MAVLink message: a stack that reads
    a frame before it says anything is not left waiting out connect_timeout_s."""
    quiet = tmp_path / "quiet.py"
    quiet.write_text(textwrap.dedent("""\
        import os, socket, struct, sys
        video = socket.create_connection(("127.0.0.1", int(os.environ["HARNESS_VIDEO_PORT"])))
        head = b""
        while len(head) < 22:  # harness.external.video.HEADER
            head += video.recv(22 - len(head))
        magic, seq, t_us = struct.unpack("<4sIQ", head[:16])
        print(f"frame {seq} captured at {t_us} us, before any MAVLink", file=sys.stderr, flush=True)
        sys.exit(4)
        """))
    t0 = time.monotonic()
    row = fly(tmp_path, campaign({"process": ["python", str(quiet)], "connect_timeout_s": 20.0})).iloc[0]
    assert time.monotonic() - t0 < 15
    assert row.outcome == "STACK_ERROR" and "did not connect" not in row.reason
    assert "frame 1 captured at 0 us, before any MAVLink" in row.traceback


def test_a_depth_camera_streams_each_frame_s_depth_after_it_under_its_sequence_number(tmp_path):
    """depth_camera with an external stack: after each colour frame its 64 x 48 depth image, Z16 in mm
    (harness.external.video), under the same sequence number and capture time; camera.json describes it.
    The stack reads three pairs, says what it got and exits, so its words come back in the row."""
    reader = tmp_path / "depth_reader.py"
    reader.write_text(textwrap.dedent("""\
        import json, os, socket, struct, sys
        import numpy as np
        HEADER = struct.Struct("<4sIQHHBB")
        video = socket.create_connection(("127.0.0.1", int(os.environ["HARNESS_VIDEO_PORT"])))
        def exact(n):
            b = b""
            while len(b) < n:
                b += video.recv(n - len(b))
            return b
        info = json.load(open(os.environ["HARNESS_CAMERA_INFO"]))["depth"]
        print("depth info", info["width_px"], info["height_px"], info["format"], info["range_m"], file=sys.stderr)
        for _ in range(3):
            _, seq, t_us, w, h, ch, fmt = HEADER.unpack(exact(HEADER.size))
            exact(w * h * ch)
            _, dseq, dt_us, dw, dh, dch, dfmt = HEADER.unpack(exact(HEADER.size))
            depth = np.frombuffer(exact(dw * dh * dch * 2), "<u2").reshape(dh, dw)
            centre = depth[dh // 2 - 1:dh // 2 + 1, dw // 2 - 1:dw // 2 + 1].mean() / 1000.0
            print(f"frame {seq} {w}x{h}x{ch} format {fmt}; depth {dseq} at {dt_us - t_us} us {dw}x{dh}x{dch} "
                  f"format {dfmt} centre {centre:.2f} m", file=sys.stderr, flush=True)
            video.sendall(struct.pack("<4sI", b"HACK", seq))
        sys.exit(5)
        """))
    params = {"start_north_m": 0.0, "start_east_m": 0.0, "start_alt_m": 5.0, "depth_camera": True}
    row = fly(tmp_path, campaign({"process": ["python", str(reader)]}, params=params)).iloc[0]
    assert row.outcome == "STACK_ERROR", row.reason  # its exit (or the closed stream, whichever is seen first)
    assert "depth info 64 48 1 [0.5, 18.0]" in row.traceback
    lines = [ln for ln in row.traceback.splitlines() if ln.startswith("frame ")]
    assert len(lines) == 3, row.traceback
    for i, ln in enumerate(lines, 1):
        assert ln.startswith(f"frame {i} 640x480x3 format 0; depth {i} at 0 us 64x48x1 format 1 centre "), ln
        centre_m = float(ln.split("centre ")[1].split()[0])
        # the camera 5 m up (less its mount and the pad's thickness); the noise's sigma is 0.25 m at 5 m
        assert 4.0 < centre_m < 5.5, ln


@pytest.mark.parametrize("behaviour,reason", [
    # answers every frame at once and never reads one: the harness's sends fill the socket and stall
    ("for seq in range(1, 100000):\n    video.sendall(struct.pack('<4sI', b'HACK', seq))\n    time.sleep(0.01)",
     "the stack stopped reading its frames"),
    ("video.recv(22)\nvideo.sendall(struct.pack('<4sI', b'HACK', 7))\ntime.sleep(30)",
     "the stack answered frame 7, which was never sent"),
])
def test_a_video_client_that_breaks_the_stream_s_rules_is_a_stack_error_in_time(tmp_path, behaviour, reason):
    script = tmp_path / "rude.py"
    script.write_text("import os, socket, struct, time\n"
                      "video = socket.create_connection(('127.0.0.1', int(os.environ['HARNESS_VIDEO_PORT'])))\n"
                      + behaviour + "\n")
    t0 = time.monotonic()
    row = fly(tmp_path, campaign({"process": ["python", str(script)], "answer_timeout_s": 3.0})).iloc[0]
    assert row.outcome == "STACK_ERROR" and reason in row.reason, row.reason
    assert time.monotonic() - t0 < 25  # the send's own timeout, never a hang of the harness


def test_a_stack_that_exits_before_connecting_is_a_stack_error_at_once(tmp_path):
    t0 = time.monotonic()
    row = fly(tmp_path, campaign({"process": ["python", "-c", "print('nothing to do')"]})).iloc[0]
    assert row.outcome == "STACK_ERROR" and "before it said anything" in row.reason
    assert time.monotonic() - t0 < 20 and "nothing to do" in row.traceback


def test_a_stack_over_its_memory_limit_is_a_stack_error_naming_it_and_the_campaign_goes_on(tmp_path):
    doc = campaign({"process": ["python", "-c", "b = bytearray(2 ** 31)"], "memory_limit_mb": 256}, episodes=2)
    rows = fly(tmp_path, doc)
    assert len(rows) == 2 and (rows.outcome == "STACK_ERROR").all()
    assert rows.reason.str.contains("memory_limit_mb is 256 MiB").all()
    assert rows.traceback.str.contains("MemoryError").all()


def test_a_stack_that_exits_with_an_error_is_a_stack_error(tmp_path):
    doc = campaign({"process": ["python", "-c", "import sys; print('no camera for me', file=sys.stderr); sys.exit(3)"]})
    row = fly(tmp_path, doc).iloc[0]
    assert row.outcome == "STACK_ERROR" and "exited with status 3" in row.reason
    assert "no camera for me" in row.traceback


def test_mavsdk_flies_an_offboard_landing(tmp_path):
    """MAVSDK (its native library) connects, arms, starts offboard, flies to the pad and lands."""
    pytest.importorskip("mavsdk")
    doc = campaign({"process": ["python", MAVSDK_STACK], "video": "none", "realtime_factor": 2.0},
                   params={"start_north_m": 2.0, "start_east_m": -1.5, "start_alt_m": 4.0, "nav": "ideal"})
    row = fly(tmp_path, doc).iloc[0]
    assert row.autopilot_modes == "hold>offboard>land", row.reason
    assert row.success and row.landing_error_m < 0.5, (row.outcome, row.landing_error_m, row.traceback)
    assert row.mavlink_ignored == 0


def _stacks_running(needle: str) -> list:
    out = []
    for p in psutil.process_iter(["cmdline"]):
        try:
            if any(needle in part for part in p.info["cmdline"] or ()):
                out.append(p)
        except psutil.Error:
            continue
    return out


def test_killing_the_campaign_leaves_no_stack_process(tmp_path):
    spec = tmp_path / "kill.toml"
    marker = str(tmp_path / "kill_stack.py")
    Path(marker).write_text(Path(ARUCO_STACK).read_text())
    spec.write_text(textwrap.dedent(f"""\
        [campaign]
        name = "kill"
        episodes = 4
        sites = ["aruco"]
        stack = {{process = ["python", "{marker}"]}}
        """))
    proc = subprocess.Popen([sys.executable, "-m", "harness.cli", "campaign", str(spec), "--out",
                             str(tmp_path / "run"), "--workers", "2"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, env={**os.environ, "PYOPENGL_PLATFORM": "osmesa"})
    deadline = time.monotonic() + 120
    while not _stacks_running(marker):
        assert proc.poll() is None and time.monotonic() < deadline, "no stack process started"
        time.sleep(0.2)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    deadline = time.monotonic() + 20
    while _stacks_running(marker) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not _stacks_running(marker)


@pytest.mark.parametrize("stack, message", [
    ({"process": ["python", ARUCO_STACK], "autopilt": "px4"}, "campaign.stack.autopilt: unknown key"),
    ({"process": ["python", ARUCO_STACK], "autopilot": "inav"}, "campaign.stack.autopilot"),
    ({"process": ["no-such-program-here"]}, "not a program on PATH"),
    ({"process": ["python", "/nowhere/stack.py"]}, "no such script"),
])
def test_bad_stacks_are_one_config_error(stack, message):
    with pytest.raises(ConfigError, match=message.replace(".", r"\.")):
        campaign_from_dict(campaign(stack), "test.toml")


def test_a_stack_beside_roles_in_one_table_is_refused():
    doc = campaign({"process": ["python", ARUCO_STACK]})
    doc["campaign"]["detectors"] = ["aruco"]
    with pytest.raises(ConfigError, match="set stack or them, not both"):
        campaign_from_dict(doc, "test.toml")


def test_the_shipped_external_campaigns_pair_up():
    ext = load_campaign(ROOT / "scenes" / "campaigns" / "external.toml")
    base = load_campaign(ROOT / "scenes" / "campaigns" / "external_baseline.toml")
    assert [g.detectors[0].name for g in ext.stack_groups] == ["external"]
    assert [g.detectors[0].name for g in base.stack_groups] == ["aruco"]
    assert (ext.root_seed, ext.episodes, ext.sites, ext.params) == (base.root_seed, base.episodes, base.sites,
                                                                    base.params)


def test_the_example_lands_through_ardupilot_in_body_frd(tmp_path):
    doc = campaign({"process": ["python", ARUCO_STACK], "autopilot": "ardupilot"},
                   params={"start_north_m": 1.0, "start_east_m": -1.0, "start_alt_m": 5.0})
    row = fly(tmp_path, doc).iloc[0]
    assert row.success and row.landing_targets > 20 and row.landing_targets_ignored == 0
    assert row.autopilot_modes == "hold>precland"  # ArduPilot's LAND, its precision landing


def test_a_stack_already_running_is_connected_to(tmp_path):
    """process = []: the harness sends to the stack's fixed port and serves the stream on a fixed one."""
    import socket

    from harness.camera.renderer import default_camera
    from harness.external.session import free_udp_port
    from harness.external.video import camera_info

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        video_port = s.getsockname()[1]
    mav_port = free_udp_port()
    env = {**os.environ, "HARNESS_MAVLINK_PORT": str(mav_port), "HARNESS_VIDEO_PORT": str(video_port),
           "HARNESS_CAMERA_INFO": str(camera_info(default_camera(), tmp_path / "camera.json"))}
    stack = subprocess.Popen([sys.executable, ARUCO_STACK], env=env, stderr=subprocess.PIPE)
    try:
        doc = campaign({"mavlink_port": mav_port, "video_port": video_port},
                       params={"start_north_m": 0.5, "start_east_m": 0.5, "start_alt_m": 4.0})
        row = fly(tmp_path, doc).iloc[0]
        assert row.success and row.landing_targets > 10, row.reason
        assert stack.wait(20) == 0  # it saw the stream close and ended on its own
    finally:
        stack.kill()
        stack.wait()


def test_the_example_lands_on_h264_over_rtp_as_px4_s_simulation_sends_it(tmp_path):
    """video = "rtp-paced": the frames go out as H.264/RTP with an SDP file (harness.external.rtp_video), unanswered;
    the example decodes them with FFmpeg's SDP demuxer, lands through PX4, and its targets are scored."""
    pytest.importorskip("av")
    doc = campaign({"process": ["python", ARUCO_STACK], "video": "rtp-paced"},
                   params={"start_north_m": 1.0, "start_east_m": -1.0, "start_alt_m": 5.0})
    row = fly(tmp_path, doc).iloc[0]
    assert row.success and row.landing_error_m < 0.5, (row.outcome, row.reason, row.traceback)
    assert row.landing_targets > 20 and row.landing_targets_ignored == 0
    assert row.autopilot_modes == "hold>precland"
    assert row.landing_target_error_m < 0.5  # targets that came between frames, scored at their arrival
