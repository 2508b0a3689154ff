"""A plug-in outside the install: where Python must find it is said when it
cannot, recorded in the run, and carried into every replay command the run prints."""

import sys

import pytest
from _tasks import seeded_task

from harness.campaign.runner import run_campaign
from harness.campaign.spec import campaign_from_dict
from harness.campaign.store import RunStore
from harness.config import ConfigError
from harness.episode.loop import run_episode
from harness.episode.spec import EpisodeSpec
from harness.plugins import resolve_class
from harness.report.build import replay_command


def test_a_missing_plugin_module_says_where_python_looks():
    with pytest.raises(ConfigError) as e:
        resolve_class("detector", "no_such_stack_mod:MyDet", "c.toml", "campaign.detectors[0]")
    msg = str(e.value)
    assert msg.startswith("c.toml: campaign.detectors[0]: cannot import 'no_such_stack_mod:MyDet': ModuleNotFoundError")
    assert "run from the folder that holds it, or set PYTHONPATH to that folder" in msg
    with pytest.raises(ConfigError) as e:  # a plug-in's own broken import is not blamed on the path
        resolve_class("detector", "harness.no_such_module:X")
    assert "PYTHONPATH" not in str(e.value)


def test_a_replayed_episode_names_itself_not_a_placeholder():
    spec = EpisodeSpec(site="L3", detector="no_such_stack_mod:MyDet", root_seed=4, index=2)
    with pytest.raises(ConfigError) as e:
        run_episode(spec)
    assert str(e.value).startswith("episode 4-00002: detector: cannot import") and "<spec>" not in str(e.value)


def test_the_run_records_its_plugin_folder_and_replays_carry_it(tmp_path, monkeypatch):
    stack = tmp_path / "my stack"
    stack.mkdir()
    (stack / "outside_stack.py").write_text("from harness.perception.baselines import OracleDetector as MyDet  # noqa\n")
    monkeypatch.syspath_prepend(str(stack))
    monkeypatch.delitem(sys.modules, "outside_stack", raising=False)  # imported anew, and forgotten after
    spec = campaign_from_dict({"campaign": {"name": "p", "root_seed": 3, "episodes": 2, "sites": ["L3"],
                                            "detectors": ["oracle", "outside_stack:MyDet"], "controllers": ["paper"]}})
    run = tmp_path / "run"
    run_campaign(spec, run, executor="serial", task=seeded_task, progress=False)
    assert RunStore(run).manifest()["plugin_paths"] == [str(stack.resolve())]
    assert replay_command(run, "3-00001") == f"PYTHONPATH='{stack.resolve()}' harness run --from {run} --episode 3-00001"
    # a campaign of built-in stacks only needs no PYTHONPATH
    plain = campaign_from_dict({"campaign": {"name": "q", "root_seed": 3, "episodes": 1, "sites": ["L3"],
                                             "detectors": ["oracle"], "controllers": ["paper"]}})
    run_campaign(plain, tmp_path / "plain", executor="serial", task=seeded_task, progress=False)
    assert replay_command(tmp_path / "plain", "3-00000").startswith("harness run --from ")
