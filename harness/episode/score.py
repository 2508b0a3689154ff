"""The row's columns of a flown episode: its outcome and verdict, the landing, perception and navigation figures.

Landing error is the horizontal distance of the vehicle's CG at rest from the
pad centre (the world origin unless the site offsets its pad), m; heading
error is the yaw relative to the pad, folded by 90 degrees like theta. On a
moving carrier every figure is taken in the carrier's frame. The verdict
(harness.verdict) judges the outcome and figures into the row's ``success``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from harness.episode.end_rules import EpisodeEnd
from harness.episode.spec import EpisodeSpec
from harness.guidance.states import fold_quarter
from harness.types import Outcome, VehicleState
from harness.verdict import judge, landed_outcome, pad_margin_m


@dataclass
class Flown:
    """What the loop left: its end (EpisodeEnd: a landing's place is decided
    by the score), the stack's traceback on a STACK_ERROR, the final truth
    state, the first skid contact, the recorded frames, when the loop began
    (perf_counter, s; None if the stack's reset raised) and the host wall
    time of the loop's own stages, s."""

    end: EpisodeEnd
    stack_tb: str | None
    final: VehicleState
    touchdown: object  # the flight's first skid contact (harness.dynamics.flight), None without one
    frames: list
    loop0: float | None
    stage_s: dict
    obstacles: dict = field(default_factory=dict)  # the flight's obstacle figures (``obstacle_figures``)


def obstacle_figures(flight) -> dict:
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


def perception_columns(perception, telemetry: pd.DataFrame) -> dict:
    """The row's detection, estimate and timing columns (``perception``: the
    episode's harness.episode.perception_step.Perception)."""
    stats, pipe = perception.stats, perception.pipeline
    return dict(
        detection_accuracy=stats.accuracy, detection_accuracy_paper=stats.paper_accuracy,
        false_detections=int(stats.false_detections), frames=int(stats.frames),
        frames_visible=int(stats.frames_visible), frames_dropped=int(pipe.n_dropped),
        detections_lost=int(pipe.n_lost), **estimate_quality(telemetry), mean_frame_ms=stats.mean_ms,
        cpu_percent=100.0 * perception.cpu_s / perception.det_wall_s if perception.det_wall_s > 0 else None)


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


def estimate_quality(tel: pd.DataFrame) -> dict:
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


def _landing_figures(spec: EpisodeSpec, scene, final, touchdown) -> dict:
    """The landing's figures at rest (error from the pad's centre, m, north and east; on the pad; margin, m;
    heading error, rad; touchdown and mean descent speed, m/s; landing time, s; rest height, m; the carrier's
    columns), in the carrier's frame on a moving one: the pad where it is at the end."""
    centre, corners, pad_yaw, _ = scene.pad_at(final.t_s)
    n = float(final.pos_ned_m[0] - centre[0])
    e = float(final.pos_ned_m[1] - centre[1])
    margin = pad_margin_m(final.pos_ned_m, corners)
    surface_z = 0.0 if scene.carrier is None else float(scene.carrier.pose(final.t_s).pos_ned_m[2])
    return dict(
        landing_error_m=math.hypot(n, e), landing_error_north_m=n, landing_error_east_m=e,
        on_pad=margin >= 0.0, pad_margin_m=margin,
        heading_error_rad=abs(fold_quarter(final.yaw_rad - pad_yaw)),
        touchdown_speed_mps=float(touchdown.relative_vel_ned_mps[2]),
        landing_time_s=float(touchdown.t_s),
        mean_descent_speed_mps=(spec.start.alt_m - float(-touchdown.pos_ned_m[2])) / max(touchdown.t_s, 1e-9),
        rest_height_m=surface_z - float(final.pos_ned_m[2]),
        **carrier_columns(touchdown),
    )


def score_flight(spec: EpisodeSpec, scene, end: EpisodeEnd, final, touchdown, obstacles: dict | None = None) -> dict:
    """The outcome and landing metrics of a finished flight, and its verdict.

    A landing (``end.landed``) is placed here from where the CG came to rest:
    on an obstacle's top, on the pad or off it. On a moving carrier every
    figure is taken in the carrier's frame: the pad where it is at the end,
    the touchdown's speed relative to what was touched, the rest height above
    the carrier's surface.
    """
    m = dict(
        landing_error_m=None, landing_error_north_m=None, landing_error_east_m=None, on_pad=None,
        pad_margin_m=None, heading_error_rad=None, touchdown_speed_mps=None, mean_descent_speed_mps=None,
        landing_time_s=None, rest_height_m=None, **carrier_columns(None),
    )
    outcome, reason = end.outcome, end.reason
    if touchdown is not None and (end.landed or outcome is Outcome.CRASHED):
        m.update(_landing_figures(spec, scene, final, touchdown))
    obstacles = obstacles or {}
    blocked = pad_blocked(scene) if scene.obstacles else None
    if end.landed and obstacles.get("rest_on"):
        outcome, reason = Outcome.LANDED_ON_OBSTACLE, f"at rest on {obstacles['rest_on']}"
    elif outcome is Outcome.CRASHED and obstacles.get("obstacle_hit"):  # tipped off an obstacle's top
        outcome = Outcome.CRASHED_OBSTACLE
    if outcome is None:  # a landing, not on an obstacle: on the pad or off it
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


def carrier_columns(touchdown) -> dict:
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
