"""The ``generalisation`` block: the recorded run of
``scenes/campaigns/generalisation.toml`` (``reports/baselines/generalisation/``:
the run's rows, reduced to GEN_COLUMNS, and measured.json, kept by
``harness docs record generalisation RUN_DIR``) per site and per
illumination, and its targets judged from those rows when the block is
rendered.

The targets (GEN_TARGETS) are data: a target is a metric, a bar and the
conditions it holds in, pooled or per site x illumination cell, so the calm-air
block (harness.docs.calm) judges a subset of them on its own run.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

from harness.docs.fmt import num, pct
from harness.docs.paper import PAPER_SITES
from harness.docs.rows import flown_rows, k_of_n, load_recorded, metric, outcome_counts, require_columns, wilson
from harness.measured import provenance_sentence as _provenance

GEN_CAMPAIGN = "generalisation"
#: The calm-air campaign (scenes/campaigns/generalisation_calm.toml): the per-cell targets on every cell.
GEN_CALM_CAMPAIGN = "generalisation-calm"
#: The generalisation campaigns ``harness docs record generalisation`` records, and the folder under the baselines of each.
GEN_RECORDED = {GEN_CAMPAIGN: "generalisation", GEN_CALM_CAMPAIGN: "generalisation_calm"}
#: Columns of the run's episodes.csv that the block is rendered from (and that
#: a recorded run keeps: the conditions, the verdict, the outcome and why, the
#: landing error and both detection accuracies).
GEN_COLUMNS = ("episode_id", "site", "detector", "estimator", "controller", "illumination", "occlusion",
               "wind_speed_mps", "outcome", "reason", "success", "verdict_reason", "landing_error_m",
               "detection_accuracy", "detection_accuracy_paper", "false_detections")
#: "Calm air" for the generalisation block's first target, chosen here: a mean wind of at most
#: 1 m/s at 10 m, the top of Beaufort 1 ("light air", 0.3-1.5 m/s) rounded
#: down, in which the wind moves the vehicle by less than the navigation's own
#: velocity error moves it; the campaign flies wind U(0, 4) m/s, so about a
#: quarter of its episodes are calm by this rule.
CALM_WIND_MAX_MPS = 1.0
GEN_TARGET_SITES = PAPER_SITES
GEN_ILLUMINATIONS = tuple(float(i) for i in range(1, 11))


@dataclasses.dataclass(frozen=True)
class GenTarget:
    """One of the generalisation targets: ``metric`` (``success`` or ``detection``) at least ``minimum`` over the
    episodes of the L1-L5 sites within the wind and occlusion limits; ``per_cell``: in every
    site x illumination 1-10 cell (each cell's own rate; a cell without a detection figure counts as
    below), else pooled over the episodes. Judged on the measured rate; the 95 % interval of a pooled
    success rate is printed beside it, so a "met" on few episodes reads as what it is."""

    text: str
    metric: str
    minimum: float
    wind_max_mps: float
    occlusion_max: float = math.inf
    per_cell: bool = False


GEN_TARGETS = (
    GenTarget(f"every L1-L5 site at every illumination 1-10 in calm air (wind <= {CALM_WIND_MAX_MPS:g} m/s): "
              "success >= 95 %", "success", 0.95, CALM_WIND_MAX_MPS, per_cell=True),
    GenTarget(f"every L1-L5 site at every illumination 1-10 in calm air (wind <= {CALM_WIND_MAX_MPS:g} m/s): "
              "detection accuracy >= 95 %", "detection", 0.95, CALM_WIND_MAX_MPS, per_cell=True),
    GenTarget("L1-L5 with occlusion <= 0.3 and wind <= 4 m/s: success >= 90 %", "success", 0.90, 4.0,
              occlusion_max=0.3),
)


def require_gen_columns(rows, path) -> None:
    require_columns(rows, path, GEN_COLUMNS, "generalisation campaign")


def load_generalisation(gen_dir: Path):
    """(rows DataFrame, measured dict) of the recorded generalisation run, checked for the columns needed."""
    return load_recorded(gen_dir, "episodes.csv",
                         "record a finished generalisation run with `harness docs record generalisation RUN_DIR`",
                         require_gen_columns)


def judge_target(flown, target: GenTarget) -> tuple[str, str]:
    """(what the run measured for ``target``, verdict): verdict is 'met', 'NOT met' or
    'not measured by this run: ...' where its condition holds for no episode (or, per cell, for some cells)."""
    sel = flown[flown["site"].isin(GEN_TARGET_SITES) & (flown["wind_speed_mps"] <= target.wind_max_mps)
                & (flown["occlusion"] <= target.occlusion_max)]
    what = "success" if target.metric == "success" else "detection accuracy"
    if not len(sel):
        return "no episode", (f"not measured by this run: no L1-L5 episode with wind <= {target.wind_max_mps:g} m/s"
                              + (f" and occlusion <= {target.occlusion_max:g}" if math.isfinite(target.occlusion_max)
                                 else ""))
    pooled = metric(sel, target.metric)
    counts = f", {k_of_n(sel)}" if target.metric == "success" else ""
    if not target.per_cell:
        lo, hi = wilson(int(sel["success"].sum()), len(sel)) if target.metric == "success" else (math.nan, math.nan)
        ci = f", 95 % interval {pct(lo)}-{pct(hi)}" if target.metric == "success" else ""
        measured = f"{what} {pct(pooled)} over {len(sel)} episodes{counts}{ci}"
        return measured, "met" if pooled >= target.minimum else "NOT met"
    cells = {(s, i): metric(g, target.metric) for (s, i), g in sel.groupby(["site", "illumination"])}
    wanted = [(s, i) for s in GEN_TARGET_SITES for i in GEN_ILLUMINATIONS]
    below = sorted(c for c, v in cells.items() if not v >= target.minimum)
    unmeasured = [c for c in wanted if c not in cells]
    measured = (f"{what} {pct(pooled)} over {len(sel)} episodes{counts} in {len(cells)} of {len(wanted)} "
                f"site x illumination cells; {len(below)} cell{'s' if len(below) != 1 else ''} below "
                f"{100 * target.minimum:g} %" + (": " + ", ".join(f"{s} at {i:g}" for s, i in below) if below else "")
                + (f"; {len(unmeasured)} cells without an episode" if unmeasured else ""))
    if below:
        return measured, "NOT met"
    if unmeasured:
        return measured, (f"not measured by this run: {len(unmeasured)} of {len(wanted)} cells have no episode "
                          f"with wind <= {target.wind_max_mps:g} m/s")
    return measured, "met"


def render_generalisation(rows, measured: dict, targets: tuple = GEN_TARGETS,
                          spec: str = "scenes/campaigns/generalisation.toml",
                          measured_name: str = "generalisation/measured.json") -> str:
    """The generalisation block: provenance, overall success with its Wilson interval, per site, per
    illumination, and each of its ``targets`` judged from the rows."""
    flown = flown_rows(rows)
    errors = len(rows) - len(flown)
    k, n = int(flown["success"].sum()), len(flown)
    lo, hi = wilson(k, n)
    lines = [
        f"The {'calm-air ' if targets is not GEN_TARGETS else ''}generalisation campaign "
        f"(`{measured.get('spec', spec)}`: "
        f"{len(rows)} episodes{', ' + measured['conditions'] if measured.get('conditions') else ''}). "
        f"{_provenance(measured, measured_name)}. A success is at rest on the pad within the "
        f"success criteria; detection accuracy is the IoU definition over frames with the pad in view. "
        f"Overall: {k}/{n} successes ({pct(k / n if n else math.nan)}, 95 % Wilson interval "
        f"{pct(lo)}-{pct(hi)})" + (f"; {errors} harness error{'s' if errors != 1 else ''} in no rate" if errors
                                     else "") + ".",
        "",
        "| site | episodes | success | off pad | crashed/tipped | target lost | other failure | detection accuracy (%) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for site, g in flown.groupby("site", sort=True):
        c = outcome_counts(g)
        lines.append(f"| {site} | {len(g)} | {k_of_n(g)} ({pct(metric(g, 'success'), 0)}) | {c['off pad']} | "
                     f"{c['crashed/tipped']} | {c['target lost']} | {c['other failure']} | "
                     f"{num(100 * metric(g, 'detection'), '.1f')} |")
    levels = sorted(flown["illumination"].unique())
    lines += ["", "By illumination, all sites:", "",
              "| illumination | " + " | ".join(f"{v:g}" for v in levels) + " |",
              "|---|" + "---|" * len(levels)]
    by = {v: flown[flown["illumination"] == v] for v in levels}
    lines.append("| success | " + " | ".join(k_of_n(by[v]) for v in levels) + " |")
    lines.append("| detection accuracy (%) | " + " | ".join(num(100 * metric(by[v], "detection"), ".1f")
                                                         for v in levels) + " |")
    lines += ["", "The targets, judged from these rows:", ""]
    for target in targets:
        what, verdict = judge_target(flown, target)
        lines.append(f"- {target.text}: measured {what}: **{verdict}**")
    return "\n".join(lines) + "\n"


#: The block this module renders, name -> renderer of a Sources.
BLOCKS = {"generalisation": lambda s: render_generalisation(*load_generalisation(s.generalisation_dir))}
