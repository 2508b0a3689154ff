"""Store, resume, error rows and the three executors, with a seeded (non-flying) episode.

The episode function (tests/campaign/_tasks.py) is real and picklable: rows are
computed from each episode's own seed stream, so these tests check the
campaign machinery itself; tests/campaign/test_campaign_episodes.py repeats
the key checks with real JSBSim episodes.
"""

import fcntl
import json
import os
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest
from _tasks import seeded_task

from harness.campaign.runner import run_campaign
from harness.campaign.spec import campaign_from_dict
from harness.campaign.store import RunStore, rows_equal
from harness.episode.result import COLUMNS, comparable
from harness.errors import HarnessError

HERE = Path(__file__).parent


def make_spec(episodes=4, **kw):
    c = {"name": "t", "root_seed": 11, "episodes": episodes, "sites": ["L3", "L4"], "detectors": ["oracle"],
         "controllers": ["paper"], "params": {"wind_speed_mps": {"choice": [0, 3]}, "illumination": {"uniform": [2, 9]},
                                               "start_north_m": {"normal": [0, 2]}}}
    c.update(kw)
    return campaign_from_dict({"campaign": c})


def test_serial_store_and_rows(tmp_path):
    spec = make_spec()
    run = run_campaign(spec, tmp_path / "run", executor="serial", task=seeded_task, progress=False)
    assert run.n_episodes == 8 and run.n_ran == 8 and len(run.table) == 8
    rows = RunStore(run.run_dir).rows()
    assert [r["index"] for r in rows] == list(range(8))
    assert set(rows[0]) == set(COLUMNS)
    man = json.loads((run.run_dir / "manifest.json").read_text())
    assert man["campaign_hash"] == spec.hash() and man["root_seed"] == 11 and len(man["episode_ids"]) == 8
    assert (run.run_dir / "episodes.parquet").is_file() and (run.run_dir / "episodes.csv").is_file()
    assert (run.run_dir / "telemetry" / f"{rows[0]['episode_id']}.parquet").is_file()
    # provenance in every row
    assert all(r["config_hash"] and r["version"] and r["spec_json"] for r in rows)
    # a second run into the same folder without --resume is refused, with one line
    with pytest.raises(HarnessError, match="pass --resume"):
        run_campaign(spec, tmp_path / "run", executor="serial", task=seeded_task, progress=False)
    # resume with a different campaign is refused
    with pytest.raises(HarnessError, match="needs the same campaign"):
        run_campaign(make_spec(root_seed=12), tmp_path / "run", executor="serial", task=seeded_task, resume=True, progress=False)


def test_resume_runs_only_missing(tmp_path):
    spec = make_spec()
    run = run_campaign(spec, tmp_path / "run", executor="serial", task=seeded_task, progress=False)
    store = RunStore(run.run_dir)
    full = store.rows()
    for eid in ("11-00002", "11-00005"):
        store.row_path(eid).unlink()
    again = run_campaign(spec, tmp_path / "run", executor="serial", task=seeded_task, resume=True, progress=False)
    assert again.n_ran == 2 and len(again.table) == 8
    assert all(rows_equal(comparable(a), comparable(b)) for a, b in zip(full, store.rows()))


def test_error_rows_do_not_stop_the_campaign(tmp_path, monkeypatch):
    monkeypatch.setenv("HARNESS_TEST_RAISE", "1,6")
    run = run_campaign(make_spec(), tmp_path / "run", executor="pool", workers=2, task=seeded_task, progress=False)
    t = run.table
    assert len(t) == 8
    err = t[t.outcome == "HARNESS_ERROR"]
    assert list(err["index"]) == [1, 6]
    assert all("RuntimeError: episode" in r for r in err["reason"])
    assert all("Traceback" in tb and "asked to fail" in tb for tb in err["traceback"])
    # the failure is fixed: --resume alone keeps the HARNESS_ERROR rows, --retry-errors reruns just those
    monkeypatch.delenv("HARNESS_TEST_RAISE")
    again = run_campaign(make_spec(), tmp_path / "run", executor="serial", task=seeded_task, resume=True, progress=False)
    assert again.n_ran == 0
    again = run_campaign(make_spec(), tmp_path / "run", executor="serial", task=seeded_task, resume=True,
                         retry_errors=True, progress=False)
    assert again.n_ran == 2 and len(again.table) == 8 and not (again.table.outcome == "HARNESS_ERROR").any()


def test_serial_pool_dask_identical(tmp_path):
    spec = make_spec(episodes=3)
    rows = {}
    for ex in ("serial", "pool", "dask"):
        run = run_campaign(spec, tmp_path / ex, executor=ex, workers=2, task=seeded_task, progress=False)
        rows[ex] = [comparable(r) for r in RunStore(run.run_dir).rows()]
    assert len(rows["serial"]) == 6
    for ex in ("pool", "dask"):
        assert all(rows_equal(a, b) for a, b in zip(rows["serial"], rows[ex])), ex


KILL_SCRIPT = """
import signal, sys
# Ctrl-C as in a terminal, whatever this test's parent ignores (a shell's
# background job starts with SIGINT ignored, and children inherit that)
signal.signal(signal.SIGINT, signal.default_int_handler)
sys.path.insert(0, {here!r})
from _tasks import seeded_task
from test_runner import make_spec
from harness.campaign.runner import run_campaign
from harness.errors import HarnessError
try:
    run_campaign(make_spec(episodes=10), {out!r}, executor="pool", workers=2, task=seeded_task,
                 resume={resume}, progress=False)
except HarnessError as e:
    print("error:", e)
    sys.exit(e.exit_code)
"""


def _resume_and_check(out: str, n: int = 20):
    done = subprocess.run([sys.executable, "-c", KILL_SCRIPT.format(here=str(HERE), out=out, resume=True)],
                          env=dict(os.environ), capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
    rows = RunStore(out).rows()
    ids = [r["episode_id"] for r in rows]
    assert len(rows) == n and len(set(ids)) == n
    assert sorted(r["index"] for r in rows) == list(range(n))
    import pandas as pd
    assert len(pd.read_parquet(Path(out) / "episodes.parquet")) == n


class Gate:
    """Holds the test campaign's episodes of index ``k`` or more (_tasks.hold):
    the test takes the exclusive flock on a file, the held episodes wait for a
    shared one. While it is held exactly episodes 0..k-1 can finish, however
    slow or fast the machine; ``release()`` (or the test's end) lets the rest go."""

    def __init__(self, path: Path, k: int):
        path.touch()
        self.k, self._f = k, open(path)
        fcntl.flock(self._f, fcntl.LOCK_EX)
        self.env = {"HARNESS_TEST_HOLD": f"{k}:{path}"}

    def release(self) -> None:
        self._f.close()


def _wait_for(what: str, done, proc) -> None:
    """Until ``done()``: a state the run must reach (the deadline only turns a
    hang into a failure; no time is asserted)."""
    deadline = time.monotonic() + 120.0
    while not done():
        assert proc.poll() is None, f"the campaign exited before {what}: {proc.communicate()[0]}"
        assert time.monotonic() < deadline, f"no {what} after 120 s"
        time.sleep(0.02)


@pytest.fixture
def held_run(tmp_path):
    """Start the 20-episode test campaign in a subprocess with episodes 4.. held;
    return (proc, store, gate) once episodes 0..3 are stored (the held ones
    never finish while the gate is held: the signal always lands mid-run)."""
    if not hasattr(os, "pidfd_open"):
        pytest.skip("waits on Linux pidfds (os.pidfd_open)")
    gate = Gate(tmp_path / "gate", 4)
    out = str(tmp_path / "run")
    proc = subprocess.Popen([sys.executable, "-c", KILL_SCRIPT.format(here=str(HERE), out=out, resume=False)],
                            env=dict(os.environ, **gate.env), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)
    store = RunStore(out)
    try:
        _wait_for(f"{gate.k} stored rows", lambda: len(store.done_ids()) >= gate.k, proc)
        yield proc, store, gate
    finally:
        gate.release()
        if proc.poll() is None:
            proc.kill()
        proc.wait(timeout=60)
        proc.stdout.close()


def _still_running(procs, timeout_s: float = 120.0) -> list:
    """The processes of ``procs`` that have not exited: waits on each one's
    pidfd, which becomes readable when the process exits (a zombie has exited:
    it waits only to be reaped). A process state, not a clock; the timeout
    only turns a hang into a failure."""
    fds = {}
    for p in procs:
        try:
            fds[p] = os.pidfd_open(p.pid)
        except ProcessLookupError:  # already gone
            pass
    deadline = time.monotonic() + timeout_s
    left = []
    try:
        for p, fd in fds.items():
            if not select.select([fd], [], [], max(0.0, deadline - time.monotonic()))[0]:
                left.append(p)
    finally:
        for fd in fds.values():
            os.close(fd)
    return left


def test_ctrl_c_then_resume(held_run):
    proc, store, gate = held_run
    proc.send_signal(signal.SIGINT)
    # the interrupted run merges what it stored (episodes.csv) and then waits for its held
    # workers to finish before it exits: only then is the gate released
    _wait_for("merge after Ctrl-C", (store.dir / "episodes.csv").is_file, proc)
    gate.release()
    proc.communicate(timeout=60)
    assert proc.returncode != 0
    assert sorted(r["index"] for r in store.rows()) == list(range(gate.k))  # no more, no fewer
    _resume_and_check(str(store.dir))


def test_sigkill_worker_then_resume(held_run):
    proc, store, gate = held_run
    workers = [c for c in psutil.Process(proc.pid).children(recursive=True) if "spawn_main" in " ".join(c.cmdline())]
    assert len(workers) == 2, "no pool worker found"
    os.kill(workers[0].pid, signal.SIGKILL)
    text, _ = proc.communicate(timeout=60)  # the pool ends the other, held worker itself
    assert proc.returncode == 1, text
    assert "worker process died" in text
    assert sorted(r["index"] for r in store.rows()) == list(range(gate.k))
    gate.release()
    _resume_and_check(str(store.dir))


def test_sigkill_parent_stops_workers(held_run, tmp_path):
    """Killed means stopped: SIGKILL the campaign process and its pool workers
    (and every other child it had) exit, though their held episodes cannot
    finish (the gate is still held): their exit is the parent-death guard's
    doing, not the end of their work. The stored rows are intact and
    --resume finishes the campaign."""
    proc, store, gate = held_run
    children = psutil.Process(proc.pid).children(recursive=True)
    workers = [c for c in children if "spawn_main" in " ".join(c.cmdline())]
    assert len(workers) == 2, [c.cmdline() for c in children]
    proc.kill()
    proc.wait(timeout=30)
    left = [(p, p.cmdline()) for p in _still_running(children)]
    for p, _ in left:  # do not leave them running on a failure
        p.kill()
    assert not left, f"still running after the parent's SIGKILL, their episodes held: {[c for _, c in left]}"
    # what was stored before the kill is whole and equal to a serial run's rows
    ref = {r["episode_id"]: r for r in RunStore(run_campaign(make_spec(episodes=10), tmp_path / "ref", executor="serial",
                                                             task=seeded_task, progress=False).run_dir).rows()}
    rows = store.rows()
    assert sorted(r["index"] for r in rows) == list(range(gate.k))
    assert all(rows_equal(comparable(r), comparable(ref[r["episode_id"]])) for r in rows)
    gate.release()
    _resume_and_check(str(store.dir))


def test_dask_existing_scheduler(tmp_path):
    from distributed import LocalCluster

    spec = make_spec(episodes=2)
    serial = run_campaign(spec, tmp_path / "serial", executor="serial", task=seeded_task, progress=False)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        run = run_campaign(spec, tmp_path / "dask", executor="dask", scheduler=cluster.scheduler_address,
                           task=seeded_task, progress=False)
    a, b = RunStore(serial.run_dir).rows(), RunStore(run.run_dir).rows()
    assert len(b) == 4 and all(rows_equal(comparable(x), comparable(y)) for x, y in zip(a, b))


def test_unreachable_scheduler_is_one_error(tmp_path):
    with pytest.raises(HarnessError, match="cannot reach the Dask scheduler at tcp://127.0.0.1:9"):
        run_campaign(make_spec(episodes=1), tmp_path / "x", executor="dask", scheduler="tcp://127.0.0.1:9",
                     task=seeded_task, progress=False)
