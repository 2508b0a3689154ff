"""A stack's process leaves nothing behind: its descendants die with it, a daemon that left its process group
included, and the folders of campaigns that were killed are swept (harness/external/process.py)."""

import os
import subprocess
import sys
import time
from pathlib import Path

from harness.external.process import DIR_PREFIX, StackProcess, processes_with_token, sweep_stale_dirs

#: A stack that forks a child ignoring SIGTERM (in its group) and a daemon (a double fork and setsid: out of its
#: group, reparented away), each writing its pid, then waits.
_FORKING_STACK = r"""
import os, signal, sys, time
out = sys.argv[1]
if os.fork() == 0:
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    open(out + ".child", "w").write(str(os.getpid()))
    time.sleep(120)
    os._exit(0)
if os.fork() == 0:
    os.setsid()
    if os.fork() == 0:
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        open(out + ".daemon", "w").write(str(os.getpid()))
        time.sleep(120)
    os._exit(0)
time.sleep(120)
"""


def _running(pid: int) -> bool:
    """Alive and not a zombie."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat[stat.rindex(")") + 2] != "Z"


def _pid_from(path: Path, timeout_s: float = 20.0) -> int:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if path.is_file() and path.read_text():
            return int(path.read_text())
        time.sleep(0.05)
    raise AssertionError(f"{path} was never written")


def test_a_child_ignoring_sigterm_and_a_daemon_die_with_the_stack(tmp_path):
    out = tmp_path / "pids"
    p = StackProcess(("python", "-c", _FORKING_STACK, str(out)), {}, tmp_path / "stack.log")
    child, daemon = _pid_from(Path(f"{out}.child")), _pid_from(Path(f"{out}.daemon"))
    assert _running(child) and _running(daemon)
    assert os.getpgid(daemon) != p.pid and os.getpgid(child) == p.pid  # the daemon left the stack's group
    assert set(processes_with_token(p.token)) >= {p.pid, child, daemon}
    p.close()
    deadline = time.monotonic() + 5.0
    while (_running(child) or _running(daemon)) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _running(child) and not _running(daemon)
    assert processes_with_token(p.token) == []


def test_the_folders_of_dead_processes_are_swept_and_no_others(tmp_path):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True,
                          check=True).stdout.strip()
    stale = tmp_path / f"{DIR_PREFIX}{dead}-abc"
    mine = tmp_path / f"{DIR_PREFIX}{os.getpid()}-def"
    other = tmp_path / f"{DIR_PREFIX}xyz"  # not named by a process: not ours to judge
    for d in (stale, mine, other):
        d.mkdir()
        (d / "stack.log").write_text("last words")
    assert sweep_stale_dirs(tmp_path) == [stale]
    assert not stale.exists() and mine.is_dir() and other.is_dir()


def test_a_stack_runs_under_its_limits_and_a_stack_out_of_memory_names_the_limit(tmp_path):
    from harness.external.process import Limits

    show = "import resource; print(resource.getrlimit(resource.RLIMIT_AS), resource.getrlimit(resource.RLIMIT_NOFILE))"
    p = StackProcess(("python", "-c", show), {}, tmp_path / "limits.log", limits=Limits(memory_mb=512, open_files=64))
    assert p.proc.wait(30) == 0
    p.close()
    assert (tmp_path / "limits.log").read_text().split() == ["(536870912,", "536870912)", "(64,", "64)"]
    greedy = StackProcess(("python", "-c", "b = bytearray(2 ** 31)"), {}, tmp_path / "greedy.log",
                          limits=Limits(memory_mb=256))
    rc = greedy.proc.wait(30)
    tail = greedy.tail()
    greedy.close()
    assert rc != 0 and "MemoryError" in tail
    assert "memory_limit_mb is 256 MiB" in greedy.limits.hint(rc, tail)
    assert Limits(memory_mb=256).hint(1, "ValueError: mine") == ""  # another failure names no limit


def test_the_camera_json_has_exactly_the_documented_keys(tmp_path):
    import json

    from harness.camera.depth import depth_camera_for
    from harness.camera.renderer import default_camera
    from harness.external.video import CAMERA_INFO_FIELDS, camera_info

    info = json.loads(camera_info(default_camera(), tmp_path / "camera.json").read_text())
    assert list(info) == [k for k in CAMERA_INFO_FIELDS if k != "depth"]  # no depth camera, no depth key
    assert set(info["stream"]) == {"header", "answer"}
    depth = depth_camera_for(default_camera())
    info = json.loads(camera_info(default_camera(), tmp_path / "camera.json", depth).read_text())
    assert list(info) == list(CAMERA_INFO_FIELDS)
    assert (info["depth"]["width_px"], info["depth"]["height_px"], info["depth"]["format"]) == (64, 48, 1)
    assert info["depth"]["K"] == depth.K.tolist()


def test_a_frame_and_its_depth_image_arrive_as_the_header_says():
    """The raw stream's bytes as a stack reads them: RGB8, then Z16 millimetres (0: no return) under the
    same sequence number and capture time."""
    import socket

    import numpy as np

    from harness.external.video import FORMAT_RGB8, FORMAT_Z16_MM, HEADER, FrameServer

    server = FrameServer()
    client = socket.create_connection(("127.0.0.1", server.port))
    assert server.accept(5.0)
    image = np.arange(4 * 6 * 3, dtype=np.uint8).reshape(4, 6, 3)
    depth_m = np.array([[0.0, 0.5, 1.2344], [1.2346, 17.9999, 0.0]], np.float32)
    seq = server.send(1.25, image, depth_m)
    server.send(1.30, image)  # no depth: the next header is the next frame's
    want = HEADER.size * 3 + image.nbytes * 2 + depth_m.size * 2
    data = b""
    while len(data) < want:
        data += client.recv(want - len(data))
    client.close()
    server.close()
    _, s1, t1, w, h, ch, f1 = HEADER.unpack_from(data)
    assert (s1, t1, w, h, ch, f1) == (seq, 1_250_000, 6, 4, 3, FORMAT_RGB8)
    assert np.array_equal(np.frombuffer(data, np.uint8, image.nbytes, HEADER.size).reshape(4, 6, 3), image)
    at = HEADER.size + image.nbytes
    _, s2, t2, w, h, ch, f2 = HEADER.unpack_from(data, at)
    assert (s2, t2, w, h, ch, f2) == (seq, 1_250_000, 3, 2, 1, FORMAT_Z16_MM)
    mm = np.frombuffer(data, "<u2", depth_m.size, at + HEADER.size).reshape(2, 3)
    assert mm.tolist() == [[0, 500, 1234], [1235, 18000, 0]]
    _, s3, t3, *_, f3 = HEADER.unpack_from(data, at + HEADER.size + depth_m.size * 2)
    assert (s3, t3, f3) == (seq + 1, 1_300_000, FORMAT_RGB8)


def test_a_stack_that_spins_past_its_cpu_limit_is_stopped_and_the_reason_names_it(tmp_path):
    import signal

    from harness.external.process import Limits

    spin = StackProcess(("python", "-c", "while True: pass"), {}, tmp_path / "spin.log", limits=Limits(cpu_s=1))
    rc = spin.proc.wait(30)  # SIGXCPU after 1 s of CPU (SIGKILL CPU_GRACE_S later), well within the wait
    spin.close()
    assert rc == -signal.SIGXCPU
    assert "cpu_limit_s is 1 s" in spin.limits.hint(rc, "")
    assert Limits(cpu_s=1).hint(1, "") == "" and Limits().hint(-signal.SIGXCPU, "") == ""


def test_a_stack_that_prints_without_end_is_stopped_at_its_output_limit(tmp_path):
    import signal

    from harness.external.process import Limits

    loud_c = "exec 2>&1; while :; do printf '%01000d\\n' 0; done"  # a program that takes SIGXFSZ as it comes
    for argv, want_rc in ((("sh", "-c", loud_c), -signal.SIGXFSZ),
                          (("python", "-c", "while True: print('x' * 1000, flush=True)"), 1)):  # Python ignores it
        loud = StackProcess(argv, {}, tmp_path / "loud.log", limits=Limits(output_mb=1))
        rc = loud.proc.wait(60)  # at the write that takes its output file past 1 MiB
        tail, size = loud.tail(), loud.output_bytes()
        loud.close()
        assert rc == want_rc, argv
        assert size <= 1024 * 1024 and (tmp_path / "loud.log").stat().st_size == size
        assert "output_limit_mb of 1 MiB" in loud.limits.hint(rc, tail, size)
    assert Limits(output_mb=1).hint(1, "ValueError") == "" and Limits().hint(-signal.SIGXFSZ, "") == ""
