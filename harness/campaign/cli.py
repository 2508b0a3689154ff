"""``harness campaign SPEC``: run a Monte-Carlo campaign and write its report."""

from __future__ import annotations

import os
from pathlib import Path

import click

from harness import paths
from harness.campaign.executors import EXECUTORS, require_dask
from harness.campaign.sampler import sample_episodes
from harness.campaign.spec import load_campaign
from harness.config import read_text
from harness.errors import HarnessError
from harness.types import Outcome


class HarnessFault(HarnessError):
    """Some episodes hit a fault of the harness itself: every finished row is
    stored and reported, and the command exits 3 so CI cannot miss it."""

    exit_code = 3


class StackNeverFlew(HarnessError):
    """Every flown episode ended in a stack error: the stack under test raised
    (or broke its contract) before it could land once, so the campaign
    measured nothing about landing. Its rows are stored and reported; the
    command exits 1, as a failed check does, so a script cannot take the run
    for a measurement."""

    exit_code = 1


def _warn_checkpoints(cspec) -> None:
    """Repeat, on stderr, the readiness warnings of every detector checkpoint
    the campaign flies (harness.perception.readiness): advice, never a refusal."""
    if not cspec.checkpoints:
        return
    from harness.perception.readiness import checkpoint_warnings

    for path, sites in _by_path(cspec.checkpoints).items():
        try:
            warnings = checkpoint_warnings(path)
        except HarnessError:  # a plug-in's own checkpoint format: not ours to judge
            continue
        for w in warnings:
            click.echo(f"warning: {_shown(path)} ({', '.join(sites)}): {w}", err=True)


def _shown(path: str) -> str:
    """A checkpoint's path as a reader finds it: relative to the shipped data when it is shipped."""
    p = Path(path).resolve()
    try:
        return f"{p.relative_to(paths.SHIPPED_ROOT.resolve())} (shipped)"
    except ValueError:
        return str(path)


def _by_path(pairs) -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    for site, path in pairs:
        out.setdefault(path, []).append(site)
    return out


@click.command("campaign")
@click.argument("spec", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Run directory (default: reports/runs/<campaign name>).")
@click.option("--workers", type=click.IntRange(1, 1024), default=os.cpu_count() or 1, show_default=True,
              help="Worker processes (pool and local Dask).")
@click.option("--executor", type=click.Choice(EXECUTORS), default="pool", show_default=True)
@click.option("--scheduler", default=None, metavar="tcp://HOST:PORT",
              help="Use an existing Dask cluster (implies --executor dask).")
@click.option("--resume", is_flag=True, help="Run only the episodes that have no stored row yet.")
@click.option("--retry-errors", is_flag=True, help="With --resume: also rerun episodes stored as HARNESS_ERROR.")
@click.option("--no-report", is_flag=True, help="Store rows only; skip report.html.")
@click.option("--until-bound", type=click.FloatRange(0.0, 1.0, min_open=True, max_open=True), default=None,
              metavar="P", help="Stop once the 95% upper bound of the failure probability falls below P.")
@click.option("--quiet", is_flag=True, help="No progress bar.")
@click.option("--ulog-failed", is_flag=True,
              help="Also write each failed episode's telemetry as a PX4 ULog, RUN/ulog/<episode_id>.ulg.")
@click.option("--explain", is_flag=True,
              help="Check SPEC and print every campaign key and parameter (unit, range, default, doc) "
                   "and how SPEC sets it; run nothing.")
def campaign_cmd(spec, out_dir, workers, executor, scheduler, resume, retry_errors, no_report, until_bound, quiet,
                 ulog_failed, explain):
    """Run campaign SPEC (a TOML file or a campaign's name) and write its results and report.

    A name is looked up as scenes/campaigns/NAME.toml in HARNESS_PATH, then in the shipped campaigns."""
    spec = paths.campaign_file(spec)
    cspec = load_campaign(spec)  # a malformed spec stops here, before anything is written
    sample_episodes(cspec)  # so does a combination of values no episode can fly
    if explain:
        from harness.campaign.explain import explain as explain_lines

        click.echo("\n".join(explain_lines(cspec)))
        return
    if scheduler:
        executor = "dask"
    if executor == "dask":
        require_dask()
    _warn_checkpoints(cspec)
    from harness.campaign.runner import run_campaign  # pandas and scipy: only once something flies

    run = run_campaign(cspec, out_dir, executor=executor, workers=workers, scheduler=scheduler,
                       resume=resume, retry_errors=retry_errors, spec_text=read_text(spec), progress=not quiet,
                       until_bound=until_bound)
    t = run.table
    outcome = t["outcome"]
    errors = int((outcome == Outcome.HARNESS_ERROR).sum())
    flown = len(t) - errors
    ok = int(t["success"].fillna(False).astype(bool).sum())
    landed = int(outcome.isin([o for o in Outcome if o.landed]).sum())
    stack = int((outcome == Outcome.STACK_ERROR).sum())
    click.echo(f"{run.run_dir}: {len(t)}/{run.n_episodes} episodes stored ({run.n_ran} run now in {run.wall_s:.1f} s); "
               f"success {ok}/{flown} (landed anywhere {landed}), {stack} stack errors, {errors} harness errors")
    if until_bound is not None:
        click.echo(bound_message(run, until_bound, flown, flown - ok))
    if ulog_failed:
        click.echo(f"ULogs of {len(write_failed_ulogs(run.run_dir))} failed episode(s) in {run.run_dir / 'ulog'}")
    if not no_report:
        from harness.report.build import write_report

        path = write_report(run.run_dir)
        click.echo(f"report: {path}")
    if errors:
        where = "the report and the rows" if not no_report else "the stored rows"
        raise HarnessFault(f"{errors} episode(s) ended in a harness error (not counted in any rate); "
                           f"their tracebacks are in {where}; fix and rerun with --resume --retry-errors")
    if flown and stack == flown:
        first = t[outcome == Outcome.STACK_ERROR].sort_values("episode_id").iloc[0]
        raise StackNeverFlew(f"every one of the {flown} flown episodes ended in a stack error: the stack under test "
                             f"never landed; the first ({first['episode_id']}): {first['reason']}")


def write_failed_ulogs(run_dir: Path) -> list[Path]:
    """Each stored episode that did not succeed (a harness error included), its
    stored telemetry as a ULog in RUN/ulog/ (harness.episode.ulog)."""
    from harness.campaign.store import RunStore
    from harness.episode.ulog import write_ulog

    store, out = RunStore(run_dir), []
    for row in store.rows():
        telemetry = store.telemetry(row["episode_id"])
        if str(row.get("success")).strip().lower() != "true" and telemetry is not None:
            out.append(write_ulog(telemetry, row, Path(run_dir) / "ulog" / f"{row['episode_id']}.ulg"))
    return out


def bound_message(run, until_bound: float, flown: int, failures: int) -> str:
    """What ``--until-bound`` achieved, in words."""
    from harness.report.metrics import failure_sentence, failure_upper_bound

    if run.stopped_at_bound:
        return f"stopped at the bound: {failure_sentence(failures, flown)} (target {100 * until_bound:g} %)"
    best = failure_upper_bound(0, run.n_episodes)
    if best >= until_bound:
        return (f"the budget cannot reach the bound: even with no failure in all {run.n_episodes} episodes the "
                f"95 % bound would be {100 * best:.1f} %, not below {100 * until_bound:g} %; raise `episodes`")
    return f"not below the bound after the whole budget: {failure_sentence(failures, flown)} (target {100 * until_bound:g} %)"
