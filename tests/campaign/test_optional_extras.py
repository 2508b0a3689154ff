"""The optional extras (pyproject.toml: dask, bench): without them, one error line naming the extra."""

import sys

import pytest

from harness.cli import main
from harness.errors import HarnessError, require_extra


def test_require_extra_returns_the_module_or_names_the_extra():
    assert require_extra("json", "test", "x").dumps([1]) == "[1]"
    with pytest.raises(HarnessError, match=r"^frobbing needs the Python package 'no_such_mod', which is not "
                                           r"installed; install it with: pip install 'harness\[bench\]'$"):
        require_extra("no_such_mod", "bench", "frobbing")


@pytest.mark.parametrize("argv", [["campaign", "quick", "--executor", "dask"],
                                  ["campaign", "quick", "--scheduler", "tcp://127.0.0.1:1"],
                                  ["search", "search", "--budget", "4", "--executor", "dask"]])
def test_dask_without_distributed_is_one_error_before_anything_runs(argv, monkeypatch, capsys, tmp_path):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    assert main([*argv, "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["error: --executor dask needs the Python package 'distributed', which is not installed; "
                   "install it with: pip install 'harness[dask]'"]
    assert not (tmp_path / "run").exists()


def test_bench_campaign_without_psutil_names_the_bench_extra(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "psutil", None)
    assert main(["bench", "campaign", "--episodes", "2", "--repeat", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["error: harness bench campaign needs the Python package 'psutil', which is not installed; "
                   "install it with: pip install 'harness[bench]'"]
