"""The ``moving`` and ``moving-targets`` blocks: the recorded run of
``scenes/campaigns/moving.toml`` (``harness docs record moving RUN_DIR`` into
``reports/baselines/moving/``) per stack, carrier and condition, and its
targets judged from its rows.

Speeds are the carrier's at the start (m/s), sea states WMO code 3700,
relative touchdown speeds m/s. ``moving`` is the guide's full form (the
tables and the targets), ``moving-targets`` the README's short one.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

from harness.docs.fmt import num
from harness.docs.rows import (
    TARGET_CONTROLLER,
    flown_rows,
    judged_rate,
    load_recorded,
    outcome_counts,
    rate_cell,
    require_columns,
)
from harness.measured import provenance_sentence as _provenance

MOVING_CAMPAIGN = "moving"
MOVING_COLUMNS = ("episode_id", "site", "detector", "estimator", "controller", "platform", "platform_speed_mps",
                  "sea_state", "illumination", "occlusion", "wind_speed_mps", "outcome", "reason", "success",
                  "verdict_reason", "landing_error_m", "relative_touchdown_mps", "carrier_speed_mps",
                  "detection_accuracy")


@dataclasses.dataclass(frozen=True)
class MovingTarget:
    """One of the moving-platform targets: the improved stack's success at least
    ``minimum`` over its episodes on ``platform`` whose ``column`` lies in
    [lo, hi]; judged on the measured rate, its Wilson interval beside it."""

    text: str
    platform: str
    column: str
    lo: float
    hi: float
    minimum: float


MOVING_TARGETS = (
    MovingTarget("truck at up to 5 m/s: on the pad >= 95 %", "truck", "platform_speed_mps", 0.0, 5.0, 0.95),
    MovingTarget("truck at 10 m/s: on the pad >= 90 %", "truck", "platform_speed_mps", 10.0, 10.0, 0.90),
    MovingTarget("ship at sea state 3: on the pad with a relative touchdown under 1 m/s >= 90 %", "ship",
                 "sea_state", 3.0, 3.0, 0.90),
)


def require_moving_columns(rows, path) -> None:
    require_columns(rows, path, MOVING_COLUMNS, "moving campaign")


def load_moving(folder: Path):
    """(rows DataFrame, measured dict) of the recorded moving run, checked for the columns needed."""
    return load_recorded(folder, "episodes.csv",
                         "record a finished moving run with `harness docs record moving RUN_DIR`",
                         require_moving_columns)


def judge_moving_target(flown, target: MovingTarget) -> tuple[str, str]:
    sel = flown[(flown["controller"] == TARGET_CONTROLLER) & (flown["platform"] == target.platform)]
    x = sel[target.column].astype(float)
    sel = sel[(x >= target.lo - 1e-9) & (x <= target.hi + 1e-9)]
    if not len(sel):
        return "no episode", "not measured by this run"
    return judged_rate(int(sel["success"].sum()), len(sel), target.minimum)


def render_moving_targets(rows, measured: dict) -> str:
    """The README's short form: provenance and its targets judged (render_moving has the tables)."""
    flown = flown_rows(rows)
    lines = [f"{_provenance(measured, 'moving/measured.json')}; {len(rows)} episodes. The improved stack against "
             "its targets:", ""]
    for t in MOVING_TARGETS:
        what, verdict = judge_moving_target(flown, t)
        lines.append(f"- {t.text}: measured {what}: **{verdict}**")
    return "\n".join(lines) + "\n"


def render_moving(rows, measured: dict) -> str:
    """The block: provenance, success per stack x carrier condition, failures by kind, the targets."""
    flown = flown_rows(rows)
    lines = [f"The moving-platform campaign (`{measured.get('spec', 'scenes/campaigns/moving.toml')}`: {len(rows)} "
             f"episodes{', ' + measured['conditions'] if measured.get('conditions') else ''}). "
             f"{_provenance(measured, 'moving/measured.json')}. A success is at rest on the pad, judged on the "
             "carrier, with a touchdown under 1 m/s relative to it.", ""]
    for kind, column, label in (("truck", "platform_speed_mps", "truck speed, m/s"),
                                ("ship", "sea_state", "sea state (WMO)")):
        sub = flown[flown["platform"] == kind]
        if not len(sub):
            continue
        values = sorted(sub[column].astype(float).unique())
        lines += [f"| {label} | " + " | ".join(f"{v:g}" for v in values) + " | failures: off pad / crashed / "
                  "target lost / other | mean relative touchdown, m/s |",
                  "|---|" + "---|" * (len(values) + 2)]
        for ctl, g in sub.groupby("controller", sort=True):
            c = outcome_counts(g)
            rel = g["relative_touchdown_mps"].astype(float)
            lines.append(f"| {ctl} | " + " | ".join(rate_cell(g[g[column].astype(float) == v]) for v in values)
                         + f" | {c['off pad']} / {c['crashed/tipped']} / {c['target lost']} / {c['other failure']} "
                         f"| {num(rel.mean() if rel.notna().any() else math.nan, '.2f')} |")
        lines.append("")
    lines += ["The targets (the improved stack), judged from these rows:", ""]
    for t in MOVING_TARGETS:
        what, verdict = judge_moving_target(flown, t)
        lines.append(f"- {t.text}: measured {what}: **{verdict}**")
    return "\n".join(lines) + "\n"


#: The blocks this module renders, name -> renderer of a Sources.
BLOCKS = {
    "moving": lambda s: render_moving(*load_moving(s.baselines / "moving")),
    "moving-targets": lambda s: render_moving_targets(*load_moving(s.baselines / "moving")),
}
