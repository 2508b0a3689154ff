"""The campaign machinery with real episodes (JSBSim, oracle detector, no rendering).

Covers the issue's must-show items end to end through the ``harness`` CLI:
a malformed spec exits 2 with one line and writes nothing; serial, pool and a
real Dask LocalCluster give identical rows; a worker killed with SIGKILL,
then ``--resume``, ends with exactly N rows, none duplicated; the example
plug-ins run in a campaign beside the built-ins and appear in the report.
"""

import fcntl
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import psutil
import pytest

from harness.campaign.runner import run_campaign
from harness.campaign.spec import campaign_from_dict, load_campaign
from harness.campaign.store import RunStore, rows_equal
from harness.cli import main
from harness.episode.result import COLUMNS, comparable

ROOT = Path(__file__).parents[2]
CI = ROOT / "scenes" / "campaigns" / "ci.toml"
HARNESS = [sys.executable, "-m", "harness.cli"]


def cli_env(**extra):
    return dict(os.environ, PYOPENGL_PLATFORM="osmesa", **extra)


@pytest.mark.parametrize("body, needle", [
    ('[campaign]\nname = "x"\nsites = ["L3"]\nepisods = 2\n', "bad.toml: campaign.episods: unknown key (did you mean 'episodes'?)"),
    ('[campaign]\nname = "x"\nsites = ["L3"]\nepisodes = -4\n', "bad.toml: campaign.episodes: out of range: -4 (must be >= 1)"),
    ('[campaign]\nname = "x"\nsites = ["L3"]\n[campaign.params]\nillumination = {gaussian = [5, 1]}\n',
     "bad.toml: campaign.params.illumination.gaussian: unknown distribution"),
    ('[campaign]\nname = "x"\nsites = ["L3"]\ndetectors = ["mypkg_missing.det:Det"]\n',
     "bad.toml: campaign.detectors[0]: cannot import 'mypkg_missing.det:Det'"),
])
def test_malformed_spec_exits_2_and_writes_nothing(tmp_path, body, needle):
    spec = tmp_path / "bad.toml"
    spec.write_text(body)
    out = tmp_path / "out"
    res = subprocess.run(HARNESS + ["campaign", str(spec), "--out", str(out)], capture_output=True, text=True,
                         env=cli_env(), timeout=120)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and needle in lines[0], res.stderr
    assert res.stdout == ""
    assert not out.exists()


def test_shipped_campaigns_load():
    n = {p.stem: load_campaign(p).n_episodes for p in (ROOT / "scenes" / "campaigns").glob("*.toml")}
    assert {"ci", "quick", "paper", "stress"} <= set(n)
    assert n["ci"] == 15 and n["paper"] == 96


@pytest.mark.slow
def test_real_episodes_identical_on_serial_pool_dask(tmp_path):
    spec = campaign_from_dict({"campaign": {
        "name": "det", "root_seed": 4, "episodes": 2, "sites": ["L3", "L4"], "detectors": ["oracle"],
        "controllers": ["paper"], "timeout_s": 30.0,
        "params": {"wind_speed_mps": {"uniform": [0, 3]}, "turbulence": "light",
                   "start_north_m": {"uniform": [-1, 1]}, "start_yaw_deg": {"uniform": [-30, 30]}}}})
    rows = {}
    for ex in ("serial", "pool", "dask"):
        run = run_campaign(spec, tmp_path / ex, executor=ex, workers=2, progress=False)
        rows[ex] = RunStore(run.run_dir).rows()
        assert len(rows[ex]) == 4 and set(rows[ex][0]) == set(COLUMNS)
        assert not any(r["outcome"] == "HARNESS_ERROR" for r in rows[ex]), [r["traceback"] for r in rows[ex]]
    for ex in ("pool", "dask"):
        for a, b in zip(rows["serial"], rows[ex]):
            assert rows_equal(comparable(a), comparable(b)), (ex, a["episode_id"])


@pytest.mark.slow
def test_sigkill_worker_mid_campaign_then_resume(tmp_path):
    # the ci campaign without its rendered episodes: 12 image-free ones, flown by the paper's controller
    # behind a gate (tests/campaign/_gated.py): the first 2 episodes fly, the others wait in reset()
    # until the gate opens, so the kill always lands mid-campaign with exactly 2 rows stored
    text = CI.read_text()
    spec = tmp_path / "ci12.toml"
    spec.write_text(text.split("[[campaign.groups]]")[0].replace('controllers = ["paper"]',
                                                                 'controllers = ["_gated:GatedPaperController"]')
                    + "\n[campaign.params]" + text.split("[campaign.params]")[1])
    assert load_campaign(spec).n_episodes == 12
    gate = tmp_path / "gate"
    gate.touch()
    held = open(gate)
    fcntl.flock(held, fcntl.LOCK_EX)
    env = cli_env(PYTHONPATH=str(Path(__file__).parent) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    out = tmp_path / "run"
    args = HARNESS + ["campaign", str(spec), "--out", str(out), "--workers", "2", "--no-report", "--quiet"]
    proc = subprocess.Popen(args, env=dict(env, HARNESS_TEST_HOLD=f"2:{gate}"), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    store = RunStore(out)
    try:
        deadline = time.monotonic() + 300  # only turns a hang into a failure: the 2 rows must come
        while len(store.done_ids()) < 2:
            assert proc.poll() is None, f"the campaign ended before 2 rows: {proc.communicate()[1]}"
            assert time.monotonic() < deadline, "no 2 stored rows after 300 s"
            time.sleep(0.05)
        workers = [c for c in psutil.Process(proc.pid).children(recursive=True)
                   if "spawn_main" in " ".join(c.cmdline())]
        assert len(workers) == 2, "no pool worker to kill"
        os.kill(workers[-1].pid, signal.SIGKILL)
        _, err = proc.communicate(timeout=120)
    finally:
        held.close()  # opens the gate
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 1 and "worker process died" in err and "--resume" in err, err
    assert len(store.done_ids()) == 2
    res = subprocess.run(args + ["--resume"], env=env, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert "(10 run now" in res.stdout
    rows = store.rows()
    assert len(rows) == 12 and len({r["episode_id"] for r in rows}) == 12
    assert len(pd.read_parquet(out / "episodes.parquet")) == 12
    assert not [p for p in (out / "rows").iterdir() if p.suffix != ".json"]


@pytest.mark.slow
def test_example_plugins_in_a_campaign(tmp_path):
    spec = tmp_path / "mine.toml"
    spec.write_text("""
[campaign]
name = "mine"
root_seed = 5
episodes = 1
sites = ["L3"]
detectors = ["oracle", {name = "mystack.detector:ThresholdDetector"}]
controllers = ["paper", "mystack.controller:ProportionalController"]
timeout_s = 20.0
[campaign.params]
start_alt_m = 4.0
""")
    out = tmp_path / "run"
    env = cli_env(PYTHONPATH=str(ROOT / "examples") + os.pathsep + os.environ.get("PYTHONPATH", ""))
    res = subprocess.run(HARNESS + ["campaign", str(spec), "--out", str(out), "--workers", "2", "--quiet"],
                         env=env, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    t = pd.read_csv(out / "episodes.csv")
    assert len(t) == 4
    assert set(t["detector"]) == {"oracle", "mystack.detector:ThresholdDetector"}
    assert set(t["controller"]) == {"paper", "mystack.controller:ProportionalController"}
    assert not (t["outcome"] == "HARNESS_ERROR").any(), t["traceback"].dropna().tolist()
    summary = pd.read_csv(out / "summary.csv")
    assert len(summary) == 4
    page = (out / "report.html").read_text()
    assert "mystack.detector:ThresholdDetector / mystack.controller:ProportionalController" in page or \
        "mystack.detector:ThresholdDetector" in page
    assert "mystack.controller:ProportionalController" in page


def test_until_bound_stops_once_the_failure_bound_is_reached(tmp_path, capsys):
    """Oracle landings from near the pad in calm air: with no failure, the exact one-sided
    95 % bound falls below 10 % after 29 episodes (1 - 0.05 ** (1 / 29) = 9.8 %)."""
    spec = tmp_path / "b.toml"
    spec.write_text('[campaign]\nname = "b"\nroot_seed = 3\nepisodes = 60\nsites = ["L3"]\ndetectors = ["oracle"]\n'
                    '[campaign.params]\nstart_alt_m = 4.0\nstart_north_m = {uniform = [-0.3, 0.3]}\n')
    out = tmp_path / "run"
    assert main(["campaign", str(spec), "--out", str(out), "--executor", "serial", "--until-bound", "0.1",
                 "--quiet", "--no-report"]) == 0
    text = capsys.readouterr().out
    rows = RunStore(out).rows()
    assert len(rows) == 29 and all(r["success"] for r in rows)
    assert "stopped at the bound: with 0 failures in 29 episodes, failure probability is below 9.9 %" in text
    # the rest of the budget is still there for --resume
    assert RunStore(out).manifest()["n_episodes"] == 60
    small = tmp_path / "s.toml"
    small.write_text(spec.read_text().replace("episodes = 60", "episodes = 3").replace('name = "b"', 'name = "s"'))
    assert main(["campaign", str(small), "--out", str(tmp_path / "s"), "--executor", "serial", "--until-bound", "0.1",
                 "--quiet", "--no-report"]) == 0
    assert "the budget cannot reach the bound: even with no failure in all 3 episodes" in capsys.readouterr().out


def test_a_campaign_sweeps_the_stack_folders_of_dead_processes_when_it_ends(tmp_path, monkeypatch):
    """A stack folder a killed worker left (its process is gone) is removed when the next campaign ends; the
    folder of a live process stays."""
    import tempfile

    from harness.external.process import DIR_PREFIX

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True,
                          check=True).stdout.strip()
    stale, live = tmp_path / f"{DIR_PREFIX}{dead}-left", tmp_path / f"{DIR_PREFIX}{os.getpid()}-mine"
    for d in (stale, live):
        d.mkdir()
        (d / "stack.log").write_text("last words")
    spec = campaign_from_dict({"campaign": {"name": "sweep", "root_seed": 1, "episodes": 1, "sites": ["L3"],
                                            "detectors": ["oracle"], "timeout_s": 2.0}}, source="sweep.toml")
    run_campaign(spec, tmp_path / "run", executor="serial", progress=False)
    assert not stale.exists() and live.is_dir()
