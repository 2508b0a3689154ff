"""The closed loop: one landing episode from an EpisodeSpec to a result row.

Loop: JSBSim vehicle + PX4-like autopilot at physics_hz (240 Hz); camera ->
detector -> estimator -> controller at control_hz (20 Hz). Each control step:
the camera renders the vehicle's true pose; the detector is given the frame
(image, capture time, camera) when it is free (processing latency, frame
policy and camera faults: harness.perception.timing); the estimator gets the
detection released to it now (stamped with its capture time) and the
navigation estimate (harness.dynamics.navigation), never the truth; the
controller issues a Setpoint; the flight advances one control period, its
autopilot closing its velocity loop on the estimated velocity.

Detectors that need no image (GPS, oracle: the harness's reference detectors,
shown the truth through a ReferenceView) skip rendering, which is why oracle
campaigns run some hundred times faster than real time.

Ends (harness.types.Outcome): the flight's own end rules
(harness.dynamics.flight.flight_end: landed, crashed, flew away, timed out),
with a landing refined into LANDED_ON_PAD or LANDED_OFF_PAD by where the CG
came to rest, plus TARGET_LOST (no accepted detection for ``LOST_TIMEOUT_S``
in flight) and STACK_ERROR (the stack under test raised). The verdict
(harness.verdict) judges the result into the row's ``success`` column.
Landing error is the horizontal distance of the vehicle's CG at rest from the
pad centre (the world origin unless the site offsets its pad), m; heading
error is the yaw relative to the pad, folded by 90 degrees like theta.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import os
import time
import traceback
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from harness import plugins
from harness.camera.sensor import Sensor
from harness.episode.result import EpisodeRow, provenance_columns, spec_columns
from harness.episode.spec import EpisodeSpec, camera_spec
from harness.episode.telemetry import TelemetryRecorder
from harness.external.session import EXTERNAL_COLUMNS, HARNESS_SIDE
from harness.external.session import StackFault as ExternalFault
from harness.faults import CAMERA_FAULTS
from harness.guidance.states import fold_quarter
from harness.seeding import Streams, episode_seed
from harness.types import (
    CameraModel,
    Detection,
    Estimate,
    FlightPhase,
    Frame,
    FrameTruth,
    ImageStates,
    NavState,
    Outcome,
    RenderedFrame,
    Setpoint,
    VehicleState,
)
from harness.verdict import judge, landed_outcome, pad_margin_m

LOST_TIMEOUT_S = 10.0
SETTLE_S = 1.0  # simulated after the land detector fires, to see the vehicle at rest


@dataclass
class EpisodeOutput:
    """row: the result row (harness.episode.result.EpisodeRow, as its dict). telemetry: one row per
    control step, truth and estimates side by side. frames: (RGB image,
    detection, truth, estimate, time s) of each step when recording was asked
    for, else empty; scene and camera: the built scene and the camera model
    then (for the MCAP's 3D and calibration), else None. files: name -> bytes
    an episode keeps beside its row (an external stack's output and tlog). stages: the
    host's wall time per stage of the loop (StageTimes): machine-dependent,
    so kept out of the row, which must be the same on every machine."""

    row: dict
    telemetry: pd.DataFrame
    frames: list = field(default_factory=list)
    stages: StageTimes | None = None
    scene: object = None
    camera: CameraModel | None = None
    files: dict = field(default_factory=dict)


#: The stages of one control step, in loop order, as StageTimes reports them.
#: render: the camera image with its truth (Renderer.render); truth: the
#: analytic ground truth of an image-free step (Scene.truth); detect: the
#: detector's detect() (its preprocessing included; ``harness bench episode``
#: splits that off); estimate, control: the estimator's update() and the
#: controller's step(); telemetry: the step's telemetry record; physics: the
#: flight's control period (JSBSim, autopilot); nav: the navigation's share of
#: it (EKF2 and its sensors: ``host_s`` of harness.dynamics.ekf2; 0 for the
#: error-process levels, whose few operations stay in physics); other: the
#: rest of the loop (latency and frame-policy bookkeeping, contract checks,
#: end rules).
STAGES = ("render", "truth", "detect", "estimate", "control", "telemetry", "physics", "nav", "other")


@dataclass
class StageTimes:
    """Host wall time per stage of one episode's loop, s (STAGES), with the
    set-up before it and the scoring after it.

    Why always on: each control step reads ``time.perf_counter`` at most 11
    times (some 0.1 us each; ``harness bench episode`` measures it and reports
    the share, well under 1 % of an oracle step), so there is no switch to
    forget and no second code path to keep equal. Never in the row: rows are
    machine-independent, these are not."""

    steps: int = 0
    setup_s: float = 0.0
    loop_s: float = 0.0
    finish_s: float = 0.0
    stage_s: dict = field(default_factory=lambda: dict.fromkeys(STAGES, 0.0))
    clock_reads: int = 0

    def per_step_ms(self) -> dict:
        """Mean wall time per control step of each stage, ms."""
        n = max(self.steps, 1)
        return {k: 1e3 * v / n for k, v in self.stage_s.items()}


def episode_scene(spec: EpisodeSpec, streams: Streams | None = None):
    """(SiteSpec, Scene) of an episode: the site as it always is (textures and
    clutter from the site's own fixed stream, as its detector saw it when
    fine-tuned) with the episode's conditions (illumination, pad scale, an
    occluder placed from the episode's "occluder" stream)."""
    from harness.camera.scene import build_scene
    from harness.camera.site import load_site
    from harness.episode.spec import platform_spec

    streams = streams or Streams(episode_seed(spec.root_seed, spec.index))
    site = load_site(spec.site)
    platform = platform_spec(spec, site)
    scene = build_scene(site, illumination=spec.illumination, occlusion=spec.occlusion,
                        pad_scale=spec.pad_scale, rng=None, episode_rng=streams.rng("occluder"),
                        platform=platform, platform_rng=streams.rng("platform") if platform.moving else None,
                        duration_s=spec.timeout_s + SETTLE_S,
                        obstacle=spec.obstacle if spec.obstacle.kind != "none" else None)
    return site, scene


class StackFault(Exception):
    """The detector, estimator or controller under test raised, or broke its
    contract (a detector returning something that is not a Detection, say):
    a failure of that stack, recorded as STACK_ERROR with the traceback."""

    def __init__(self, role: str, message: str, tb: str):
        super().__init__(f"{role} raised {message}")
        self.role, self.traceback = role, tb


def _stack_call(role: str, fn, *args, **kwargs):
    """fn(*args) of the stack under test; whatever it raises is the stack's fault, except where ``fn`` is
    the harness's own side of an external stack (its autopilot and endpoint), whose exceptions are the
    harness's: only what the stack's process did (an ExternalFault) is the stack's there."""
    try:
        return fn(*args, **kwargs)
    except ExternalFault as e:  # an external stack's failure: what its process printed, not our traceback
        fault = StackFault("stack", str(e), e.tail or None)
        fault.args = (f"external stack: {e}",)
        raise fault from e
    except Exception as e:
        if isinstance(getattr(fn, "__self__", None), HARNESS_SIDE):
            raise  # the harness's own code in an external stack's place: its fault, a harness error
        raise StackFault(role, f"{type(e).__name__}: {e}", traceback.format_exc()) from e


def pad_surfaces(scene) -> tuple:
    """The solid surfaces of a scene for the flight: the pad's top (a mat's
    2 cm or a box's height) and the flat tops of its solid obstacles (a car,
    a wall, a box: harness.dynamics.obstacles). Chosen here: the site's
    distractors and clutter (drums, boxes) are pictures, not solids; a
    vehicle over one descends through it (an obstacle is what is solid)."""
    from harness.dynamics.flight import Surface

    top = scene.pad_corners_ned_m
    tops = tuple(Surface(o.top.outline_ne_m(), float(o.top.top_m), o.name) for o in scene.obstacles if o.top)
    return (Surface(np.asarray(top[:, :2], float), float(-top[0, 2])),) + tops


def site_priors(site, scene, platform=None) -> plugins.Priors:
    """The priors a site declares (harness.plugins.PRIOR_NAMES), as flown: the
    pad's size with the episode's pad_scale applied, the carrier in effect
    (``platform``, a PlatformSpec; None: the site's own)."""
    platform = platform if platform is not None else site.platform
    known = {"pad_size_m": tuple(float(v) for v in scene.pad_size_m), "pad_kind": site.pad.kind,
             "pad_height_m": float(site.pad.top_m), "carrier_kind": platform.kind,
             "carrier_surface_height_m": float(platform.surface_m),
             "carrier_max_speed_mps": float(platform.speed_bound_mps)}
    return plugins.Priors(site.name, {k: known[k] for k in site.priors})


#: What each role's result must be built with, named in its contract error.
_CONTRACT_HINTS = {
    "detector": "return None or a Detection: Detection.from_box((x0, y0, x1, y1), score) for a plain box, "
                "Detection(corners_px, bbox_xyxy, score) for corners (harness.types)",
    "estimator": "return an Estimate (harness.types)",
    "controller": "return a Setpoint (harness.types)",
}


def _where(method) -> tuple[str, str]:
    """(``file:line``, the traceback line) of a plug-in's bound method: its own
    source, not the harness's check that found the fault."""
    import inspect

    fn = getattr(method, "__func__", method)
    try:
        path = inspect.getsourcefile(fn) or "?"
        line = inspect.getsourcelines(fn)[1]
    except (OSError, TypeError):
        return "?", ""
    name = getattr(fn, "__qualname__", getattr(fn, "__name__", "?"))
    return f"{os.path.basename(path)}:{line}, {name}", f'  File "{path}", line {line}, in {name}\n'


def _contract_error(role: str, what: str, method=None) -> StackFault:
    """The stack's fault of a result that breaks its contract, named at the
    plug-in's method that returned it (``method``) with what to return instead."""
    where, frame = _where(method) if method is not None else ("", "")
    at = f" ({where})" if where else ""
    return StackFault(role, f"a contract error: {what}{at}; {_CONTRACT_HINTS[role]}",
                      f"Traceback: the {role}'s result, as its method returned it\n{frame}"
                      f"{role} contract: {what}\n")


def _finite(a, shape: tuple[int, ...]) -> bool:
    if type(a) is np.ndarray and a.dtype == np.float64:  # the usual case: no conversion to try
        x = a
    else:
        try:
            x = np.asarray(a, dtype=float)
        except (TypeError, ValueError):
            return False
    # a few values (corners, a box, a velocity) at 20 Hz: plain floats are several times faster than a ufunc
    return x.shape == shape and all(map(math.isfinite, x.ravel().tolist()))


def _check_detection(det, method=None):
    """A detector's result: None, or a Detection with finite (4, 2) corners and a 4-value box."""
    if det is None:
        return None
    if not isinstance(det, Detection):
        raise _contract_error("detector", f"it returned {type(det).__name__}, not a Detection or None", method)
    if not (_finite(det.corners_px, (4, 2)) and _finite(det.bbox_xyxy, (4,))):
        raise _contract_error("detector", "its Detection needs finite corners_px (4, 2) and bbox_xyxy (4,)", method)
    return det


def _check_estimate(est, method=None):
    if not isinstance(est, Estimate):
        raise _contract_error("estimator", f"it returned {type(est).__name__}, not an Estimate", method)
    if est.states is not None and not isinstance(est.states, ImageStates):
        raise _contract_error("estimator", f"Estimate.states is {type(est.states).__name__}, not ImageStates or None",
                              method)
    return est


def _check_setpoint(sp, method=None):
    if not isinstance(sp, Setpoint):
        raise _contract_error("controller", f"it returned {type(sp).__name__}, not a Setpoint", method)
    if not (_finite(sp.vel_ned_mps, (3,)) and math.isfinite(float(sp.yaw_rate_rps))):
        raise _contract_error("controller", "its Setpoint needs a finite vel_ned_mps (3,) and yaw_rate_rps", method)
    return sp


@dataclass(frozen=True)
class _Capture:
    """A captured frame as the harness keeps it: the rendered frame (truth
    included), the navigation estimate at capture, and the capture time the
    camera claims (a frozen camera restamps an old frame)."""

    t_s: float
    rendered: RenderedFrame
    nav: NavState
    depth_m: np.ndarray | None = None  # the depth camera's image of the same instant (harness.camera.depth)


class _Perception:
    """Camera -> detector -> what reaches the estimator, for one episode: the
    processing latency, frame policy and camera faults (harness.perception.
    timing), the reference view for the harness's own reference detectors,
    the detection metrics and the detector's CPU time."""

    def __init__(self, spec: EpisodeSpec, detector, scene, camera, renderer, streams: Streams, dt_s: float,
                 sensor=None, illumination: float = math.nan):
        from harness.perception.metrics import DetectionStats
        from harness.perception.timing import DetectionPipeline, frame_policy

        self.detector, self.scene, self.camera, self.renderer = detector, scene, camera, renderer
        self.sensor = sensor  # the camera's sensor: exposure state across the episode's frames
        self.reference = bool(getattr(detector, "reference", False))
        self.pipeline = DetectionPipeline(spec.latency, streams.rng("latency"), dt_s, frame_policy(detector),
                                          [f for f in spec.faults if f.kind in CAMERA_FAULTS])
        self.stats = DetectionStats()
        self.cpu_s = self.det_wall_s = 0.0
        self.render_s = self.truth_s = self.detect_s = 0.0  # host wall time per stage (StageTimes)
        self.last: _Capture | None = None  # the latest capture
        self.illumination = float(illumination)
        # each detector run's (captured frame less its image, detection), where a caller asks (harness pem fit)
        self.frame_log: list | None = None
        self.depth = _depth_camera(spec, scene, camera, streams)

    def capture(self, state: VehicleState, nav: NavState) -> _Capture:
        w0 = time.perf_counter()
        if self.renderer is not None:
            rendered = self.renderer.render(self.scene, state, self.sensor)
            self.render_s += time.perf_counter() - w0
        else:
            rendered = RenderedFrame(state.t_s, None, state, self.camera, self.scene.truth(self.camera, state))
            self.truth_s += time.perf_counter() - w0
        depth = None
        if self.depth is not None:
            from harness.camera.depth import sensed_depth_m, true_depth_m

            cam, rng = self.depth
            depth = sensed_depth_m(true_depth_m(self.scene, cam, state), rng)
        self.last = _Capture(state.t_s, rendered, nav, depth)
        return self.last

    def display(self, state: VehicleState, nav: NavState) -> _Capture:
        """A frame of ``state`` for a recording only (a video's frame the pipeline did not take): drawn
        through a copy of the camera's sensor, so its exposure control and noise stream, and the
        episode's latest capture, stay as if it had not been drawn."""
        if self.renderer is None:
            rendered = RenderedFrame(state.t_s, None, state, self.camera, self.scene.truth(self.camera, state))
        else:
            rendered = self.renderer.render(self.scene, state, copy.deepcopy(self.sensor))
        return _Capture(state.t_s, rendered, nav)

    def truth_now(self, state: VehicleState) -> FrameTruth:
        """The ground truth at ``state``: the frame captured from it this step,
        if any (no second projection), else computed."""
        last = self.last
        if last is not None and last.rendered.state is state:
            return last.rendered.truth
        w0 = time.perf_counter()
        truth = self.scene.truth(self.camera, state)
        self.truth_s += time.perf_counter() - w0
        return truth

    def _detect(self, cap: _Capture):
        frame = Frame(cap.t_s, cap.rendered.image, self.camera, cap.depth_m)
        w0, c0 = time.perf_counter(), time.process_time()
        if self.reference:
            # on a moving carrier the GPS baseline's surveyed pad is where the carrier says it is at the frame
            # (its own exact broadcast, as in cooperative landings); on the ground, where it was laid
            corners = (self.scene.pad_corners_ned_m if self.scene.carrier is None
                       else self.scene.pad_at(cap.rendered.state.t_s)[1])
            view = plugins.ReferenceView(cap.rendered.truth, cap.nav, cap.rendered.state, corners,
                                         self.illumination)
            det = _stack_call("detector", self.detector.detect, frame, view)
        else:
            det = _stack_call("detector", self.detector.detect, frame)
        self.cpu_s += time.process_time() - c0
        self.detect_s += time.perf_counter() - w0
        return _check_detection(det, self.detector.detect)

    def step(self, t_s: float, nav: NavState, capture):
        """The StepResult of this control step (harness.perception.timing)."""
        res = self.pipeline.step(t_s, nav.alt_m, capture, self._detect)
        for run in res.runs:
            self.stats.add(run.frame.rendered.truth, run.output, run.wall_ms)
            self.det_wall_s += run.wall_ms / 1e3
            if self.frame_log is not None:
                self.frame_log.append((dataclasses.replace(run.frame.rendered, image=None), run.output))
        return res


@dataclass
class _Built:
    """One episode, built and not yet flown: the site and its scene, the stack
    under test, the camera (renderer, sensor spec, model), the flight, the
    perception pipeline, the telemetry recorder and the stack's context."""

    spec: EpisodeSpec
    site: object
    scene: object
    illumination: float
    detector: object
    estimator: object
    controller: object
    cam_spec: object
    flight: object
    perception: _Perception
    telemetry: TelemetryRecorder
    ctx: plugins.EpisodeContext
    platform: object = None  # the pad's carrier in effect (PlatformSpec)
    external: object = None  # an external stack's session (harness.external.session.ExternalStack)

    def close(self) -> None:
        """Close the flight and an external stack's process and sockets."""
        try:
            if self.external is not None:
                self.external.close()
        finally:
            self.flight.close()


def build_episode(spec: EpisodeSpec, record_frames: bool = False) -> _Built:
    """Everything one episode needs, from its spec alone (its streams from
    (root_seed, index)): build the stack and run its preflight (a missing
    checkpoint is bad input, not a landing failure), the renderer only where
    the detector needs images or frames are recorded, and the flight at its
    start pose. The caller owns ``flight`` and must close it."""
    from harness.camera.renderer import default_camera, get_renderer
    from harness.dynamics.flight import Flight
    from harness.dynamics.navigation import make_navigation
    from harness.episode.spec import platform_spec

    streams = Streams(episode_seed(spec.root_seed, spec.index))
    site, scene = episode_scene(spec, streams)
    platform = platform_spec(spec, site)
    illumination = spec.illumination if spec.illumination is not None else site.illumination
    stack = [plugins.build(role, getattr(spec, role), getattr(spec, f"{role}_options"),
                           source=f"episode {spec.root_seed}-{spec.index:05d}", path=role)
             for role in ("detector", "estimator", "controller")]
    for obj in stack:
        plugins.preflight(obj, site.name or spec.site)
    external = _external_stack(spec, stack)
    detector = stack[0]
    renderer = get_renderer(backend=spec.gl) if (detector.needs_image or record_frames) else None
    cam_spec = camera_spec(spec, site)
    camera = renderer.camera_for(cam_spec) if renderer is not None else default_camera()
    if renderer is None and cam_spec.distorted:  # the image-free path's truth follows the same lens
        camera = dataclasses.replace(camera, dist_k=(cam_spec.distortion_k1, cam_spec.distortion_k2))
    dt = 1.0 / spec.control_hz
    st = spec.start
    carrier = scene.carrier
    flight = Flight(
        aircraft=spec.aircraft, physics_hz=spec.physics_hz, control_hz=spec.control_hz,
        init_pos_ned_m=np.array([st.north_m, st.east_m, -st.alt_m]),
        init_yaw_rad=math.radians(st.yaw_deg),
        # on a moving carrier the vehicle starts moving with it: its approach brought it there
        init_vel_ned_mps=np.zeros(3) if carrier is None else np.array([*carrier.pose0.vel_ned_mps[:2], 0.0]),
        wind=spec.wind, streams=streams,
        navigation=make_navigation(spec.nav, streams, faults=spec.faults),
        surfaces=pad_surfaces(scene) if carrier is None else (), carrier=carrier, obstacles=scene.obstacles,
    )
    _check_start(flight, st)
    if external is not None:
        external.bind(flight, bool(flight.navigation is not None and getattr(spec.nav, "rangefinder", False)),
                      lambda t: scene.pad_at(t)[0], spec.depth_camera)
    try:
        perception = _Perception(spec, detector, scene, camera, renderer, streams, dt,
                                 Sensor(cam_spec, streams.rng("camera")), illumination)
        telemetry = TelemetryRecorder(math.ceil((spec.timeout_s + SETTLE_S) * spec.control_hz) + 2)
        ctx = plugins.EpisodeContext(
            camera=camera, control_dt_s=dt, streams=plugins.RoleStreams(streams), priors=site_priors(site, scene, platform),
            site_name=site.name or spec.site, cg_height_m=flight.cg_height_on_ground_m,
        )
    except BaseException:
        flight.close()
        raise
    return _Built(spec, site, scene, illumination, *stack, cam_spec, flight, perception, telemetry, ctx, platform,
                  external)


def _check_start(flight, st) -> None:
    """Bad input, before anything flies: a start pose whose airframe touches
    or lies inside an obstacle (the flight is closed)."""
    if flight.obstacles is None:
        return
    from harness.dynamics.obstacles import start_problem

    problem = start_problem(flight.obstacles, (st.north_m, st.east_m, -st.alt_m), math.radians(st.yaw_deg))
    if problem:
        flight.close()
        from harness.errors import HarnessError

        raise HarnessError(problem)


def _external_stack(spec: EpisodeSpec, stack: list):
    """The session of an external stack (all three roles "external"), its
    faces put in the estimator's and controller's places; None for a stack
    of plug-ins. "external" in some roles only is bad input."""
    names = (spec.detector, spec.estimator, spec.controller)
    if "external" not in names:
        return None
    if set(names) != {"external"}:
        from harness.errors import HarnessError

        raise HarnessError("an external stack is the whole stack: name it with campaign.stack, not as one role")
    session = stack[0]
    stack[1], stack[2] = session.estimator_role, session.controller_role
    return session


@dataclass
class _Flown:
    """What the loop left: the end (outcome None: landed, on or off the pad
    decided by the score), its reason, the stack's traceback on a
    STACK_ERROR, the final truth state, the first skid contact, the recorded
    frames, when the loop began (perf_counter, s; None if the stack's reset
    raised) and the host wall time of the loop's own stages, s."""

    outcome: Outcome | None
    reason: str
    stack_tb: str | None
    final: VehicleState
    touchdown: object
    frames: list
    loop0: float | None
    stage_s: dict
    obstacles: dict = field(default_factory=dict)  # the flight's obstacle figures (``_obstacle_figures``)


class _EndRules:
    """The episode's end rules, checked after every control step: the
    flight's own (landed and crashed after SETTLE_S more, to see the vehicle
    at rest; flew away; timed out) and TARGET_LOST."""

    def __init__(self, timeout_s: float):
        from harness.dynamics.flight import FlightEnd, flight_end

        self.timeout_s, self.settle_until, self.last_seen_t = timeout_s, None, 0.0
        self._flight_end, self._at_rest = flight_end, (FlightEnd.LANDED, FlightEnd.CRASHED)
        self._landed = FlightEnd.LANDED

    def check(self, flight, t: float, est: Estimate, sp: Setpoint) -> tuple[Outcome | None, str] | None:
        """(outcome, reason) once the episode ends, outcome None for a landing; None while it goes on."""
        if est.accepted:
            self.last_seen_t = t
        contact = flight.obstacle_contact
        if contact is not None:  # at once: the touch is the end, nothing after it is the stack's landing
            return Outcome.CRASHED_OBSTACLE, flight.status.reason
        if sp.abort and flight.phase is FlightPhase.FLYING:
            return Outcome.ABORTED, f"the stack aborted the landing {flight.nav_state.alt_m:.1f} m up"
        end = self._flight_end(flight, self.timeout_s)
        if end is not None and end[0] in self._at_rest:
            if self.settle_until is None:  # simulate on a little, to see the vehicle at rest
                self.settle_until = t + SETTLE_S
            elif t >= self.settle_until:
                return (None if end[0] is self._landed else Outcome.CRASHED), end[1]
        elif end is not None:
            return Outcome(end[0].value), end[1]
        elif t - self.last_seen_t > LOST_TIMEOUT_S and not sp.land:  # a committed landing needs no target
            return Outcome.TARGET_LOST, f"no accepted detection for {LOST_TIMEOUT_S:.0f} s"
        return None


def _depth_camera(spec: EpisodeSpec, scene, camera, streams: Streams):
    """(DepthCamera, its noise stream) where the episode flies one (``depth_camera``), else None; on a moving
    carrier it is not modelled (bad input)."""
    if not spec.depth_camera:
        return None
    from harness.errors import HarnessError

    if scene.carrier is not None:
        raise HarnessError("depth_camera: a depth image beside a moving carrier is not modelled")
    from harness.camera.depth import depth_camera_for

    return depth_camera_for(camera), streams.rng("depth")


def _stamped(det: Detection | None, capture_t_s: float | None) -> Detection | None:
    """The detection as the estimator gets it: stamped with its frame's capture time."""
    if det is None:
        return None
    if type(det) is Detection:  # what dataclasses.replace gives, without its introspection
        return Detection(det.corners_px, det.bbox_xyxy, det.score, capture_t_s, det.zone_clear)
    return dataclasses.replace(det, capture_t_s=capture_t_s)


def step_episode(ep: _Built, state: VehicleState, record_frames: bool, stage_s: dict,
                 frames: list) -> tuple[Estimate, Setpoint]:
    """One control step at ``state``: camera and detector (through the
    perception pipeline), estimator, controller, the step's telemetry, and its
    frame when recording; adds the host wall time of the estimate, control
    and telemetry stages to ``stage_s``. Returns the estimate and the setpoint."""
    clock = time.perf_counter
    flight, perception = ep.flight, ep.perception
    t = state.t_s
    nav = flight.nav_state
    captured: list[_Capture] = []

    def capture() -> _Capture:
        if not captured:
            captured.append(perception.capture(state, nav))
        return captured[0]

    res = perception.step(t, nav, capture)
    # a recorded episode flies as an unrecorded one: a step whose frame the pipeline did not take (a busy
    # detector's dropped frame) is drawn for the video only, its camera state untouched
    shown = (captured[0] if captured else perception.display(state, nav)) if record_frames else None
    if ep.external is not None:
        ep.external.release(res)
    det = _stamped(res.detection, res.capture_t_s)
    c0 = clock()
    est = _check_estimate(_stack_call("estimator", ep.estimator.update, t, det, nav), ep.estimator.update)
    c1 = clock()
    sp = _check_setpoint(_stack_call("controller", ep.controller.step, t, est, nav), ep.controller.step)
    c2 = clock()
    truth = perception.truth_now(state)
    c3 = clock()
    ep.telemetry.append(state, nav, truth, det, est, sp, res, flight.ground_below_m,
                        getattr(flight.navigation, "status", None))
    c4 = clock()
    stage_s["estimate"] += c1 - c0
    stage_s["control"] += c2 - c1
    stage_s["telemetry"] += c4 - c3
    if shown is not None and shown.rendered.image is not None:
        frames.append((shown.rendered.image, det, truth, est, t))
    return est, sp


def fly_episode(ep: _Built, record_frames: bool, stages: StageTimes, wall0: float) -> _Flown:
    """Reset the stack and step the loop until an end rule fires; an
    exception of the stack under test ends it as STACK_ERROR. ``wall0``: when
    the episode began (perf_counter, s), for the set-up time."""
    clock = time.perf_counter
    flight = ep.flight
    stage_s = {"estimate": 0.0, "control": 0.0, "telemetry": 0.0, "physics": 0.0}
    frames: list = []
    outcome, reason, stack_tb, loop0 = None, "", None, None
    try:
        for role in ("detector", "estimator", "controller"):
            _stack_call(role, getattr(ep, role).reset, ep.ctx)
        loop0 = clock()
        stages.setup_s = loop0 - wall0
        ends = _EndRules(ep.spec.timeout_s)
        state = flight.state
        while True:
            est, sp = step_episode(ep, state, record_frames, stage_s, frames)
            end = ends.check(flight, state.t_s, est, sp)
            if end is not None:
                outcome, reason = end
                break
            c0 = clock()
            state = flight.step(sp)
            stage_s["physics"] += clock() - c0
    except StackFault as fault:
        outcome, reason, stack_tb = Outcome.STACK_ERROR, str(fault), fault.traceback or None
    return _Flown(outcome, reason, stack_tb, flight.state, flight.status.touchdown, frames, loop0, stage_s,
                  _obstacle_figures(flight))


def _obstacle_figures(flight) -> dict:
    """What the flight measured of its obstacles: the smallest clearance of
    the airframe over the flight and at the first skid contact (m), the
    nearest obstacle, the one it hit, and the obstacle whose top it rests on
    ("" for none); empty without obstacles."""
    if flight.obstacles is None:
        return {}
    pos = flight.vehicle.pos_ned_m()
    below = flight.surface_below(pos[0], pos[1])
    contact = flight.obstacle_contact
    least = flight.obstacle_clearance_m
    return {"obstacle_clearance_m": least if math.isfinite(least) else None,
            "touchdown_clearance_m": flight.touchdown_clearance_m,
            "obstacle_nearest": flight.obstacle_nearest,
            "obstacle_hit": contact.name if contact else flight.tipped_on,
            "rest_on": below.obstacle if below is not None else ""}


def run_episode(spec: EpisodeSpec, *, record_frames: bool = False) -> EpisodeOutput:
    """Fly one episode and judge it: build, fly (step after step), score.

    The stack is given what a vehicle would have: frames (after the
    detector's latency), the navigation estimate, the site's priors. An
    exception inside the stack under test ends the episode as STACK_ERROR (a
    failure, with its traceback in the row); an exception of the harness
    itself propagates (the campaign stores it as HARNESS_ERROR).
    """
    wall0 = time.perf_counter()
    ep = build_episode(spec, record_frames)
    stages = StageTimes()
    try:
        flown = fly_episode(ep, record_frames, stages, wall0)
    finally:
        ep.close()
    return score_episode(ep, flown, stages, wall0)


def score_episode(ep: _Built, flown: _Flown, stages: StageTimes, wall0: float) -> EpisodeOutput:
    """The row of a flown episode (its spec, outcome and verdict, landing,
    detection and estimate metrics, provenance), its telemetry and frames,
    and the stage times of its loop."""
    finish0 = time.perf_counter()
    steps = ep.telemetry.n
    if steps:
        stages.loop_s = finish0 - flown.loop0
    telemetry = ep.telemetry.frame()
    spec, perception = ep.spec, ep.perception
    row = EpisodeRow(
        **spec_columns(spec, ep.illumination, ep.cam_spec, ep.platform),
        **_score(spec, ep.scene, flown.outcome, flown.reason, flown.final, flown.touchdown, flown.obstacles),
        **(ep.external.columns() if ep.external is not None else dict.fromkeys(EXTERNAL_COLUMNS)),
        **_perception_columns(ep, telemetry), **navigation_error(telemetry),
        sim_time_s=float(flown.final.t_s), wall_time_s=time.perf_counter() - wall0,
        **provenance_columns(spec, flown.stack_tb),
    ).as_dict()
    known = {"render": perception.render_s, "truth": perception.truth_s, "detect": perception.detect_s,
             **flown.stage_s}
    nav_s = float(getattr(ep.flight.navigation, "host_s", 0.0))  # timed inside the physics stage: split off
    known["nav"] = nav_s
    known["physics"] = max(0.0, known["physics"] - nav_s)
    known["other"] = max(0.0, stages.loop_s - sum(known.values()))
    stages.stage_s.update(known)
    stages.steps = steps
    # at most 11 clock reads a step: the loop's 7, two around the capture (or truth_now) and two around detect();
    # an EKF2 navigation reads two around each physics step's IMU and two around its control-rate sensors
    stages.clock_reads = 11 * steps + int(getattr(ep.flight.navigation, "clock_reads", 0))
    stages.finish_s = time.perf_counter() - finish0
    recorded = bool(flown.frames)
    return EpisodeOutput(row, telemetry, flown.frames, stages, ep.scene if recorded else None,
                         ep.ctx.camera if recorded else None, dict(ep.external.files) if ep.external else {})


#: The columns of what a stack detected and estimated, which the harness cannot see inside an external stack's
#: process (None there), and its CPU share, which is the harness's own process's time.
_UNSEEN_IN_A_PROCESS = ("detection_accuracy", "detection_accuracy_paper", "false_detections", "est_age_p95_s",
                        "est_age_max_s", "est_error_p95_px", "cpu_percent")


def _perception_columns(ep: _Built, telemetry: pd.DataFrame) -> dict:
    """The row's detection, estimate and timing columns."""
    perception = ep.perception
    stats, pipe = perception.stats, perception.pipeline
    out = dict(
        detection_accuracy=stats.accuracy, detection_accuracy_paper=stats.paper_accuracy,
        false_detections=int(stats.false_detections), frames=int(stats.frames),
        frames_visible=int(stats.frames_visible), frames_dropped=int(pipe.n_dropped),
        detections_lost=int(pipe.n_lost), **_estimate_quality(telemetry), mean_frame_ms=stats.mean_ms,
        cpu_percent=100.0 * perception.cpu_s / perception.det_wall_s if perception.det_wall_s > 0 else None)
    if ep.external is not None:
        out.update(dict.fromkeys(_UNSEEN_IN_A_PROCESS))
    return out


def navigation_error(tel: pd.DataFrame) -> dict:
    """The navigation's error over the episode (estimate minus truth, every
    control step): rms of the horizontal position error's length, m, of the
    velocity error's length, m/s, of the height error above what lies below,
    m, and of the heading error, deg. Exactly 0 under an ideal navigation."""
    keys = ("nav_pos_err_rms_m", "nav_vel_err_rms_mps", "nav_alt_err_rms_m", "nav_heading_err_rms_deg")
    if tel.empty:
        return dict.fromkeys(keys)

    def col(name: str) -> np.ndarray:
        return tel[name].to_numpy(float)

    def rms(x: np.ndarray) -> float:
        return float(np.sqrt(np.mean(np.square(x))))

    pos = np.hypot(col("nav_pos_n_m") - col("pos_n_m"), col("nav_pos_e_m") - col("pos_e_m"))
    vel = np.sqrt(np.square(col("nav_vel_n_mps") - col("vel_n_mps")) + np.square(col("nav_vel_e_mps") - col("vel_e_mps"))
                  + np.square(col("nav_vel_d_mps") - col("vel_d_mps")))
    alt = col("nav_alt_m") - (col("alt_m") - col("ground_m"))
    yaw = np.degrees(np.angle(np.exp(1j * (col("nav_yaw_rad") - col("yaw_rad")))))
    return dict(zip(keys, (rms(pos), rms(vel), rms(alt), rms(yaw))))


def _estimate_quality(tel: pd.DataFrame) -> dict:
    """How good and how fresh the stack's estimate was while it tracked the pad
    in flight (the steps with a valid estimate before touchdown): the 95th
    percentile and maximum of its age, s, and of its centroid error against
    the truth, px. The criteria of PX4's vision-target test (an estimate no
    older than 0.25 s) can be applied to these."""
    out = {"est_age_p95_s": None, "est_age_max_s": None, "est_error_p95_px": None}
    if tel.empty:
        return out
    # on the columns' arrays (the same numbers as the Series, without pandas' per-operation cost)
    tracking = tel["est_valid"].to_numpy(bool) & ~tel["on_ground"].to_numpy(bool)
    if not tracking.any():
        return out

    def col(name: str) -> np.ndarray:
        return tel[name].to_numpy(float)[tracking]

    age = col("est_age_s")
    age = age[np.isfinite(age)]
    err = np.hypot(col("est_xc_px") - col("truth_xc_px"), col("est_yc_px") - col("truth_yc_px"))
    err = err[np.isfinite(err)]
    if len(age):
        out.update(est_age_p95_s=float(np.percentile(age, 95)), est_age_max_s=float(age.max()))
    if len(err):
        out["est_error_p95_px"] = float(np.percentile(err, 95))
    return out


def _score(spec: EpisodeSpec, scene, outcome: Outcome | None, reason: str, final, touchdown,
           obstacles: dict | None = None) -> dict:
    """The outcome and landing metrics of a finished flight, and its verdict.

    outcome None means the flight landed: on or off the pad is decided here
    from where the CG came to rest. On a moving carrier every figure is
    taken in the carrier's frame: the pad where it is at the end, the
    touchdown's speed relative to what was touched, the rest height above
    the carrier's surface.
    """
    m = dict(
        landing_error_m=None, landing_error_north_m=None, landing_error_east_m=None, on_pad=None,
        pad_margin_m=None, heading_error_rad=None, touchdown_speed_mps=None, mean_descent_speed_mps=None,
        landing_time_s=None, rest_height_m=None, **_carrier_columns(None),
    )
    if touchdown is not None and outcome in (None, Outcome.CRASHED):
        centre, corners, pad_yaw, _ = scene.pad_at(final.t_s)
        n = float(final.pos_ned_m[0] - centre[0])
        e = float(final.pos_ned_m[1] - centre[1])
        margin = pad_margin_m(final.pos_ned_m, corners)
        surface_z = 0.0 if scene.carrier is None else float(scene.carrier.pose(final.t_s).pos_ned_m[2])
        m.update(
            landing_error_m=math.hypot(n, e), landing_error_north_m=n, landing_error_east_m=e,
            on_pad=margin >= 0.0, pad_margin_m=margin,
            heading_error_rad=abs(fold_quarter(final.yaw_rad - pad_yaw)),
            touchdown_speed_mps=float(touchdown.relative_vel_ned_mps[2]),
            landing_time_s=float(touchdown.t_s),
            mean_descent_speed_mps=(spec.start.alt_m - float(-touchdown.pos_ned_m[2])) / max(touchdown.t_s, 1e-9),
            rest_height_m=surface_z - float(final.pos_ned_m[2]),
            **_carrier_columns(touchdown),
        )
    obstacles = obstacles or {}
    blocked = pad_blocked(scene) if scene.obstacles else None
    if outcome is None and obstacles.get("rest_on"):
        outcome, reason = Outcome.LANDED_ON_OBSTACLE, f"at rest on {obstacles['rest_on']}"
    elif outcome is Outcome.CRASHED and obstacles.get("obstacle_hit"):  # tipped off an obstacle's top
        outcome = Outcome.CRASHED_OBSTACLE
    if outcome is None:
        outcome = landed_outcome(m["pad_margin_m"]) if m["pad_margin_m"] is not None else Outcome.LANDED_OFF_PAD
    success, why = judge(outcome, spec.success, m["landing_error_m"], m["touchdown_speed_mps"], m["heading_error_rad"],
                         m["relative_touchdown_mps"], pad_blocked=bool(blocked))
    figures = {k: obstacles.get(k) for k in ("obstacle_clearance_m", "touchdown_clearance_m", "obstacle_nearest",
                                             "obstacle_hit")}
    return {"outcome": outcome.value, "reason": reason, "success": success, "verdict_reason": why, **m,
            "pad_blocked": blocked, **figures}


def pad_blocked(scene) -> bool:
    """Whether an obstacle's footprint covers part of the pad's top (harness.dynamics.obstacles.footprint_overlaps)."""
    from harness.dynamics.obstacles import footprint_overlaps

    return any(footprint_overlaps(o, scene.pad_corners_ned_m[:, :2]) for o in scene.obstacles)


def _carrier_columns(touchdown) -> dict:
    """The touchdown's speed relative to the surface touched (3-D, m/s) and,
    on a moving carrier, the carrier's speed and its deck's roll and pitch
    then (m/s, deg); None where there is no touchdown or no carrier."""
    out = dict(relative_touchdown_mps=None, carrier_speed_mps=None, deck_roll_deg=None, deck_pitch_deg=None)
    if touchdown is None:
        return out
    out["relative_touchdown_mps"] = float(np.linalg.norm(touchdown.relative_vel_ned_mps))
    pose = touchdown.carrier_pose
    if pose is not None:
        out.update(carrier_speed_mps=float(np.linalg.norm(pose.vel_ned_mps[:2])),
                   deck_roll_deg=math.degrees(float(pose.euler_rad[0])),
                   deck_pitch_deg=math.degrees(float(pose.euler_rad[1])))
    return out
