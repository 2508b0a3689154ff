"""The install a new user does: ``pip install .`` (not editable) into a fresh virtual environment, then
the harness from an empty folder renders a site, passes ``doctor`` and flies the shipped ``smoke``
campaign by name (the Faster R-CNN detector among its stacks). What ``make install`` does, an
editable install of the checkout, is the venv this suite runs in: the last test runs its entry point
from an empty folder and finds the checkout's data through setuptools' finder.

Slow (a few minutes: the dependencies are installed and EKF2 compiled), so it runs when asked:
``make test`` asks (HARNESS_TEST_INSTALL=1), a bare ``python -m pytest`` skips it. The package index
is whatever pip is set up to use; nothing else is downloaded (the build's pybind11 and setuptools come
from it too).

torch, torchvision and torch's CUDA wheels (triton, nvidia-*, cuda-*: 5.3 GB of the 6.8 GB a venv
holds) are not copied a second time: the fresh venv sees this venv's installed copies through a
``.pth`` file, at the versions pyproject pins (``pip check`` and pip's resolver judge them as any
installed distribution). Everything else is installed into the fresh venv from the index, so a
dependency pyproject forgets still fails here. Chosen here because copying them filled a CI machine's
disk, and they are the wheels this project does not build or configure.
"""

import csv
import importlib.metadata
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

_ASKED = pytest.mark.skipif(not os.environ.get("HARNESS_TEST_INSTALL"),
                            reason="a fresh-venv install takes minutes; set HARNESS_TEST_INSTALL=1")


def _source_copy(dest: Path) -> Path:
    """The files git would commit (tracked and untracked-but-not-ignored), as a fresh clone has them."""
    listed = subprocess.run(["git", "ls-files", "-co", "--exclude-standard", "-z"], cwd=REPO, capture_output=True,
                            check=True).stdout.decode().split("\0")
    for rel in filter(None, listed):
        src = REPO / rel
        if src.is_file():
            (dest / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / rel)
    return dest


_SHARED_DISTRIBUTIONS = re.compile(r"^(torch|torchvision|triton|nvidia-.*|cuda-.*)$")


def _norm(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def _torch_wheels() -> list[importlib.metadata.Distribution]:
    """The installed distributions of torch, torchvision and torch's CUDA wheels (by name, not by
    requirement tree: torch asks for cuda-toolkit with extras, whose wheels are named alike)."""
    found = {_norm(d.metadata["Name"]): d for d in importlib.metadata.distributions()
             if _SHARED_DISTRIBUTIONS.match(_norm(d.metadata["Name"]))}
    return list(found.values())


def _share_torch_wheels(venv: Path, shared: Path) -> list[str]:
    """Links this venv's installed torch wheels into ``shared`` and puts it on ``venv``'s path; their names."""
    shared.mkdir()
    dists = _torch_wheels()
    for dist in dists:
        site = Path(dist.locate_file(""))
        for top in {Path(str(f)).parts[0] for f in dist.files or []} - {".."}:
            if not (shared / top).exists():
                (shared / top).symlink_to(site / top)
    site_dir = next((venv / "lib").glob("python*/site-packages"))
    (site_dir / "_harness_test_shared_torch.pth").write_text(f"{shared}\n")
    return sorted(_norm(d.metadata["Name"]) for d in dists)


@pytest.mark.slow
@_ASKED
def test_pip_install_gives_a_working_harness_from_any_folder(tmp_path):
    src = _source_copy(tmp_path / "src")
    venv = tmp_path / "venv"
    base_python = getattr(sys, "_base_executable", sys.executable)
    subprocess.run([base_python, "-m", "venv", str(venv)], check=True)
    shared = _share_torch_wheels(venv, tmp_path / "shared")
    assert {"torch", "torchvision"} <= set(shared), shared
    bin_ = venv / "bin"
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYOPENGL_PLATFORM", "VIRTUAL_ENV")}
    env["HARNESS_CACHE_DIR"] = str(tmp_path / "cache")
    t0 = time.perf_counter()
    # pip's own default: bytecode compiled at install (make install does the same, see the Makefile)
    subprocess.run([str(bin_ / "pip"), "install", "-q", str(src)], check=True, env=env, cwd=tmp_path)
    install_s = time.perf_counter() - t0
    site_dir = next((venv / "lib").glob("python*/site-packages"))
    assert not (site_dir / "torch").exists(), "pip installed torch again instead of taking the shared copy"
    shutil.rmtree(src)  # nothing may be read from the source tree any more

    empty = tmp_path / "empty"
    empty.mkdir()

    def harness(*args, timeout=600):
        return subprocess.run([str(bin_ / "harness"), *args], cwd=empty, env=env, capture_output=True, text=True,
                              timeout=timeout)

    where = subprocess.run([str(bin_ / "python"), "-c", "import harness; print(harness.__file__)"], cwd=empty,
                           env=env, capture_output=True, text=True, check=True).stdout.strip()
    assert where.startswith(str(venv)), where
    check = subprocess.run([str(bin_ / "pip"), "check"], env=env, capture_output=True, text=True)
    assert check.returncode == 0, check.stdout

    render = harness("scenes", "render", "L3", "--out", "frames")
    assert render.returncode == 0, render.stderr
    assert sorted(p.name for p in (empty / "frames").glob("*.png")) == [
        "L3_above.png", "L3_low.png", "L3_offset.png", "L3_tilted.png"]

    doctor = harness("doctor")
    assert doctor.returncode == 0, doctor.stdout
    assert f"data: {venv}" in doctor.stdout and "(as installed)" in doctor.stdout

    # a campaign by name, flown end to end: physics, EKF2, renders, the Faster R-CNN detector (its shipped
    # checkpoint, exported to ONNX at load), the store and the report
    smoke = harness("campaign", "smoke", "--out", "runs/smoke", "--quiet")
    assert smoke.returncode == 0, smoke.stderr
    assert smoke.stdout.startswith("runs/smoke: 3/3 episodes stored"), smoke.stdout
    assert "0 harness errors" in smoke.stdout and (empty / "runs" / "smoke" / "report.html").is_file()
    rows = {r["detector"]: r for r in csv.DictReader((empty / "runs" / "smoke" / "episodes.csv").open())}
    assert set(rows) == {"oracle", "gps", "frcnn"}
    assert (rows["frcnn"]["outcome"], rows["frcnn"]["success"]) == ("LANDED_ON_PAD", "True"), rows["frcnn"]
    assert float(rows["frcnn"]["detection_accuracy"]) > 0.9, rows["frcnn"]

    dask = harness("campaign", "quick", "--executor", "dask", "--out", "runs/q")
    assert dask.returncode == 2
    assert dask.stderr.strip().splitlines() == [
        "error: --executor dask needs the Python package 'distributed', which is not installed; "
        "install it with: pip install 'harness[dask]'"]
    print(f"fresh-venv install: {install_s:.0f} s")


def test_the_checkout_s_editable_install_runs_from_any_folder(tmp_path):
    """``make install``'s editable install (the package_dir mapping of scenes/, models/, ... into the
    package under setuptools' finder) as the venv's ``harness`` sees it from outside the checkout."""
    exe = Path(sys.executable).parent / "harness"
    if not exe.is_file():
        pytest.skip(f"no harness entry point beside {sys.executable}: not a make install venv")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "HARNESS_PATH")}
    listed = subprocess.run([str(exe), "scenes", "list"], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert listed.returncode == 0 and "L3" in listed.stdout.split(), listed.stderr
    doctor = subprocess.run([str(exe), "doctor", "--quick"], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert doctor.returncode == 0, doctor.stdout
    assert f"harness: {REPO / 'harness'} (data: {REPO})" in doctor.stdout, doctor.stdout
