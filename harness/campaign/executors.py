"""Run a list of episodes serially, in a local process pool, or on Dask.

A *task* is a picklable top-level function ``task(spec) -> TaskResult``; the
default, ``run_task``, calls ``harness.episode.loop.run_episode`` and turns any
exception that escapes it (a fault of the harness: the stack's own exceptions
are STACK_ERROR rows) into a HARNESS_ERROR row with its traceback, so one bad
episode never stops a campaign. Results are handed to ``on_result`` in the parent process as they
finish (completion order); the parent stores them, so rows reach the results
store the same way whichever executor ran them.

- serial: in this process.
- pool: ``concurrent.futures.ProcessPoolExecutor`` with the ``spawn`` context;
  each worker process keeps its own renderer and detector (cached inside
  harness.episode.loop) and runs episodes one after another; workers exit within
  about a second when the parent dies, even by SIGKILL (``_exit_with_parent``).
- dask: ``distributed.LocalCluster`` (processes, one thread each), or an
  existing cluster at ``scheduler="tcp://HOST:PORT"``.
"""

from __future__ import annotations

import contextlib
import ctypes
import multiprocessing
import os
import signal
import sys
import threading
import time
import traceback
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from harness.episode.result import error_row
from harness.episode.spec import EpisodeSpec
from harness.errors import HarnessError

if TYPE_CHECKING:  # only named in annotations: a command that flies nothing need not import pandas
    import pandas as pd

EXECUTORS = ("serial", "pool", "dask")


@dataclass
class TaskResult:
    """What one episode hands back: its row, its telemetry (or None) and the files it keeps (name -> bytes)."""

    row: dict
    telemetry: pd.DataFrame | None = None
    files: dict | None = None


class WorkerDied(HarnessError):
    """A worker process died (killed, out of memory); finished rows are stored."""

    exit_code = 1


def run_task(spec: EpisodeSpec, episode_fn: Callable | None = None) -> TaskResult:
    """Run one episode; an exception becomes a HARNESS_ERROR row, never a lost episode.

    episode_fn: ``spec -> object with .row and .telemetry``; default
    ``harness.episode.loop.run_episode``. Tests pass
    ``functools.partial(run_task, episode_fn=...)`` (picklable) to exercise
    executors without flying.
    """
    t0 = time.perf_counter()
    try:
        if episode_fn is None:
            from harness.episode.loop import run_episode as episode_fn

        out = episode_fn(spec)
        return TaskResult(dict(out.row), getattr(out, "telemetry", None), getattr(out, "files", None) or None)
    except Exception as e:  # stored with its traceback; the campaign goes on
        return TaskResult(error_row(spec, f"{type(e).__name__}: {e}", traceback.format_exc(), time.perf_counter() - t0))


def default_workers() -> int:
    return os.cpu_count() or 1


PR_SET_PDEATHSIG = 1  # <linux/prctl.h>


def _exit_with_parent(parent_pid: int, pdeathsig: bool, poll_s: float = 0.5) -> None:
    """Make this pool worker exit when the campaign process dies, SIGKILL included.

    Without it, a worker whose parent was killed runs its current episode and
    the queued ones to the end: minutes of every core. Two guards:

    - Linux, if ``pdeathsig``: ``prctl(PR_SET_PDEATHSIG, SIGKILL)``, so the
      kernel kills the worker when the parent *thread* that spawned it ends,
      even inside a long C call (JSBSim, torch, an OSMesa render) that holds
      the GIL. See _Pool for which thread that is.
    - everywhere: a daemon thread checks every ``poll_s`` seconds that
      getppid() is still ``parent_pid`` (an orphan is re-parented to init or a
      subreaper) and calls ``os._exit(1)`` if not; GIL-holding C code can delay
      this check, not the signal.

    The parent may have died before this runs (then getppid() already
    differs): checked after prctl, so no death goes unseen.
    """
    if pdeathsig and sys.platform.startswith("linux"):
        try:  # a refusal or a missing prctl leaves the watchdog thread alone on guard
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent_pid:
        os._exit(1)

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(poll_s)
        os._exit(1)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


def _worker_init(threads: int, parent_pid: int | None = None, pdeathsig: bool = False) -> None:
    # Before torch/OpenCV are imported in this worker: keep workers from
    # oversubscribing the cores with their own thread pools.
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ[var] = str(threads)
    os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")
    if threads == 1:  # llvmpipe rasterises in the worker's own thread (the same pixels), not a thread per core
        os.environ.setdefault("LP_NUM_THREADS", "0")
    if parent_pid is not None:
        _exit_with_parent(parent_pid, pdeathsig)


def run_serial(specs: Iterable[EpisodeSpec], on_result: Callable[[TaskResult], None], task: Callable = run_task, **_: Any) -> None:
    for spec in specs:
        on_result(task(spec))


class _Pool(ProcessPoolExecutor):
    """Arms the parent-death signal only for workers spawned on the main thread.

    The kernel sends it when the *thread* that spawned a worker ends. With the
    spawn context (and no max_tasks_per_child) CPython 3.11 spawns workers
    inside ``submit()``/``map()``, in the submitting thread, not in the pool's
    management thread; a worker spawned by a side thread would be killed when
    that thread ends, so only the main thread, which ends with the process,
    arms it. ``_spawn_process`` is CPython's own per-worker hook, called under
    the pool's lock; where it is missing every worker keeps the watchdog alone.
    """

    def _spawn_process(self) -> None:
        self._initargs = (*self._initargs[:2], threading.current_thread() is threading.main_thread())
        super()._spawn_process()


def make_pool(workers: int) -> ProcessPoolExecutor:
    """A spawn-context process pool whose workers exit when this process dies
    (``_exit_with_parent``, ``_Pool``)."""
    threads = max(1, default_workers() // max(1, workers))
    return _Pool(
        max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
        initializer=_worker_init, initargs=(threads, os.getpid(), False),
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


def rows_in_env(specs: Iterable[EpisodeSpec], workers: int, env: dict[str, str] | None = None) -> list[dict]:
    """The rows of ``specs`` flown on a process pool whose workers start in
    ``env`` on top of this process's environment (None: as it is; used to fly
    episodes on other numerics, harness.numerics.other_numerics_env). The
    environment is restored afterwards."""
    env = env or {}
    saved = {k: os.environ.get(k) for k in env}
    rows: list[dict] = []
    os.environ.update(env)  # the spawned workers take the environment they start in
    try:
        run_pool(specs, lambda res: rows.append(res.row), workers=workers)
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    return rows


def require_dask() -> None:
    """Dask is an optional extra: without it, one clear error before anything runs."""
    from harness.errors import require_extra

    require_extra("distributed", "dask", "--executor dask")


def _dask_client(workers: int | None, scheduler: str | None):
    """(client, cluster or None): an existing cluster's client, or a local cluster's."""
    require_dask()
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            return Client(scheduler, timeout="10s"), None
        except (OSError, TimeoutError) as e:
            raise HarnessError(f"cannot reach the Dask scheduler at {scheduler}: {e}") from None
    cluster = LocalCluster(
        n_workers=workers or default_workers(), threads_per_worker=1, processes=True,
        dashboard_address=None, silence_logs=40,
    )
    return Client(cluster), cluster


def run_dask(
    specs: Iterable[EpisodeSpec], on_result: Callable[[TaskResult], None], task: Callable = run_task,
    workers: int | None = None, scheduler: str | None = None, client: Any = None, **_: Any,
) -> None:
    require_dask()
    from distributed import as_completed as dask_completed

    specs = list(specs)
    own = client is None
    cluster = None
    if own:
        client, cluster = _dask_client(workers, scheduler)
    try:
        futures = [client.submit(task, s, pure=False) for s in specs]
        for fut in dask_completed(futures):
            on_result(fut.result())
    finally:
        if own:
            client.close()
            if cluster is not None:
                cluster.close()


@contextlib.contextmanager
def open_executor(executor: str, task: Callable = run_task, workers: int | None = None,
                  scheduler: str | None = None) -> Iterator[Callable[[list[EpisodeSpec], Callable[[TaskResult], None]], None]]:
    """A ``run(specs, on_result)`` that keeps its workers between calls.

    For callers that run many small batches, each chosen from the results of
    the one before (harness.search): a fresh process pool or Dask cluster per
    batch would pay the workers' start (imports, renderer, detector) every
    time. The rows are the same as ``execute``'s.
    """
    if executor not in EXECUTORS:
        raise HarnessError(f"unknown executor {executor!r}; use one of {', '.join(EXECUTORS)}")
    if executor == "serial":
        yield lambda specs, on_result: run_serial(specs, on_result, task=task)
        return
    if executor == "pool":
        pool = make_pool(workers or default_workers())
        try:
            yield lambda specs, on_result: run_pool(specs, on_result, task=task, pool=pool) if specs else None
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
        return
    client, cluster = _dask_client(workers, scheduler)
    try:
        yield lambda specs, on_result: run_dask(specs, on_result, task=task, client=client) if specs else None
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
