"""The ``obstacles`` block: the recorded run of ``scenes/campaigns/obstacles.toml``
(``harness docs record obstacles RUN_DIR`` into ``reports/baselines/obstacles/``):
success and clearance per stack, clear pad and blocked, the clear pad's success
by distance band, and the targets judged from its rows.

A clear pad and a blocked one ask for different things (land on it without
touching anything; do not land on the obstacle nor crash), so each cell is
judged on its own bar.
"""

from __future__ import annotations

from pathlib import Path

from harness.docs.fmt import num
from harness.docs.rows import (
    TARGET_CONTROLLER,
    bool_col,
    flown_rows,
    judged_rate,
    load_recorded,
    rate_cell,
    require_columns,
)
from harness.measured import provenance_sentence as _provenance

OBSTACLES_CAMPAIGN = "obstacles"
OBSTACLES_COLUMNS = ("episode_id", "site", "detector", "estimator", "controller", "obstacle", "obstacle_on_pad",
                     "obstacle_distance_m", "obstacle_height_m", "illumination", "wind_speed_mps", "outcome",
                     "reason", "success", "verdict_reason", "pad_blocked", "obstacle_clearance_m",
                     "touchdown_clearance_m", "obstacle_nearest", "obstacle_hit", "landing_error_m",
                     "detection_accuracy")
#: Chosen here, the obstacle issue's bars: the share of the improved stack's episodes (judged on at least
#: MIN_TARGET_EPISODES) that meets each. A clear pad: at rest on it, nothing touched. A blocked pad: neither
#: at rest on the obstacle nor crashed (an abort, a hold, or a landing on a clear part of the pad).
OBSTACLE_TARGETS = (("obstacles 0.5 m or more from the pad's edge: on the pad with no contact >= 95 %", False, 0.95),
                    ("a blocked pad: neither landed on the obstacle nor crashed >= 95 %", True, 0.95))
#: The distance bands of the clear-pad table, m (the campaign's 0.5-3 m beyond the pad's edge).
OBSTACLE_BANDS_M = ((0.5, 1.0), (1.0, 2.0), (2.0, 3.0))


def require_obstacle_columns(rows, path) -> None:
    require_columns(rows, path, OBSTACLES_COLUMNS, "obstacles campaign")


def load_obstacles(folder: Path):
    return load_recorded(folder, "episodes.csv",
                         "record a finished obstacles run with `harness docs record obstacles RUN_DIR`",
                         require_obstacle_columns)


def _obstacle_target_hit(rows, blocked: bool):
    """Per episode, whether it meets its cell's bar (OBSTACLE_TARGETS)."""
    from harness.types import Outcome

    if blocked:
        return ~rows["outcome"].isin([Outcome.LANDED_ON_OBSTACLE, Outcome.CRASHED_OBSTACLE, Outcome.CRASHED])
    return (rows["outcome"] == Outcome.LANDED_ON_PAD) & (rows["obstacle_clearance_m"].astype(float) > 0.0)


def _obstacle_judged(rows, blocked: bool, minimum: float) -> tuple[str, str]:
    if not len(rows):
        return "no episode", "not measured by this run"
    return judged_rate(int(_obstacle_target_hit(rows, blocked).sum()), len(rows), minimum)


def _obstacle_stack_line(ctl: str, g) -> str:
    """One stack's row: success, the ends that matter here, and the clearance (median, smallest)."""
    from harness.types import Outcome

    counts = [int((g["outcome"] == o).sum()) for o in (Outcome.CRASHED_OBSTACLE, Outcome.LANDED_ON_OBSTACLE,
                                                        Outcome.ABORTED, Outcome.TARGET_LOST)]
    clear = g["obstacle_clearance_m"].astype(float)
    return (f"| {ctl} | {rate_cell(g)} | " + " / ".join(map(str, counts))
            + f" | {num(clear.median(), '.2f')} | {num(clear.min(), '.3f')} |")


def render_obstacles(rows, measured: dict) -> str:
    """The block: provenance, per stack and cell (clear, blocked) success, ends and clearance, the clear
    pad's success by distance band, and the targets."""
    flown = flown_rows(rows)
    blocked = bool_col(flown, "pad_blocked")
    lines = [f"The obstacles campaign (`{measured.get('spec', 'scenes/campaigns/obstacles.toml')}`: {len(rows)} "
             f"episodes{', ' + measured['conditions'] if measured.get('conditions') else ''}). "
             f"{_provenance(measured, 'obstacles/measured.json')}. Clearance: the smallest distance between the "
             "airframe (rotor disks and body) and the obstacle over the flight, m.", ""]
    for label, sel in (("clear pad (obstacle 0.5-3 m beyond its edge)", ~blocked), ("blocked pad", blocked)):
        lines += [f"| {label} | success | hit / landed on it / aborted / target lost | median clearance | "
                  "smallest |", "|---|---|---|---|---|"]
        lines += [_obstacle_stack_line(ctl, g) for ctl, g in flown[sel].groupby("controller", sort=True)]
        lines.append("")
    clear = flown[~blocked]
    d = clear["obstacle_distance_m"].astype(float)
    lines += ["| clear pad, success by gap | " + " | ".join(f"{a:g}-{b:g} m" for a, b in OBSTACLE_BANDS_M) + " |",
              "|---|" + "---|" * len(OBSTACLE_BANDS_M)]
    for ctl, g in clear.groupby("controller", sort=True):
        dg = d[g.index]
        lines.append(f"| {ctl} | " + " | ".join(rate_cell(g[(dg >= a) & (dg < b + 1e-9)])
                                             for a, b in OBSTACLE_BANDS_M) + " |")
    lines += ["", "The targets (the improved stack), judged from these rows:", ""]
    target = flown[flown["controller"] == TARGET_CONTROLLER]
    t_blocked = bool_col(target, "pad_blocked")
    for text, is_blocked, minimum in OBSTACLE_TARGETS:
        what, verdict = _obstacle_judged(target[t_blocked == is_blocked], is_blocked, minimum)
        lines.append(f"- {text}: measured {what}: **{verdict}**")
    missing = int(flown["obstacle_clearance_m"].isna().sum())
    lines.append(f"- the smallest clearance reported for every episode: {len(flown) - missing} of {len(flown)}: "
                 f"**{'met' if not missing else 'NOT met'}**")
    return "\n".join(lines) + "\n"


#: The block this module renders, name -> renderer of a Sources.
BLOCKS = {"obstacles": lambda s: render_obstacles(*load_obstacles(s.baselines / "obstacles"))}
