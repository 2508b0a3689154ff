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
def regress_cmd(run_dir, baseline, junit, write_baseline):
    """Compare RUN_DIR with a baseline; exit 1 on a regression."""
    from harness.report.regress import baseline_toml, compare, format_table, junit_xml

    store = RunStore(run_dir)
    manifest = store.manifest()
    df = store.merge()
    if df.empty:
        raise HarnessError(f"{run_dir}: no stored episodes")
    if write_baseline is not None:
        tolerances = None
        if write_baseline.is_file():  # re-baselining keeps the file's own tolerances
            from harness.config import to_dict
            from harness.report.regress import load_baseline

            tolerances = {k: {a: b for a, b in to_dict(t).items() if b is not None}
                          for k, t in load_baseline(write_baseline)[0].items()}
        write_baseline.write_text(baseline_toml(df, manifest.get("campaign", "?"), tolerances))
        click.echo(f"baseline: {write_baseline} ({len(df)} episodes)")
        return
    if baseline is None:
        raise HarnessError("regress needs --baseline FILE (or --write-baseline FILE)")
    if len(df) < manifest.get("n_episodes", 0):
        raise HarnessError(f"{run_dir}: only {len(df)} of {manifest['n_episodes']} episodes stored; finish it with --resume first")
    checks = compare(df, baseline)
    click.echo(format_table(checks))
    xml = junit_xml(checks, junit or Path(run_dir) / "regress.xml")
    bad = [c for c in checks if c.failed]
    summary = f"{len(bad)} regression(s) in {len(checks)} checks against {baseline}; JUnit: {xml}"
    if bad:
        raise RegressionFound(summary)
    click.echo(summary)
