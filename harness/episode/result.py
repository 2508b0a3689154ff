"""The episode result row: one flat record per episode, the unit of every campaign.

Every value is a JSON/Parquet scalar (str, int, float, bool or None). Units are
in the column names. ``spec_json`` holds the full EpisodeSpec, so a row can be
replayed exactly (``harness run --from RUN_DIR --episode ID``).
"""

from __future__ import annotations

import dataclasses
import math
import platform

from harness import __version__
from harness.config import config_hash
from harness.episode.spec import EpisodeSpec
from harness.types import Outcome

# Columns in order: spec parameters, then outcome and metrics, then provenance.
SPEC_COLUMNS = (
    "episode_id", "index", "root_seed", "site", "detector", "estimator", "controller",
    "illumination", "occlusion", "pad_scale",
    "wind_speed_mps", "wind_from_deg", "turbulence", "gust_mps", "gust_start_s", "wind_profile",
    "start_alt_m", "start_north_m", "start_east_m", "start_yaw_deg",
    "nav", "latency_ms", "exposure", "noise", "blur", "distortion_k1", "fault", "fault_start_s", "fault_start_below_m", "fault_duration_s", "fault_magnitude",
)
METRIC_COLUMNS = (
    "outcome", "reason", "success", "verdict_reason",
    "landing_error_m", "landing_error_north_m", "landing_error_east_m", "on_pad", "pad_margin_m",
    "heading_error_rad", "touchdown_speed_mps", "mean_descent_speed_mps", "landing_time_s", "rest_height_m",
    "detection_accuracy", "detection_accuracy_paper", "false_detections", "frames", "frames_visible",
    "frames_dropped", "detections_lost", "est_age_p95_s", "est_age_max_s", "est_error_p95_px",
    "mean_frame_ms", "cpu_percent", "sim_time_s", "wall_time_s",
)
PROVENANCE_COLUMNS = ("version", "config_hash", "spec_json", "traceback", "host")
COLUMNS = SPEC_COLUMNS + METRIC_COLUMNS + PROVENANCE_COLUMNS

# Columns that depend on the machine's speed, not on the seed: excluded when
# rows are compared for determinism (serial vs parallel vs replay).
TIMING_COLUMNS = ("mean_frame_ms", "cpu_percent", "wall_time_s", "host")


def episode_id(spec: EpisodeSpec) -> str:
    return f"{spec.root_seed}-{spec.index:05d}"


def spec_columns(spec: EpisodeSpec, illumination: float | None = None, camera=None) -> dict:
    """The spec part of a row. ``illumination`` and ``camera`` (a CameraSpec)
    are the values in effect (the site's own where the spec leaves them);
    without ``camera`` the row shows the episode's overrides on the defaults."""
    from harness.camera.sensor import CameraSpec

    w, s = spec.wind, spec.start
    if camera is None:
        try:
            camera = dataclasses.replace(CameraSpec(), **spec.camera)
        except (TypeError, ValueError):
            camera = CameraSpec()
    return {
        "episode_id": episode_id(spec),
        "index": spec.index,
        "root_seed": spec.root_seed,
        "site": spec.site,
        "detector": spec.detector,
        "estimator": spec.estimator,
        "controller": spec.controller,
        "illumination": float(illumination if illumination is not None else (spec.illumination or math.nan)),
        "occlusion": spec.occlusion,
        "pad_scale": spec.pad_scale,
        "wind_speed_mps": w.speed_mps,
        "wind_from_deg": w.from_deg,
        "turbulence": w.turbulence,
        "gust_mps": w.gust_mps,
        "gust_start_s": w.gust_start_s,
        "wind_profile": w.profile,
        "start_alt_m": s.alt_m,
        "start_north_m": s.north_m,
        "start_east_m": s.east_m,
        "start_yaw_deg": s.yaw_deg,
        "nav": spec.nav.level,
        "latency_ms": spec.latency.effective_latency_ms,
        "exposure": camera.exposure,
        "noise": float(camera.noise),
        "blur": bool(camera.blur),
        "distortion_k1": float(camera.distortion_k1),
        **_fault_columns(spec.faults),
    }


def _fault_columns(faults) -> dict:
    """The first fault of the episode as columns (None without one)."""
    f = faults[0] if faults else None
    return {"fault": f.kind if f else None, "fault_start_s": f.start_s if f and f.start_below_m is None else None,
            "fault_start_below_m": f.start_below_m if f else None, "fault_duration_s": f.duration_s if f else None,
            "fault_magnitude": f.magnitude if f else None}


def provenance_columns(spec: EpisodeSpec, traceback: str | None = None) -> dict:
    return {
        "version": __version__,
        "config_hash": config_hash(spec),
        "spec_json": spec.to_json(),
        "traceback": traceback,
        "host": platform.node(),
    }


def empty_metrics() -> dict:
    return {c: None for c in METRIC_COLUMNS}


def error_row(spec: EpisodeSpec, reason: str, traceback: str | None = None, wall_time_s: float | None = None) -> dict:
    """The row of an episode in which the harness itself failed: outcome
    HARNESS_ERROR (no verdict: success is None), its reason and traceback."""
    row = spec_columns(spec)
    m = empty_metrics()
    m.update(outcome=Outcome.HARNESS_ERROR.value, reason=reason, verdict_reason="harness error", wall_time_s=wall_time_s)
    row.update(m)
    row.update(provenance_columns(spec, traceback))
    return row


def comparable(row: dict) -> dict:
    """A row without its timing columns, for determinism checks."""
    return {k: v for k, v in row.items() if k not in TIMING_COLUMNS}
