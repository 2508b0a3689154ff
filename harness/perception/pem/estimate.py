"""Failure probability from many PEM episodes and a few paired rendered ones.

Two estimators of p = P(a rendered episode fails), from n paired episodes
(each flown rendered and on the PEM with the same seeds: failures y_r, y_p)
and N >= n PEM episodes (the paired ones first: the samples are nested):

- **the control variate** (multi-fidelity Monte Carlo; Peherstorfer, Willcox
  and Gunzburger, 2016): p_cv = mean_n(y_r) + a (mean_N(y_p) - mean_n(y_p)),
  a = cov(y_r, y_p) / var(y_p) from the pairs. Its variance is
  var(y_r) / n (1 - (1 - n / N) rho^2): what the PEM's correlation with the
  rendered outcome buys. Its interval is the normal one, given only where
  the pairs hold at least MIN_EVENTS failures and MIN_EVENTS successes (with
  fewer the variance's own estimate is not to be trusted, and a rare
  failure's interval would be far too narrow);
- **the exact bound**, which assumes nothing of the PEM: p = P(both fail) +
  P(rendered fails, PEM does not) <= P(PEM fails) + P(rendered only fails),
  each term bounded by its exact one-sided Clopper-Pearson bound at
  1 - alpha / 2 (from the N PEM episodes and the n pairs), so the sum holds at
  1 - alpha at least. The PEM makes it tight only where it fails wherever
  the rendered episode does; the pairs' discordance term needs as many
  pairs as plain Monte Carlo needs episodes to bound a rare failure.

``optimal_ratio`` is N / n at which the control variate's variance per unit
of machine time is least, from the costs and the correlation
(Peherstorfer et al., eq. 3.13 with two models).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

#: Fewest failures and successes among the pairs for the control variate's
#: normal interval (chosen here: the usual rule of thumb for a normal
#: approximation of a binomial mean).
MIN_EVENTS = 5


@dataclass(frozen=True)
class Estimate:
    n_pairs: int
    n_pem: int
    rendered_failures: int
    pem_failures: int  # over all N PEM episodes
    rendered_only_failures: int  # pairs where the rendered episode failed and the PEM's did not
    rho: float  # correlation of the paired failures (NaN where either never varies)
    p_rendered: float  # the pairs' rendered failure rate alone
    p_cv: float
    cv_interval_95: tuple[float, float] | None  # None where the pairs hold too few events
    exact_upper_95: float
    rendered_upper_95: float  # the exact one-sided bound of the rendered episodes alone

    def as_dict(self) -> dict:
        return asdict(self)


def _upper(k: int, n: int, confidence: float) -> float:
    from harness.report.metrics import failure_upper_bound

    return failure_upper_bound(k, n, confidence)


def estimate(y_rendered, y_pem_paired, y_pem_more=(), alpha: float = 0.05) -> Estimate:
    """Both estimators of the module docstring (failures as 0/1 arrays)."""
    from scipy import stats

    yr, yp = np.asarray(y_rendered, float), np.asarray(y_pem_paired, float)
    if yr.shape != yp.shape or yr.ndim != 1 or len(yr) < 2:
        raise ValueError("need at least two pairs of equal length")
    ya = np.concatenate([yp, np.asarray(y_pem_more, float)])
    n, N = len(yr), len(ya)
    var_r, var_p = float(yr.var(ddof=1)), float(yp.var(ddof=1))
    cov = float(np.cov(yr, yp, ddof=1)[0, 1])
    a = cov / var_p if var_p > 0 else 0.0
    p_cv = float(yr.mean() + a * (ya.mean() - yp.mean()))
    rho = cov / math.sqrt(var_r * var_p) if var_r > 0 and var_p > 0 else math.nan
    k = int(yr.sum())
    interval = None
    if MIN_EVENTS <= k <= n - MIN_EVENTS:
        var = var_r / n - (cov * cov / var_p if var_p > 0 else 0.0) * (1.0 / n - 1.0 / N)
        z = float(stats.norm.ppf(1 - alpha / 2))
        half = z * math.sqrt(max(var, 0.0))
        interval = (max(0.0, p_cv - half), min(1.0, p_cv + half))
    only = int(((yr > 0.5) & (yp < 0.5)).sum())
    exact = min(1.0, _upper(int(ya.sum()), N, 1 - alpha / 2) + _upper(only, n, 1 - alpha / 2))
    return Estimate(n, N, k, int(ya.sum()), only, rho, float(yr.mean()), p_cv, interval, exact,
                    _upper(k, n, 1 - alpha))


def optimal_ratio(rho: float, cost_rendered_s: float, cost_pem_s: float) -> float:
    """N / n minimising the control variate's variance for a given machine time
    (inf where the PEM is perfectly correlated, 1 where it is uncorrelated)."""
    if not math.isfinite(rho) or rho * rho <= 0.0:
        return 1.0
    if rho * rho >= 1.0:
        return math.inf
    return max(1.0, math.sqrt(cost_rendered_s * rho * rho / (cost_pem_s * (1.0 - rho * rho))))
