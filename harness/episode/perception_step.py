"""The perception step of the loop: camera -> detector -> what reaches the estimator.

Each control step the pipeline (harness.perception.timing: processing
latency, frame policy, camera faults) asks for the camera's frame only when
it will be processed (rendering is the costly part), runs the detector on it
when it is free, and releases the result its latency later, stamped with the
frame's capture time. The harness's own reference detectors (oracle, GPS,
PEM) are shown the truth through a ReferenceView; every other detector gets
the Frame alone. Detection metrics and the detector's CPU and wall time are
kept here for the row.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from harness import plugins
from harness.episode.contract import check_detection, stack_call
from harness.episode.spec import EpisodeSpec
from harness.faults import CAMERA_FAULTS
from harness.seeding import Streams
from harness.types import Detection, Frame, FrameTruth, NavState, RenderedFrame, VehicleState


@dataclass(frozen=True)
class Capture:
    """A captured frame as the harness keeps it: the rendered frame (truth
    included), the navigation estimate at capture, and the capture time the
    camera claims, s (a frozen camera restamps an old frame)."""

    t_s: float
    rendered: RenderedFrame
    nav: NavState
    depth_m: np.ndarray | None = None  # the depth camera's image of the same instant, m (harness.camera.depth)


class Perception:
    """Camera -> detector -> what reaches the estimator, for one episode: the
    processing latency, frame policy and camera faults (harness.perception.
    timing), the reference view for the harness's own reference detectors,
    the detection metrics and the detector's CPU time. ``clock``: the host
    clock of the stage timers (s; the episode's counting LoopClock)."""

    def __init__(self, spec: EpisodeSpec, detector, scene, camera, renderer, streams: Streams, dt_s: float,
                 sensor=None, illumination: float = math.nan, clock: Callable[[], float] = time.perf_counter):
        from harness.perception.metrics import DetectionStats
        from harness.perception.timing import DetectionPipeline, frame_policy

        self.detector, self.scene, self.camera, self.renderer = detector, scene, camera, renderer
        self.sensor = sensor  # the camera's sensor: exposure state across the episode's frames
        self.clock = clock
        self.reference = bool(getattr(detector, "reference", False))
        self.pipeline = DetectionPipeline(spec.latency, streams.rng("latency"), dt_s, frame_policy(detector),
                                          [f for f in spec.faults if f.kind in CAMERA_FAULTS], clock)
        self.stats = DetectionStats()
        self.cpu_s = self.det_wall_s = 0.0
        self.render_s = self.truth_s = self.detect_s = 0.0  # host wall time per stage (StageTimes)
        self.last: Capture | None = None  # the latest capture
        self.illumination = float(illumination)
        # each detector run's (captured frame less its image, detection), where a caller asks (harness pem fit)
        self.frame_log: list | None = None
        self.depth = depth_camera_of(spec, scene, camera, streams)

    def capture(self, state: VehicleState, nav: NavState) -> Capture:
        """The camera's frame of ``state`` (rendered, or its truth alone for a detector that needs no image),
        with the depth camera's image where the episode flies one."""
        w0 = self.clock()
        if self.renderer is not None:
            rendered = self.renderer.render(self.scene, state, self.sensor)
            self.render_s += self.clock() - w0
        else:
            rendered = RenderedFrame(state.t_s, None, state, self.camera, self.scene.truth(self.camera, state))
            self.truth_s += self.clock() - w0
        depth = None
        if self.depth is not None:
            from harness.camera.depth import sensed_depth_m, true_depth_m

            cam, rng = self.depth
            depth = sensed_depth_m(true_depth_m(self.scene, cam, state), rng)
        self.last = Capture(state.t_s, rendered, nav, depth)
        return self.last

    def display(self, state: VehicleState, nav: NavState) -> Capture:
        """A frame of ``state`` for a recording only (a video's frame the pipeline did not take): drawn
        through a copy of the camera's sensor, so its exposure control and noise stream, and the
        episode's latest capture, stay as if it had not been drawn."""
        if self.renderer is None:
            rendered = RenderedFrame(state.t_s, None, state, self.camera, self.scene.truth(self.camera, state))
        else:
            rendered = self.renderer.render(self.scene, state, copy.deepcopy(self.sensor))
        return Capture(state.t_s, rendered, nav)

    def truth_now(self, state: VehicleState) -> FrameTruth:
        """The ground truth at ``state``: the frame captured from it this step,
        if any (no second projection), else computed."""
        last = self.last
        if last is not None and last.rendered.state is state:
            return last.rendered.truth
        w0 = self.clock()
        truth = self.scene.truth(self.camera, state)
        self.truth_s += self.clock() - w0
        return truth

    def _detect(self, cap: Capture):
        frame = Frame(cap.t_s, cap.rendered.image, self.camera, cap.depth_m)
        w0, c0 = self.clock(), time.process_time()
        if self.reference:
            # on a moving carrier the GPS baseline's surveyed pad is where the carrier says it is at the frame
            # (its own exact broadcast, as in cooperative landings); on the ground, where it was laid
            corners = (self.scene.pad_corners_ned_m if self.scene.carrier is None
                       else self.scene.pad_at(cap.rendered.state.t_s)[1])
            view = plugins.ReferenceView(cap.rendered.truth, cap.nav, cap.rendered.state, corners,
                                         self.illumination)
            det = stack_call("detector", self.detector.detect, frame, view)
        else:
            det = stack_call("detector", self.detector.detect, frame)
        self.cpu_s += time.process_time() - c0
        self.detect_s += self.clock() - w0
        return check_detection(det, self.detector.detect)

    def step(self, t_s: float, nav: NavState, capture):
        """The StepResult of this control step (harness.perception.timing)."""
        res = self.pipeline.step(t_s, nav.alt_m, capture, self._detect)
        for run in res.runs:
            self.stats.add(run.frame.rendered.truth, run.output, run.wall_ms)
            self.det_wall_s += run.wall_ms / 1e3
            if self.frame_log is not None:
                self.frame_log.append((dataclasses.replace(run.frame.rendered, image=None), run.output))
        return res


def depth_camera_of(spec: EpisodeSpec, scene, camera, streams: Streams):
    """(DepthCamera, its noise stream) where the episode flies one (``depth_camera``), else None; on a moving
    carrier it is not modelled (bad input)."""
    if not spec.depth_camera:
        return None
    from harness.errors import HarnessError

    if scene.carrier is not None:
        raise HarnessError("depth_camera: a depth image beside a moving carrier is not modelled")
    from harness.camera.depth import depth_camera_for

    return depth_camera_for(camera), streams.rng("depth")


def stamped(det: Detection | None, capture_t_s: float | None) -> Detection | None:
    """The detection as the estimator gets it: stamped with its frame's capture time, s."""
    if det is None:
        return None
    if type(det) is Detection:  # what dataclasses.replace gives, without its introspection
        return Detection(det.corners_px, det.bbox_xyxy, det.score, capture_t_s, det.zone_clear)
    return dataclasses.replace(det, capture_t_s=capture_t_s)
