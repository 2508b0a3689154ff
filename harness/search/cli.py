"""``harness search SPEC --budget N --out DIR``: look for the campaign's failures."""

from __future__ import annotations

import json
import os
from pathlib import Path

import click

from harness import paths
from harness.campaign.executors import EXECUTORS, require_dask
from harness.campaign.sampler import sample_episodes
from harness.campaign.spec import load_campaign
from harness.config import read_text
from harness.errors import HarnessError
from harness.search.confirm import confirm, require_pem
from harness.search.search import DEFAULT_SHRINK_BUDGET, SAMPLERS, check_settings, run_search
from harness.search.shrink import DEFAULT_STEPS_PER_DIMENSION


def _fmt(v) -> str:
    return f"{v:.3g}" if isinstance(v, float) else str(v)


def _n(k: int, word: str) -> str:
    return f"{k} {word}{'' if k == 1 else 's'}"


def format_summary(s: dict) -> list[str]:
    """The search's result in lines, as the command prints it."""
    rate = s["failures_per_episode"]
    lines = [f"{s['run_dir']}: {s['sampler']} search, {s['episodes']} episodes: {_n(s['failures_found'], 'failure')} "
             f"({100 * rate:.1f} % of episodes; {s['distinct_failures']} distinct), lowest margin "
             f"{_fmt(s['min_margin'])}; shrinking spent {s['shrink_episodes']} episodes"
             if rate is not None else f"{s['run_dir']}: no episode flown"]
    for f in s["shrunk"]:
        changed = ", ".join(f"{k} {_fmt(c['shrunk'])} (nominal {_fmt(c['nominal'])})" for k, c in f["changed"].items())
        lines.append(f"  {f['episode_id']} -> {f['shrunk_id']}{'' if f['complete'] else ' (shrink budget spent)'}: "
                     f"{f['kind']}, margin {_fmt(f['shrunk_margin'])}; off nominal: {changed or 'nothing'}")
        lines.append(f"    {f['replay']}")
    if s["not_shrunk"]:
        lines.append(f"  not shrunk (shrink budget spent): {', '.join(s['not_shrunk'])}")
    if "rendered_confirmation" in s:
        c = s["rendered_confirmation"]
        lines.append(f"rendered confirmation (the real detector, same seeds): {c['kept']} of {c['confirmed']} "
                     "failures kept")
        lines += [f"  {i}: rendered {e['outcome']}, {'kept' if e['kept'] else 'the PEM alone'}"
                  for i, e in c["episodes"].items()]
    if "random" in s:
        r = s["random"]
        rate_r = r["failures_per_episode"] or 0.0
        lines.append(f"random sampling, same space, budget and seed ({r['run_dir']}): {_n(r['failures_found'], 'failure')} "
                     f"in {r['episodes']} episodes ({100 * rate_r:.1f} %); {s['ratio_text']}")
    return lines


@click.command("search")
@click.argument("spec", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--budget", type=int, default=60, show_default=True, help="Episodes the search may fly.")
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Run directory (default: reports/runs/<campaign name>-search).")
@click.option("--sampler", default="tpe", show_default=True, help=f"Optuna sampler: {' | '.join(SAMPLERS)}.")
@click.option("--batch", type=int, default=None, help="Trials asked and flown together [default: --workers; 1 serially].")
@click.option("--shrink-budget", type=int, default=DEFAULT_SHRINK_BUDGET, show_default=True,
              help="Further episodes shrinking the distinct failures may fly (0: no shrinking).")
@click.option("--shrink-steps", type=int, default=DEFAULT_STEPS_PER_DIMENSION, show_default=True,
              help="Episodes per parameter while shrinking (the jump to nominal, then halvings).")
@click.option("--compare-random", is_flag=True,
              help="Also fly the same budget with random sampling (same space and seed) into OUT/random and report the ratio.")
@click.option("--workers", type=int, default=os.cpu_count() or 1, show_default=True,
              help="Worker processes (pool and local Dask).")
@click.option("--executor", default="pool", show_default=True, help=f"{' | '.join(EXECUTORS)}")
@click.option("--scheduler", default=None, metavar="tcp://HOST:PORT", help="Use an existing Dask cluster (implies --executor dask).")
@click.option("--resume", is_flag=True, help="Finish a search killed half-way: stored episodes are read back, not flown.")
@click.option("--no-report", is_flag=True, help="Store rows only; skip report.html.")
@click.option("--confirm-rendered", is_flag=True,
              help="For a campaign flying the PEM: fly every reported failure again rendered, with the real detector.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
@click.option("--quiet", is_flag=True, help="No progress bar.")
def search_cmd(spec, budget, out_dir, sampler, batch, shrink_budget, shrink_steps, compare_random, workers, executor,
               scheduler, resume, no_report, confirm_rendered, as_json, quiet):
    """Search the space of campaign SPEC (a TOML file or a campaign's name) for the episodes closest to failing
    (and failing), and shrink each distinct failure toward the campaign's nominal values."""
    if scheduler:
        executor = "dask"
    if executor == "dask":
        require_dask()
    check_settings(budget, sampler, batch, shrink_budget, shrink_steps, executor, workers)
    spec = paths.campaign_file(spec)
    cspec = load_campaign(spec)  # a malformed spec stops here, before anything is written
    sample_episodes(cspec)  # so does a combination of values no episode can fly
    if confirm_rendered:
        require_pem(cspec)
    res = run_search(cspec, out_dir, budget=budget, sampler=sampler, batch=batch, executor=executor, workers=workers,
                     scheduler=scheduler, shrink_budget=shrink_budget, shrink_steps=shrink_steps, resume=resume,
                     spec_text=read_text(spec), progress=not quiet and not as_json, compare_random=compare_random)
    s = res.summary
    if confirm_rendered:
        s["rendered_confirmation"] = confirm(res.run_dir, s, workers)
    report = None
    if not no_report:
        from harness.report.build import write_report

        report = write_report(res.run_dir)
        if "random" in s:
            write_report(Path(s["random"]["run_dir"]))
    if as_json:
        click.echo(json.dumps({**s, "report": str(report) if report else None}))
    else:
        for line in format_summary(s):
            click.echo(line)
        if report:
            click.echo(f"report: {report}")
    if s["harness_errors"]:
        from harness.campaign.cli import HarnessFault

        raise HarnessFault(f"{s['harness_errors']} episode(s) ended in a harness error (not counted); "
                           "their tracebacks are in the stored rows; fix and rerun with --resume")
    if not s["episodes"]:
        raise HarnessError("no trial could fly: every parameter set the search asked for was invalid")
