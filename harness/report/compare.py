"""``harness compare RUN_A RUN_B``: the paired comparison of two runs of the same
episodes (same spec and seeds) with different stacks or versions.

Episodes are paired by id and must have flown the same conditions (site,
illumination, wind, start, navigation, latency, faults: every spec column but
the stack's names); a pair that differs is an error, not a silent mismatch.
Then, over the pairs where both runs flew (no harness error):

- success: McNemar's exact test, i.e. a two-sided binomial test on the
  discordant pairs (A succeeded and B failed, or the reverse), with the
  one-sided p that B is worse beside it (scipy.stats.binomtest);
- landing error: the Wilcoxon signed-rank test on the pairs where both
  landed (scipy.stats.wilcoxon), with the median of B - A, m;
- the episodes whose verdict flipped, each with the commands that replay it
  from both runs.

``--fail-if-worse`` makes it a gate: exit 1 when B's success is worse with
one-sided p below ``--alpha``.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import click
import numpy as np
import pandas as pd
from scipy import stats

from harness.campaign.store import RunStore
from harness.episode.result import SPEC_COLUMNS
from harness.errors import HarnessError
from harness.report.metrics import LANDED, mcnemar_exact_p, require_verdict
from harness.types import Outcome

#: The spec columns that name the stack, not the conditions: they may differ between the runs.
STACK_COLUMNS = ("detector", "estimator", "controller")
#: The columns a pair must agree on (the conditions it flew).
CONDITION_COLUMNS = tuple(c for c in SPEC_COLUMNS if c not in STACK_COLUMNS + ("episode_id",))


class WorseFound(HarnessError):
    """B is significantly worse than A: exit 1 (a gate)."""

    exit_code = 1


@dataclass
class Comparison:
    pairs: int
    a_successes: int
    b_successes: int
    a_only: int  # A succeeded, B failed
    b_only: int  # B succeeded, A failed
    mcnemar_p: float
    b_worse_p: float
    error_pairs: int
    error_median_diff_m: float
    wilcoxon_p: float
    flipped: list[dict] = field(default_factory=list)


def _rows(run_dir: Path) -> pd.DataFrame:
    df = RunStore(run_dir).merge()
    if df.empty:
        raise HarnessError(f"{run_dir}: no stored episodes")
    require_verdict(df)
    return df.set_index("episode_id")


def _same(a, b) -> bool:
    if pd.isna(a) and pd.isna(b):
        return True
    if isinstance(a, (int, float, np.number)) and isinstance(b, (int, float, np.number)):
        return math.isclose(float(a), float(b), rel_tol=0.0, abs_tol=1e-12)
    return a == b


def paired(a: pd.DataFrame, b: pd.DataFrame) -> pd.Index:
    """The episode ids both runs hold, after checking that each pair flew the same conditions."""
    ids = a.index.intersection(b.index)
    if ids.empty:
        raise HarnessError("the two runs share no episode id: compare runs of the same spec and seeds")
    for eid in ids:
        for col in CONDITION_COLUMNS:
            if col in a.columns and col in b.columns and not _same(a.at[eid, col], b.at[eid, col]):
                va, vb = (v.item() if hasattr(v, "item") else v for v in (a.at[eid, col], b.at[eid, col]))
                raise HarnessError(f"episode {eid} is not a pair: {col} is {va!r} in A and {vb!r} in B "
                                   "(compare runs of the same spec and seeds)")
    return ids


def compare_runs(run_a: Path, run_b: Path, replay=lambda run, eid: f"harness run --from {run} --episode {eid}") -> Comparison:
    a, b = _rows(run_a), _rows(run_b)
    ids = paired(a, b)
    flown = [e for e in ids if a.at[e, "outcome"] != Outcome.HARNESS_ERROR and b.at[e, "outcome"] != Outcome.HARNESS_ERROR]
    sa = np.array([bool(a.at[e, "success"]) for e in flown])
    sb = np.array([bool(b.at[e, "success"]) for e in flown])
    a_only, b_only = int((sa & ~sb).sum()), int((~sa & sb).sum())
    n_disc = a_only + b_only
    mcnemar = mcnemar_exact_p(a_only, n_disc)
    worse = float(stats.binomtest(a_only, n_disc, 0.5, alternative="greater").pvalue) if n_disc else 1.0
    both = [e for e in flown if a.at[e, "outcome"] in LANDED and b.at[e, "outcome"] in LANDED]
    diff = np.array([float(b.at[e, "landing_error_m"]) - float(a.at[e, "landing_error_m"]) for e in both])
    if len(diff) and np.any(diff != 0):
        wil = float(stats.wilcoxon(diff).pvalue)
    else:
        wil = 1.0 if len(diff) else math.nan
    flipped = [{"episode_id": e, "a": a.at[e, "outcome"], "b": b.at[e, "outcome"],
                "a_success": bool(a.at[e, "success"]), "b_success": bool(b.at[e, "success"]),
                "replay_a": replay(run_a, e), "replay_b": replay(run_b, e)}
               for e, x, y in zip(flown, sa, sb) if x != y]
    return Comparison(len(flown), int(sa.sum()), int(sb.sum()), a_only, b_only, mcnemar, worse, len(both),
                      float(np.median(diff)) if len(diff) else math.nan, wil, flipped)


def format_comparison(c: Comparison, run_a: Path, run_b: Path) -> str:
    lines = [f"A: {run_a}", f"B: {run_b}",
             f"{c.pairs} paired episodes: success A {c.a_successes}/{c.pairs}, B {c.b_successes}/{c.pairs}",
             f"discordant pairs: {c.a_only} only A succeeded, {c.b_only} only B succeeded; "
             f"McNemar exact p = {c.mcnemar_p:.3g} (B worse, one-sided: p = {c.b_worse_p:.3g})"]
    if c.error_pairs:
        lines.append(f"landing error, {c.error_pairs} pairs where both landed: median B - A {c.error_median_diff_m:+.3f} m, "
                     f"Wilcoxon signed-rank p = {c.wilcoxon_p:.3g}")
    if c.flipped:
        lines.append("flipped episodes:")
        for f in c.flipped:
            lines.append(f"  {f['episode_id']}: A {f['a']} -> B {f['b']}")
            lines.append(f"    {f['replay_a']}")
            lines.append(f"    {f['replay_b']}")
    return "\n".join(lines)


@click.command("compare")
@click.argument("run_a", type=click.Path(file_okay=False, path_type=Path))
@click.argument("run_b", type=click.Path(file_okay=False, path_type=Path))
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
@click.option("--fail-if-worse", is_flag=True, help="Exit 1 when B's success is worse with one-sided p < --alpha.")
@click.option("--alpha", type=click.FloatRange(0.0, 1.0, min_open=True), default=0.05, show_default=True)
def compare_cmd(run_a, run_b, as_json, fail_if_worse, alpha):
    """Paired comparison of RUN_A and RUN_B (the same episodes, two stacks or versions)."""
    c = compare_runs(run_a, run_b)
    click.echo(json.dumps(asdict(c)) if as_json else format_comparison(c, run_a, run_b))
    if fail_if_worse and c.b_worse_p < alpha:
        raise WorseFound(f"B is worse than A: {c.a_only} episodes only A landed on the pad, {c.b_only} only B "
                         f"(one-sided p = {c.b_worse_p:.3g} < {alpha:g})")
