"""A bad command line is one ``error:`` line and exit 2, before anything runs,
as a bad spec is (click's own usage errors included)."""

import pytest

from harness.cli import main


@pytest.mark.parametrize("argv, says", [
    (["campaign", "ci", "--workers", "0"], "error: harness campaign: Invalid value for '--workers'"),
    (["campaign"], "error: harness campaign: Missing argument 'SPEC'"),
    (["no-such-command"], "error: harness: No such command 'no-such-command'"),
    (["train", "stage2", "--site", "L1", "--base-views", "0"], "error: harness train stage2: Invalid value for '--base-views'"),
    (["train", "stage2", "--site", "L1", "--images", "0"], "error: harness train stage2: Invalid value for '--images'"),
    (["run", "L3", "--no-such-option"], "error: harness run: No such option '--no-such-option'"),
])
def test_a_bad_command_line_is_one_error_line(argv, says, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    cap = capsys.readouterr()
    assert cap.out == ""
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(says), lines
    assert list(tmp_path.iterdir()) == []  # nothing written
