"""``harness report RUN_DIR`` and ``harness regress RUN_DIR --baseline FILE``."""

from __future__ import annotations

from pathlib import Path

import click

from harness.campaign.store import RunStore
from harness.errors import HarnessError


class RegressionFound(HarnessError):
    """The gate failed: printed as one line, exit status 1 (CI fails the job)."""

    exit_code = 1


@click.command("report")
@click.argument("run_dir", type=click.Path(file_okay=False, path_type=Path))
def report_cmd(run_dir):
    """Regenerate RUN_DIR's report (report.html, episodes.csv, summary.csv) from its stored rows."""
    from harness.report.build import write_report

    click.echo(f"report: {write_report(run_dir)}")


@click.command("regress")
@click.argument("run_dir", type=click.Path(file_okay=False, path_type=Path))
@click.option("--baseline", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Baseline TOML to compare with (e.g. reports/baselines/ci.toml).")
@click.option("--junit", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="JUnit XML output (default: RUN_DIR/regress.xml).")
@click.option("--write-baseline", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Instead of comparing, write a baseline from RUN_DIR to this file.")
@click.option("--platform-replay/--no-platform-replay", default=True, show_default=True,
              help="With --write-baseline: fly RUN_DIR's episodes again on other numerics (harness/numerics.py) "
                   "for the tolerances of a run on another CPU or library build.")
@click.option("--workers", type=click.IntRange(min=1), default=None, help="Processes for the platform replay.")
def regress_cmd(run_dir, baseline, junit, write_baseline, platform_replay, workers):
    """Compare RUN_DIR with a baseline; exit 1 on a regression.

    Row by row (each episode's outcome, verdict and metrics) when RUN_DIR ran
    the baseline's campaign with the same seeds; statistically always.
    """
    from harness.report.build import replay_command
    from harness.report.regress import baseline_toml, compare, format_table, junit_xml, replay_on_other_numerics

    store = RunStore(run_dir)
    manifest = store.manifest()
    df = store.merge()
    if df.empty:
        raise HarnessError(f"{run_dir}: no stored episodes")
    if len(df) < manifest.get("n_episodes", 0):
        raise HarnessError(f"{run_dir}: only {len(df)} of {manifest['n_episodes']} episodes stored; finish it with --resume first")
    if write_baseline is not None:
        other, env = replay_on_other_numerics(store, workers) if platform_replay else (None, None)
        write_baseline.write_text(baseline_toml(df, manifest, other, env))
        replayed = f", replayed on other numerics ({len(other)} episodes)" if other is not None else ""
        click.echo(f"baseline: {write_baseline} ({len(df)} episodes{replayed})")
        return
    if baseline is None:
        raise HarnessError("regress needs --baseline FILE (or --write-baseline FILE)")
    checks = compare(df, baseline, manifest, replay=lambda eid: replay_command(Path(run_dir), eid))
    click.echo(format_table(checks))
    if any(c.verdict == "other platform" for c in checks):
        from harness.report.regress import load_baseline

        click.echo(f"numeric platform of the baseline: {load_baseline(baseline).platform}\n"
                   f"numeric platform of this run:     {manifest.get('numeric_platform')}")
    xml = junit_xml(checks, junit or Path(run_dir) / "regress.xml")
    bad = [c for c in checks if c.failed]
    rows = sum(1 for c in checks if c.metric == "episode" or c.threshold.startswith("row tol"))
    mode = f"{rows} episodes compared row by row, " if rows else "statistical only (other seeds or spec), "
    summary = f"{len(bad)} regression(s) in {len(checks)} checks ({mode}against {baseline}); JUnit: {xml}"
    if bad:
        raise RegressionFound(summary)
    click.echo(summary)
