"""A recorded run's table as the blocks read it: loaded and checked for its
columns, reduced to the flown rows, counted into rates, and judged against a
target.

The generalisation, moving-platform, obstacle and external blocks are all
rendered from an episodes.csv that ``harness docs record`` kept; what they
share (a missing column is one error naming what to rerun, a harness error is
in no rate, a rate is judged only on enough episodes) is here, once.
"""

from __future__ import annotations

import math
from pathlib import Path

from harness.docs.fmt import pct, read_json
from harness.errors import HarnessError

#: The stack the moving-platform and obstacle targets are for: our controller (it tracks the pad's velocity).
TARGET_CONTROLLER = "improved"
#: Chosen here, the moving-platform issue's bar: a target judged on fewer episodes is "not judged" (a
#: met on 6 proves little: 6/6 has a 95 % Wilson interval down to 61 %).
MIN_TARGET_EPISODES = 30


def load_recorded(folder: Path, table: str, hint: str, require) -> tuple:
    """(table DataFrame, measured dict) of a run recorded into ``folder`` by a
    ``harness docs record`` command; ``require(df, path)`` checks its columns."""
    import pandas as pd

    measured = read_json(folder / "measured.json", hint)
    path = folder / table
    if not path.is_file():
        raise HarnessError(f"{path}: missing ({hint})")
    df = pd.read_csv(path)
    require(df, path)
    return df, measured


def require_columns(rows, path, columns: tuple[str, ...], rerun: str) -> None:
    """A recorded table's columns are all there, or one HarnessError naming the missing ones and what to rerun."""
    missing = [c for c in columns if c not in rows.columns]
    if missing:
        raise HarnessError(f"{path}: no column {', '.join(repr(c) for c in missing)}; rerun the {rerun} with this "
                           "harness")


def flown_rows(rows):
    """The rows that count in the rates (a harness error is in none), success as bool."""
    from harness.types import Outcome

    out = rows[rows["outcome"] != Outcome.HARNESS_ERROR].copy()
    out["success"] = bool_col(out, "success")
    return out


def bool_col(rows, column: str):
    """A recorded CSV column of booleans as bools (read back as text or as bools)."""
    return rows[column].map(lambda v: str(v).strip().lower() == "true")


def metric(rows, name: str) -> float:
    """Success rate, or mean IoU detection accuracy (a fraction), of ``rows``; nan without rows."""
    if not len(rows):
        return math.nan
    if name == "success":
        return float(rows["success"].mean())
    return float(rows["detection_accuracy"].astype(float).mean())


def k_of_n(rows) -> str:
    return f"{int(rows['success'].sum())}/{len(rows)}"


def rate_cell(rows) -> str:
    """``k/n (rate %)`` of a group's successes."""
    k, n = int(rows["success"].sum()), len(rows)
    return f"{k}/{n} ({pct(k / n, 0)})" if n else "-"


def wilson(k: int, n: int) -> tuple[float, float]:
    from harness.report.metrics import wilson_interval

    return wilson_interval(k, n)


def outcome_counts(rows) -> dict:
    """Failures by kind: off the pad, crashed (a tip-over at rest is a crash), target lost, other."""
    from harness.types import Outcome

    fail = rows[~rows["success"]]
    kinds = {"off pad": (Outcome.LANDED_OFF_PAD,), "crashed/tipped": (Outcome.CRASHED,),
             "target lost": (Outcome.TARGET_LOST,)}
    out = {k: int(fail["outcome"].isin(v).sum()) for k, v in kinds.items()}
    out["other failure"] = len(fail) - sum(out.values())
    return out


def judged_rate(k: int, n: int, minimum: float) -> tuple[str, str]:
    """(``k/n (rate, Wilson interval)``, its verdict against ``minimum``): "not judged" below
    MIN_TARGET_EPISODES episodes."""
    lo, hi = wilson(k, n)
    measured = f"{k}/{n} ({pct(k / n)}, 95 % interval {pct(lo)}-{pct(hi)})"
    if n < MIN_TARGET_EPISODES:
        return measured, f"not judged (fewer than {MIN_TARGET_EPISODES} episodes)"
    return measured, "met" if k / n >= minimum else "NOT met"
