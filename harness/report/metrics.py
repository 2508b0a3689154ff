"""Campaign metrics from result rows: success rates with their intervals, failure
bounds, error statistics.

Units follow the row columns: landing errors in m (horizontal, at rest, to the
pad centre), speeds in m/s, times in s, frame time in ms, CPU in % of one core,
detection accuracy as a fraction 0..1 in rows and in % in summaries.

Success is the row's ``success`` column (harness.verdict: at rest on the pad,
touchdown within its limit, and any further criteria of the campaign). Every
flown episode counts in the denominator, a stack's own exception
(STACK_ERROR) included; only HARNESS_ERROR rows (the harness failed, not the
landing) are counted apart and kept out of every rate. Error, speed and time
statistics are over landed episodes (on the pad or off it: a crash has no
meaningful landing error).

Intervals come from scipy.stats.binomtest: the Wilson score interval of the
success rate, and the exact (Clopper-Pearson) one-sided 95 % upper bound of
the failure probability: with 0 failures in 60 episodes it is 4.9 %.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from scipy import stats

from harness.errors import HarnessError
from harness.types import Outcome

#: The outcomes at rest on the skids, on the pad or off it.
LANDED = tuple(o for o in Outcome if o.landed)
GROUP_KEYS = ("site", "detector", "estimator", "controller")
#: The outcome counts of a summary, one column each (lower-case outcome names).
OUTCOME_COUNTS = tuple(o for o in Outcome if o is not Outcome.HARNESS_ERROR)


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion; (nan, nan) for n = 0."""
    if n <= 0:
        return (math.nan, math.nan)
    ci = stats.binomtest(int(successes), int(n)).proportion_ci(confidence_level=confidence, method="wilson")
    return (float(ci.low), float(ci.high))


def mcnemar_exact_p(k: int, discordant: int) -> float:
    """McNemar's exact test: the two-sided binomial p of ``k`` of the ``discordant``
    pairs going one way at even odds (scipy.stats.binomtest); 1 with no discordant pair."""
    return float(stats.binomtest(int(k), int(discordant), 0.5).pvalue) if discordant else 1.0


def failure_upper_bound(failures: int, n: int, confidence: float = 0.95) -> float:
    """Exact (Clopper-Pearson) one-sided upper confidence bound of the failure
    probability after ``failures`` in ``n`` episodes; nan for n = 0."""
    if n <= 0:
        return math.nan
    ci = stats.binomtest(int(failures), int(n), alternative="less").proportion_ci(
        confidence_level=confidence, method="exact")
    return float(ci.high)


def failure_sentence(failures: int, n: int, confidence: float = 0.95) -> str:
    """The failure bound in words, as the report prints it."""
    if n <= 0:
        return "no episodes flown: no bound on the failure probability"
    if failures >= n:
        return f"all {n} episode{'s' if n != 1 else ''} failed: no bound below 100 % on the failure probability"
    ub_pct = math.ceil(1000.0 * failure_upper_bound(failures, n, confidence) - 1e-9) / 10.0  # rounded up: a bound
    return (f"with {failures} failure{'s' if failures != 1 else ''} in {n} episode{'s' if n != 1 else ''}, "
            f"failure probability is below {ub_pct:.1f} % at {100 * confidence:.0f} % confidence")


def cep50_m(north_m: np.ndarray, east_m: np.ndarray) -> float:
    """Circular error probable about the mean touchdown point, m: the radius
    holding half the touchdowns (dispersion; the median error is the accuracy
    about the pad centre)."""
    n, e = np.asarray(north_m, float), np.asarray(east_m, float)
    ok = np.isfinite(n) & np.isfinite(e)
    if not ok.any():
        return math.nan
    n, e = n[ok], e[ok]
    return float(np.median(np.hypot(n - n.mean(), e - e.mean())))


def _std(x) -> float:
    x = pd.to_numeric(pd.Series(x), errors="coerce").dropna()
    return float(x.std(ddof=1)) if len(x) >= 2 else math.nan


def _mean(x) -> float:
    x = pd.to_numeric(pd.Series(x), errors="coerce").dropna()
    return float(x.mean()) if len(x) else math.nan


def require_verdict(df: pd.DataFrame) -> None:
    """Rows from before the verdict (old outcome names, no ``success``) cannot be judged."""
    known = set(Outcome)
    old = sorted(set(df["outcome"].dropna().astype(str)) - known)
    unjudged = "success" not in df.columns or bool(
        df.loc[df["outcome"] != Outcome.HARNESS_ERROR, "success"].isna().any())
    if old or unjudged:
        what = f"outcome {old[0]!r}" if old else "no 'success' verdict"
        raise HarnessError(f"these rows have {what} (written by an older harness, before the verdict); "
                           "rerun the campaign")


def summarize(df: pd.DataFrame) -> dict:
    """Metrics of one group of rows, as a flat dict (see module docstring for units)."""
    require_verdict(df)
    n_all = len(df)
    errors = int((df["outcome"] == Outcome.HARNESS_ERROR).sum())
    flown = df[df["outcome"] != Outcome.HARNESS_ERROR]
    n = len(flown)
    k = int(flown["success"].fillna(False).astype(bool).sum())
    landed = flown[flown["outcome"].isin(LANDED)]
    lo, hi = wilson_interval(k, n)
    err = pd.to_numeric(landed["landing_error_m"], errors="coerce").dropna().to_numpy()
    counts = {o.lower(): int((flown["outcome"] == o).sum()) for o in OUTCOME_COUNTS}
    paper_acc = flown["detection_accuracy_paper"] if "detection_accuracy_paper" in flown else pd.Series(dtype=float)
    return {
        "episodes": n_all,
        "flown": n,
        "successes": k,
        "failures": n - k,
        "errors": errors,
        "landed": len(landed),
        **counts,
        "success_rate": k / n if n else math.nan,
        "success_lo95": lo,
        "success_hi95": hi,
        "failure_rate_upper95": failure_upper_bound(n - k, n),
        "landed_rate": len(landed) / n if n else math.nan,
        "on_pad_rate": counts["landed_on_pad"] / n if n else math.nan,
        "landing_error_mean_m": float(err.mean()) if len(err) else math.nan,
        "landing_error_std_m": _std(err),
        "landing_error_median_m": float(np.median(err)) if len(err) else math.nan,
        "landing_error_p95_m": float(np.percentile(err, 95)) if len(err) else math.nan,
        "cep50_m": cep50_m(landed["landing_error_north_m"], landed["landing_error_east_m"]),
        "heading_error_mean_deg": math.degrees(_mean(pd.to_numeric(landed["heading_error_rad"], errors="coerce").abs())),
        "touchdown_speed_mean_mps": _mean(landed["touchdown_speed_mps"]),
        "touchdown_speed_std_mps": _std(landed["touchdown_speed_mps"]),
        "descent_speed_mean_mps": _mean(landed["mean_descent_speed_mps"]),
        "landing_time_mean_s": _mean(landed["landing_time_s"]),
        "landing_time_std_s": _std(landed["landing_time_s"]),
        "detection_accuracy_pct": 100.0 * _mean(flown["detection_accuracy"]),
        "detection_accuracy_std_pct": 100.0 * _std(flown["detection_accuracy"]),
        "detection_accuracy_paper_pct": 100.0 * _mean(paper_acc),
        "frame_ms_mean": _mean(flown["mean_frame_ms"]),
        "cpu_percent_mean": _mean(flown["cpu_percent"]),
    }


#: The interpreters an external stack's command line may start with: its program is the argument after
_INTERPRETERS = ("python", "python3", "python3.11", "uv", "node", "bash", "sh")


def external_stack_name(options: dict) -> str:
    """An external stack's name: its ``name`` option, else its program's file name (the first argument
    of its command line that is not an interpreter or an option), else "running" (a stack started
    outside the harness)."""
    import os

    if options.get("name"):
        return str(options["name"])
    for arg in options.get("process") or ():
        base = os.path.basename(str(arg))
        if base not in _INTERPRETERS and not base.startswith("-") and not base.startswith("python"):
            return base
    return "running"


def with_stack_names(df: pd.DataFrame) -> pd.DataFrame:
    """The rows with each external stack named in its detector column (``external:aruco_precland.py``),
    from its spec (``spec_json``): two external stacks in one campaign are two groups, and a report names
    them; other rows as they are."""
    import json

    if "spec_json" not in df or not (df["detector"] == "external").any():
        return df
    out = df.copy()
    ext = out["detector"] == "external"
    out.loc[ext, "detector"] = [f"external:{external_stack_name(json.loads(js).get('detector_options') or {})}"
                                for js in out.loc[ext, "spec_json"]]
    return out


def landing_target_counts(df: pd.DataFrame) -> dict:
    """An external stack's LANDING_TARGETs over a group: used and ignored by the autopilot, and the median
    of the episodes' median target errors (m); {} for rows of no external stack."""
    if "landing_targets" not in df or df["landing_targets"].isna().all():
        return {}
    err = pd.to_numeric(df["landing_target_error_m"], errors="coerce").dropna()
    return {"landing_targets": int(pd.to_numeric(df["landing_targets"], errors="coerce").fillna(0).sum()),
            "landing_targets_ignored": int(pd.to_numeric(df["landing_targets_ignored"], errors="coerce")
                                           .fillna(0).sum()),
            "landing_target_error_median_m": float(err.median()) if len(err) else math.nan}


def summary_table(df: pd.DataFrame, by: tuple[str, ...] = GROUP_KEYS) -> pd.DataFrame:
    """One summary row per group (default: site x detector x estimator x controller)."""
    if df.empty:
        return pd.DataFrame(columns=list(by))
    out = []
    for keys, g in df.groupby(list(by), sort=True, dropna=False):
        keys = keys if isinstance(keys, tuple) else (keys,)
        out.append({**dict(zip(by, keys)), **summarize(g), **landing_target_counts(g)})
    return pd.DataFrame(out)


def two_proportion_test(k_base: int, n_base: int, k_now: int, n_now: int) -> float:
    """One-sided p-value that the success rate dropped (Fisher's exact test).

    H0: p_now >= p_base; small p means the drop is unlikely to be chance.
    """
    if n_base <= 0 or n_now <= 0:
        return math.nan
    table = [[k_now, n_now - k_now], [k_base, n_base - k_base]]
    return float(stats.fisher_exact(table, alternative="less").pvalue)
