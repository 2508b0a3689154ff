"""The verdict: success means at rest on the pad within the criteria; the stack's
own exceptions count against it; bad input fails before anything flies."""

import dataclasses
import math
import sys
from pathlib import Path

import pytest

from harness.campaign.spec import campaign_from_dict
from harness.cli import main
from harness.config import ConfigError
from harness.episode.loop import run_episode
from harness.episode.spec import EpisodeSpec, StartSpec
from harness.report.metrics import summarize
from harness.types import Outcome
from harness.verdict import SuccessCriteria, judge

HERE = Path(__file__).parent


@pytest.fixture(autouse=True)
def faulty_plugins_importable(monkeypatch):
    monkeypatch.syspath_prepend(str(HERE))


def test_judge_needs_the_pad_and_the_limits():
    c = SuccessCriteria()
    assert judge(Outcome.LANDED_ON_PAD, c, 0.1, 0.3) == (True, "")
    assert judge(Outcome.LANDED_OFF_PAD, c, 1.7, 0.3) == (False, "landed off the pad")
    assert judge(Outcome.CRASHED, c, 0.1, 2.0)[0] is False
    assert judge(Outcome.STACK_ERROR, c) == (False, "stack error")
    ok, why = judge(Outcome.LANDED_ON_PAD, dataclasses.replace(c, max_touchdown_mps=0.2), 0.1, 0.3)
    assert not ok and why == "touchdown at 0.30 m/s, over the 0.2 m/s limit"
    ok, why = judge(Outcome.LANDED_ON_PAD, dataclasses.replace(c, max_error_m=0.05), 0.1, 0.1)
    assert not ok and "landing error 0.10 m" in why
    ok, why = judge(Outcome.LANDED_ON_PAD, dataclasses.replace(c, max_heading_deg=5.0), 0.1, 0.1, math.radians(8))
    assert not ok and "heading error 8.0 deg" in why
    # the lenient judge only when asked for
    assert judge(Outcome.LANDED_OFF_PAD, dataclasses.replace(c, on_pad=False), 1.7, 0.3) == (True, "")


def test_on_pad_landing_succeeds_and_criteria_travel_in_the_spec():
    spec = EpisodeSpec(site="L3", detector="oracle", root_seed=1, start=StartSpec(alt_m=6.0, north_m=0.5))
    r = run_episode(spec).row
    assert r["outcome"] == "LANDED_ON_PAD" and r["success"] is True and r["verdict_reason"] == ""
    assert r["on_pad"] is True and r["pad_margin_m"] > 0.0
    strict = run_episode(spec.replace(success=SuccessCriteria(max_touchdown_mps=0.05))).row
    assert strict["outcome"] == "LANDED_ON_PAD" and strict["success"] is False
    assert strict["verdict_reason"].startswith("touchdown at") and "0.05 m/s limit" in strict["verdict_reason"]
    assert EpisodeSpec.from_json(strict["spec_json"]).success.max_touchdown_mps == 0.05


def test_an_exception_in_the_stack_is_its_failure():
    spec = EpisodeSpec(site="L3", detector="faulty_plugins:RaisingDetector", root_seed=1,
                       start=StartSpec(alt_m=6.0))
    out = run_episode(spec)
    r = out.row
    assert r["outcome"] == "STACK_ERROR" and r["success"] is False
    assert r["reason"].startswith("detector raised ZeroDivisionError")
    assert "ZeroDivisionError" in r["traceback"] and "faulty_plugins.py" in r["traceback"]
    assert len(out.telemetry) == 39  # the frames flown before the fault
    m = summarize(__import__("pandas").DataFrame([r]))
    assert (m["flown"], m["successes"], m["errors"], m["stack_error"]) == (1, 0, 0, 1)
    wrong = run_episode(spec.replace(detector="faulty_plugins:WrongTypeDetector"))
    bad = wrong.row
    assert bad["outcome"] == "STACK_ERROR" and bad["success"] is False and bad["verdict_reason"] == "stack error"
    assert "it returned tuple, not a Detection or None" in bad["reason"] and bad["traceback"]
    assert len(wrong.telemetry) == 0  # its very first detection broke the contract: no step was flown
    nan = run_episode(spec.replace(detector="faulty_plugins:NanBoxDetector")).row
    assert nan["outcome"] == "STACK_ERROR" and "finite corners_px (4, 2) and bbox_xyxy (4,)" in nan["reason"]


def test_a_contract_error_names_the_plugins_own_method_and_what_to_return():
    """A detector returning a tuple is told where (its own file and line, not
    the harness's check) and how to build a Detection instead."""
    spec = EpisodeSpec(site="L3", detector="faulty_plugins:WrongTypeDetector", root_seed=1, start=StartSpec(alt_m=6.0))
    r = run_episode(spec).row
    lines = (HERE / "faulty_plugins.py").read_text().splitlines()
    cls = next(i for i, t in enumerate(lines) if t.startswith("class WrongTypeDetector"))
    line = next(i for i in range(cls, len(lines)) if lines[i].strip().startswith("def detect")) + 1
    assert f"(faulty_plugins.py:{line}, WrongTypeDetector.detect)" in r["reason"], r["reason"]
    assert "Detection.from_box((x0, y0, x1, y1), score)" in r["reason"]
    assert f'File "{HERE / "faulty_plugins.py"}"' in r["traceback"] and "loop.py" not in r["traceback"]


def test_a_campaign_whose_stack_never_flew_says_so_and_exits_1(tmp_path, capsys):
    spec = tmp_path / "c.toml"
    spec.write_text('[campaign]\nname = "c"\nepisodes = 2\nsites = ["L3"]\n'
                    'detectors = ["faulty_plugins:WrongTypeDetector"]\n')
    out = tmp_path / "run"
    assert main(["campaign", str(spec), "--out", str(out), "--quiet", "--executor", "serial", "--no-report"]) == 1
    cap = capsys.readouterr()
    assert "success 0/2 (landed anywhere 0), 2 stack errors, 0 harness errors" in cap.out
    err = cap.err.strip()
    assert err.startswith("error: every one of the 2 flown episodes ended in a stack error: the stack under test "
                          "never landed; the first (") and "Detection.from_box" in err and "\n" not in err
    assert len(list((out / "rows").glob("*.json"))) == 2  # stored all the same


def _campaign(tmp_path, body: str) -> Path:
    p = tmp_path / "c.toml"
    p.write_text('[campaign]\nname = "c"\nepisodes = 1\nsites = ["L3"]\n' + body)
    return p


@pytest.mark.parametrize("detector, needle", [
    ('{name = "frcnn", options = {checkpoint = "/nonexistent/x.pt"}}', "no such file"),
    ('{name = "frcnn", options = {checkpoint = "JUNK"}}', "truncated or not a torch checkpoint"),
])
def test_bad_checkpoint_fails_at_load_with_no_rows(tmp_path, capsys, detector, needle):
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"not a checkpoint at all")
    spec = _campaign(tmp_path, f"detectors = [{detector.replace('JUNK', str(junk))}]\n")
    out = tmp_path / "run"
    assert main(["campaign", str(spec), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: c.toml: campaign.detectors[0]:") and needle in err and "\n" not in err
    assert not out.exists()


def test_site_without_a_checkpoint_fails_at_load(tmp_path):
    # helipad is a scene with no fine-tuned checkpoint in models/stage2
    assert not (Path(__file__).parents[2] / "models/stage2/helipad.pt").exists()
    with pytest.raises(ConfigError, match=r"campaign.groups\[0\].detectors\[0\]: checkpoint .*helipad.pt: no such file"):
        campaign_from_dict({"campaign": {"name": "c", "sites": ["L3"], "detectors": ["oracle"],
                                         "groups": [{"sites": ["helipad"], "detectors": ["frcnn"]}]}})


def test_plugin_constructor_fault_fails_at_load():
    with pytest.raises(ConfigError, match=r"campaign.controllers\[0\]: cannot build .*RuntimeError: no gains"):
        campaign_from_dict({"campaign": {"name": "c", "sites": ["L3"], "detectors": ["oracle"],
                                         "controllers": ["faulty_plugins:BrokenConstructorController"]}})


def test_non_utf8_campaign_is_one_error(tmp_path, capsys):
    p = tmp_path / "bin.toml"
    p.write_bytes(b'[campaign]\nname = "\xff\xfe"\n')
    assert main(["campaign", str(p), "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: bin.toml: not UTF-8 text") and "\n" not in err


def test_success_table_is_validated_and_recorded(tmp_path):
    with pytest.raises(ConfigError, match=r"campaign.success.max_touchdown_ms: unknown key \(did you mean 'max_touchdown_mps'"):
        campaign_from_dict({"campaign": {"name": "c", "sites": ["L3"], "detectors": ["oracle"],
                                         "success": {"max_touchdown_ms": 0.5}}})
    with pytest.raises(ConfigError, match=r"campaign.success.max_heading_deg: out of range"):
        campaign_from_dict({"campaign": {"name": "c", "sites": ["L3"], "detectors": ["oracle"],
                                         "success": {"max_heading_deg": 90}}})
    from harness.campaign.runner import manifest_for
    from harness.campaign.sampler import sample_episodes

    spec = campaign_from_dict({"campaign": {"name": "c", "sites": ["L3"], "detectors": ["oracle"],
                                            "success": {"max_error_m": 0.2}}})
    assert manifest_for(spec)["campaign_spec"]["success"]["max_error_m"] == 0.2
    assert sample_episodes(spec)[0].success.max_error_m == 0.2


def test_harness_error_makes_the_campaign_exit_nonzero(tmp_path, monkeypatch, capsys):
    """A fault of the harness (not of the stack) is kept out of the rates; the
    campaign stores every row, writes the report, and exits 3."""
    import functools

    import harness.campaign.runner as crunner
    from harness.campaign.runner import run_campaign

    sys.path.insert(0, str(HERE.parent / "campaign"))
    from _tasks import seeded_task

    monkeypatch.setenv("HARNESS_TEST_RAISE", "1")
    # the campaign command imports the runner when it flies (harness/campaign/cli.py)
    monkeypatch.setattr(crunner, "run_campaign", functools.partial(run_campaign, task=seeded_task, executor="serial"))
    spec = tmp_path / "c.toml"
    spec.write_text('[campaign]\nname = "c"\nepisodes = 4\nsites = ["L3"]\ndetectors = ["oracle"]\n')
    out = tmp_path / "run"
    assert main(["campaign", str(spec), "--out", str(out), "--quiet"]) == 3
    cap = capsys.readouterr()
    assert "1 episode(s) ended in a harness error" in cap.err
    assert len(list((out / "rows").glob("*.json"))) == 4 and (out / "report.html").is_file()
    assert "3 harness errors" not in cap.out and ", 1 harness errors" in cap.out


def test_a_plugin_that_reaches_for_the_truth_fails_clearly():
    spec = EpisodeSpec(site="L3", detector="faulty_plugins:TruthPeekingDetector", root_seed=1,
                       start=StartSpec(alt_m=6.0))
    r = run_episode(spec).row
    assert r["outcome"] == "STACK_ERROR" and r["success"] is False
    assert "detector raised AttributeError" in r["reason"]
    assert "the truth and the vehicle state are never given to a plug-in" in r["reason"]
    r = run_episode(spec.replace(detector="oracle", controller="faulty_plugins:ScenePeekingController")).row
    assert r["outcome"] == "STACK_ERROR" and "EpisodeContext has no 'site'" in r["reason"]
    r = run_episode(spec.replace(detector="faulty_plugins:ScenarioPeekingDetector")).row
    assert r["outcome"] == "STACK_ERROR" and "stream 'scenario' is the harness's own" in r["reason"]
    with pytest.raises(ConfigError, match="only the harness's own reference detectors"):
        run_episode(spec.replace(detector="faulty_plugins:FakeReferenceDetector"))
