"""Run a campaign: sample its episodes, run the missing ones, store every row.

``run_campaign(spec, out_dir)`` is what ``harness campaign`` calls and what the
tests call directly. It writes the run manifest, runs the episodes that have
no stored row yet (all of them on a fresh run), stores each row as it arrives,
shows a progress bar with ETA and live success rate, and finally merges the
rows into episodes.parquet / episodes.csv.
"""

from __future__ import annotations

import os
import platform
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
from tqdm import tqdm

from harness import __version__
from harness.campaign.executors import TaskResult, execute, run_task
from harness.campaign.sampler import sample_episodes
from harness.campaign.spec import CampaignSpec
from harness.campaign.store import RunStore
from harness.config import to_dict
from harness.episode.result import episode_id
from harness.errors import HarnessError
from harness.external.process import sweep_stale_dirs
from harness.numerics import cpu_model, numeric_platform
from harness.plugins import plugin_folders
from harness.report.metrics import failure_upper_bound
from harness.types import Outcome


@dataclass
class CampaignRun:
    """What a campaign run did: where, how many episodes in all, how many it ran
    now; with ``until_bound``, whether it stopped once the bound was reached."""

    run_dir: Path
    n_episodes: int
    n_ran: int
    wall_s: float
    table: pd.DataFrame
    stopped_at_bound: bool = False


class _BoundReached(Exception):
    """Raised from the result callback to stop the executor (``until_bound``)."""


def manifest_for(spec: CampaignSpec, spec_text: str | None = None, episode_ids: list[str] | None = None,
                 **extra) -> dict:
    """The run manifest: the campaign, its hash and text, the episode ids (by
    default the sampler's), provenance; ``extra`` keys beside them (a search's
    settings, harness.search)."""
    if episode_ids is None:
        episode_ids = [episode_id(e) for e in sample_episodes(spec)]
    return {
        "campaign": spec.name,
        "campaign_hash": spec.hash(),
        "campaign_spec": to_dict(spec),
        "campaign_source": spec.source,
        "campaign_text": spec_text,
        "root_seed": spec.root_seed,
        "n_episodes": len(episode_ids),
        "episode_ids": list(episode_ids),
        "version": __version__,
        **git_provenance(),
        "python": sys.version.split()[0],
        "host": platform.node(),
        "numeric_platform": numeric_platform(),
        "plugin_paths": plugin_folders(i.name for g in spec.stack_groups
                                       for i in (*g.detectors, *g.estimators, *g.controllers)),
        "cpu_model": cpu_model(),
        "cpus": os.cpu_count(),
        "created_unix_s": time.time(),
        **extra,
    }


def open_run(run_dir: Path, spec: CampaignSpec, resume: bool, manifest: Callable[[], dict],
             same: Callable[[dict], str | None] = lambda old: None) -> RunStore:
    """The store of run ``run_dir``: a new one (written with ``manifest()``), or,
    with ``resume``, the existing run of the same campaign. ``same(old_manifest)``
    may name a further difference that makes resuming wrong (None: none)."""
    store = RunStore(run_dir)
    if store.exists():
        old = store.manifest()
        if not resume:
            raise HarnessError(f"{run_dir} already holds a run of {old.get('campaign')!r}; pass --resume to finish it or choose another --out")
        if old.get("campaign_hash") != spec.hash():
            raise HarnessError(
                f"{run_dir} holds campaign {old.get('campaign')!r} with hash {old.get('campaign_hash')}, "
                f"not this spec ({spec.hash()}); --resume needs the same campaign"
            )
        why = same(old)
        if why:
            raise HarnessError(f"{run_dir}: {why}")
    elif run_dir.exists() and any(run_dir.iterdir()):
        raise HarnessError(f"{run_dir} exists and is not a campaign run; choose another --out")
    else:
        store.create(manifest())
    return store


def git_provenance() -> dict:
    """{"git_commit", "git_dirty"} of the harness checkout (None outside one):
    provenance for figures recorded from a run."""
    from harness.bench_all import git_state

    commit, dirty = git_state()
    return {"git_commit": commit, "git_dirty": dirty}


def default_run_dir(spec: CampaignSpec) -> Path:
    return Path("reports") / "runs" / spec.name


def run_campaign(
    spec: CampaignSpec,
    out_dir: str | Path | None = None,
    executor: str = "pool",
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    retry_errors: bool = False,
    task: Callable[[object], TaskResult] = run_task,
    spec_text: str | None = None,
    progress: bool = True,
    until_bound: float | None = None,
) -> CampaignRun:
    """Run (or resume) campaign ``spec`` into ``out_dir``.

    resume: run only the episodes without a stored row. retry_errors: with
    resume, also rerun episodes stored as HARNESS_ERROR (a harness failure since fixed,
    e.g. a checkpoint that was missing); their rows are replaced atomically.
    A stored HARNESS_ERROR row is kept out of every rate; ``harness campaign``
    exits non-zero while any remains.
    until_bound: stop as soon as the exact one-sided 95 % upper bound of the
    failure probability over the flown episodes falls below this (0..1); the
    episodes not run stay unstored (``--resume`` runs them). Which episodes
    had finished by then depends on the executor's completion order; each
    stored row is the same as ever.
    """
    run_dir = Path(out_dir) if out_dir is not None else default_run_dir(spec)
    episodes = sample_episodes(spec)
    store = open_run(run_dir, spec, resume, lambda: manifest_for(spec, spec_text, [episode_id(e) for e in episodes]))
    todo, kept = _pending(episodes, store.rows(), retry_errors)
    finished = len(episodes) - len(todo)
    bar = tqdm(total=len(episodes), initial=finished, desc=spec.name, unit="ep", disable=not progress,
               file=sys.stderr, dynamic_ncols=True, smoothing=0.1)
    tally = _Tally(kept, until_bound)

    def on_result(res: TaskResult) -> None:
        store.put(res.row, res.telemetry, res.files)
        tally.add(res.row)
        if tally.n:
            bar.set_postfix_str(f"success {100.0 * tally.ok / tally.n:.0f}%", refresh=False)
        bar.update(1)
        if tally.below_bound():
            raise _BoundReached()

    t0 = time.perf_counter()
    stopped = False
    try:
        if tally.below_bound():
            todo = []  # a resumed run already below the bound
            stopped = True
        execute(executor, todo, on_result, task=task, workers=workers, scheduler=scheduler)
    except _BoundReached:
        stopped = True
    finally:
        bar.close()
        table = store.merge()
        sweep_stale_dirs()  # the stack folders of workers that died (a killed worker cannot remove its own)
    n_ran = len(store.done_ids()) - finished if stopped else len(todo)
    return CampaignRun(run_dir, len(episodes), n_ran, time.perf_counter() - t0, table, stopped)


def _pending(episodes: list, stored: list[dict], retry_errors: bool) -> tuple[list, list[dict]]:
    """(the episodes still to run, the stored rows kept): an episode is done when
    it has a stored row, unless ``retry_errors`` and that row is a HARNESS_ERROR."""
    done = {r["episode_id"] for r in stored if not (retry_errors and r["outcome"] == Outcome.HARNESS_ERROR)}
    todo = [e for e in episodes if episode_id(e) not in done]
    kept = [r for r in stored if r["episode_id"] in done]
    return todo, kept


class _Tally:
    """Successes ``ok`` over flown episodes ``n`` (HARNESS_ERROR rows left out),
    and whether the failure bound has fallen below ``until_bound`` (None: never)."""

    def __init__(self, kept: list[dict], until_bound: float | None):
        self.ok = sum(bool(r.get("success")) for r in kept)
        self.n = sum(r["outcome"] != Outcome.HARNESS_ERROR for r in kept)
        self.until_bound = until_bound

    def add(self, row: dict) -> None:
        self.n += row.get("outcome") != Outcome.HARNESS_ERROR
        self.ok += bool(row.get("success"))

    def below_bound(self) -> bool:
        return self.until_bound is not None and bool(self.n) and \
            failure_upper_bound(self.n - self.ok, self.n) < self.until_bound
