"""The ``external`` block: the recorded runs of ``scenes/campaigns/external.toml``
(the example stack in its own process, over MAVLink) and ``external_baseline.toml``
(the built-in ArUco stack at the same seed and parameters), ``harness docs
record external RUN_DIR`` each, into ``reports/baselines/external/<campaign>/``;
paired by episode index.

EXTERNAL_RECORDED_COLUMNS are the columns of those recorded rows, not the
row's external-stack columns (harness.external.session.EXTERNAL_RECORDED_COLUMNS).
"""

from __future__ import annotations

from pathlib import Path

from harness.docs.fmt import num, pct
from harness.docs.rows import load_recorded, require_columns
from harness.measured import provenance_sentence as _provenance

#: The external campaigns ``harness docs record external`` records, and the folder under the baselines of each.
EXTERNAL_RECORDED = {"external": "external/external", "external_baseline": "external/external_baseline"}
#: Columns of a recorded external run's episodes.csv that the block is rendered from (and that a
#: recorded run keeps).
EXTERNAL_RECORDED_COLUMNS = ("episode_id", "index", "site", "detector", "estimator", "controller", "illumination",
                             "start_north_m", "start_east_m", "wind_speed_mps", "outcome", "reason", "success",
                             "landing_error_m", "landing_time_s", "touchdown_speed_mps", "landing_targets",
                             "landing_targets_ignored", "landing_target_error_m", "autopilot_modes")


def require_external_columns(rows, path) -> None:
    require_columns(rows, path, EXTERNAL_RECORDED_COLUMNS, "external campaigns")


def load_external(baselines: Path) -> dict:
    """{campaign: (rows, measured)} of both recorded external runs."""
    hint = "record finished runs of external.toml and external_baseline.toml with `harness docs record external RUN_DIR`"
    return {c: load_recorded(baselines / sub, "episodes.csv", hint, require_external_columns)
            for c, sub in EXTERNAL_RECORDED.items()}


def render_external(recorded: dict) -> str:
    """The block: each run's provenance, success and landing figures, and the pairs' agreement with the exact
    two-sided test of the discordant pairs (scipy's binomial test)."""
    from harness.report.metrics import mcnemar_exact_p

    ext, ext_m = recorded["external"]
    base, base_m = recorded["external_baseline"]
    lines = [f"The example external stack (`scenes/campaigns/external.toml`): {_provenance(ext_m, 'external')}. "
             f"The built-in ArUco stack at the same seed and parameters (`external_baseline.toml`): "
             f"{_provenance(base_m, 'external_baseline')}.", "",
             "| stack | episodes | on the pad | landing error (m) | landing time (s) | LANDING_TARGET used / ignored "
             "| target error (m) |", "|---|---|---|---|---|---|---|"]
    for label, rows in (("`aruco_precland.py`, its own process, PX4 AUTO.PRECLAND", ext),
                        ("built-in `aruco` / `kalman` / `paper`", base)):
        landed = rows[rows["landing_error_m"].notna()]
        k, n = int(rows["success"].fillna(False).astype(bool).sum()), len(rows)
        used = rows["landing_targets"]
        targets = "-" if used.isna().all() else f"{int(used.sum())} / {int(rows['landing_targets_ignored'].sum())}"
        err = rows["landing_target_error_m"].astype(float)
        lines.append(f"| {label} | {n} | {k}/{n} ({pct(k / n, 0)}) | {num(landed['landing_error_m'].mean(), '.2f')} "
                     f"| {num(landed['landing_time_s'].mean(), '.1f')} | {targets} "
                     f"| {num(err.median(), '.2f') if err.notna().any() else '-'} |")
    pairs = ext.merge(base, on="index", suffixes=("_ext", "_base"))
    a, b = (pairs[f"success_{s}"].fillna(False).astype(bool) for s in ("ext", "base"))
    only_ext, only_base = int((a & ~b).sum()), int((b & ~a).sum())
    p = mcnemar_exact_p(only_ext, only_ext + only_base)
    lines += ["", "Landing error and time are means over landed episodes; the target error is the median over "
                  "episodes of each episode's median error of the targets the autopilot used, relative to the "
                  "vehicle, against the true pad's (`landing_target_error_m`).",
              "", f"Paired by episode ({len(pairs)} pairs, the same start, wind and light): both on the pad "
                  f"{int((a & b).sum())}, the external stack only {only_ext}, the built-in only {only_base} "
                  f"(exact two-sided test of the discordant pairs: p = {p:.2g})."]
    return "\n".join(lines) + "\n"


#: The block this module renders, name -> renderer of a Sources.
BLOCKS = {"external": lambda s: render_external(load_external(s.baselines))}
