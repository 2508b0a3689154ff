"""The episode result row: one flat record per episode, the unit of every campaign.

``EpisodeRow`` is the typed contract: a frozen dataclass with one field per
column, in column order, each of one scalar kind (str, int, float or bool;
every column may be None where an episode has no value for it: a harness
error has no metrics). Rows travel as plain dicts (``EpisodeRow(...).as_dict()``):
JSON files in the run store, Parquet and CSV tables; ``EpisodeRow.from_dict``
checks one read back. Units are in the column names. ``spec_json`` holds the
full EpisodeSpec, so a row can be replayed exactly (``harness run --from
RUN_DIR --episode ID``).

Columns in order: the episode's identity and stack; one column per campaign
parameter (``harness.campaign.params.PARAMS``: derived from that table, so a
parameter a campaign can vary is never missing from its rows), with the value
in effect (the site's illumination and camera where the spec leaves them, the
navigation level's figures where not overridden, a device's latency, the
first fault); then the outcome, verdict and metrics; then provenance.
"""

from __future__ import annotations

import dataclasses
import math
import platform
import typing
from typing import Any

import numpy as np

from harness import __version__
from harness.campaign.params import PARAMS
from harness.config import config_hash
from harness.episode.spec import EpisodeSpec
from harness.types import Outcome

#: The episode's identity and the stack it flew.
IDENTITY_COLUMNS = ("episode_id", "index", "root_seed", "site", "detector", "estimator", "controller")
_IDENTITY_KINDS = {"index": int, "root_seed": int}

#: Where each parameter's owner sits in an EpisodeSpec, in column order.
_GROUPS = ("", "wind", "start", "nav", "latency", "camera", "platform", "fault", "obstacle")
#: Column names that are not the parameter's: ``distortion``'s column has
#: been ``distortion_k1`` since the camera's parameters reached the rows (kept,
#: so rows compare across versions).
_RENAMED = {"distortion": "distortion_k1"}


def _param_columns() -> dict[str, str]:
    """{column: the parameter it shows}: one per field a parameter sets (the
    first parameter naming it gives the column's name: ``exposure``, not its
    alias ``camera_exposure``), grouped by where the field sits in the spec."""
    first: dict[tuple[type, str], str] = {}
    for name, (owner, fname, _) in PARAMS.items():
        first.setdefault((owner, fname), name)
    names = sorted(first.values(), key=lambda n: _GROUPS.index(PARAMS[n][2]))  # stable: table order within a group
    return {_RENAMED.get(n, n): n for n in names}


PARAM_COLUMNS: dict[str, str] = _param_columns()
#: The column that shows each campaign parameter (aliases share their field's).
COLUMN_OF: dict[str, str] = {name: next(c for c, p in PARAM_COLUMNS.items() if PARAMS[p][:2] == spec[:2])
                             for name, spec in PARAMS.items()}
SPEC_COLUMNS = IDENTITY_COLUMNS + tuple(PARAM_COLUMNS)

_METRIC_KINDS = {
    "outcome": str, "reason": str, "success": bool, "verdict_reason": str,
    "landing_error_m": float, "landing_error_north_m": float, "landing_error_east_m": float, "on_pad": bool,
    "pad_margin_m": float, "heading_error_rad": float, "touchdown_speed_mps": float, "mean_descent_speed_mps": float,
    "landing_time_s": float, "rest_height_m": float,
    "relative_touchdown_mps": float, "carrier_speed_mps": float, "deck_roll_deg": float, "deck_pitch_deg": float,
    "pad_blocked": bool, "obstacle_clearance_m": float, "touchdown_clearance_m": float, "obstacle_nearest": str,
    "obstacle_hit": str,
    "landing_targets": int, "landing_targets_ignored": int, "landing_target_error_m": float,
    "mavlink_ignored": int, "autopilot_modes": str,
    "detection_accuracy": float, "detection_accuracy_paper": float, "false_detections": int, "frames": int,
    "frames_visible": int, "frames_dropped": int, "detections_lost": int, "est_age_p95_s": float,
    "est_age_max_s": float, "est_error_p95_px": float,
    "nav_pos_err_rms_m": float, "nav_vel_err_rms_mps": float, "nav_alt_err_rms_m": float,
    "nav_heading_err_rms_deg": float,
    "mean_frame_ms": float, "cpu_percent": float, "sim_time_s": float, "wall_time_s": float,
}
METRIC_COLUMNS = tuple(_METRIC_KINDS)
_PROVENANCE_KINDS = {"version": str, "config_hash": str, "spec_json": str, "traceback": str, "host": str}
PROVENANCE_COLUMNS = tuple(_PROVENANCE_KINDS)
COLUMNS = SPEC_COLUMNS + METRIC_COLUMNS + PROVENANCE_COLUMNS

# Columns that depend on the machine's speed, not on the seed: excluded when
# rows are compared for determinism (serial vs parallel vs replay).
TIMING_COLUMNS = ("mean_frame_ms", "cpu_percent", "wall_time_s", "host")


def _field_kind(owner: type, fname: str) -> type:
    """The scalar kind of a spec field (its annotation, None stripped)."""
    tp = typing.get_type_hints(owner)[fname]
    args = [a for a in typing.get_args(tp) if a is not type(None)] or [tp]
    return args[0]


#: The scalar kind of every column.
KINDS: dict[str, type] = {
    **{c: _IDENTITY_KINDS.get(c, str) for c in IDENTITY_COLUMNS},
    **{c: _field_kind(*PARAMS[p][:2]) for c, p in PARAM_COLUMNS.items()},
    **_METRIC_KINDS, **_PROVENANCE_KINDS,
}


def _checked(column: str, v: Any) -> Any:
    """``v`` as a plain scalar of the column's kind (a numpy scalar becomes
    its Python value, bit for bit; an int in a float column a float), or a
    TypeError naming the column."""
    if v is None:
        return None
    if isinstance(v, np.generic):
        v = v.item()
    kind = KINDS[column]
    if kind is float and isinstance(v, int) and not isinstance(v, bool):
        return float(v)
    if kind is str and isinstance(v, str):
        return str(v)  # a StrEnum member (an outcome) as the plain string it equals
    if type(v) is not kind:
        raise TypeError(f"row column {column!r} holds {type(v).__name__} {v!r}, not {kind.__name__} or None")
    return v


def _post_init(self) -> None:
    for c in COLUMNS:
        object.__setattr__(self, c, _checked(c, getattr(self, c)))


def _as_dict(self) -> dict:
    """The row as the dict that is stored (JSON) and tabled (Parquet, CSV), in column order."""
    return {c: getattr(self, c) for c in COLUMNS}


def _from_dict(cls, row: dict) -> EpisodeRow:
    """A stored row, checked: every column present (a row written before a
    column existed gets None for it), no unknown key, each value of its kind."""
    extra = sorted(set(row) - set(COLUMNS))
    if extra:
        raise TypeError(f"row has unknown column(s) {', '.join(extra)}")
    return cls(**{c: row.get(c) for c in COLUMNS})


#: One field per column, in column order, every one required (a row cannot
#: be built with a column missing).
EpisodeRow = dataclasses.make_dataclass(
    "EpisodeRow", [(c, KINDS[c] | None) for c in COLUMNS], frozen=True,
    namespace={"__post_init__": _post_init, "as_dict": _as_dict, "from_dict": classmethod(_from_dict),
               "__doc__": "One episode's result: a field per column of COLUMNS (see the module docstring)."},
)
EpisodeRow.__module__ = __name__


def episode_id(spec: EpisodeSpec) -> str:
    return f"{spec.root_seed}-{spec.index:05d}"


def spec_columns(spec: EpisodeSpec, illumination: float | None = None, camera=None, platform=None) -> dict:
    """The spec part of a row (SPEC_COLUMNS). ``illumination``, ``camera`` (a
    CameraSpec) and ``platform`` (a PlatformSpec) are the values in effect (the
    site's own where the spec leaves them); without them the row shows the
    episode's overrides on the defaults."""
    from harness.camera.sensor import CameraSpec
    from harness.dynamics.platform_spec import PlatformSpec

    if platform is None:
        try:
            platform = dataclasses.replace(PlatformSpec(), **spec.platform)
        except (TypeError, ValueError):
            platform = PlatformSpec()

    if camera is None:
        try:
            camera = dataclasses.replace(CameraSpec(), **spec.camera)
        except (TypeError, ValueError):
            camera = CameraSpec()
    fault = spec.faults[0] if spec.faults else None  # the first fault of the episode
    parts = {"": spec, "wind": spec.wind, "start": spec.start, "nav": spec.nav, "latency": spec.latency,
             "camera": camera, "platform": platform, "fault": fault, "obstacle": spec.obstacle}
    row = {
        "episode_id": episode_id(spec), "index": spec.index, "root_seed": spec.root_seed, "site": spec.site,
        "detector": spec.detector, "estimator": spec.estimator, "controller": spec.controller,
    }
    for column, name in PARAM_COLUMNS.items():
        _, fname, where = PARAMS[name]
        part = parts[where]
        if part is None:
            value = None
        elif where == "nav" and fname != "level":
            value = spec.nav.figure(fname)  # the level's figure unless overridden
        else:
            value = getattr(part, fname)
        row[column] = _checked(column, value)
    row["illumination"] = float(illumination if illumination is not None else (spec.illumination or math.nan))
    row["latency_ms"] = spec.latency.effective_latency_ms  # a device's frame time where one is named
    if fault is not None and fault.start_below_m is not None:
        row["fault_start_s"] = None  # it starts by height, not time
    return row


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
    m = empty_metrics()
    m.update(outcome=Outcome.HARNESS_ERROR.value, reason=reason, verdict_reason="harness error", wall_time_s=wall_time_s)
    return EpisodeRow(**spec_columns(spec), **m, **provenance_columns(spec, traceback)).as_dict()


def comparable(row: dict) -> dict:
    """A row without its timing columns, for determinism checks."""
    return {k: v for k, v in row.items() if k not in TIMING_COLUMNS}
