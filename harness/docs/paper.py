"""The ``paper`` and ``paper-gnss-denied`` blocks: the recorded paper campaign
(``reports/baselines/paper/``, a run of ``scenes/campaigns/paper.toml``) and
the same without GNSS (``paper_gnss_denied/``), per detector over all sites,
beside the paper's Table III figures.

Each is rendered from the run's summary.csv and measured.json, kept by
``harness docs record paper RUN_DIR``; rates are recomputed from the counts
and means weighted by the episodes each is a mean over, so the figures are
the run's, not an average of averages.
"""

from __future__ import annotations

import math
from pathlib import Path

from harness.docs.fmt import bound_pct, num, pct
from harness.docs.rows import load_recorded
from harness.errors import HarnessError
from harness.measured import provenance_sentence as _provenance

PAPER_FILES = ("summary.csv", "table_ii.csv", "table_iii.csv")
#: Columns the paper block needs from summary.csv (``successes`` and
#: ``failure_rate_upper95`` came with the verdict: success = on the pad within the criteria).
PAPER_COLUMNS = ("detector", "flown", "landed", "errors", "successes", "failure_rate_upper95",
                 "landing_error_mean_m", "descent_speed_mean_mps", "landing_time_mean_s", "detection_accuracy_pct")
#: Each per-group mean of summary.csv and the count of the episodes it is a mean over.
MEAN_WEIGHTS = {
    "landing_error_mean_m": "landed",
    "descent_speed_mean_mps": "landed",
    "landing_time_mean_s": "landed",
    "detection_accuracy_pct": "flown",
}
PAPER_SITES = ("L1", "L2", "L3", "L4", "L5")
#: The paper campaigns ``harness docs record paper`` records, and the folder under the baselines of each: the paper's
#: (scenes/campaigns/paper.toml) and the same without GNSS (paper_gnss_denied.toml).
PAPER_RECORDED = {"paper": "paper", "paper_gnss_denied": "paper_gnss_denied"}


def load_paper(paper_dir: Path):
    """(summary DataFrame, measured dict) of the recorded paper campaign, checked for the columns needed."""
    return load_recorded(paper_dir, "summary.csv",
                         "record a finished paper run with `harness docs record paper RUN_DIR`", require_paper_columns)


def require_paper_columns(summary, path) -> None:
    """A clear error for a summary.csv from before the verdict (no ``successes``/``failure_rate_upper95``)."""
    missing = [c for c in PAPER_COLUMNS if c not in summary.columns]
    if missing:
        raise HarnessError(
            f"{path}: no column {', '.join(repr(c) for c in missing)}: it was written by an older harness "
            "(before success meant landed on the pad within the criteria); rerun the paper campaign and "
            "`harness docs record paper RUN_DIR`")


def failure_upper95(failures: int, n: int) -> float:
    """Exact (Clopper-Pearson) one-sided 95 % upper bound of the failure probability; nan for n = 0."""
    from harness.report.metrics import failure_upper_bound

    return failure_upper_bound(failures, n)


def weighted_mean(values, weights) -> float:
    """Mean of per-group means weighted by each group's count, skipping groups without a value."""
    total = wsum = 0.0
    for v, w in zip(values, weights):
        if w and w > 0 and v is not None and not math.isnan(float(v)):
            total += float(v) * float(w)
            wsum += float(w)
    return total / wsum if wsum else math.nan


def aggregate_detector(groups) -> dict:
    """One detector's figures over all its summary rows (sites): rates recomputed from the counts,
    means weighted by the episodes each is a mean over."""
    flown = int(groups["flown"].sum())
    successes = int(groups["successes"].sum())
    out = {
        "flown": flown,
        "successes": successes,
        "landed": int(groups["landed"].sum()),
        "errors": int(groups["errors"].sum()),
        "sites": sorted(str(s) for s in groups["site"].unique()) if "site" in groups else [],
        "success_rate": successes / flown if flown else math.nan,
        "failure_rate_upper95": failure_upper95(flown - successes, flown),
    }
    for col, weight in MEAN_WEIGHTS.items():
        out[col] = weighted_mean(groups[col].tolist(), groups[weight].tolist())
    return out


def paper_detectors(summary) -> list[str]:
    """The paper's methods first (frcnn, gps, aruco), then any other detector of the run."""
    from harness.report.paper import METHOD_ROWS

    present = [str(d) for d in summary["detector"].unique()]
    return [d for d in METHOD_ROWS if d in present] + sorted(d for d in present if d not in METHOD_ROWS)


def paper_rows(detector: str) -> list[tuple[str, str, str, str, str]]:
    """(source, landing error m, descent m/s, time s, detection accuracy %) of the paper beside ``detector``."""
    from harness.report.paper import PAPER_TABLE_II, PAPER_TABLE_III

    acc = [v[0] for v in PAPER_TABLE_II.values()]
    sources = {"frcnn": [("the paper (Mathur et al.)", "Ours")], "gps": [("the paper's GPS-based landing", "GPS-based")],
               "aruco": [("Wubben et al.", "Wubben et al."), ("Araar et al.", "Araar et al.")]}.get(detector, [])
    rows = []
    for label, key in sources:
        err, speed, time_s = PAPER_TABLE_III[key]
        rows.append((label, err, speed, time_s or "-", f"{min(acc)}-{max(acc)}" if key == "Ours" else "-"))
    return rows


def render_paper(summary, measured: dict) -> str:
    """The paper block: per detector over all sites, beside the paper's Table III figures."""
    lines = [
        f"The paper's campaign (`{measured.get('spec', 'scenes/campaigns/paper.toml')}`: "
        f"{int(summary['flown'].sum() + summary['errors'].sum())} episodes"
        f"{', ' + measured['conditions'] if measured.get('conditions') else ''}). "
        f"{_provenance(measured, 'paper/measured.json')}. All sites together; a success is a landing on the pad "
        "within the success criteria, and the failure bound is the exact one-sided 95 % upper bound of the "
        "failure probability. Landing error, descent speed and time are means over landed episodes; the "
        "paper's figures in italics:",
        "",
        "| detector | episodes flown | successes | failure rate, 95 % upper bound | landing error (m) "
        "| descent speed (m/s) | landing time (s) | detection accuracy (%) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for det in paper_detectors(summary):
        rows = summary[summary["detector"] == det]
        controllers = sorted(str(c) for c in rows["controller"].unique()) if "controller" in rows else []
        stacks = [(f"`{det}` / `{c}`", rows[rows["controller"] == c]) for c in controllers] if len(controllers) > 1 \
            else [(f"`{det}`", rows)]
        for label, group in stacks:
            lines.append(_paper_line(label, aggregate_detector(group)))
        for label, err, speed, time_s, acc in paper_rows(det):
            lines.append(f"| *{label}* | | | | *{err}* | *{speed}* | *{time_s}* | *{acc}* |")
    return "\n".join(lines) + "\n"


def _paper_line(label: str, a: dict) -> str:
    errors = f" ({a['errors']} harness error{'s' if a['errors'] != 1 else ''})" if a["errors"] else ""
    return (f"| {label} | {a['flown']}{errors} | {a['successes']} ({pct(a['success_rate'], 0)}) | "
            f"{bound_pct(a['failure_rate_upper95'])} | {num(a['landing_error_mean_m'], '.2f')} | "
            f"{num(a['descent_speed_mean_mps'], '.2f')} | {num(a['landing_time_mean_s'], '.1f')} | "
            f"{num(a['detection_accuracy_pct'], '.1f')} |")


#: The blocks this module renders, name -> renderer of a Sources.
BLOCKS = {
    "paper": lambda s: render_paper(*load_paper(s.paper_dir)),
    "paper-gnss-denied": lambda s: render_paper(*load_paper(s.paper_gnss_denied_dir)),
}
