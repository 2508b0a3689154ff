"""The CI regression gate: compare a run's metrics with a committed baseline.

A baseline (TOML, e.g. reports/baselines/ci.toml) holds tolerances and the
baseline's metrics per group ("all", and one group per landing stack
"detector / estimator / controller")::

    [tolerances]
    success_rate = {alpha = 0.05}                    # one-sided Fisher exact test on the drop
    landing_error_mean_m = {max_increase = 0.05}     # absolute, in the metric's unit
    detection_accuracy_pct = {max_decrease = 5.0}

    [groups."all"]
    flown = 24
    landed = 24
    landing_error_mean_m = 0.061

A metric regresses when it moves the wrong way by more than its tolerance (for
the means of landing error, touchdown speed and landing time, only if Welch's
one-sided t-test on the stored std and count also gives p < 0.05: a small
campaign's noise is not a regression); the success rate regresses when Fisher's exact test gives a one-sided p below
``alpha`` for "now lower than baseline". A group of the baseline missing from
the run is a regression too. The "all" group stores (and so gates) only the
success rate: its error means mix stacks and move whenever one stack starts
landing more often. Timing metrics (ms per frame, CPU %) depend on
the machine and are not gated unless a tolerance names them.
"""

from __future__ import annotations

import math
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from harness.config import ConfigError, from_dict, read_toml, spec_field
from harness.report.metrics import summarize, two_proportion_test

ALL = "all"
DEFAULT_TOLERANCES = {
    "success_rate": {"alpha": 0.05},
    "landing_error_mean_m": {"max_increase": 0.05},
    "landing_error_p95_m": {"max_increase": 0.10},
    "touchdown_speed_mean_mps": {"max_increase": 0.10},
    "landing_time_mean_s": {"max_increase": 5.0},
    "detection_accuracy_pct": {"max_decrease": 5.0},
}
STORED_METRICS = ("flown", "landed", "success_rate", "landing_error_mean_m", "landing_error_std_m",
                  "landing_error_median_m", "landing_error_p95_m", "cep50_m", "touchdown_speed_mean_mps",
                  "touchdown_speed_std_mps", "descent_speed_mean_mps", "landing_time_mean_s", "landing_time_std_s",
                  "detection_accuracy_pct", "frame_ms_mean", "cpu_percent_mean")
# A mean that moved past its tolerance regresses only if Welch's one-sided t-test
# (from the stored std and count of landed episodes) also finds the move significant.
MEAN_STD = {"landing_error_mean_m": "landing_error_std_m", "touchdown_speed_mean_mps": "touchdown_speed_std_mps",
            "landing_time_mean_s": "landing_time_std_s"}
MEAN_ALPHA = 0.05


@dataclass(frozen=True)
class Tolerance:
    """max_increase / max_decrease: allowed absolute change in the metric's unit;
    alpha: significance of the one-sided test (success_rate only)."""

    max_increase: float | None = spec_field(None, lo=0.0)
    max_decrease: float | None = spec_field(None, lo=0.0)
    alpha: float | None = spec_field(None, lo=0.0, hi=1.0, lo_open=True)


@dataclass
class Check:
    group: str
    metric: str
    baseline: float
    now: float
    delta: float
    threshold: str
    verdict: str  # ok | REGRESSED | improved | missing

    @property
    def failed(self) -> bool:
        return self.verdict in ("REGRESSED", "missing")


def stack_label(detector: str, estimator: str, controller: str) -> str:
    return f"{detector} / {estimator} / {controller}"


def group_metrics(df: pd.DataFrame) -> dict[str, dict]:
    out = {ALL: summarize(df)}
    for (d, e, c), g in df.groupby(["detector", "estimator", "controller"], sort=True):
        out[stack_label(d, e, c)] = summarize(g)
    return out


def baseline_toml(df: pd.DataFrame, campaign: str, tolerances: dict | None = None) -> str:
    """A baseline file (TOML text) from a run's rows."""
    lines = [f"# Regression baseline of campaign {campaign!r}, written {time.strftime('%Y-%m-%d')}",
             "# by `harness regress RUN_DIR --write-baseline FILE`. Tolerances are absolute, in the metric's unit.",
             "", "[tolerances]"]
    for k, v in (tolerances or DEFAULT_TOLERANCES).items():
        lines.append(f"{k} = {{{', '.join(f'{a} = {b!r}' for a, b in v.items())}}}")
    for group, m in group_metrics(df).items():
        lines += ["", f'[groups."{group}"]']
        # "all" mixes stacks: its means move when one stack lands more often, so it gates success only
        for k in (("flown", "landed", "success_rate") if group == ALL else STORED_METRICS):
            v = m[k]
            if isinstance(v, float) and not math.isfinite(v):
                continue
            lines.append(f"{k} = {v!r}")
    return "\n".join(lines) + "\n"


def load_baseline(path: str | Path) -> tuple[dict[str, Tolerance], dict[str, dict]]:
    p = Path(path)
    data = read_toml(p)
    src = p.name
    for k in data:
        if k not in ("tolerances", "groups"):
            raise ConfigError(src, k, "unknown key (expected [tolerances] and [groups.\"...\"])")
    tol = {}
    for metric, t in data.get("tolerances", {}).items():
        if metric not in STORED_METRICS:
            raise ConfigError(src, f"tolerances.{metric}", f"unknown metric; use one of {', '.join(STORED_METRICS[2:])}")
        tol[metric] = from_dict(Tolerance, t, source=src, path=f"tolerances.{metric}")
        if metric == "success_rate" and tol[metric].alpha is None:
            raise ConfigError(src, "tolerances.success_rate", "needs alpha")
    groups = data.get("groups", {})
    if not groups:
        raise ConfigError(src, "groups", "missing required table")
    for g, m in groups.items():
        for k, v in m.items():
            if k not in STORED_METRICS:
                raise ConfigError(src, f"groups.{g}.{k}", "unknown metric")
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ConfigError(src, f"groups.{g}.{k}", f"expected a number, got {v!r}")
    return tol, groups


def compare(df: pd.DataFrame, baseline: str | Path) -> list[Check]:
    """Every check of the run's rows against the baseline file."""
    tol, groups = load_baseline(baseline)
    now = group_metrics(df)
    checks = []
    for group, base in groups.items():
        cur = now.get(group)
        for metric, t in tol.items():
            if metric not in base:
                continue
            b = float(base[metric])
            if cur is None:
                checks.append(Check(group, metric, b, math.nan, math.nan, "-", "missing"))
                continue
            c = float(cur[metric])
            delta = c - b
            if metric == "success_rate":
                p = two_proportion_test(int(base["landed"]), int(base["flown"]), int(cur["landed"]), int(cur["flown"]))
                verdict = "REGRESSED" if (math.isfinite(p) and p < t.alpha) else ("improved" if delta > 0 else "ok")
                checks.append(Check(group, metric, b, c, delta, f"alpha {t.alpha:g} (p={p:.3g})", verdict))
                continue
            if not math.isfinite(c):
                checks.append(Check(group, metric, b, c, math.nan, "-", "missing"))
                continue
            verdict, thr = "ok", []
            if t.max_increase is not None:
                thr.append(f"+{t.max_increase:g}")
                if delta > t.max_increase:
                    verdict = "REGRESSED"
                    p = _welch_greater(metric, base, cur)
                    if math.isfinite(p):
                        thr.append(f"p={p:.3g}")
                        if p >= MEAN_ALPHA:
                            verdict = "moved (n.s.)"
                elif t.max_decrease is None and delta < -t.max_increase:
                    verdict = "improved"
            if t.max_decrease is not None:
                thr.append(f"-{t.max_decrease:g}")
                if -delta > t.max_decrease:
                    verdict = "REGRESSED"
                elif t.max_increase is None and delta > t.max_decrease:
                    verdict = "improved"
            checks.append(Check(group, metric, b, c, delta, " / ".join(thr), verdict))
    return checks


def _welch_greater(metric: str, base: dict, cur: dict) -> float:
    """One-sided p that the run's mean is above the baseline's; nan without stds."""
    sd = MEAN_STD.get(metric)
    if sd is None:
        return math.nan
    sb, sc = float(base.get(sd, math.nan)), float(cur.get(sd, math.nan))
    nb, nc = int(base.get("landed", 0)), int(cur.get("landed", 0))
    if not (math.isfinite(sb) and math.isfinite(sc)) or nb < 2 or nc < 2 or (sb == 0 and sc == 0):
        return math.nan
    from scipy import stats

    return float(stats.ttest_ind_from_stats(float(cur[metric]), sc, nc, float(base[metric]), sb, nb,
                                            equal_var=False, alternative="greater").pvalue)


def format_table(checks: list[Check]) -> str:
    head = ("group", "metric", "baseline", "now", "delta", "threshold", "verdict")
    rows = [head] + [(c.group, c.metric, f"{c.baseline:.4g}", f"{c.now:.4g}", f"{c.delta:+.4g}", c.threshold, c.verdict)
                     for c in checks]
    widths = [max(len(r[i]) for r in rows) for i in range(len(head))]
    lines = ["  ".join(v.ljust(w) for v, w in zip(r, widths)).rstrip() for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def junit_xml(checks: list[Check], path: str | Path, name: str = "harness.regress") -> Path:
    failures = sum(c.failed for c in checks)
    root = ET.Element("testsuites", tests=str(len(checks)), failures=str(failures))
    suite = ET.SubElement(root, "testsuite", name=name, tests=str(len(checks)), failures=str(failures), errors="0")
    for c in checks:
        case = ET.SubElement(suite, "testcase", classname=f"{name}.{c.group}", name=c.metric)
        if c.failed:
            f = ET.SubElement(case, "failure", message=f"{c.metric} {c.verdict}: baseline {c.baseline:.4g}, now {c.now:.4g}, "
                                                        f"delta {c.delta:+.4g}, threshold {c.threshold}")
            f.text = f"group {c.group}"
    p = Path(path)
    tree = ET.ElementTree(root)
    ET.indent(tree)
    tree.write(p, encoding="utf-8", xml_declaration=True)
    return p
