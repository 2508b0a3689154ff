"""The closed loop: one landing episode from an EpisodeSpec to a result row.

Loop (DESIGN.md): JSBSim vehicle + PX4-like autopilot at physics_hz (240 Hz);
camera -> detector -> estimator -> controller at control_hz (20 Hz). Each
control step: the camera sees the vehicle's truth state, the detector gives a
Detection or None, the estimator filters it, the controller issues a Setpoint,
and the flight advances one control period.

Detectors that need no image (GPS, oracle) skip rendering: their frames carry
only the pose and the exact ground truth, which is why oracle campaigns run
some hundred times faster than real time.

Ends: LANDED (at rest on the skids after the autopilot's land detector fired),
CRASHED (as the dynamics judge it), TARGET_LOST (no accepted detection for
``LOST_TIMEOUT_S`` in flight), TIMEOUT (spec.timeout_s of simulated time).
Landing error is the horizontal distance of the vehicle's CG at rest from the
pad centre (the world origin unless the site offsets its pad), m; heading error is the yaw relative to the
pad, folded by 90 degrees like theta; on_pad says whether the CG at rest is
over the pad's footprint (a GPS landing 2 m off is LANDED but not on the pad).
"""

from __future__ import annotations

import inspect
import math
import time
from dataclasses import dataclass, field

import cv2
import numpy as np
import pandas as pd

from harness import plugins
from harness.guidance.states import fold_quarter, states_from_corners
from harness.result import provenance_columns, spec_columns
from harness.scenario import EpisodeSpec
from harness.seeding import Streams, episode_seed
from harness.types import Frame, Outcome

LOST_TIMEOUT_S = 10.0
SETTLE_S = 1.0  # simulated after the land detector fires, to see the vehicle at rest


@dataclass
class EpisodeOutput:
    """row: the result row (harness.result.COLUMNS). telemetry: one row per
    control step, truth and estimates side by side. frames: RGB images with
    their detections when recording was asked for, else empty."""

    row: dict
    telemetry: pd.DataFrame
    frames: list = field(default_factory=list)


def _nan_states():
    return [math.nan] * 5


def episode_scene(spec: EpisodeSpec, streams: Streams | None = None):
    """(SiteSpec, Scene) of an episode: the site as it always is (textures and
    clutter from the site's own fixed stream, as its detector saw it when
    fine-tuned) with the episode's conditions (illumination, pad scale, an
    occluder placed from the episode's "occluder" stream)."""
    from harness.camera.scene import build_scene, load_site

    streams = streams or Streams(episode_seed(spec.root_seed, spec.index))
    site = load_site(spec.site)
    scene = build_scene(site, illumination=spec.illumination, occlusion=spec.occlusion,
                        pad_scale=spec.pad_scale, rng=None, episode_rng=streams.rng("occluder"))
    return site, scene


def run_episode(spec: EpisodeSpec, *, record_frames: bool = False) -> EpisodeOutput:
    """Fly one episode. Raises on internal failure (the campaign stores it as ERROR)."""
    from harness.camera.renderer import default_camera, get_renderer
    from harness.dynamics.flight import Flight
    from harness.perception.metrics import DetectionStats

    wall0 = time.perf_counter()
    streams = Streams(episode_seed(spec.root_seed, spec.index))
    site, scene = episode_scene(spec, streams)
    illumination = spec.illumination if spec.illumination is not None else site.illumination
    detector = plugins.build("detector", spec.detector, spec.detector_options, path="detector")
    estimator = plugins.build("estimator", spec.estimator, spec.estimator_options, path="estimator")
    controller = plugins.build("controller", spec.controller, spec.controller_options, path="controller")
    renderer = get_renderer(backend=spec.gl) if (detector.needs_image or record_frames) else None
    camera = renderer.camera if renderer is not None else default_camera()

    st = spec.start
    flight = Flight(
        aircraft=spec.aircraft, physics_hz=spec.physics_hz, control_hz=spec.control_hz,
        init_pos_ned_m=np.array([st.north_m, st.east_m, -st.alt_m]),
        init_yaw_rad=math.radians(st.yaw_deg), init_vel_ned_mps=np.zeros(3),
        wind=spec.wind, streams=streams,
    )
    try:
        dt = 1.0 / spec.control_hz
        ctx = plugins.EpisodeContext(
            site=scene, camera=camera, pad_size_m=tuple(scene.pad_size_m), control_dt_s=dt,
            streams=streams, cg_height_m=flight.cg_height_on_ground_m,
        )
        detector.reset(ctx)
        estimator.reset(ctx)
        controller.reset(ctx)
        takes_state = "state" in inspect.signature(estimator.update).parameters
        stats = DetectionStats()
        rows, frames = [], []
        cpu_s = det_wall_s = 0.0
        outcome, reason, settle_until = None, "", None
        last_seen_t = 0.0
        state = flight.state
        while True:
            t = state.t_s
            if renderer is not None:
                frame = renderer.render(scene, state)
                truth = frame.truth
            else:
                truth = scene.truth(camera, state)
                frame = Frame(t, None, state, camera, truth)
            c0, w0 = time.process_time(), time.perf_counter()
            det = detector.detect(frame)
            ms = (time.perf_counter() - w0) * 1e3
            cpu_s += time.process_time() - c0
            det_wall_s += ms / 1e3
            stats.add(truth, det, ms)
            est = estimator.update(t, det, state=state) if takes_state else estimator.update(t, det)
            sp = controller.step(t, est, state)
            if est.accepted:
                last_seen_t = t
            rows.append(_telemetry_row(state, truth, det, est, sp, ms))
            if record_frames and renderer is not None:
                frames.append((frame.image, det, truth, est))

            status = flight.status
            if settle_until is None and status.phase != "flying":
                settle_until = t + SETTLE_S
            if settle_until is not None and t >= settle_until:
                outcome = Outcome.LANDED if status.phase == "landed" else Outcome.CRASHED
                reason = status.reason
                break
            if settle_until is None:
                if t - last_seen_t > LOST_TIMEOUT_S and not sp.land:  # a committed landing needs no target
                    outcome, reason = Outcome.TARGET_LOST, f"no accepted detection for {LOST_TIMEOUT_S:.0f} s"
                    break
                if t >= spec.timeout_s:
                    outcome, reason = Outcome.TIMEOUT, f"not landed after {spec.timeout_s:.0f} s"
                    break
            state = flight.step(sp)
        final = flight.state
        touchdown = flight.status.touchdown
    finally:
        flight.close()

    telemetry = pd.DataFrame(rows)
    row = spec_columns(spec, illumination)
    metrics = dict(
        outcome=outcome.value, reason=reason,
        landing_error_m=None, landing_error_north_m=None, landing_error_east_m=None, on_pad=None,
        heading_error_rad=None,
        touchdown_speed_mps=None, mean_descent_speed_mps=None, landing_time_s=None,
        detection_accuracy=stats.accuracy, false_detections=int(stats.false_detections),
        frames=int(stats.frames), frames_visible=int(stats.frames_visible),
        mean_frame_ms=stats.mean_ms, cpu_percent=100.0 * cpu_s / det_wall_s if det_wall_s > 0 else None,
        sim_time_s=float(final.t_s), wall_time_s=time.perf_counter() - wall0,
    )
    if touchdown is not None:
        n = float(final.pos_ned_m[0] - scene.pad_center_ned_m[0])
        e = float(final.pos_ned_m[1] - scene.pad_center_ned_m[1])
        metrics.update(
            landing_error_m=math.hypot(n, e), landing_error_north_m=n, landing_error_east_m=e,
            on_pad=_over_pad(final.pos_ned_m, scene.pad_corners_ned_m),
            heading_error_rad=abs(fold_quarter(final.yaw_rad - scene.pad_yaw_rad)),
            touchdown_speed_mps=float(touchdown.vel_ned_mps[2]),
            landing_time_s=float(touchdown.t_s),
            mean_descent_speed_mps=(spec.start.alt_m - float(-touchdown.pos_ned_m[2])) / max(touchdown.t_s, 1e-9),
        )
    row.update(metrics)
    row.update(provenance_columns(spec))
    return EpisodeOutput(row, telemetry, frames)


def _over_pad(pos_ned_m, pad_corners_ned_m) -> bool:
    """Whether the CG at rest lies over the pad's footprint (north/east polygon)."""
    poly = np.ascontiguousarray(np.asarray(pad_corners_ned_m, np.float32)[:, :2]).reshape(-1, 1, 2)
    return bool(cv2.pointPolygonTest(poly, (float(pos_ned_m[0]), float(pos_ned_m[1])), False) >= 0)


def _telemetry_row(state, truth, det, est, sp, ms: float) -> dict:
    try:
        tr = states_from_corners(truth.corners_px).as_array().tolist()
    except ValueError:
        tr = _nan_states()
    dt_ = states_from_corners(det.corners_px).as_array().tolist() if det is not None else _nan_states()
    es = est.states.as_array().tolist() if est.valid else _nan_states()
    names = ("xc_px", "yc_px", "theta_rad", "w_px", "h_px")
    r = {
        "t_s": state.t_s,
        "pos_n_m": state.pos_ned_m[0], "pos_e_m": state.pos_ned_m[1], "alt_m": state.alt_m,
        "vel_n_mps": state.vel_ned_mps[0], "vel_e_mps": state.vel_ned_mps[1], "vel_d_mps": state.vel_ned_mps[2],
        "roll_rad": state.euler_rad[0], "pitch_rad": state.euler_rad[1], "yaw_rad": state.euler_rad[2],
        "on_ground": bool(state.on_ground),
        "visible_fraction": truth.visible_fraction, "in_frame_fraction": truth.in_frame_fraction,
        "detected": det is not None, "det_score": det.score if det is not None else math.nan,
        "est_valid": est.valid, "est_accepted": est.accepted, "est_age_s": est.age_s,
        "sp_vel_n_mps": sp.vel_ned_mps[0], "sp_vel_e_mps": sp.vel_ned_mps[1], "sp_vel_d_mps": sp.vel_ned_mps[2],
        "sp_yaw_rate_rps": sp.yaw_rate_rps, "sp_land": sp.land, "frame_ms": ms,
    }
    for prefix, vals in (("truth_", tr), ("det_", dt_), ("est_", es)):
        r.update({prefix + n: v for n, v in zip(names, vals)})
    return r
