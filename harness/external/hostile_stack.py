"""A hostile external stack: random valid and invalid traffic, random timing and a random end, seeded.

Run by ``harness fuzz-stacks`` (harness.external.fuzz) as an episode's stack
process; its behaviour comes from HARNESS_STACK_SEED (the episode's "stack"
stream), so a fuzzed episode is replayable. What it may do, each drawn per
episode or per action:

- MAVLink: heartbeats; SET_POSITION_TARGET_LOCAL_NED and LANDING_TARGET with
  random frames, masks and fields (NaN, infinite, huge); COMMAND_LONG with
  random or real commands (arm, disarm, mode changes, land, go-around);
  messages under another system id; packets with a flipped byte (a bad CRC);
  garbage datagrams; a burst of a few thousand messages;
- video: never connect, connect and never read, read and answer right,
  answer an older or a future frame, answer with garbage, close the stream;
- its end: exit 0, exit with an error, crash (SIGSEGV), hang, or run on.

It knows the harness only as any stack does (docs/external.md). Nothing here
is a test oracle: the fuzz driver checks the harness, not this program.
"""

from __future__ import annotations

import math
import os
import random
import signal
import socket
import struct
import sys
import time

os.environ.setdefault("MAVLINK20", "1")

from pymavlink.dialects.v20 import common as M  # noqa: E402

HEADER = struct.Struct("<4sIQHHBB")
ACK = struct.Struct("<4sI")
_ODD = (math.nan, math.inf, -math.inf, 1e30, -1e30, 0.0, 1.0, -3.5)


class _Link:
    """A UDP MAVLink link to the vehicle, sending as system ``sysid``: it listens on ``port``
    (HARNESS_MAVLINK_PORT) and answers the address the vehicle sends from."""

    def __init__(self, port: int, sysid: int):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", port))
        self.peer = ("127.0.0.1", 9)  # until the vehicle has sent something (port 9: discard)
        self.mav = M.MAVLink(self, srcSystem=sysid, srcComponent=191)

    def write(self, buf: bytes) -> None:
        try:
            self.sock.sendto(buf, self.peer)
        except OSError:
            pass

    def learn_peer(self) -> None:
        """The vehicle's address, from the first datagram it sends (up to half a second)."""
        self.sock.settimeout(0.5)
        try:
            _, self.peer = self.sock.recvfrom(65535)
        except OSError:
            pass
        self.sock.setblocking(False)

    def drain(self) -> None:
        while True:
            try:
                self.sock.recvfrom(65535)
            except OSError:
                return


def _odd(rng: random.Random) -> float:
    return rng.choice(_ODD) if rng.random() < 0.5 else rng.uniform(-50.0, 50.0)


def _one_message(link: _Link, rng: random.Random, t_us: int) -> None:
    """One random message, valid, odd or broken."""
    mav = link.mav
    kind = rng.randrange(8)
    if kind == 0:
        mav.heartbeat_send(18, 8, 0, 0, 4)
    elif kind == 1:
        mav.set_position_target_local_ned_send(0, 1, 1, rng.choice((1, 7, 8, 9, 12, 99)), rng.randrange(4096),
                                               *(_odd(rng) for _ in range(9)), _odd(rng), _odd(rng))
    elif kind == 2:
        mav.landing_target_send(rng.choice((0, t_us, 2 ** 63)), 0, rng.choice((1, 8, 12, 50)), _odd(rng), _odd(rng),
                                _odd(rng), 0.0, 0.0, _odd(rng), _odd(rng), _odd(rng), [1.0, 0.0, 0.0, 0.0], 2,
                                rng.randrange(2))
    elif kind == 3:
        cmd = rng.choice((400, 176, 21, 191, 512, 511, 520, 31337, rng.randrange(65536)))
        mav.command_long_send(rng.choice((0, 1, 7)), rng.choice((0, 1, 100)), cmd, 0,
                              *(rng.choice((0.0, 1.0, 4.0, 6.0, 9.0, _odd(rng))) for _ in range(7)))
    elif kind == 4:  # another system id on the same socket
        other = M.MAVLink(link, srcSystem=rng.randrange(2, 250), srcComponent=1)
        other.command_long_send(1, 1, 400, 0, 0, 0, 0, 0, 0, 0, 0)
    elif kind == 5:  # a valid packet with one byte flipped: a bad CRC or a bad length
        buf = bytearray(mav.heartbeat_encode(18, 8, 0, 0, 4).pack(mav))
        buf[rng.randrange(len(buf))] ^= 1 << rng.randrange(8)
        link.write(bytes(buf))
    elif kind == 6:
        link.write(bytes(rng.randrange(256) for _ in range(rng.randrange(1, 300))))
    else:
        mav.timesync_send(0, rng.randrange(2 ** 40))


def _video(rng: random.Random) -> tuple[str, socket.socket | None]:
    """How it treats the frame stream this episode, and the connection (None: never connects)."""
    how = rng.choice(("none", "silent", "right", "old", "future", "garbage", "close"))
    port = os.environ.get("HARNESS_VIDEO_PORT")
    if how == "none" or not port:
        return "none", None
    try:
        return how, socket.create_connection(("127.0.0.1", int(port)), timeout=5.0)
    except OSError:
        return "none", None


def _read_frame(video: socket.socket) -> int | None:
    """Read one frame (and skip its pixels); its sequence number, None if the stream ended."""
    head = b""
    while len(head) < HEADER.size:
        chunk = video.recv(HEADER.size - len(head))
        if not chunk:
            return None
        head += chunk
    _, seq, _, w, h, ch, fmt = HEADER.unpack(head)
    left = w * h * ch * (2 if fmt == 1 else 1)
    while left > 0:
        chunk = video.recv(min(left, 1 << 20))
        if not chunk:
            return None
        left -= len(chunk)
    return seq


def _answer(video: socket.socket, how: str, seq: int, rng: random.Random) -> None:
    if how == "right":
        video.sendall(ACK.pack(b"HACK", seq))
    elif how == "old":
        video.sendall(ACK.pack(b"HACK", max(0, seq - 1)) + ACK.pack(b"HACK", seq))
    elif how == "future":
        video.sendall(ACK.pack(b"HACK", seq + rng.randrange(1, 5)))
    elif how == "garbage":
        video.sendall(bytes(rng.randrange(256) for _ in range(8)))
    elif how == "close":
        video.close()


def _end(rng: random.Random) -> None:
    """How it ends: its choice of exit, crash or hang."""
    end = rng.choice(("exit0", "exit3", "segv", "hang", "run"))
    if end == "exit0":
        sys.exit(0)
    if end == "exit3":
        print("hostile stack: exiting with status 3", file=sys.stderr)
        sys.exit(3)
    if end == "segv":
        os.kill(os.getpid(), signal.SIGSEGV)
    while True:  # hang or run on: the episode's end or a timeout stops it
        time.sleep(0.2)


def main() -> None:
    rng = random.Random(int(os.environ.get("HARNESS_STACK_SEED", "0")))
    link = _Link(int(os.environ["HARNESS_MAVLINK_PORT"]), rng.choice((1, 255, 42)))
    link.learn_peer()
    how, video = _video(rng)
    deadline = time.monotonic() + rng.uniform(0.5, 6.0)  # wall seconds before it ends its way
    burst = rng.random() < 0.2
    while time.monotonic() < deadline:
        for _ in range(rng.randrange(3000) if burst and rng.random() < 0.1 else rng.randrange(4)):
            _one_message(link, rng, int(time.monotonic() * 1e6))
        link.drain()
        if video is not None and how != "silent":
            try:
                video.settimeout(0.3)
                seq = _read_frame(video)
            except OSError:
                seq = None
            if seq is None:
                video = None
                continue
            try:
                _answer(video, how, seq, rng)
            except OSError:
                video = None
            if how == "close":
                video = None
        else:
            time.sleep(rng.choice((0.0, 0.01, 0.05)))
    _end(rng)


if __name__ == "__main__":
    main()
