"""An external stack in the episode loop: one process, the three roles' places.

A campaign's ``stack = {process = [...]}`` flies as the detector, estimator
and controller named "external" (harness.plugins.BUILTIN). The detector's
place is ``ExternalStack``, the session itself; the estimator's and the
controller's are its two faces (``estimator_role``, ``controller_role``),
bound to it when the episode is built (``bind``). Per control step:

1. telemetry: the endpoint sends the streams due (harness.external.endpoint),
   from the navigation estimate;
2. the camera: when the perception pipeline offers a frame
   (harness.perception.timing: the plug-in path's latency, frame policy and
   camera faults), ``detect`` sends it on the raw stream and waits (wall
   clock, up to ``answer_timeout_s``) for the stack's answer, keeping what
   it sent meanwhile; simulated time stands still while it waits;
3. ``release``: when the pipeline releases that frame's result (its
   latency later, in simulated time) what the stack sent about it reaches
   the autopilot, so a deterministic stack gives the same rows on a rerun
   however fast the host is; each target the autopilot used is kept as the
   stack saw it, relative to the vehicle (``targets_seen``), for the
   harness to score against the truth (harness.episode.stack), which the
   session never reads;
4. the controller's face: what the stack sent outside a frame's answer
   (heartbeats, commands of a stack without video) reaches the autopilot
   now, and the autopilot's mode gives the Setpoint the FCS flies.

Without video (``video = "none"``) there is no frame to answer: the loop is
paced at ``realtime_factor`` times the wall clock, as a stack that runs on
its own timers (MAVSDK's offboard loop) expects, and its rows are as
repeatable as its timing is. With ``video = "rtp-paced"`` the frames go out as
PX4's simulation sends them (H.264 over RTP on UDP, an SDP file in
HARNESS_VIDEO_SDP; harness.external.rtp_video), unanswered, so the loop is
paced the same way and what the stack sends reaches the autopilot when it
arrives.

The episode starts once the stack has sent its first MAVLink message or,
with video, connected to the video stream, whichever comes first (the first
frame goes out at once, so a stack that listens for a frame before it speaks
is not left waiting). A stack that does neither within ``connect_timeout_s``, does not answer
a frame in time, exits with a non-zero status, or breaks the stream's
framing ends the episode as STACK_ERROR with the last lines it printed (a
StackProcessFault, harness.episode.contract). A stack that exits with
status 0 has left the vehicle to its autopilot.

The loop sees the session through one adapter (harness.episode.stack.
ExternalStackAdapter), as it sees a stack of plug-ins.
"""

from __future__ import annotations

import json
import shutil
import socket
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from harness.config import spec_field
from harness.episode.contract import HarnessSide, StackProcessFault
from harness.external.autopilot import Autopilot
from harness.external.endpoint import Endpoint
from harness.external.modes import AUTOPILOTS
from harness.external.process import Limits, StackProcess, command_problem, stack_dir, sweep_stale_dirs
from harness.external.rtp_video import RtpCamera
from harness.external.video import FrameServer, StreamClosed, camera_info
from harness.types import Estimate, FlightPhase, NavState, Setpoint

VIDEO_MODES = ("raw", "rtp-paced", "none")
#: The row's columns of an external stack (None for a stack of plug-ins): ``columns`` gives them but
#: ``landing_target_error_m``, which the harness scores against the truth (harness.episode.stack)
EXTERNAL_ROW_COLUMNS = ("landing_targets", "landing_targets_ignored", "landing_target_error_m", "mavlink_ignored",
                        "autopilot_modes")


def free_udp_port() -> int:
    """A UDP port on localhost that nothing holds now, for the stack to listen on."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class ExternalStack(HarnessSide):
    """The session of one episode's external stack (see the module docstring)."""

    reference = False

    @dataclass(frozen=True)
    class Options:
        process: tuple[str, ...] = spec_field((), doc="the stack's command line, started per episode; "
                                                      "empty: connect to a stack already running")
        autopilot: str = spec_field("px4", choices=AUTOPILOTS, doc="the autopilot the vehicle speaks as")
        video: str = spec_field("raw", choices=VIDEO_MODES,
                                doc="raw: frames over TCP, answered (lockstep); rtp-paced: H.264 over RTP on UDP with an "
                                    "SDP file, as PX4's simulation sends its camera, paced by the wall clock "
                                    "(harness.external.rtp_video); none: no camera, real-time pacing")
        mavlink_port: int = spec_field(0, lo=0, hi=65535, doc="UDP port the stack listens on; 0: a free one")
        video_port: int = spec_field(0, lo=0, hi=65535, doc="TCP port of the raw frames, or the UDP port the "
                                     "RTP video is sent to (PX4's simulation: 5600); 0: a free one")
        answer_timeout_s: float = spec_field(20.0, lo=0.1, hi=600.0,
                                             doc="wall time a stack has to answer a frame, s")
        connect_timeout_s: float = spec_field(60.0, lo=0.1, hi=600.0,
                                              doc="wall time a stack has to connect (its first MAVLink message or, "
                                                  "with video, its connection to the frame stream), s")
        memory_limit_mb: int = spec_field(8192, lo=64, hi=1048576,
                                          doc="the stack process's address space (RLIMIT_AS, its children "
                                              "inherit it), MiB. Chosen here: a third of the 24 GiB machine, "
                                              "so two workers' stacks cannot take it")
        open_files_limit: int = spec_field(1024, lo=16, hi=1048576,
                                           doc="files and sockets the stack process may hold open (RLIMIT_NOFILE). "
                                               "Chosen here: Linux's usual soft limit")
        cpu_limit_s: int = spec_field(3600, lo=1, hi=86400,
                                      doc="CPU time the stack process may use in its episode (RLIMIT_CPU), s. Chosen "
                                          "here: an hour of one core, some thirty times a 120 s episode's at full "
                                          "load, so only a runaway stack meets it")
        output_limit_mb: int = spec_field(1024, lo=1, hi=1048576, since="output-limit",
                                          doc="the largest file the stack process may write (RLIMIT_FSIZE), its "
                                              "printed output included, MiB. Chosen here: a GiB, so two workers' "
                                              "stacks printing without end cannot fill the temporary disk")
        realtime_factor: float = spec_field(1.0, lo=0.1, hi=100.0,
                                            doc="without lockstep video (rtp-paced, none): simulated seconds per wall "
                                                "second")
        frame_policy: str = spec_field("drop", choices=("drop", "latest"),
                                       doc="frames offered while the stack is busy: dropped or the latest kept")
        env: dict[str, str] = spec_field(default_factory=dict, doc="more environment variables for the process")
        name: str = spec_field("", since="stack-name",
                               doc="the stack's name in the report and summary; empty: its program's file name")

        def __post_init__(self):
            if self.video_port and self.process and self.video == "raw":
                raise ValueError("video_port is for a stack already running (process = []) on the raw stream")

    def __init__(self, options: ExternalStack.Options | None = None):
        self.options = options or ExternalStack.Options()
        self.needs_image = self.options.video in ("raw", "rtp-paced")
        self.lockstep = self.options.video == "raw"  # a frame waits for its answer; otherwise the wall clock paces
        self.frame_policy = self.options.frame_policy
        self.estimator_role = _EstimatorFace(self)
        self.controller_role = _ControllerFace(self)
        self.flight = None
        self.pilot: Autopilot | None = None
        self.proc: StackProcess | None = None
        self.video: FrameServer | None = None
        self.rtp: RtpCamera | None = None
        self.endpoint: Endpoint | None = None
        self._dir: Path | None = None
        self._answers: dict[float, tuple] = {}  # capture time, s -> (messages, nav position at detection, NED m)
        # (capture time s, the target's north-east position relative to the vehicle, m) of each target used
        self.targets_seen: list[tuple[float, np.ndarray]] = []
        self._published_t: float | None = None
        self._wall0 = 0.0
        self.files: dict[str, bytes] = {}  # what the episode keeps of the stack (``close``)

    # --- the harness's side ---------------------------------------------------

    def preflight(self, site_name: str) -> None:
        if self.options.process:
            why = command_problem(self.options.process)
            if why is not None:
                raise ValueError(why)

    def bind(self, flight, rangefinder: bool, depth_camera: bool = False) -> None:
        """Attach the episode's flight before ``reset``: its navigation (what the streams send), its land
        detector (the autopilot's landed state), never its truth; ``rangefinder``: the vehicle streams
        DISTANCE_SENSOR; ``depth_camera``: the frames carry a depth image, streamed after each colour
        frame (harness.external.video)."""
        self.flight, self._rangefinder = flight, rangefinder
        self._depth_camera = depth_camera

    def reset(self, ctx) -> None:
        """Start the endpoint, the stream and the process, and wait for the stack to connect."""
        o = self.options
        self.files = {}
        sweep_stale_dirs()  # those a killed campaign left
        self._dir = stack_dir()
        port = o.mavlink_port or free_udp_port()
        depth = None
        if self._depth_camera:
            from harness.camera.depth import depth_camera_for

            depth = depth_camera_for(ctx.camera)
        info = camera_info(ctx.camera, self._dir / "camera.json", depth)
        self.endpoint = Endpoint(port, o.autopilot, self._rangefinder, ctx.camera, info.as_uri())
        nav = self.flight.nav_state
        self.pilot = Autopilot(o.autopilot, nav, self._rangefinder)
        env = {"HARNESS_MAVLINK_PORT": str(port), "HARNESS_MAVLINK_URL": f"udpin://127.0.0.1:{port}",
               "HARNESS_AUTOPILOT": o.autopilot, "HARNESS_STACK_SEED": str(ctx.streams.int_seed("stack")),
               "HARNESS_CAMERA_INFO": str(info),
               "HARNESS_PRIORS": json.dumps(_priors(ctx.priors)), **o.env}
        env["HARNESS_VIDEO"] = o.video
        if self.lockstep:
            self.video = FrameServer(o.video_port, send_timeout_s=o.answer_timeout_s)
            env["HARNESS_VIDEO_PORT"] = str(self.video.port)
        elif o.video == "rtp-paced":
            self.rtp = RtpCamera(o.video_port or free_udp_port(), ctx.camera.width_px, ctx.camera.height_px,
                                 ctx.camera.rate_hz)
            env["HARNESS_VIDEO_PORT"] = str(self.rtp.port)
            env["HARNESS_VIDEO_SDP"] = str(self.rtp.write_sdp(self._dir / "camera.sdp"))
        if o.process:
            self.proc = StackProcess(o.process, env, self._dir / "stack.log",
                                     limits=Limits(o.memory_limit_mb, o.open_files_limit, o.cpu_limit_s,
                                                 o.output_limit_mb))
        self._connect(nav)
        self._wall0 = time.monotonic()

    def _connect(self, nav: NavState) -> None:
        """Until the stack has spoken over MAVLink or connected to the video stream, whichever comes
        first: a stack that waits for its first frame before it says anything is not left waiting."""
        deadline = time.monotonic() + self.options.connect_timeout_s
        while not self.endpoint.heard and not (self.video is not None and self.video.accept(0.0)):
            self._check_alive()
            if self.proc is not None and self.proc.returncode() == 0:
                raise StackProcessFault("the stack process exited (status 0) before it said anything over MAVLink",
                                 self._tail())
            if time.monotonic() > deadline:
                raise StackProcessFault(f"the stack did not connect over MAVLink within {self.options.connect_timeout_s:g} s "
                                 "(no message from it" + (", no video connection" if self.video else "") + ")",
                                 self._tail())
            self.endpoint.publish(nav, self.pilot)
            for msg in self.endpoint.receive(0.05):
                self.endpoint.handle(msg, nav, self.pilot)
            self.endpoint.restart_streams()  # until it listens, every stream is sent again
        if self.video is not None:
            while not self.video.accept(0.05):
                self._check_alive()
                if time.monotonic() > deadline:
                    raise StackProcessFault("the stack did not connect to the video stream within "
                                     f"{self.options.connect_timeout_s:g} s", self._tail())

    def _tail(self) -> str:
        return self.proc.tail() if self.proc is not None else ""

    def _check_alive(self) -> None:
        rc = self.proc.returncode() if self.proc is not None else None
        if rc not in (None, 0):
            tail = self._tail()
            why = self.proc.limits.hint(rc, tail, self.proc.output_bytes())
            raise StackProcessFault(f"the stack process exited with status {rc}{why}", tail)

    def _publish(self, nav: NavState) -> None:
        if self._published_t != nav.t_s:
            self._published_t = nav.t_s
            self.endpoint.publish(nav, self.pilot)

    # --- the detector's place -------------------------------------------------

    def detect(self, frame) -> None:
        """Send the frame, wait for the stack's answer and keep what it sent with it."""
        nav = self.flight.nav_state
        self._publish(nav)
        kept: list = []
        if self.rtp is not None:  # sent, not answered: what the stack makes of it comes over MAVLink
            self.rtp.send(frame.t_s, frame.image)
            return None
        if self.video is None or (self.proc is not None and self.proc.returncode() == 0):
            return None  # no camera stream, or the stack has finished: nobody reads the camera
        try:
            seq = self.video.send(frame.t_s, frame.image, frame.depth_m)
            deadline = time.monotonic() + self.options.answer_timeout_s
            if not self.video.wait_ack(seq, deadline, lambda: kept.extend(self._poll())):
                raise StackProcessFault(f"the stack did not answer the frame captured at t = {frame.t_s:.2f} s within "
                                 f"{self.options.answer_timeout_s:g} s (wall clock)", self._tail())
        except StreamClosed as e:
            self._check_alive()
            if self.proc is None or self.proc.returncode() != 0:
                raise StackProcessFault(str(e), self._tail()) from None
        kept.extend(self.endpoint.receive())
        self._answers[frame.t_s] = (kept, np.asarray(nav.pos_ned_m, float))
        return None

    def _poll(self) -> list:
        self._check_alive()
        return self.endpoint.receive()

    def release(self, res) -> None:
        """The perception pipeline's step result: what the stack sent about a released frame reaches the
        autopilot; a target it used is kept in ``targets_seen`` as the stack saw it, relative to the
        vehicle (the target less the navigation's position when the frame was detected, north-east, m)."""
        if res.released is None:
            return
        t_cap = res.released.capture_t_s
        nav = self.flight.nav_state
        for t in [t for t in self._answers if t <= t_cap]:
            msgs, nav_pos = self._answers.pop(t)
            if t != t_cap:
                continue
            used = self.pilot.counters.landing_targets
            for msg in msgs:
                self.endpoint.handle(msg, nav, self.pilot)
            if self.pilot.counters.landing_targets > used:
                self.targets_seen.append((t, self.pilot.target.pos_ned_m[:2] - nav_pos[:2]))

    def control(self, nav: NavState) -> Setpoint:
        """The controller's place: the rest of what the stack sent, then the autopilot's setpoint."""
        self._publish(nav)
        if not self.lockstep:  # paced by the wall clock: wait until this step's simulated time is due
            due = self._wall0 + nav.t_s / self.options.realtime_factor
            while True:
                left = due - time.monotonic()
                used = self.pilot.counters.landing_targets
                for msg in self.endpoint.receive(max(0.0, min(left, 0.02))):
                    self.endpoint.handle(msg, nav, self.pilot)
                if self.pilot.counters.landing_targets > used:  # as the stack saw it, now (no frame to refer to)
                    self.targets_seen.append((nav.t_s, self.pilot.target.pos_ned_m[:2] - np.asarray(nav.pos_ned_m)[:2]))
                self._check_alive()
                if left <= 0:
                    break
        else:
            self._check_alive()
            for msg in self.endpoint.receive():
                self.endpoint.handle(msg, nav, self.pilot)
        landed = self.flight.status.phase is FlightPhase.LANDED
        sp = self.pilot.setpoint(nav, landed)
        # the autopilot's own way to call a landing off (a mode change out of it, MAV_CMD_DO_GO_AROUND): ABORTED
        return Setpoint(sp.vel_ned_mps, sp.yaw_rate_rps, sp.land, abort=True) if self.pilot.aborted else sp

    def columns(self) -> dict:
        """The row's columns of an external stack but the target error (harness.episode.stack scores it)."""
        c = self.pilot.counters if self.pilot is not None else None
        return {"landing_targets": None if c is None else c.landing_targets,
                "landing_targets_ignored": None if c is None else c.landing_targets_ignored,
                "mavlink_ignored": None if c is None else c.ignored + self.endpoint.foreign + self.endpoint.flooded,
                "autopilot_modes": None if self.pilot is None else ">".join(self.pilot.modes)}

    def close(self) -> None:
        """Stop the process and close the sockets; nothing of the stack is left but ``files``: its output
        (``stack.log``, the last STACK_LOG_MAX_BYTES) and the link's traffic (``mavlink.tlog``)."""
        try:
            if self.proc is not None:
                self.proc.close()
                self.files["stack.log"] = _log_tail(self.proc.log_path)
            if self.endpoint is not None:
                self.files["mavlink.tlog"] = self.endpoint.tlog.data()
        finally:
            for part in (self.video, self.rtp, self.endpoint):
                if part is not None:
                    part.close()
            if self._dir is not None:
                shutil.rmtree(self._dir, ignore_errors=True)


#: Chosen here: the most of a stack's output an episode keeps, its last bytes (where a failure is told)
STACK_LOG_MAX_BYTES = 1024 * 1024


def _log_tail(path: Path) -> bytes:
    try:
        with open(path, "rb") as f:
            f.seek(max(0, f.seek(0, 2) - STACK_LOG_MAX_BYTES))
            return f.read()
    except OSError:
        return b""


def _priors(priors) -> dict:
    """The site's priors as JSON values (what the stack may know, as a plug-in would)."""
    from harness.plugins import PRIOR_NAMES

    return {n: list(getattr(priors, n)) if isinstance(getattr(priors, n), tuple) else getattr(priors, n)
            for n in PRIOR_NAMES if n in priors}


class _EstimatorFace(HarnessSide):
    """The estimator's place: the estimate is the stack's own, inside its process, so the harness sees no
    states (``Estimate.valid`` is False). ``accepted`` is what the harness can see truthfully: the
    autopilot used a LANDING_TARGET of the stack since the last control step (released with a frame, or
    sent outside one and handled by the controller's face).

    What ends an external episode for a lost target: not the TARGET_LOST rule, which the harness does
    not judge for an external stack (harness.episode.stack.ExternalStackAdapter: a stack may land on its
    own estimate and send no target at all), but what its autopilot then flies: a landing off the pad, a
    fly-away, the stack's abort, or the episode's timeout."""

    def __init__(self, session: ExternalStack):
        self.session = session
        self._used = 0  # the autopilot's count of landing targets used, at the last update

    def reset(self, ctx) -> None:
        self._used = 0

    def update(self, t_s: float, detection, nav: NavState) -> Estimate:
        pilot = self.session.pilot
        used = pilot.counters.landing_targets if pilot is not None else 0
        accepted, self._used = used > self._used, used
        return Estimate(None, accepted=accepted)


class _ControllerFace(HarnessSide):
    """The controller's place: the autopilot flying what the stack asked for."""

    def __init__(self, session: ExternalStack):
        self.session = session

    def reset(self, ctx) -> None:
        pass

    def step(self, t_s: float, estimate: Estimate, nav: NavState) -> Setpoint:
        return self.session.control(nav)


class ExternalEstimator(HarnessSide):
    """The name "external" in the estimator's role: replaced by the session's face when the episode is built."""

    def reset(self, ctx) -> None:
        pass

    def update(self, t_s: float, detection, nav: NavState) -> Estimate:
        raise RuntimeError("the external estimator flies only with the external detector (campaign.stack)")


class ExternalController(HarnessSide):
    """The name "external" in the controller's role: replaced by the session's face when the episode is built."""

    def reset(self, ctx) -> None:
        pass

    def step(self, t_s: float, estimate: Estimate, nav: NavState) -> Setpoint:
        raise RuntimeError("the external controller flies only with the external detector (campaign.stack)")

