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

The parts: build.py assembles the episode (BuiltEpisode), stack.py is the
one view the loop has of the stack under test (plug-ins or an external
stack), contract.py wraps every call into it and checks what it returns,
perception_step.py is the camera -> detector step, end_rules.py says after
each step whether and how the episode ends (harness.types.Outcome; STACK_ERROR
when the stack under test raised), score.py makes the row's columns, and
timing.py the host's stage times. This module steps the loop and flies the
episode.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import pandas as pd

from harness.episode.build import ROLES, BuiltEpisode, build_episode, episode_scene, site_priors
from harness.episode.contract import StackFault, check_estimate, check_setpoint, stack_call
from harness.episode.end_rules import LOST_TIMEOUT_S, SETTLE_S, EndRules, EpisodeEnd
from harness.episode.perception_step import Capture, stamped
from harness.episode.result import EpisodeRow, provenance_columns, spec_columns
from harness.episode.score import Flown, navigation_error, obstacle_figures, perception_columns, score_flight
from harness.episode.spec import EpisodeSpec
from harness.episode.timing import STAGES, StageTimes
from harness.types import CameraModel, Estimate, Outcome, Setpoint, VehicleState

#: what other modules import from here (the loop's parts re-exported where they were before the split)
__all__ = ["LOST_TIMEOUT_S", "SETTLE_S", "STAGES", "EpisodeOutput", "StackFault", "StageTimes", "build_episode",
           "episode_scene", "fly_episode", "run_episode", "score_episode", "site_priors", "step_episode"]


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


def step_episode(ep: BuiltEpisode, state: VehicleState, record_frames: bool, stage_s: dict,
                 frames: list) -> tuple[Estimate, Setpoint]:
    """One control step at ``state``: camera and detector (through the
    perception pipeline), estimator, controller, the step's telemetry, and its
    frame when recording; adds the host wall time of the estimate, control
    and telemetry stages to ``stage_s``. Returns the estimate and the setpoint."""
    clock = ep.clock
    flight, perception, stack = ep.flight, ep.perception, ep.stack
    t = state.t_s
    nav = flight.nav_state
    captured: list[Capture] = []

    def capture() -> Capture:
        if not captured:
            captured.append(perception.capture(state, nav))
        return captured[0]

    res = perception.step(t, nav, capture)
    # a recorded episode flies as an unrecorded one: a step whose frame the pipeline did not take (a busy
    # detector's dropped frame) is drawn for the video only, its camera state untouched
    shown = (captured[0] if captured else perception.display(state, nav)) if record_frames else None
    stack.after_perception(res, state)
    det = stamped(res.detection, res.capture_t_s)
    c0 = clock()
    est = check_estimate(stack_call("estimator", stack.estimator.update, t, det, nav), stack.estimator.update)
    c1 = clock()
    sp = check_setpoint(stack_call("controller", stack.controller.step, t, est, nav), stack.controller.step)
    c2 = clock()
    truth = perception.truth_now(state)
    c3 = clock()
    ep.telemetry.append(state, nav, truth, det, est, sp, res, flight.ground_below_m, flight.navigation.status)
    c4 = clock()
    stage_s["estimate"] += c1 - c0
    stage_s["control"] += c2 - c1
    stage_s["telemetry"] += c4 - c3
    if shown is not None and shown.rendered.image is not None:
        frames.append((shown.rendered.image, det, truth, est, t))
    return est, sp


def fly_episode(ep: BuiltEpisode, record_frames: bool, stages: StageTimes, wall0: float) -> Flown:
    """Reset the stack and step the loop until an end rule fires; an
    exception of the stack under test ends it as STACK_ERROR. ``wall0``: when
    the episode began (perf_counter, s), for the set-up time."""
    clock = ep.clock
    flight = ep.flight
    stage_s = {"estimate": 0.0, "control": 0.0, "telemetry": 0.0, "physics": 0.0}
    frames: list = []
    stack_tb, loop0 = None, None
    try:
        for role in ROLES:
            stack_call(role, getattr(ep.stack, role).reset, ep.ctx)
        loop0 = clock()
        stages.setup_s = loop0 - wall0
        ends = EndRules(ep.spec.timeout_s, ep.stack.lost_timeout_s)
        state = flight.state
        while True:
            est, sp = step_episode(ep, state, record_frames, stage_s, frames)
            end = ends.check(flight, state.t_s, est, sp)
            if end.over:
                break
            c0 = clock()
            state = flight.step(sp)
            stage_s["physics"] += clock() - c0
    except StackFault as fault:
        end, stack_tb = EpisodeEnd.ended(Outcome.STACK_ERROR, str(fault)), fault.traceback or None
    return Flown(end, stack_tb, flight.state, flight.status.touchdown, frames, loop0, stage_s,
                 obstacle_figures(flight))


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


def score_episode(ep: BuiltEpisode, flown: Flown, stages: StageTimes, wall0: float) -> EpisodeOutput:
    """The row of a flown episode (its spec, outcome and verdict, landing,
    detection and estimate metrics, the stack's own columns, provenance), its
    telemetry and frames, and the stage times of its loop."""
    finish0 = time.perf_counter()
    steps = ep.telemetry.n
    if steps:
        stages.loop_s = finish0 - flown.loop0
    telemetry = ep.telemetry.frame()
    spec, perception = ep.spec, ep.perception
    row = EpisodeRow(
        **spec_columns(spec, ep.illumination, ep.cam_spec, ep.platform),
        **score_flight(spec, ep.scene, flown.end, flown.final, flown.touchdown, flown.obstacles),
        **{**perception_columns(perception, telemetry), **ep.stack.columns()}, **navigation_error(telemetry),
        sim_time_s=float(flown.final.t_s), wall_time_s=time.perf_counter() - wall0,
        **provenance_columns(spec, flown.stack_tb),
    ).as_dict()
    stages.account({"render": perception.render_s, "truth": perception.truth_s, "detect": perception.detect_s,
                    **flown.stage_s}, ep.flight.navigation, steps, ep.clock)
    stages.finish_s = time.perf_counter() - finish0
    recorded = bool(flown.frames)
    return EpisodeOutput(row, telemetry, flown.frames, stages, ep.scene if recorded else None,
                         ep.ctx.camera if recorded else None, dict(ep.stack.files))
