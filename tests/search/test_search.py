"""`harness search`: the adaptive search beats random sampling where failures are
rare, is reproducible across executors and on --resume, stores ordinary
episodes (replayable, reported), and refuses bad input before anything runs.

Most tests fly the synthetic corner episode (tests/search/_search_tasks.py,
milliseconds); test_real_failures_replay_and_report flies real oracle episodes.
"""

import json

import pytest
from _search_tasks import corner_task

from harness.campaign.spec import campaign_from_dict
from harness.campaign.store import RunStore, rows_equal
from harness.cli import main
from harness.episode.result import comparable
from harness.errors import HarnessError
from harness.search.search import run_search


def corner_spec(**kw):
    c = {"name": "corner", "root_seed": 5, "episodes": 1, "sites": ["L3"], "detectors": ["oracle"],
         "controllers": ["paper"],
         "params": {"wind_speed_mps": {"uniform": [0, 10]}, "start_north_m": {"uniform": [-3, 3]},
                    "start_east_m": {"uniform": [-3, 3]}, "gust_mps": {"uniform": [0, 5]},
                    "nav": {"choice": ["ideal", "typical"]}}}
    c.update(kw)
    return campaign_from_dict({"campaign": c})


def test_search_finds_more_failures_than_random(tmp_path):
    # failures: wind_speed_mps * (start_north_m + 3) > 48, about 2 % of the box
    res = run_search(corner_spec(), tmp_path / "s", budget=60, executor="serial", shrink_budget=12, task=corner_task,
                     progress=False, compare_random=True)
    s = res.summary
    assert s["episodes"] == 60 and s["random"]["episodes"] == 60 and s["sampler"] == "tpe"
    assert s["failures_found"] >= 2 * max(1, s["random"]["failures_found"])
    rows = RunStore(res.run_dir).rows()
    trials = [r for r in rows if r["search_role"] == "trial"]
    assert [r["index"] for r in trials] == list(range(60))
    assert sum(r["robustness_margin"] < 0 for r in trials) == s["failures_found"]
    assert all((r["robustness_margin"] < 0) == (not r["success"]) for r in rows)
    # each shrunk counterexample still fails, is stored beside its original, and sits nearer nominal
    assert s["shrunk"] and s["shrink_episodes"] <= 12
    for f in s["shrunk"]:
        shrunk = json.loads(RunStore(res.run_dir).row_path(f["shrunk_id"]).read_text())
        assert shrunk["robustness_margin"] < 0
        if f["shrunk_id"] != f["episode_id"]:
            assert shrunk["search_role"] == "shrunk" and shrunk["shrunk_from"] == f["episode_id"]
            assert len(f["changed"]) < len(s["dimensions"])
    assert (res.run_dir / "random" / "manifest.json").is_file()


def test_same_rows_on_a_pool_and_on_resume(tmp_path):
    spec = corner_spec()
    kw = dict(budget=10, batch=2, shrink_budget=6, task=corner_task, progress=False)
    serial = run_search(spec, tmp_path / "serial", executor="serial", **kw)
    pool = run_search(spec, tmp_path / "pool", executor="pool", workers=2, **kw)
    a, b = RunStore(serial.run_dir).rows(), RunStore(pool.run_dir).rows()
    assert len(a) == len(b) >= 10 and all(rows_equal(comparable(x), comparable(y)) for x, y in zip(a, b))
    # kill half-way: drop some rows; --resume flies exactly those again and ends where the first run ended
    store = RunStore(serial.run_dir)
    for r in a[3:7]:
        store.row_path(r["episode_id"]).unlink()
    again = run_search(spec, serial.run_dir, executor="serial", resume=True, **kw)
    assert all(rows_equal(comparable(x), comparable(y)) for x, y in zip(a, store.rows()))
    assert again.summary["failing_episodes"] == serial.summary["failing_episodes"]
    with pytest.raises(HarnessError, match="pass --resume"):
        run_search(spec, serial.run_dir, executor="serial", **kw)
    with pytest.raises(HarnessError, match="same campaign and search settings"):
        run_search(spec, serial.run_dir, executor="serial", resume=True, **{**kw, "budget": 11})


def test_bad_input_is_one_error_line_before_anything_runs(tmp_path, capsys):
    spec = "scenes/campaigns/search.toml"
    for args, msg in ((["--budget", "0"], "--budget must be at least 1"), (["--sampler", "grid"], "unknown sampler"),
                      (["--shrink-budget", "-1"], "--shrink-budget"), (["--executor", "mpi"], "unknown executor")):
        assert main(["search", spec, "--out", str(tmp_path / "x"), *args]) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: ") and msg in err and err.count("\n") == 1
    bad = tmp_path / "bad.toml"
    bad.write_text('[campaign]\nname = "b"\ndetectors = ["oracle"]\n[campaign.params]\nwind_sped_mps = {uniform = [0, 3]}\n')
    assert main(["search", str(bad), "--out", str(tmp_path / "x")]) == 2
    assert "did you mean 'wind_speed_mps'" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_real_failures_replay_and_report(tmp_path, capsys):
    # real oracle episodes in a corner where strong wind often blows the vehicle off the pad
    path = tmp_path / "windy.toml"
    path.write_text('[campaign]\nname = "windy"\nroot_seed = 17\nsites = ["L3"]\ndetectors = ["oracle"]\n'
                    'controllers = ["paper"]\ntimeout_s = 90.0\n[campaign.params]\n'
                    'wind_speed_mps = {uniform = [7.5, 10]}\nwind_from_deg = {uniform = [200, 300]}\n'
                    'start_alt_m = 5.0\nstart_east_m = {uniform = [-2, 0]}\n')
    out = tmp_path / "run"
    assert main(["search", str(path), "--budget", "6", "--shrink-budget", "3", "--executor", "serial",
                 "--out", str(out), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert {"episodes", "failures_found", "sampler"} <= set(s) and s["episodes"] == 6
    assert s["failures_found"] >= 1, "this corner should hold failures"
    store = RunStore(out)
    f = s["shrunk"][0]
    replay_id = f["shrunk_id"]
    stored = json.loads(store.row_path(replay_id).read_text())
    assert stored["success"] is False
    # the replay flies the stored spec again and gets the same row
    assert main(["run", "--from", str(out), "--episode", replay_id, "--json", "--no-video"]) == 0
    replay = json.loads(capsys.readouterr().out)
    assert {k: v for k, v in comparable(replay).items()} == {k: stored[k] for k in comparable(replay)
                                                             if k not in ("spec_json", "traceback")}
    html = (out / "report.html").read_text()
    assert "Failures found" in html and f"harness run --from {out} --episode {replay_id}" in html
    assert "image-free" in html and f["shrunk_id"] in html


@pytest.mark.parametrize("sampler", ["cmaes", "random"])
def test_other_samplers_fly_the_same_space(tmp_path, sampler):
    kw = dict(budget=16, sampler=sampler, executor="serial", shrink_budget=0, task=corner_task, progress=False)
    a = run_search(corner_spec(), tmp_path / "a", **kw)
    b = run_search(corner_spec(), tmp_path / "b", **kw)  # seeded: the same episodes again
    ra, rb = RunStore(a.run_dir).rows(), RunStore(b.run_dir).rows()
    assert a.summary["sampler"] == sampler and a.summary["episodes"] == 16
    assert all(rows_equal(comparable(x), comparable(y)) for x, y in zip(ra, rb))
    assert len({r["wind_speed_mps"] for r in ra}) == 16  # a search, not one point repeated


def test_report_shows_frames_of_a_rendered_stack(tmp_path):
    # the seeded (non-flying) episode records a pose track, so the report re-renders frames of a camera stack
    from _tasks import seeded_task

    from harness.report.build import write_report

    spec = corner_spec(detectors=["frcnn"], params={"start_north_m": {"uniform": [-2, 2]}, "wind_speed_mps": {"uniform": [0, 4]}})
    res = run_search(spec, tmp_path / "r", budget=12, executor="serial", shrink_budget=2, task=seeded_task, progress=False)
    assert res.summary["shrunk"], "the seeded episode fails about one time in five"
    html = write_report(res.run_dir).read_text()
    f = res.summary["shrunk"][0]
    assert f'alt="frames of {f["shrunk_id"]}"' in html and "image-free" not in html
