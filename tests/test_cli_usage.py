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


def test_the_command_table_says_what_each_command_says_of_itself():
    """--help lists the commands from harness.cli's table without importing them; each line must be
    the command's own one-line help."""
    import importlib

    from harness.cli import BENCH_COMMANDS, COMMANDS

    for table in (COMMANDS, BENCH_COMMANDS):
        for name, (target, help_) in table.items():
            mod, _, attr = target.partition(":")
            cmd = getattr(importlib.import_module(mod), attr)
            assert cmd.get_short_help_str(limit=1000) == help_, f"{name}: update its help in harness/cli.py"


def test_help_imports_no_command():
    """`harness --help` and `harness bench --help` list every command without importing one (torch
    alone took seconds a call)."""
    import subprocess
    import sys

    code = ("import sys, contextlib, io\n"
            "from harness.cli import main, COMMANDS, BENCH_COMMANDS\n"
            "out = io.StringIO()\n"
            "with contextlib.redirect_stdout(out):\n"
            "    main(['--help']); main(['bench', '--help'])\n"
            "mods = {t.split(':')[0] for table in (COMMANDS, BENCH_COMMANDS) for t, _ in table.values()}\n"
            "print(sorted(m for m in sys.modules if m in mods or m.split('.')[0] in ('torch', 'cv2', 'jsbsim')))\n"
            "print(all(n in out.getvalue() for n in COMMANDS) and all(n in out.getvalue() for n in BENCH_COMMANDS))\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert res.stdout.splitlines()[-2:] == ["[]", "True"], res.stdout
