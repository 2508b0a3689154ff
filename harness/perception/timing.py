"""Processing latency, dropped frames and camera faults, between camera and estimator.

A real detector takes time: the paper's takes 62-74 ms a frame on its target
computer, longer than the 50 ms frame period of the 20 Hz loop. A
``DetectionPipeline`` models that on the control steps the episode loop
already has, without ever using the host's own (measured) time, so rows stay
reproducible whatever machine flies them.

Schedule (times in s; chosen here for the 20 Hz loop, not taken from a paper):

- The camera offers a frame at every control step t_k. The detector has one
  job at a time. A job that starts at s with latency L finishes at f = s + L;
  its result is *released* at the first control step t >= f (releases are
  discretised to control steps because the estimator and controller only run
  there). With L = 0 the frame captured at t_k is released at t_k: exactly
  the loop without latency.
- The detector is free again at f itself (continuous time). A frame captured
  at t_k >= f starts at t_k. Frames captured while it is busy (t_k < f) are,
  by the stack's ``frame_policy``:
  ``"drop"``: dropped; it waits for the next new frame. Every start is then a
  control step: at 20 Hz and 70 ms, frames 0, 2, 4 ... are processed and each
  result is released 100 ms after its capture.
  ``"latest"``: a queue of one; at f it takes the newest frame captured while
  it was busy and starts at once (s = f, between steps), unless a new frame is
  captured at f itself, which is newer. At 70 ms: 5 frames per 7 steps, ages
  100-150 ms.
- Several results falling due at one step (only with jitter, under
  "latest") release the newest; the older counts as dropped.

Rendering is the costly part, so ``capture()`` is called only for a frame
that will be processed, one a "latest" queue may still take (at its capture
step: the image must show the pose then; not when the next frame surely
replaces it), and the frame just before a camera_frozen fault may start.

Camera faults (harness.faults, each with its FaultClock, asked once a step
with the estimated height): ``camera_blackout``: no frame is captured during
the fault (a job or queued frame from before it still completes);
``camera_frozen``: the camera repeats the last frame it captured before the
fault (the same image, stamped with the new step's time: ``capture_t_s`` is
what the camera claims), nothing if there was none; ``detector_dropout``: the
detector runs, but results falling due during the fault are lost.

Random numbers: a per-frame latency jitter is drawn from the generator given
(the episode's "sensor" stream), one normal draw per job, only when
``jitter_ms > 0``: latency 0 or a fixed latency draws nothing.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from harness.config import spec_field
from harness.faults import CAMERA_FAULTS, FaultClock, FaultSpec

# Mathur, Jangir & Goveas (2021), "A Generalized Kalman Filter Augmented
# Deep-Learning based Approach for Autonomous Landing in MAVs", Table II:
# average detection time per frame, ms, on sites L1-L5, on a dual-core Intel
# Core i3-4010U. (The same figures are in harness.report.paper.PAPER_TABLE_II;
# a test keeps them equal.)
PAPER_I3_4010U_FRAME_MS = (62.11, 62.64, 66.56, 74.12, 70.62)

# device preset -> mean latency, ms. Only figures with a source: no other
# target computer is given here because none has a published frame time for
# this detector.
DEVICE_LATENCY_MS = {"i3-4010u": sum(PAPER_I3_4010U_FRAME_MS) / len(PAPER_I3_4010U_FRAME_MS)}

FRAME_POLICIES = ("drop", "latest")
TIME_TOL_S = 1e-6  # times within 1 us are equal: control-step times are sums of float periods


@dataclass(frozen=True)
class LatencySpec:
    """How long the detector takes per frame, in simulated time.

    latency_ms: mean processing latency, ms (0: results apply at capture).
    jitter_ms: standard deviation of each frame's latency, ms, drawn from the
    episode's "sensor" stream; latencies are clipped at 0.
    device: a preset that gives the latency from a target computer's frame
    time, or "" for none: "i3-4010u" = the mean of the paper's Table II
    frame times (about 67.2 ms). Giving a non-zero latency_ms as well is an
    error (an explicit 0 cannot be told from the default and is allowed).
    """

    latency_ms: float = spec_field(0.0, lo=0.0, hi=10_000.0, doc="mean detector processing latency, ms")
    jitter_ms: float = spec_field(0.0, lo=0.0, hi=10_000.0, doc="standard deviation of each frame's latency, ms")
    device: str = spec_field("", choices=("",) + tuple(DEVICE_LATENCY_MS),
                             doc="a target computer whose frame time is the latency (\"\": none)")

    def __post_init__(self):
        if self.device and self.device not in DEVICE_LATENCY_MS:
            raise ValueError(f"unknown device {self.device!r}; choose from {', '.join(DEVICE_LATENCY_MS)}")
        if self.device and self.latency_ms != 0:
            raise ValueError(f"give latency_ms or device, not both: device {self.device!r} sets the latency "
                             f"to {DEVICE_LATENCY_MS[self.device]:.2f} ms")
        if not (self.latency_ms >= 0 and self.jitter_ms >= 0):
            raise ValueError(f"latency_ms and jitter_ms must be >= 0, got {self.latency_ms}, {self.jitter_ms}")

    @property
    def effective_latency_ms(self) -> float:
        """The mean latency, ms: the device's when one is named."""
        return DEVICE_LATENCY_MS[self.device] if self.device else float(self.latency_ms)


def frame_policy(detector: Any) -> str:
    """The frame policy a detector declares (class attribute ``frame_policy``), default "drop"."""
    policy = getattr(detector, "frame_policy", "drop")
    if policy not in FRAME_POLICIES:
        raise ValueError(f"frame_policy must be one of {', '.join(FRAME_POLICIES)}, got {policy!r}")
    return policy


@dataclass(frozen=True)
class Run:
    """One detector job. Times in s, durations in ms.

    capture_t_s: the frame's capture time as the camera claims it (a frozen
    frame: the step it was repeated at). start_t_s / release_t_s: modelled
    start and finish (start + latency); the result is released at the first
    control step at or after release_t_s. latency_ms: this job's modelled
    latency. wall_ms: the host's measured time of detect(), reported only.
    frame, output: what detect() was given and returned. frozen: a repeated
    frame of a camera_frozen fault.
    """

    capture_t_s: float
    start_t_s: float
    release_t_s: float
    latency_ms: float
    wall_ms: float
    frame: Any
    output: Any
    frozen: bool = False


@dataclass(frozen=True)
class StepResult:
    """What happened at the control step ``t_s``.

    runs: detector jobs started (detect() called) this step, usually 0 or 1.
    released: the job whose result the estimator gets now, or None: nothing
    new. detection: its output (a Detection or None), None when nothing new.
    lost: a result fell due but a detector_dropout lost it. dropped: frames
    whose result will never reach the estimator, counted at the step this
    became certain. captured: capture() was called. faults: the camera fault
    kinds active at this step.
    """

    t_s: float
    runs: tuple[Run, ...] = ()
    released: Run | None = None
    lost: bool = False
    dropped: int = 0
    captured: bool = False
    faults: tuple[str, ...] = ()

    @property
    def detection(self):
        return self.released.output if self.released is not None else None

    @property
    def ran(self) -> bool:
        return bool(self.runs)

    @property
    def capture_t_s(self) -> float | None:
        """Capture time of the released result, s."""
        return self.released.capture_t_s if self.released is not None else None

    @property
    def age_s(self) -> float | None:
        """How old the released result's frame is at release, s."""
        return self.t_s - self.released.capture_t_s if self.released is not None else None

    @property
    def wall_ms(self) -> float | None:
        """Measured host time of this step's detect() calls, ms (None: it did not run)."""
        return sum(r.wall_ms for r in self.runs) if self.runs else None


@dataclass
class _Acc:
    runs: list
    released: Run | None = None
    dropped: int = 0


class DetectionPipeline:
    """Latency, frame policy and camera faults between camera and estimator
    (see the module docstring for the schedule).

    spec: the LatencySpec. rng: a numpy Generator (the episode's "sensor"
    stream); used only when spec.jitter_ms > 0. dt_s: the control period, s.
    policy: "drop" or "latest" (``frame_policy(detector)``). faults: FaultSpecs
    of kinds in CAMERA_FAULTS. clock: the host clock that times each
    detect() (s; the episode loop passes its counting clock,
    harness.episode.timing.LoopClock); reported only, never scheduled on.
    Call ``step`` once per control step, in time order. Counters: n_runs,
    n_released, n_dropped, n_lost.
    """

    def __init__(self, spec: LatencySpec, rng: np.random.Generator | None, dt_s: float,
                 policy: str = "drop", faults: Sequence[FaultSpec] = (),
                 clock: Callable[[], float] = time.perf_counter):
        if policy not in FRAME_POLICIES:
            raise ValueError(f"frame_policy must be one of {', '.join(FRAME_POLICIES)}, got {policy!r}")
        if not dt_s > 0:
            raise ValueError(f"dt_s must be > 0, got {dt_s}")
        bad = [f.kind for f in faults if f.kind not in CAMERA_FAULTS]
        if bad:
            raise ValueError(f"not a camera fault: {', '.join(bad)} (camera faults: {', '.join(CAMERA_FAULTS)})")
        if spec.jitter_ms > 0 and rng is None:
            raise ValueError("a latency jitter needs a random generator (the episode's 'sensor' stream)")
        self.spec, self.rng, self.dt_s, self.policy = spec, rng, float(dt_s), policy
        self._clock = clock
        self._mean_ms, self._jitter_ms = spec.effective_latency_ms, float(spec.jitter_ms)
        self._clocks = [FaultClock(f) for f in faults]
        self._job: Run | None = None
        self._queue: tuple[float, Any, bool] | None = None  # (capture t, frame, frozen) for "latest"
        self._last_frame = None  # the camera's last captured frame, for camera_frozen
        self._detect: Callable[[Any], Any] | None = None
        self.n_runs = self.n_released = self.n_dropped = self.n_lost = 0

    def step(self, t_s: float, est_alt_m: float, capture: Callable[[], Any],
             detect: Callable[[Any], Any]) -> StepResult:
        """One control step at time t_s, s. est_alt_m: the estimated height, m
        (for height-triggered faults). capture(): the camera frame at t_s
        (called at most once, only when needed). detect(frame): the detector."""
        t, self._detect = float(t_s), detect
        active = {clock.spec.kind for clock in self._clocks if clock.active(t, est_alt_m)}
        captured: list = []

        def camera_frame():
            if not captured:
                captured.append(capture())
                self._last_frame = captured[0]
            return captured[0]

        if "camera_blackout" in active:
            source, frozen = None, False
        elif "camera_frozen" in active:
            last = self._last_frame
            source, frozen = (None if last is None else (lambda: _restamp(last, t))), True
        else:
            source, frozen = camera_frame, False

        acc = _Acc([])
        self._release_due(t, acc, source is not None)
        if source is not None:
            self._offer(t, source, frozen, acc)
        self._release_due(t, acc, False)  # a result with (near) zero latency is due at once
        if source is camera_frame and not captured and self._frozen_may_start(t):
            camera_frame()  # the image a camera_frozen fault starting next step repeats

        lost = acc.released is not None and "detector_dropout" in active
        released = None if lost else acc.released
        self.n_runs += len(acc.runs)
        self.n_dropped += acc.dropped
        self.n_lost += int(lost)
        self.n_released += int(released is not None)
        return StepResult(t, tuple(acc.runs), released, lost, acc.dropped, bool(captured),
                          tuple(k for k in CAMERA_FAULTS if k in active) if active else ())

    # -- the detector's own timeline --------------------------------------

    def _release_due(self, t: float, acc: _Acc, frame_now: bool) -> None:
        while self._job is not None and self._job.release_t_s <= t + TIME_TOL_S:
            done, self._job = self._job, None
            if acc.released is not None:
                acc.dropped += 1  # overtaken by a newer result due at the same step
            acc.released = done
            if self._queue is not None:
                q_t, q_frame, q_frozen = self._queue
                self._queue = None
                if frame_now and t <= done.release_t_s + TIME_TOL_S:
                    acc.dropped += 1  # a frame captured at the very instant it frees is newer
                else:
                    self._start(q_frame, q_t, done.release_t_s, q_frozen, acc)

    def _offer(self, t: float, source: Callable[[], Any], frozen: bool, acc: _Acc) -> None:
        if self._job is None:
            self._start(source(), t, t, frozen, acc)
        elif self.policy == "drop":
            acc.dropped += 1
        else:
            if self._queue is not None:
                acc.dropped += 1  # replaced by a newer frame
                self._queue = None
            if self._superseded(t):
                acc.dropped += 1  # the next frame arrives before the detector frees: never render this one
            else:
                self._queue = (t, source(), frozen)

    def _start(self, frame, capture_t: float, start: float, frozen: bool, acc: _Acc) -> None:
        lat_ms = self._mean_ms
        if self._jitter_ms > 0:
            lat_ms = max(0.0, float(self.rng.normal(lat_ms, self._jitter_ms)))
        w0 = self._clock()
        out = self._detect(frame)
        wall_ms = (self._clock() - w0) * 1e3
        self._job = Run(capture_t, start, start + lat_ms / 1e3, lat_ms, wall_ms, frame, out, frozen)
        acc.runs.append(self._job)

    def _superseded(self, t: float) -> bool:
        """A frame queued at t will surely be replaced: the next one (t + dt)
        is captured by the time the detector frees, and no blackout can stop it."""
        nxt = t + self.dt_s
        if nxt > self._job.release_t_s + TIME_TOL_S:
            return False
        for c in self._clocks:
            if c.spec.kind == "camera_blackout" and (
                    c.started_s is None
                    or c.started_s - TIME_TOL_S <= nxt < c.started_s + c.spec.duration_s + TIME_TOL_S):
                return False
        return True

    def _frozen_may_start(self, t: float) -> bool:
        """A camera_frozen fault may start at the next step (a height trigger
        not yet fired, or a start time in (t, t + dt])."""
        return any(c.spec.kind == "camera_frozen" and (
            c.started_s is None or t - TIME_TOL_S <= c.started_s <= t + self.dt_s + TIME_TOL_S)
            for c in self._clocks)


def _restamp(frame, t_s: float):
    """A frozen frame: the same image, stamped with the new capture time."""
    if dataclasses.is_dataclass(frame) and any(f.name == "t_s" for f in dataclasses.fields(frame)):
        return dataclasses.replace(frame, t_s=t_s)
    return frame
