"""`harness check-plugin`: a working plug-in passes; a broken one is told what is wrong, in words."""

from pathlib import Path

import pytest

from harness.cli import main

ROOT = Path(__file__).parents[2]


@pytest.fixture(autouse=True)
def importable(monkeypatch):
    monkeypatch.syspath_prepend(str(ROOT / "examples"))
    monkeypatch.syspath_prepend(str(ROOT / "tests" / "episode"))


def test_templates_and_example_pass(capsys):
    for target, role in (("templates.estimator:MyEstimator", "an estimator"),
                         ("mystack.controller:ProportionalController", "a controller")):
        assert main(["check-plugin", target]) == 0
        out = capsys.readouterr().out
        assert out.startswith(f"ok: {target} works as {role}:") and "landed on the pad" in out


@pytest.mark.parametrize("target, words", [
    ("faulty_plugins:TruthPeekingDetector", "reached for something a vehicle does not know"),
    ("faulty_plugins:WrongTypeDetector", "returned the wrong kind of value"),
    ("faulty_plugins:RaisingDetector", "detector raised ZeroDivisionError"),
])
def test_broken_plugins_are_explained(capsys, target, words):
    assert main(["check-plugin", target]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"error: detector {target} failed in its first episode:") and words in err
    assert "\n" not in err


def test_bad_targets_are_one_error(capsys):
    assert main(["check-plugin", "nope.mod:X"]) == 2
    assert "cannot import: ModuleNotFoundError" in capsys.readouterr().err
    assert main(["check-plugin", "faulty_plugins:FakeReferenceDetector"]) == 2
    assert "only the harness's own reference detectors" in capsys.readouterr().err
    assert main(["check-plugin", "harness.types:Detection"]) == 2
    assert "cannot tell its role" in capsys.readouterr().err


@pytest.mark.parametrize("target, words", [
    ("faulty_plugins:GlobalRandomController",
     "is not deterministic: two fresh instances flew the same seed to different rows"),
    ("faulty_plugins:ForgetfulController", "keeps state across episodes: one instance flew the same seed twice"),
])
def test_undeterministic_plugins_are_named(capsys, target, words):
    assert main(["check-plugin", target]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"error: controller {target} {words}") and "\n" not in err
    if "GlobalRandom" in target:
        assert "drew from numpy's global random state" in err and "ctx.streams.rng(role)" in err
    else:
        assert "reset(ctx) must clear" in err and "global random" not in err


def test_a_clock_reading_plugin_is_warned_of_but_passes(capsys):
    assert main(["check-plugin", "faulty_plugins:ClockReadingController"]) == 0
    out = capsys.readouterr().out
    assert "warning: faulty_plugins:ClockReadingController read the host's clock (time.perf_counter)" in out
    assert "ok: faulty_plugins:ClockReadingController works as a controller" in out
