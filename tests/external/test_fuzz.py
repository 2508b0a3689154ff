"""Hostile external stacks (harness.external.hostile_stack) flown by ``harness fuzz-stacks``: every episode
ends as a row and none as a harness error, the campaign finishes, nothing of the stacks is left; and the
rule that tells a stack's fault from the harness's in an external stack's place."""

from __future__ import annotations

import pytest

from harness.cli import main
from harness.episode.contract import StackFault, StackProcessFault, stack_call
from harness.external.fuzz import fuzz_stacks
from harness.external.session import ExternalStack

pytestmark = pytest.mark.slow


def test_hostile_stacks_end_as_rows_and_leave_nothing(tmp_path):
    f = fuzz_stacks(5, seed=11, out=tmp_path / "fz")
    assert f["episodes"] == 10 and sum(f["outcomes"].values()) == 10
    assert f["harness_errors"] == 0 and f["leftover_processes"] == 0 and f["leftover_folders"] == 0
    assert "STACK_ERROR" in f["outcomes"] and len(f["outcomes"]) >= 2  # some broke the rules, some flew
    assert f["mavlink_ignored"] > 0


def test_the_command_says_what_held_and_exits_0(tmp_path, capsys):
    assert main(["fuzz-stacks", "--episodes", "1", "--seed", "4", "--out", str(tmp_path / "fz")]) == 0
    out = capsys.readouterr().out
    assert "2 episodes of hostile stacks at seed 4" in out
    assert "harness errors 0, stack processes left 0, stack folders left 0" in out


def test_an_exception_of_the_harness_s_own_side_is_the_harness_s_not_the_stack_s():
    session = ExternalStack()

    def broken(nav):
        raise ValueError("a bug of the autopilot model")

    session.control = broken
    with pytest.raises(ValueError, match="autopilot model"):
        stack_call("controller", session.controller_role.step, 0.0, None, None)

    def stack_did(nav):
        raise StackProcessFault("the stack process exited with status 3", "its last words")

    session.control = stack_did
    with pytest.raises(StackFault, match="external stack: the stack process exited") as fault:
        stack_call("controller", session.controller_role.step, 0.0, None, None)
    assert fault.value.role == "stack" and fault.value.traceback == "its last words"  # the process's, not ours

    def plugin(t, est, nav):  # a plug-in's own code: whatever it raises is the stack's
        raise ValueError("a plug-in's bug")

    with pytest.raises(StackFault, match="controller raised ValueError"):
        stack_call("controller", plugin, 0.0, None, None)
