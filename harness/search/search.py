"""``run_search``: an adaptive search of a campaign's space for its failures.

Optuna proposes parameter sets (ask), the campaign executors fly them as
ordinary episodes in batches, and each episode's robustness margin
(harness.verdict.robustness_margin: negative exactly on a failure) goes back
(tell), lowest first. Trials are told in trial order, never in completion
order, and the sampler is seeded from the campaign's root seed (its "search"
stream), so a search gives the same episodes whichever executor flies them,
and ``--resume`` re-asks the same trials and reads back the stored rows
instead of flying them again.

Episode ids and seeds: trial k is episode k of the campaign's root seed (id
``ROOT-0000k``, seeded ``SeedSequence(root, (k,))`` as any episode); the
shrinking steps (harness.search.shrink) follow from index ``budget`` on. Every
row is stored through the campaign store with four more columns:
``search_role`` (trial | shrink | shrunk: a shrinking step, and the minimal
failing episode of a shrink), ``shrunk_from`` (the trial it shrinks),
``robustness_margin`` and ``search_values`` (the dimension values, JSON).
``search.json`` beside the rows holds the summary the CLI prints and the
report's "Failures found" section reads.
"""

from __future__ import annotations

import json
import math
import sys
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from harness.campaign.executors import EXECUTORS, TaskResult, open_executor, run_task
from harness.campaign.runner import manifest_for, open_run
from harness.campaign.spec import CampaignSpec
from harness.campaign.store import RunStore, atomic_write_bytes
from harness.episode.result import episode_id
from harness.errors import HarnessError
from harness.search.shrink import DEFAULT_STEPS_PER_DIMENSION, Shrinker, distinct_failures, failure_kind, values_of
from harness.search.space import SearchSpace
from harness.seeding import Streams
from harness.types import Outcome
from harness.verdict import robustness_margin

SAMPLERS = ("tpe", "cmaes", "random")
SEARCH_FILE = "search.json"
#: Chosen here: episodes shrinking may spend by default: two failures of a
#: ten-dimension space, where most parameters jump to nominal in one episode
#: and a few need the full three steps (measured on scenes/campaigns/search.toml).
DEFAULT_SHRINK_BUDGET = 40
#: Chosen here: TPE's random start, Optuna's default of 10 trials, but at most
#: a quarter of the budget, so a small budget still gets to exploit.
TPE_STARTUP_TRIALS = 10


@dataclass
class SearchResult:
    run_dir: Path
    summary: dict


def search_seed(root_seed: int) -> int:
    """The sampler's seed: the campaign root seed's "search" stream."""
    return Streams.from_seed(root_seed).int_seed("search")


def make_sampler(name: str, seed: int, budget: int):
    import optuna

    startup = max(1, min(TPE_STARTUP_TRIALS, budget // 4))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        if name == "tpe":
            # multivariate: wind and start offsets fail together; constant_liar: a batch's
            # trials, asked before any is told, spread out instead of repeating one point
            return optuna.samplers.TPESampler(seed=seed, n_startup_trials=startup, multivariate=True,
                                              constant_liar=True)
        if name == "cmaes":
            return optuna.samplers.CmaEsSampler(seed=seed, n_startup_trials=startup,
                                                independent_sampler=optuna.samplers.RandomSampler(seed=seed),
                                                warn_independent_sampling=False)
        return optuna.samplers.RandomSampler(seed=seed)


def check_settings(budget: int, sampler: str, batch: int | None, shrink_budget: int, shrink_steps: int,
                   executor: str, workers: int | None) -> None:
    """Bad settings are one HarnessError before anything runs."""
    if not isinstance(budget, int) or budget < 1:
        raise HarnessError(f"--budget must be at least 1 episode, got {budget!r}")
    if budget > 100_000:
        raise HarnessError(f"--budget {budget} is over the 100000 episodes a search may fly")
    if sampler not in SAMPLERS:
        raise HarnessError(f"unknown sampler {sampler!r}; use one of {', '.join(SAMPLERS)}")
    if batch is not None and batch < 1:
        raise HarnessError(f"--batch must be at least 1, got {batch}")
    if shrink_budget < 0:
        raise HarnessError(f"--shrink-budget must be 0 or more episodes, got {shrink_budget}")
    if shrink_steps < 1:
        raise HarnessError(f"--shrink-steps must be at least 1, got {shrink_steps}")
    if executor not in EXECUTORS:
        raise HarnessError(f"unknown executor {executor!r}; use one of {', '.join(EXECUTORS)}")
    if workers is not None and workers < 1:
        raise HarnessError(f"--workers must be at least 1, got {workers}")


class _Flyer:
    """Flies batches of episodes (or reads them back on resume) and stores their rows."""

    def __init__(self, store: RunStore, run_batch, criteria, bar):
        self.store, self.run_batch, self.criteria, self.bar = store, run_batch, criteria, bar
        self.stored = {r["episode_id"]: r for r in store.rows()}

    def fly(self, items: list[tuple]) -> list[dict]:
        """items: (EpisodeSpec, extra columns); the rows in the same order."""
        out: dict[str, dict] = {}
        todo, extra = [], {}
        for spec, cols in items:
            eid = episode_id(spec)
            old = self.stored.get(eid)
            if old is not None:
                if old.get("spec_json") != spec.to_json():
                    raise HarnessError(f"{self.store.dir}: stored episode {eid} is not the one this search asks for; "
                                       "--resume needs the same campaign, seed and search settings")
                out[eid] = old
                self.bar.update(1)
            else:
                todo.append(spec)
                extra[eid] = cols

        def on_result(res: TaskResult) -> None:
            row = dict(res.row)
            row.update(extra[row["episode_id"]])
            row["robustness_margin"] = robustness_margin(row, self.criteria)
            self.store.put(row, res.telemetry, res.files)
            out[row["episode_id"]] = row
            self.bar.update(1)

        self.run_batch(todo, on_result)
        return [out[episode_id(spec)] for spec, _ in items]


def _settings(sampler: str, budget: int, batch: int, shrink_budget: int, shrink_steps: int, seed: int) -> dict:
    return {"sampler": sampler, "budget": budget, "batch": batch, "shrink_budget": shrink_budget,
            "shrink_steps": shrink_steps, "seed": seed}


def run_search(
    spec: CampaignSpec,
    out_dir: str | Path | None = None,
    budget: int = 60,
    sampler: str = "tpe",
    batch: int | None = None,
    executor: str = "pool",
    workers: int | None = None,
    scheduler: str | None = None,
    shrink_budget: int = DEFAULT_SHRINK_BUDGET,
    shrink_steps: int = DEFAULT_STEPS_PER_DIMENSION,
    resume: bool = False,
    task: Callable = run_task,
    spec_text: str | None = None,
    progress: bool = True,
    compare_random: bool = False,
) -> SearchResult:
    """Search campaign ``spec`` for failures with ``budget`` episodes, shrink the
    distinct ones with up to ``shrink_budget`` more, store it all in ``out_dir``.

    batch: trials asked (and flown) together; default: the workers (1 serially).
    compare_random: also run the same budget with Optuna's RandomSampler over
    the same space and seed, into ``out_dir/random`` (no shrinking), and
    record the ratio of failures found.
    """
    check_settings(budget, sampler, batch, shrink_budget, shrink_steps, executor, workers)
    space = SearchSpace(spec)
    batch = batch if batch is not None else (1 if executor == "serial" else (workers or 1))
    seed = search_seed(spec.root_seed)
    settings = _settings(sampler, budget, batch, shrink_budget, shrink_steps, seed)
    run_dir = Path(out_dir) if out_dir is not None else Path("reports") / "runs" / f"{spec.name}-search"
    if compare_random and sampler != "random":
        _check_random_dir(run_dir / "random", resume)
    store = _open_search_run(run_dir, spec, settings, resume, spec_text, budget)
    study = _study(sampler, seed, budget)
    bar = tqdm(total=budget + shrink_budget, desc=f"{spec.name} {sampler}", unit="ep", disable=not progress,
               file=sys.stderr, dynamic_ncols=True)
    t0 = time.perf_counter()
    try:
        with open_executor(executor, task=task, workers=workers, scheduler=scheduler) as run_batch:
            flyer = _Flyer(store, run_batch, spec.success, bar)
            trial_rows, invalid = _ask_and_fly(study, space, flyer, budget, batch, bar)
            failures = [r for r in trial_rows if _fails(r)]
            distinct = distinct_failures(space, failures)
            spent, shrinkers, not_started = _shrink(space, distinct, flyer, budget, batch, shrink_budget, shrink_steps)
    finally:
        bar.close()
    wall_s = time.perf_counter() - t0

    _finish_store(store, shrinkers, lambda ids: manifest_for(spec, spec_text, ids, search=settings))
    summary = _summary(spec, space, run_dir, settings, trial_rows, failures, distinct, shrinkers, not_started,
                       spent, invalid, wall_s)
    if compare_random and sampler != "random":
        rnd = run_search(spec, run_dir / "random", budget=budget, sampler="random", batch=batch, executor=executor,
                         workers=workers, scheduler=scheduler, shrink_budget=0, shrink_steps=shrink_steps,
                         resume=resume, task=task, spec_text=spec_text, progress=progress)
        summary.update(_against_random(summary, rnd.summary))
    atomic_write_bytes(run_dir / SEARCH_FILE, json.dumps(summary, indent=1, sort_keys=True).encode())
    return SearchResult(run_dir, summary)


def _study(sampler: str, seed: int, budget: int):
    """A new Optuna study minimising the margin with sampler ``sampler`` (Optuna's
    own logging down to warnings)."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna.create_study(direction="minimize", sampler=make_sampler(sampler, seed, budget))


def _against_random(summary: dict, random_summary: dict) -> dict:
    """The --compare-random keys: the random run's figures and the ratio of
    failures found."""
    return {"random": {k: random_summary[k] for k in ("run_dir", "sampler", "episodes", "failures_found",
                                                      "failures_per_episode", "distinct_failures", "min_margin")},
            **_ratio(summary["failures_found"], random_summary["failures_found"])}


def _open_search_run(run_dir: Path, spec: CampaignSpec, settings: dict, resume: bool, spec_text: str | None,
                     budget: int) -> RunStore:
    """The search's run store: a new run, or on ``resume`` the one of the same
    campaign and search settings."""
    return open_run(
        run_dir, spec, resume, lambda: manifest_for(spec, spec_text, [], search=settings, n_episodes=budget),
        same=lambda old: None if old.get("search") == settings else
        f"holds a search with settings {old.get('search')}, not {settings}; "
        "--resume needs the same campaign and search settings")


def _ask_and_fly(study, space: SearchSpace, flyer: _Flyer, budget: int, batch: int, bar) -> tuple[list[dict], int]:
    """Ask ``budget`` trials in batches of ``batch``, fly each batch and tell the
    margins in trial order; returns (the trials' rows, the trials no episode
    can fly, told as failed)."""
    import optuna

    dists = space.distributions()
    invalid = 0
    trial_rows: list[dict] = []
    asked = 0
    while asked < budget:
        trials = [study.ask(dists) for _ in range(min(batch, budget - asked))]
        asked += len(trials)
        items, flown = [], []
        for t in trials:
            try:
                ep = space.episode(t.params, t.number)
            except (ValueError, TypeError):  # a combination no episode can fly
                study.tell(t, state=optuna.trial.TrialState.FAIL)
                invalid += 1
                bar.update(1)
                continue
            items.append((ep, _columns("trial", None, t.params)))
            flown.append(t)
        for t, row in zip(flown, flyer.fly(items)):
            m = row["robustness_margin"]
            if m is None or not math.isfinite(m):
                study.tell(t, state=optuna.trial.TrialState.FAIL)
            else:
                study.tell(t, float(m))
            trial_rows.append(row)
    return trial_rows, invalid


def _finish_store(store: RunStore, shrinkers: list[Shrinker], manifest: Callable[[list[str]], dict]) -> None:
    """Mark the minimal failing episode of each shrink ``search_role = shrunk``
    in the store (a shrink that found nothing smaller keeps its trial's row),
    rewrite the manifest (``manifest(episode_ids)``) with every stored
    episode's id and merge the rows."""
    for s in shrinkers:
        if s.current_row is not s.original and s.current_row.get("search_role") != "shrunk":
            row = dict(s.current_row, search_role="shrunk")
            store.put(row)
            s.current_row = row
    rows = store.rows()
    store.create(manifest([r["episode_id"] for r in rows]))
    store.merge()


def _check_random_dir(run_dir: Path, resume: bool) -> None:
    """Refuse the random half of --compare-random before the search flies."""
    store = RunStore(run_dir)
    if store.exists() and not resume:
        raise HarnessError(f"{run_dir} already holds a run; pass --resume or choose another --out")


def _ratio(found: int, random_found: int) -> dict:
    if random_found:
        return {"ratio_vs_random": found / random_found,
                "ratio_text": f"{found / random_found:.1f}x the failures of random sampling"}
    return {"ratio_vs_random": None,
            "ratio_text": "random sampling found no failure" + (f"; the search found {found}" if found else "")}


def _columns(role: str, shrunk_from: str | None, values: dict) -> dict:
    return {"search_role": role, "shrunk_from": shrunk_from, "search_values": json.dumps(values, sort_keys=True)}


def _fails(row: dict) -> bool:
    m = row.get("robustness_margin")
    return m is not None and math.isfinite(m) and m < 0


def _shrink(space, distinct, flyer, budget, batch, shrink_budget, steps):
    """Shrink the distinct failures, up to ``batch`` at a time (one step each per
    batch, so the workers stay busy), until ``shrink_budget`` episodes are spent."""
    pending = list(distinct)
    active: list[Shrinker] = []
    finished: list[Shrinker] = []
    spent, index = 0, budget
    while (pending or active) and spent < shrink_budget:
        while pending and len(active) < batch:
            active.append(Shrinker(space, pending.pop(0), steps))
        cands = []
        for s in list(active):
            v = s.next()
            if v is None:
                active.remove(s)
                finished.append(s)
            else:
                cands.append((s, v))
        cands = cands[: shrink_budget - spent]
        items, flying = [], []
        for s, v in cands:
            spent += 1
            try:
                ep = space.episode(v, index)
            except (ValueError, TypeError):
                s.tell(None)
                continue
            finally:
                index += 1
            items.append((ep, _columns("shrink", s.original["episode_id"], v)))
            flying.append(s)
        for s, row in zip(flying, flyer.fly(items)):
            s.tell(row)
    finished.extend(active)  # stopped by the budget: done stays False (an incomplete shrink)
    order = {r["episode_id"]: i for i, r in enumerate(distinct)}
    finished.sort(key=lambda s: order[s.original["episode_id"]])
    return spent, finished, pending


def _summary(spec, space, run_dir, settings, trial_rows, failures, distinct, shrinkers, not_started, spent,
             invalid, wall_s) -> dict:
    from harness.report.build import replay_command

    flown = [r for r in trial_rows if r["outcome"] != Outcome.HARNESS_ERROR]
    margins = [r["robustness_margin"] for r in flown if r["robustness_margin"] is not None]
    nominal = space.nominal()
    out = []
    for s in shrinkers:
        r, o = s.current_row, s.original
        out.append({
            "episode_id": o["episode_id"], "kind": failure_kind(o), "outcome": o["outcome"],
            "verdict_reason": o.get("verdict_reason"), "margin": o["robustness_margin"],
            "shrunk_id": r["episode_id"], "shrunk_outcome": r["outcome"], "shrunk_verdict_reason": r.get("verdict_reason"),
            "shrunk_margin": r["robustness_margin"], "shrink_episodes": s.episodes, "complete": s.done,
            "values": values_of(space, r), "original_values": values_of(space, o),
            "changed": {k: {"original": a, "shrunk": b, "nominal": n} for k, (a, b, n) in s.changed().items()},
            "replay": replay_command(run_dir, r["episode_id"]),
        })
    return {
        "campaign": spec.name, "run_dir": str(run_dir), **settings,
        "episodes": len(flown), "failures_found": len(failures),
        "failures_per_episode": len(failures) / len(flown) if flown else None,
        "distinct_failures": len(distinct), "harness_errors": len(trial_rows) - len(flown),
        "invalid_trials": invalid, "min_margin": min(margins) if margins else None,
        "failing_episodes": [r["episode_id"] for r in failures],
        "shrink_episodes": spent, "shrunk": out, "not_shrunk": [r["episode_id"] for r in not_started],
        "nominal": nominal,
        "dimensions": [{"name": d.name, "kind": d.kind, "nominal": d.nominal,
                        **({"lo": d.lo, "hi": d.hi} if d.kind == "float" else {"choices": list(d.choices)})}
                       for d in space.dims],
        "wall_s": wall_s,
    }
