"""Campaign metrics from result rows: success rates with Wilson intervals, error statistics.

Units follow the row columns: landing errors in m (horizontal, at rest, to the
pad centre), speeds in m/s, times in s, frame time in ms, CPU in % of one core,
detection accuracy as a fraction 0..1 in rows and in % in summaries.

Success = outcome LANDED. Error, speed and time statistics are over landed
episodes only (a crash has no meaningful landing error); ERROR rows (the
harness failed, not the landing) are counted apart and excluded from the
success denominator, so a harness bug is never scored as a landing failure.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from scipy import stats

LANDED = "LANDED"
ERROR = "ERROR"
GROUP_KEYS = ("site", "detector", "estimator", "controller")


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion; (nan, nan) for n = 0."""
    if n <= 0:
        return (math.nan, math.nan)
    z = float(stats.norm.ppf(0.5 + confidence / 2.0))
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return (max(0.0, centre - half), min(1.0, centre + half))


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


def summarize(df: pd.DataFrame) -> dict:
    """Metrics of one group of rows, as a flat dict (see module docstring for units)."""
    n_all = len(df)
    errors = int((df["outcome"] == ERROR).sum())
    flown = df[df["outcome"] != ERROR]
    n = len(flown)
    landed = flown[flown["outcome"] == LANDED]
    k = len(landed)
    lo, hi = wilson_interval(k, n)
    err = pd.to_numeric(landed["landing_error_m"], errors="coerce").dropna().to_numpy()
    return {
        "episodes": n_all,
        "flown": n,
        "landed": k,
        "errors": errors,
        "crashed": int((flown["outcome"] == "CRASHED").sum()),
        "timeout": int((flown["outcome"] == "TIMEOUT").sum()),
        "target_lost": int((flown["outcome"] == "TARGET_LOST").sum()),
        "success_rate": k / n if n else math.nan,
        "success_lo95": lo,
        "success_hi95": hi,
        "on_pad_rate": (int(landed["on_pad"].fillna(False).astype(bool).sum()) / n if n else math.nan)
        if "on_pad" in landed else math.nan,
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
        "frame_ms_mean": _mean(flown["mean_frame_ms"]),
        "cpu_percent_mean": _mean(flown["cpu_percent"]),
    }


def summary_table(df: pd.DataFrame, by: tuple[str, ...] = GROUP_KEYS) -> pd.DataFrame:
    """One summary row per group (default: site x detector x estimator x controller)."""
    if df.empty:
        return pd.DataFrame(columns=list(by))
    out = []
    for keys, g in df.groupby(list(by), sort=True, dropna=False):
        keys = keys if isinstance(keys, tuple) else (keys,)
        out.append({**dict(zip(by, keys)), **summarize(g)})
    return pd.DataFrame(out)


def two_proportion_test(k_base: int, n_base: int, k_now: int, n_now: int) -> float:
    """One-sided p-value that the success rate dropped (Fisher's exact test).

    H0: p_now >= p_base; small p means the drop is unlikely to be chance.
    """
    if n_base <= 0 or n_now <= 0:
        return math.nan
    table = [[k_now, n_now - k_now], [k_base, n_base - k_base]]
    return float(stats.fisher_exact(table, alternative="less").pvalue)
