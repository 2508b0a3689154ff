"""Run a list of episodes serially, in a local process pool, or on Dask.

A *task* is a picklable top-level function ``task(spec) -> TaskResult``; the
default, ``run_task``, calls ``harness.episode.run_episode`` and turns any
exception into an ERROR row with its traceback, so one bad episode never stops
a campaign. Results are handed to ``on_result`` in the parent process as they
finish (completion order); the parent stores them, so rows reach the results
store the same way whichever executor ran them.

- serial: in this process.
- pool: ``concurrent.futures.ProcessPoolExecutor`` with the ``spawn`` context;
  each worker process keeps its own renderer and detector (cached inside
  harness.episode) and runs episodes one after another.
- dask: ``distributed.LocalCluster`` (processes, one thread each), or an
  existing cluster at ``scheduler="tcp://HOST:PORT"``.
"""

from __future__ import annotations

import multiprocessing
import os
import time
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Any, Callable, Iterable

import pandas as pd

from harness.errors import HarnessError
from harness.result import error_row
from harness.scenario import EpisodeSpec

EXECUTORS = ("serial", "pool", "dask")


@dataclass
class TaskResult:
    """What one episode hands back: its row and its telemetry (or None)."""

    row: dict
    telemetry: pd.DataFrame | None = None


class WorkerDied(HarnessError):
    """A worker process died (killed, out of memory); finished rows are stored."""

    exit_code = 1


def run_task(spec: EpisodeSpec, episode_fn: Callable | None = None) -> TaskResult:
    """Run one episode; an exception becomes an ERROR row, never a lost episode.

    episode_fn: ``spec -> object with .row and .telemetry``; default
    ``harness.episode.run_episode``. Tests pass
    ``functools.partial(run_task, episode_fn=...)`` (picklable) to exercise
    executors without flying.
    """
    t0 = time.perf_counter()
    try:
        if episode_fn is None:
            from harness.episode import run_episode as episode_fn

        out = episode_fn(spec)
        return TaskResult(dict(out.row), getattr(out, "telemetry", None))
    except Exception as e:  # stored with its traceback; the campaign goes on
        return TaskResult(error_row(spec, f"{type(e).__name__}: {e}", traceback.format_exc(), time.perf_counter() - t0))


def default_workers() -> int:
    return os.cpu_count() or 1


def _worker_init(threads: int) -> None:
    # Before torch/OpenCV are imported in this worker: keep workers from
    # oversubscribing the cores with their own thread pools.
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ[var] = str(threads)
    os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")


def run_serial(specs: Iterable[EpisodeSpec], on_result: Callable[[TaskResult], None], task: Callable = run_task, **_: Any) -> None:
    for spec in specs:
        on_result(task(spec))


def make_pool(workers: int) -> ProcessPoolExecutor:
    threads = max(1, default_workers() // max(1, workers))
    return ProcessPoolExecutor(
        max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
        initializer=_worker_init, initargs=(threads,),
    )


def run_pool(
    specs: Iterable[EpisodeSpec], on_result: Callable[[TaskResult], None], task: Callable = run_task,
    workers: int | None = None, pool: ProcessPoolExecutor | None = None, **_: Any,
) -> None:
    specs = list(specs)
    own = pool is None
    pool = pool or make_pool(workers or default_workers())
    try:
        futures = [pool.submit(task, s) for s in specs]
        try:
            for fut in as_completed(futures):
                on_result(fut.result())
        except BrokenProcessPool:
            raise WorkerDied("a worker process died (killed or out of memory); finished episodes are stored: rerun with --resume") from None
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    else:
        if own:
            pool.shutdown(wait=True)


def run_dask(
    specs: Iterable[EpisodeSpec], on_result: Callable[[TaskResult], None], task: Callable = run_task,
    workers: int | None = None, scheduler: str | None = None, **_: Any,
) -> None:
    from distributed import Client, LocalCluster, as_completed as dask_completed

    specs = list(specs)
    cluster = None
    if scheduler:
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as e:
            raise HarnessError(f"cannot reach the Dask scheduler at {scheduler}: {e}") from None
    else:
        cluster = LocalCluster(
            n_workers=workers or default_workers(), threads_per_worker=1, processes=True,
            dashboard_address=None, silence_logs=40,
        )
        client = Client(cluster)
    try:
        futures = [client.submit(task, s, pure=False) for s in specs]
        for fut in dask_completed(futures):
            on_result(fut.result())
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def execute(executor: str, specs: list[EpisodeSpec], on_result: Callable[[TaskResult], None], **kwargs: Any) -> None:
    """Run ``specs`` with the named executor, handing each TaskResult to ``on_result``."""
    runner = {"serial": run_serial, "pool": run_pool, "dask": run_dask}.get(executor)
    if runner is None:
        raise HarnessError(f"unknown executor {executor!r}; use one of {', '.join(EXECUTORS)}")
    if not specs:
        return
    runner(specs, on_result, **kwargs)
