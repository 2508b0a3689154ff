"""The CI regression gate: compare a run with a committed baseline.

A baseline (TOML, e.g. reports/baselines/ci.toml) is written from a run you
trust by ``harness regress RUN --write-baseline FILE``. It holds the run's
identity, tolerances derived from the run's own spread (never typed by hand),
its metrics per group ("all", and one group per landing stack
"detector / estimator / controller") and, for a row-by-row comparison, each
episode's outcome, verdict and key metrics::

    [baseline]
    campaign = "ci"
    campaign_hash = "3f2a..."          # the same spec and seeds -> rows are compared one by one

    [tolerances]                       # statistical comparison (any seeds)
    success_rate = {alpha = 0.05}      # one-sided Fisher exact test on the drop
    landing_error_mean_m = {max_increase = 0.012}

    [row_tolerances."frcnn / kalman / paper"]   # row-by-row comparison (same spec and seeds)
    landing_error_m = 0.001

    [groups."all"]
    flown = 18
    successes = 12

    [episodes."7-00000"]
    outcome = "LANDED_ON_PAD"
    success = true
    landing_error_m = 0.0312

Two comparisons:

- **Row by row**, when the run has the baseline's campaign hash (same spec,
  same root seed): the harness is deterministic, so every episode must end
  with the same outcome and verdict, and its metrics must agree within the
  row tolerances. A changed episode is listed by id with its replay command.
- **Statistical**, always (the only one for runs whose seeds differ): the
  success rate regresses when Fisher's exact test gives a one-sided p below
  ``alpha`` for "now lower"; a mean (landing error, touchdown speed, landing
  time) regresses when it moves past its tolerance and Welch's one-sided
  t-test on the stored std and count also gives p < 0.05; detection accuracy
  when it drops past its tolerance. A group of the baseline missing from the
  run is a regression too, and so is any harness error in the run. The "all" group gates only the success rate (its
  means mix stacks).

Tolerances from the spread: a mean's tolerance is TOL_STANDARD_ERRORS standard
errors of the baseline's own mean (std / sqrt(n)), floored at the metric's
resolution; a row tolerance is ROW_TOL_SPREAD_FRACTION of the metric's spread
over the baseline's episodes of the same stack, floored likewise. A check that cannot fail (a
success rate whose test cannot reach alpha at the baseline's size, a drop
tolerance that reaches below the metric's lowest possible value, any
tolerance past its metric's cap in either direction: MEAN_TOL_MAX,
ROW_TOL_MAX, each with its reason) is refused:
left out when the baseline is written, with a comment in the file saying
why, and an error when a hand-edited baseline holding one is read. Every
episode's row comparison can fail.
"""

from __future__ import annotations

import math
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from harness.config import ConfigError, from_dict, read_toml, spec_field
from harness.errors import HarnessError
from harness.report.metrics import summarize, two_proportion_test
from harness.types import Outcome

ALL = "all"
SUCCESS_ALPHA = 0.05
#: Chosen here: two standard errors of the baseline's mean, a move a fresh
#: sample of the same size rarely makes by chance (about 2.3 % one-sided).
TOL_STANDARD_ERRORS = 2.0
#: Chosen here: the harness replays bit for bit, so a row tolerance only needs
#: to absorb last-bit differences; 2 % of the metric's spread over the
#: baseline's episodes is tight for every campaign scale.
ROW_TOL_SPREAD_FRACTION = 0.02
# Gated means: metric -> (its per-episode std in the summary, the resolution
# below which no tolerance goes, the metric's lowest possible value, direction).
MEANS = {
    "landing_error_mean_m": ("landing_error_std_m", 0.002, 0.0, "increase"),
    "touchdown_speed_mean_mps": ("touchdown_speed_std_mps", 0.002, 0.0, "increase"),
    "landing_time_mean_s": ("landing_time_std_s", 0.05, 0.0, "increase"),
    "detection_accuracy_pct": ("detection_accuracy_std_pct", 0.1, 0.0, "decrease"),
}
# Row metrics: column -> the resolution floor of its tolerance (a 20 Hz control
# step for times, a millimetre for positions).
ROW_METRICS = {"landing_error_m": 0.001, "landing_error_north_m": 0.001, "landing_error_east_m": 0.001,
               "touchdown_speed_mps": 0.001, "landing_time_s": 0.05, "detection_accuracy": 0.001}
#: Chosen here: on another numeric platform (harness.numerics) a row or group
#: tolerance is this many times the largest change the replay on other numerics
#: made (never below the same-platform tolerance): one replay shows the size of
#: a platform's effect, not its worst case, and a 3x margin stays far below
#: what a real regression moves (the CI gate's test moves a landing by 0.1 m).
PLATFORM_FACTOR = 3.0
#: Chosen here: the largest tolerance each gated mean may have, in its unit, and
#: why. A tolerance past it would let through the changes the gate exists to
#: catch, so a baseline holding one is refused when read, and a group whose own
#: spread asks for more is written ungated with a comment saying so.
MEAN_TOL_MAX = {
    "landing_error_mean_m": (1.0, "the shipped pads are 0.5-1.8 m on a side: a mean that may grow by a metre "
                                  "cannot tell landings on the pad from landings beside it"),
    "touchdown_speed_mean_mps": (0.5, "half the 1.0 m/s at which the dynamics call a first contact a crash"),
    "landing_time_mean_s": (30.0, "the shipped campaigns land in 30-40 s: a mean that may grow by 30 s passes "
                                  "a stack that takes twice as long"),
    "detection_accuracy_pct": (10.0, "a drop of ten points is one frame in ten lost; more lets a detector "
                                     "that fails whole phases of the descent through"),
}
#: Chosen here: the largest row tolerance each row metric may have, and why.
#: Past it a row check no longer catches a changed episode; on the baseline's
#: platform tolerances sit far below (a few mm), and a replay on other numerics
#: that would need more marks the episode platform-sensitive instead.
ROW_TOL_MAX = {
    "landing_error_m": (0.05, "half the 0.1 m move of one landing that the gate must catch"),
    "landing_error_north_m": (0.05, "half the 0.1 m move of one landing that the gate must catch"),
    "landing_error_east_m": (0.05, "half the 0.1 m move of one landing that the gate must catch"),
    "touchdown_speed_mps": (0.2, "a fifth of the 1.0 m/s crash limit"),
    "landing_time_s": (1.0, "20 control steps at 20 Hz"),
    "detection_accuracy": (0.1, "a tenth of the metric's whole range (0-1)"),
}
STORED_METRICS = ("flown", "successes", "landed", "success_rate", "landing_error_mean_m", "landing_error_std_m",
                  "landing_error_median_m", "landing_error_p95_m", "cep50_m", "touchdown_speed_mean_mps",
                  "touchdown_speed_std_mps", "descent_speed_mean_mps", "landing_time_mean_s", "landing_time_std_s",
                  "detection_accuracy_pct", "detection_accuracy_std_pct", "frame_ms_mean", "cpu_percent_mean")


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
    verdict: str  # ok | REGRESSED | CHANGED | improved | moved (n.s.) | missing | skipped | other platform
    replay: str = ""

    @property
    def failed(self) -> bool:
        return self.verdict in ("REGRESSED", "CHANGED", "missing")


@dataclass
class Baseline:
    identity: dict
    tolerances: dict[str, Tolerance]
    row_tolerances: dict[str, dict[str, float]]
    groups: dict[str, dict]
    episodes: dict[str, dict]
    platform_row_tolerances: dict[str, dict[str, float]] = field(default_factory=dict)

    @property
    def platform(self) -> str | None:
        """The numeric platform the baseline was flown on (None: not recorded)."""
        return self.identity.get("numeric_platform")


def stack_label(detector: str, estimator: str, controller: str) -> str:
    return f"{detector} / {estimator} / {controller}"


def group_metrics(df: pd.DataFrame) -> dict[str, dict]:
    out = {ALL: summarize(df)}
    for (d, e, c), g in df.groupby(["detector", "estimator", "controller"], sort=True):
        out[stack_label(d, e, c)] = summarize(g)
    return out


# --- writing ----------------------------------------------------------------------------

def success_can_fail(successes: int, flown: int, alpha: float = SUCCESS_ALPHA) -> bool:
    """Whether Fisher's test can show a drop at ``alpha`` from ``successes`` of
    ``flown`` to none in a run of the same size (the most a run can fall)."""
    return flown > 0 and successes > 0 and two_proportion_test(successes, flown, 0, flown) < alpha


def _mean_tolerance(metric: str, m: dict) -> tuple[float | None, str]:
    """(tolerance, why not) for one gated mean of one group, from its spread."""
    sd_key, floor, lowest, direction = MEANS[metric]
    value, sd = m.get(metric, math.nan), m.get(sd_key, math.nan)
    n = m["landed"] if metric != "detection_accuracy_pct" else m["flown"]
    if not (isinstance(value, float) and math.isfinite(value)):
        return None, "no value"
    if not (math.isfinite(sd) and n >= 2):
        return None, f"no spread from {n} episode(s)"
    tol = max(floor, TOL_STANDARD_ERRORS * sd / math.sqrt(n))
    cap = MEAN_TOL_MAX[metric][0]
    if tol > cap:
        return None, f"its spread asks for a tolerance of {tol:.3g}, past the cap of {cap:g} ({MEAN_TOL_MAX[metric][1]})"
    if direction == "decrease" and value - tol <= lowest:
        return None, f"a drop of {tol:.3g} from {value:.3g} cannot go below {lowest:g}"
    return tol, ""


def _row_tolerances(flown_df: pd.DataFrame) -> dict[str, dict[str, float]]:
    """Stack group -> row metric -> tolerance: ROW_TOL_SPREAD_FRACTION of the
    metric's spread over the group's episodes, floored at its resolution and
    held at its cap (ROW_TOL_MAX: on one platform the rows replay bit for bit,
    so the cap takes nothing a replay needs)."""
    row_tols: dict[str, dict[str, float]] = {}
    for (d, e, c), gdf in flown_df.groupby(["detector", "estimator", "controller"], sort=True):
        tols = row_tols[stack_label(d, e, c)] = {}
        for col, floor in ROW_METRICS.items():
            x = pd.to_numeric(gdf[col], errors="coerce").dropna()
            spread = float(x.std(ddof=1)) if len(x) >= 2 else 0.0
            tols[col] = min(ROW_TOL_MAX[col][0], max(floor, ROW_TOL_SPREAD_FRACTION * spread))
    return row_tols


@dataclass
class PlatformSpread:
    """What a replay of the baseline's episodes on other numerics
    (harness.numerics.other_numerics_env) changed: the other-platform row
    tolerances per stack group, the group means' other-platform tolerances,
    the episodes not comparable across platforms (the replay changed their
    outcome or verdict, or moved a metric so far that its tolerance would pass
    its cap), the comment lines for group means left ungated across platforms,
    and the environment of the replay."""

    row_tolerances: dict[str, dict[str, float]]
    group_tolerances: dict[str, dict[str, float]]
    sensitive: list[str]
    env: dict[str, str]
    notes: list[str] = field(default_factory=list)


def platform_spread(df: pd.DataFrame, other: pd.DataFrame, row_tols: dict, group_tols: dict,
                    env: dict[str, str]) -> PlatformSpread:
    """The PlatformSpread of ``other`` (the same episodes replayed on other
    numerics) against ``df``: each tolerance PLATFORM_FACTOR times the largest
    change, never below the same-platform one and never past the metric's
    cap (ROW_TOL_MAX, MEAN_TOL_MAX): an episode that would need more is
    platform-sensitive, a group mean that would is not gated across platforms."""
    o = other.set_index("episode_id")
    sensitive, deltas = [], {}
    for _, r in df.iterrows():
        eid = r["episode_id"]
        if eid not in o.index:
            raise HarnessError(f"the replay on other numerics has no episode {eid}")
        q = o.loc[eid]
        if q["outcome"] != r["outcome"] or bool(q["success"]) != bool(r["success"]):
            sensitive.append(eid)
            continue
        moved = {col: abs(a - b) for col in ROW_METRICS
                 if math.isfinite(a := _float(r[col])) and math.isfinite(b := _float(q[col]))}
        if any(PLATFORM_FACTOR * d > ROW_TOL_MAX[col][0] for col, d in moved.items()):
            sensitive.append(eid)
            continue
        g = deltas.setdefault(stack_label(r["detector"], r["estimator"], r["controller"]), {})
        for col, d in moved.items():
            g[col] = max(g.get(col, 0.0), d)
    prow = {g: {col: max(t, PLATFORM_FACTOR * deltas.get(g, {}).get(col, 0.0)) for col, t in tols.items()}
            for g, tols in row_tols.items()}
    now, then = group_metrics(other), group_metrics(df)
    pgroup: dict[str, dict[str, float]] = {}
    notes = []
    for g, tols in group_tols.items():
        for m, t in tols.items():
            v = _float(now.get(g, {}).get(m))
            if not math.isfinite(v):
                continue
            pt = max(t, PLATFORM_FACTOR * abs(v - _float(then[g][m])))
            if pt > MEAN_TOL_MAX[m][0]:
                notes.append(f"# {g}: {m} not gated on another platform: the replay on other numerics moved it by "
                             f"{abs(v - _float(then[g][m])):.3g}, a tolerance past the cap of {MEAN_TOL_MAX[m][0]:g}")
                continue
            pgroup.setdefault(g, {})[m] = pt
    return PlatformSpread(prow, pgroup, sorted(sensitive), dict(env), notes)


def replay_on_other_numerics(store, workers: int | None = None) -> tuple[pd.DataFrame, dict[str, str]]:
    """(rows, env): every stored episode of ``store`` (a RunStore) flown again
    on this machine under harness.numerics.other_numerics_env, on a process
    pool whose workers start in that environment. A harness error in the
    replay is an error: its spread would say nothing."""
    from harness.campaign.executors import default_workers, rows_in_env
    from harness.campaign.store import rows_frame
    from harness.numerics import other_numerics_env

    env = other_numerics_env()
    rows = rows_in_env([store.row_spec(r) for r in store.rows()], workers or default_workers(), env)
    bad = [r["episode_id"] for r in rows if r["outcome"] == Outcome.HARNESS_ERROR]
    if bad:
        raise HarnessError(f"the replay on other numerics had harness errors in {', '.join(bad)}")
    return rows_frame(rows), env


def _group_tolerances(groups: dict) -> tuple[dict[str, dict[str, float]], list[str]]:
    """(group -> gated mean -> tolerance, comment lines for what is not gated)."""
    group_tols: dict[str, dict[str, float]] = {}
    notes = []
    for g, m in groups.items():
        if not success_can_fail(m["successes"], m["flown"]):
            notes.append(f"# {g}: success_rate not gated statistically: {m['successes']} successes in {m['flown']} "
                         f"episodes cannot show a drop at alpha {SUCCESS_ALPHA:g} (the rows are compared one by one)")
        if g == ALL:
            continue
        for metric in MEANS:
            tol, why = _mean_tolerance(metric, m)
            if tol is None:
                notes.append(f"# {g}: {metric} not gated: {why}")
                continue
            group_tols.setdefault(g, {})[metric] = tol
    return group_tols, notes


def _tol_line(prefix: str, metric: str, tol: float) -> str:
    key = "max_decrease" if MEANS[metric][3] == "decrease" else "max_increase"
    return f"{prefix}.{metric} = {{{key} = {tol!r}}}"


def _group_lines(groups: dict, group_tols: dict, spread: PlatformSpread | None) -> list[str]:
    lines = []
    for g, m in groups.items():
        lines.append(f'[groups."{g}"]')
        keys = ("flown", "successes", "landed", "success_rate") if g == ALL else STORED_METRICS
        for k in keys:
            v = m[k]
            if isinstance(v, float) and not math.isfinite(v):
                continue
            lines.append(f"{k} = {v!r}")
        lines += [_tol_line("tolerance", metric, tol) for metric, tol in group_tols.get(g, {}).items()]
        if spread is not None:
            lines += [_tol_line("platform_tolerance", metric, tol)
                      for metric, tol in spread.group_tolerances.get(g, {}).items()]
        lines.append("")
    return lines


def _episode_lines(df: pd.DataFrame) -> list[str]:
    lines = []
    for _, r in df.sort_values("episode_id").iterrows():
        lines.append(f'[episodes."{r["episode_id"]}"]')
        lines.append(f"outcome = {r['outcome']!r}")
        lines.append(f"success = {'true' if bool(r['success']) else 'false'}")
        for col in ROW_METRICS:
            v = _float(r[col])
            if not math.isnan(v):
                lines.append(f"{col} = {v!r}")
        lines.append("")
    return lines


def baseline_toml(df: pd.DataFrame, manifest: dict, other: pd.DataFrame | None = None,
                  other_env: dict[str, str] | None = None) -> str:
    """A baseline file (TOML text) from a run's rows and manifest; refuses a
    gate that cannot fail. ``other``: the same episodes replayed on other
    numerics (under ``other_env``), which gives the tolerances for a run on
    another numeric platform (PlatformSpread); without it such a run is
    compared with the same-platform tolerances."""
    campaign = manifest.get("campaign", "?")
    flown_df = df[df["outcome"] != Outcome.HARNESS_ERROR]
    if len(flown_df) < len(df):
        raise HarnessError(f"the run has {len(df) - len(flown_df)} harness error(s): a baseline needs a clean run")
    groups = group_metrics(df)
    group_tols, notes = _group_tolerances(groups)
    row_tols = _row_tolerances(flown_df)
    spread = platform_spread(df, other, row_tols, group_tols, other_env or {}) if other is not None else None
    lines = [f"# Regression baseline of campaign {campaign!r}, written {time.strftime('%Y-%m-%d')}",
             "# by `harness regress RUN_DIR --write-baseline FILE`; tolerances come from this run's own spread",
             "# and, for a run on another numeric platform, from a replay on other numerics",
             "# (harness/report/regress.py, harness/numerics.py), never by hand.", "",
             "[baseline]", f"campaign = {campaign!r}", f"campaign_hash = {manifest.get('campaign_hash', '')!r}",
             f"root_seed = {int(manifest.get('root_seed', 0))}", f"episodes = {len(df)}"]
    if manifest.get("numeric_platform"):
        lines.append(f"numeric_platform = {manifest['numeric_platform']!r}")
    if manifest.get("cpu_model"):
        lines.append(f"cpu_model = {manifest['cpu_model']!r}")
    if spread is not None:
        env = " ".join(f"{k}={v}" for k, v in sorted(spread.env.items()))
        lines += [f"other_numerics = {env!r}",
                  "platform_sensitive = [" + ", ".join(repr(e) for e in spread.sensitive) + "]"]
    lines += ["", "[tolerances]", f"success_rate = {{alpha = {SUCCESS_ALPHA!r}}}", ""]
    for g, tols in row_tols.items():
        lines += [f'[row_tolerances."{g}"]', *(f"{k} = {v!r}" for k, v in tols.items()), ""]
    for g, tols in (spread.row_tolerances if spread is not None else {}).items():
        lines += [f'[platform_row_tolerances."{g}"]', *(f"{k} = {v!r}" for k, v in tols.items()), ""]
    notes = notes + (spread.notes if spread is not None else [])
    lines += notes + ([""] if notes else [])
    return "\n".join(lines + _group_lines(groups, group_tols, spread) + _episode_lines(df))


# --- reading -----------------------------------------------------------------------------

def load_baseline(path: str | Path) -> Baseline:
    p = Path(path)
    data = read_toml(p)
    src = p.name
    known = ("baseline", "tolerances", "row_tolerances", "platform_row_tolerances", "groups", "episodes")
    for k in data:
        if k not in known:
            raise ConfigError(src, k, f"unknown key (expected {', '.join(known)})")
    tol = {}
    for metric, t in data.get("tolerances", {}).items():
        if metric != "success_rate":
            raise ConfigError(src, f"tolerances.{metric}", "unknown key: per-stack tolerances sit in their group "
                                                           "(tolerance.METRIC), written from the baseline's spread")
        tol[metric] = from_dict(Tolerance, t, source=src, path=f"tolerances.{metric}")
        if tol[metric].alpha is None:
            raise ConfigError(src, "tolerances.success_rate", "needs alpha")
    sens = data.get("baseline", {}).get("platform_sensitive", [])
    if not (isinstance(sens, list) and all(isinstance(e, str) for e in sens)):
        raise ConfigError(src, "baseline.platform_sensitive", f"expected a list of episode ids, got {sens!r}")
    row_tols = _row_tolerance_tables(src, data, "row_tolerances")
    platform_row_tols = _row_tolerance_tables(src, data, "platform_row_tolerances")
    groups = data.get("groups", {})
    if not groups:
        raise ConfigError(src, "groups", "missing required table")
    for g, m in groups.items():
        for k, v in m.items():
            if k in ("tolerance", "platform_tolerance"):
                _check_group_tolerances(src, g, m, v, k)
                continue
            if k not in STORED_METRICS:
                raise ConfigError(src, f"groups.{g}.{k}", "unknown metric")
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ConfigError(src, f"groups.{g}.{k}", f"expected a number, got {v!r}")
    alpha = tol["success_rate"].alpha if "success_rate" in tol else SUCCESS_ALPHA
    if "success_rate" in tol and not any(success_can_fail(int(m.get("successes", 0)), int(m.get("flown", 0)), alpha)
                                         for m in groups.values()):
        raise ConfigError(src, "tolerances.success_rate", f"a gate that cannot fail: at alpha {alpha:g} no group "
                                                          "is large enough for Fisher's test to show a drop")
    return Baseline(data.get("baseline", {}), tol, row_tols, groups, data.get("episodes", {}), platform_row_tols)


def _row_tolerance_tables(src: str, data: dict, key: str) -> dict[str, dict[str, float]]:
    """The ``key`` tables (row_tolerances, platform_row_tolerances): stack group -> row metric -> tolerance."""
    out: dict[str, dict[str, float]] = {}
    for g, table in data.get(key, {}).items():
        if not isinstance(table, dict):
            raise ConfigError(src, f"{key}.{g}", "expected a table per stack group")
        for k, v in table.items():
            path = f"{key}.{g}.{k}"
            if k not in ROW_METRICS:
                raise ConfigError(src, path, f"unknown metric; use one of {', '.join(ROW_METRICS)}")
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not v >= 0:
                raise ConfigError(src, path, f"expected a number >= 0, got {v!r}")
            cap, why = ROW_TOL_MAX[k]
            if v > cap:
                raise ConfigError(src, path, f"a gate that cannot fail: a row tolerance of {v:g} is past the cap "
                                             f"of {cap:g} ({why})")
            out.setdefault(g, {})[k] = float(v)
    return out


def _check_group_tolerances(src: str, group: str, m: dict, raw, key: str = "tolerance") -> None:
    if not isinstance(raw, dict):
        raise ConfigError(src, f"groups.{group}.{key}", "expected a table")
    for metric, t in raw.items():
        path = f"groups.{group}.{key}.{metric}"
        if metric not in MEANS:
            raise ConfigError(src, path, f"unknown metric; use one of {', '.join(MEANS)}")
        tol = from_dict(Tolerance, t, source=src, path=path)
        _, _, lowest, direction = MEANS[metric]
        cap, why = MEAN_TOL_MAX[metric]
        if direction == "decrease":
            if tol.max_decrease is None or tol.max_increase is not None:
                raise ConfigError(src, path, "needs max_decrease (and no max_increase: the metric is gated on a drop)")
            if tol.max_decrease > cap:
                raise ConfigError(src, path, f"a gate that cannot fail: a drop of {tol.max_decrease:g} is past the "
                                             f"cap of {cap:g} ({why})")
            if metric in m and float(m[metric]) - tol.max_decrease <= lowest:
                raise ConfigError(src, path, f"a gate that cannot fail: a drop of {tol.max_decrease:g} from "
                                             f"{float(m[metric]):g} cannot go below {lowest:g}")
        else:
            if tol.max_increase is None or tol.max_decrease is not None:
                raise ConfigError(src, path, "needs max_increase (and no max_decrease: the metric is gated on a rise)")
            if tol.max_increase > cap:
                raise ConfigError(src, path, f"a gate that cannot fail: a rise of {tol.max_increase:g} is past the "
                                             f"cap of {cap:g} ({why})")


# --- comparing ---------------------------------------------------------------------------

def compare(df: pd.DataFrame, baseline: str | Path, manifest: dict | None = None,
            replay=lambda episode_id: episode_id) -> list[Check]:
    """Every check of the run's rows against the baseline file: row by row when
    the run has the baseline's campaign hash, statistically always."""
    base = load_baseline(baseline)
    checks = []
    n_err = int((df["outcome"] == Outcome.HARNESS_ERROR).sum())
    if n_err:
        checks.append(Check(ALL, "harness_errors", 0.0, float(n_err), float(n_err), "0", "REGRESSED"))
    same = bool(manifest) and base.identity.get("campaign_hash") and \
        manifest.get("campaign_hash") == base.identity.get("campaign_hash")
    cross = other_platform(base, manifest or {})
    if cross:
        checks.append(Check(ALL, "numeric platform: not the baseline's (other-platform tolerances)", math.nan,
                            math.nan, math.nan, "-", "other platform"))
    if same:
        checks += _compare_rows(df, base, replay, cross)
    checks += _compare_groups(df, base, cross)
    return checks


def other_platform(base: Baseline, manifest: dict) -> bool:
    """Whether the run was flown on another numeric platform than the
    baseline (harness.numerics); a baseline or run that does not say is
    compared as on the same one only when neither says."""
    if base.platform is None:
        return False
    return manifest.get("numeric_platform") != base.platform


def _compare_rows(df: pd.DataFrame, base: Baseline, replay, cross: bool = False) -> list[Check]:
    """One check per baseline episode: the same outcome and verdict, metrics
    within the row tolerances (the other-platform ones when ``cross``)."""
    rows = {r["episode_id"]: r for _, r in df.iterrows()}
    sensitive = set(base.identity.get("platform_sensitive", [])) if cross else set()
    out = []
    for eid, b in sorted(base.episodes.items()):
        r = rows.get(eid)
        if r is None:
            out.append(Check(eid, "episode", math.nan, math.nan, math.nan, "-", "missing", replay(eid)))
            continue
        if eid in sensitive:
            out.append(Check(eid, "not compared on another platform: its replay on other numerics changed its "
                                  "outcome", math.nan, math.nan, math.nan, "-", "skipped"))
            continue
        changes = []
        if r["outcome"] != b.get("outcome"):
            changes.append(f"outcome {b.get('outcome')} -> {r['outcome']}")
        if bool(r["success"]) != bool(b.get("success")):
            changes.append(f"success {b.get('success')} -> {bool(r['success'])}")
        label = stack_label(r["detector"], r["estimator"], r["controller"])
        tols = base.row_tolerances.get(label, {})
        if cross and label in base.platform_row_tolerances:
            tols = base.platform_row_tolerances[label]
        if not tols:
            changes.append("no row tolerances for its stack in the baseline")
        for col, tol in tols.items():
            bv, nv = b.get(col), _float(r[col])
            if bv is None and math.isnan(nv):
                continue
            if bv is None or math.isnan(nv) or abs(nv - float(bv)) > tol:
                changes.append(f"{col} {_num(_float(bv))} -> {_num(nv)} (tolerance {tol:.3g})")
        bv, nv = _float(b.get("landing_error_m")), _float(r["landing_error_m"])
        thr = f"row tol {tols.get('landing_error_m', math.nan):.3g} m" + (" (other platform)" if cross else "")
        if changes:
            out.append(Check(eid, "; ".join(changes), bv, nv, nv - bv, thr, "CHANGED", replay(eid)))
        else:
            out.append(Check(eid, "episode", bv, nv, nv - bv, thr, "ok"))
    return out


def _float(v) -> float:
    """A row value as a float, nan for None / NA / non-numbers."""
    x = pd.to_numeric(pd.Series([v]), errors="coerce").iloc[0]
    return float(x) if pd.notna(x) else math.nan


def _compare_groups(df: pd.DataFrame, base: Baseline, cross: bool = False) -> list[Check]:
    now = group_metrics(df)
    checks = []
    alpha = base.tolerances.get("success_rate", Tolerance(alpha=SUCCESS_ALPHA)).alpha
    for group, b in base.groups.items():
        cur = now.get(group)
        if cur is None:
            checks.append(Check(group, "success_rate", float(b.get("success_rate", math.nan)), math.nan, math.nan,
                                "-", "missing"))
            continue
        if success_can_fail(int(b["successes"]), int(b["flown"]), alpha):
            p = two_proportion_test(int(b["successes"]), int(b["flown"]), int(cur["successes"]), int(cur["flown"]))
            delta = cur["success_rate"] - float(b["success_rate"])
            verdict = "REGRESSED" if (math.isfinite(p) and p < alpha) else ("improved" if delta > 0 else "ok")
            checks.append(Check(group, "success_rate", float(b["success_rate"]), cur["success_rate"], delta,
                                f"alpha {alpha:g} (p={p:.3g})", verdict))
        tols = dict(b.get("tolerance") or {})
        ptols = b.get("platform_tolerance") or {}
        if cross and ptols:  # a mean the replay on other numerics left ungated is not compared across platforms
            tols = dict(ptols)
        for metric, traw in tols.items():
            t = from_dict(Tolerance, traw)
            checks.append(_check_mean(group, metric, t, b, cur))
    return checks


def _check_mean(group: str, metric: str, t: Tolerance, b: dict, cur: dict) -> Check:
    bv, c = float(b[metric]), float(cur[metric])
    if not math.isfinite(c):
        return Check(group, metric, bv, c, math.nan, "-", "missing")
    delta = c - bv
    if t.max_decrease is not None:
        verdict = "REGRESSED" if -delta > t.max_decrease else ("improved" if delta > t.max_decrease else "ok")
        return Check(group, metric, bv, c, delta, f"-{t.max_decrease:.3g}", verdict)
    thr = [f"+{t.max_increase:.3g}"]
    verdict = "ok"
    if delta > t.max_increase:
        verdict = "REGRESSED"
        p = _welch_greater(metric, b, cur)
        if math.isfinite(p):
            thr.append(f"p={p:.3g}")
            if p >= SUCCESS_ALPHA:
                verdict = "moved (n.s.)"
    elif delta < -t.max_increase:
        verdict = "improved"
    return Check(group, metric, bv, c, delta, " / ".join(thr), verdict)


def _welch_greater(metric: str, base: dict, cur: dict) -> float:
    """One-sided p that the run's mean is above the baseline's; nan without stds."""
    sd = MEANS[metric][0]
    sb, sc = float(base.get(sd, math.nan)), float(cur.get(sd, math.nan))
    nb, nc = int(base.get("landed", 0)), int(cur.get("landed", 0))
    if not (math.isfinite(sb) and math.isfinite(sc)) or nb < 2 or nc < 2 or (sb == 0 and sc == 0):
        return math.nan
    from scipy import stats

    return float(stats.ttest_ind_from_stats(float(cur[metric]), sc, nc, float(base[metric]), sb, nb,
                                            equal_var=False, alternative="greater").pvalue)


# --- output ------------------------------------------------------------------------------

def _num(v: float, fmt: str = ".4g") -> str:
    return "-" if not (isinstance(v, (int, float)) and math.isfinite(v)) else format(v, fmt)


def format_table(checks: list[Check]) -> str:
    """The checks as a table; each changed episode's replay command below it."""
    head = ("group", "metric", "baseline", "now", "delta", "threshold", "verdict")
    rows = [head] + [(c.group, c.metric, _num(c.baseline), _num(c.now), _num(c.delta, "+.4g"), c.threshold, c.verdict)
                     for c in checks]
    widths = [max(len(r[i]) for r in rows) for i in range(len(head))]
    lines = ["  ".join(v.ljust(w) for v, w in zip(r, widths)).rstrip() for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    changed = [c for c in checks if c.failed and c.replay]
    if changed:
        lines += ["", "replay the changed episodes:"] + [f"  {c.replay}" for c in changed]
    return "\n".join(lines)


def junit_xml(checks: list[Check], path: str | Path, name: str = "harness.regress") -> Path:
    failures = sum(c.failed for c in checks)
    root = ET.Element("testsuites", tests=str(len(checks)), failures=str(failures))
    suite = ET.SubElement(root, "testsuite", name=name, tests=str(len(checks)), failures=str(failures), errors="0")
    for c in checks:
        case = ET.SubElement(suite, "testcase", classname=f"{name}.{c.group}", name=c.metric)
        if c.verdict == "skipped":
            ET.SubElement(case, "skipped", message=c.metric)
        if c.failed:
            f = ET.SubElement(case, "failure", message=f"{c.metric} {c.verdict}: baseline {_num(c.baseline)}, "
                                                        f"now {_num(c.now)}, delta {_num(c.delta, '+.4g')}, "
                                                        f"threshold {c.threshold}")
            f.text = f"group {c.group}" + (f"; replay: {c.replay}" if c.replay else "")
    p = Path(path)
    tree = ET.ElementTree(root)
    ET.indent(tree)
    tree.write(p, encoding="utf-8", xml_declaration=True)
    return p

