"""``harness doctor``: every check on this machine, and each failure saying what to fix."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

from harness import doctor, paths
from harness.cli import main

REPO = Path(__file__).resolve().parents[1]


def _lines(capsys) -> list[str]:
    return capsys.readouterr().out.strip().splitlines()


def test_doctor_passes_here_and_reports_every_part(capsys, monkeypatch):
    monkeypatch.delenv(paths.ENV_VAR, raising=False)
    monkeypatch.delenv("HARNESS_GL", raising=False)
    assert main(["doctor"]) == 0
    out = _lines(capsys)
    assert out[-1] == "the default path works"
    by_name = {line.split(":")[0][6:]: line for line in out[:-1]}
    assert by_name["gl osmesa (default)"].startswith("ok ")
    assert "rendered a 64x48 frame" in by_name["gl osmesa (default)"]
    assert "gl egl (optional)" in by_name  # ok or warn: egl is not the default path
    assert by_name["torch"].startswith("ok ") and "thread" in by_name["torch"]
    assert by_name["onnxruntime"].startswith("ok ")
    assert f"{REPO / 'scenes'}" in by_name["sites"] and "L3" in by_name["sites"]
    assert "f450" in by_name["aircraft"]
    shipped = sorted(p.relative_to(REPO / "models") for p in (REPO / "models").rglob("*.pt"))
    checked = [name for name in by_name if name.startswith("checkpoint ")]
    assert sorted(Path(c.removeprefix("checkpoint ")) for c in checked) == shipped
    assert all(by_name[c].startswith("ok ") and "sha256" in by_name[c] for c in checked)


def test_a_corrupt_checkpoint_fails_and_names_the_fix(tmp_path, monkeypatch):
    models = tmp_path / "models"
    (models / "stage2").mkdir(parents=True)
    shutil.copy(REPO / "models" / "stage1.pt", models / "stage1.pt")
    (models / "stage2" / "L3.pt").write_bytes((REPO / "models" / "stage2" / "L3.pt").read_bytes()[:5000])
    monkeypatch.setattr(paths, "SHIPPED_MODELS", models)
    checks = {c.name: c for c in doctor.check_checkpoints()}
    assert checks["checkpoint stage1.pt"].level == "ok"
    bad = checks["checkpoint stage2/L3.pt"]
    assert bad.level == "FAIL" and "L3.pt" in bad.detail and "reinstall" in bad.fix


def test_a_checkpoint_that_differs_from_the_installed_wheel_fails(tmp_path, monkeypatch):
    models = tmp_path / "models"
    models.mkdir()
    shutil.copy(REPO / "models" / "stage1.pt", models / "stage1.pt")
    monkeypatch.setattr(paths, "SHIPPED_MODELS", models)
    monkeypatch.setattr(doctor, "installed_hashes", lambda: {(models / "stage1.pt").resolve(): "0" * 64})
    (check,) = doctor.check_checkpoints()
    assert check.level == "FAIL" and "differs from the installed" in check.detail


def test_a_bad_setting_fails_with_its_fix(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv(paths.ENV_VAR, str(tmp_path / "typo"))
    monkeypatch.setenv("HARNESS_GL", "vulkan")
    assert main(["doctor"]) == 1
    out = _lines(capsys)
    fails = [line for line in out if line.startswith("FAIL")]
    assert any("HARNESS_GL='vulkan' is no backend; fix: set HARNESS_GL=osmesa or egl" in f for f in fails)
    assert any("HARNESS_PATH entry" in f and "fix: fix or unset HARNESS_PATH" in f for f in fails)
    assert out[-1] == f"{len(fails)} failure(s)"


def test_a_missing_extra_is_a_warning_naming_the_extra(monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "distributed" else real(name, *a))
    checks = {c.name: c for c in doctor.check_extras()}
    assert checks["extra dask"].level == "warn" and checks["extra dask"].fix == "pip install 'harness[dask]'"
    assert checks["extra test"].level == "ok"


def test_the_gl_probe_child():
    """The child prints the GL renderer's name (exit 0), or one error line (exit 1)."""
    env = {k: v for k, v in os.environ.items() if k != "PYOPENGL_PLATFORM"}
    env["PYTHONPATH"] = str(REPO)
    run = [sys.executable, "-P", "-m", "harness.doctor", "--gl-probe"]
    ok = subprocess.run([*run, "osmesa"], env=env, capture_output=True, text=True, timeout=120)
    assert ok.returncode == 0 and len(ok.stdout.strip().splitlines()) == 1, ok.stderr
    bad = subprocess.run([*run, "vulkan"], env=env, capture_output=True, text=True, timeout=120)
    assert bad.returncode == 1
    assert bad.stderr.strip().splitlines() == ["error: unknown GL backend 'vulkan'; choose from osmesa, egl"]


def test_quick_imports_no_training_framework_and_still_finds_a_damaged_checkpoint(tmp_path, monkeypatch):
    """``--quick`` in a fresh interpreter: the default path works and torch is never imported; a checkpoint cut
    short is still a failure that names it."""
    code = ("import sys\nfrom harness import doctor\nchecks = doctor.run_checks(quick=True)\n"
            "print('torch imported' if 'torch' in sys.modules else 'torch not imported')\n"
            "print('\\n'.join(c.line() for c in checks))")
    env = {k: v for k, v in os.environ.items() if k != paths.ENV_VAR}
    res = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    assert lines[0] == "torch not imported", lines
    assert not any(line.startswith("FAIL") for line in lines), lines
    torch_line = next(line for line in lines if line.startswith("ok    torch:"))
    assert "not imported" in torch_line
    assert any("checkpoint stage1.pt: intact (not loaded: --quick)" in line for line in lines), lines
    models = tmp_path / "models"
    (models / "stage2").mkdir(parents=True)
    (models / "stage2" / "L3.pt").write_bytes((REPO / "models" / "stage2" / "L3.pt").read_bytes()[:-5000])
    monkeypatch.setattr(paths, "SHIPPED_MODELS", models)
    (bad,) = doctor.check_checkpoints(quick=True)
    assert bad.level == "FAIL" and "L3.pt" in bad.detail and "reinstall" in bad.fix
