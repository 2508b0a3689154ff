"""ECL's own unit tests (third_party/px4-ecl/test: 124 googletest cases of
PX4's EKF2 on its sensor simulator and replay data), built from the vendored
sources against Debian's googletest (libgtest-dev, installed by the Makefile)
and run: the filter the harness flies passes the tests its authors wrote.

The build (about two minutes on two cores) is kept in the harness's cache
folder (``$HARNESS_CACHE_DIR``, else ``$XDG_CACHE_HOME/harness``, else
``~/.cache/harness``), under ``ecl-tests/`` and a key: the sha256 of every
vendored ECL and matrix file, the compiler flags and ``g++ --version``. The
same sources with the same compiler are not compiled again, whichever
checkout asks (a fresh clone on a machine that built them once); any change
is a new key and a full build, as ccache would do it. Built without
ECL_HARNESS, so ecl.h is upstream's (third_party/README.md).
"""

from __future__ import annotations

import concurrent.futures
import hashlib
import os
import shutil
import subprocess
from pathlib import Path

import pytest

from harness.perception.runtime import cache_root

ROOT = Path(__file__).resolve().parents[2]
ECL = ROOT / "third_party" / "px4-ecl"
MATRIX = ROOT / "third_party" / "px4-matrix"
FLAGS = ["-std=c++14", "-O1", "-DECL_STANDALONE", f"-I{ECL}", f"-I{ECL / 'EKF'}", f"-I{MATRIX}",
         f"-I{ECL / 'test'}", f"-I{ECL / 'test' / 'sensor_simulator'}", f"-I{ECL / 'test' / 'test_helper'}"]


def _sources() -> list[Path]:
    return sorted([*ECL.glob("EKF/*.cpp"), ECL / "geo" / "geo.cpp", ECL / "geo_lookup" / "geo_mag_declination.cpp",
                   *ECL.glob("test/*.cpp"), *ECL.glob("test/sensor_simulator/*.cpp"),
                   *ECL.glob("test/test_helper/*.cpp")])


#: Chosen here: test sources compiled without optimisation. test_geo_lookup.cpp is 375 kB of tabulated
#: expectations; at -O1 it alone took some 4 min of one core, the suite's longest pole, and optimising
#: a table of literals changes nothing the test checks (the code under test keeps -O1).
UNOPTIMISED = {"test_geo_lookup.cpp"}


def _build_key() -> str:
    """sha256 of what the objects are a function of: every vendored file's path and bytes, the flags, the compiler."""
    h = hashlib.sha256()
    for f in sorted(p for d in (ECL, MATRIX) for p in d.rglob("*") if p.is_file()):
        h.update(str(f.relative_to(ROOT)).encode() + b"\0" + f.read_bytes())
    h.update(repr(([f.replace(str(ROOT), "") for f in FLAGS], sorted(UNOPTIMISED))).encode())  # any checkout
    h.update(subprocess.run(["g++", "--version"], capture_output=True, text=True, check=True).stdout.encode())
    return h.hexdigest()[:16]


def _build_dir() -> Path:
    """Where this build's objects are kept (computed when the test runs: it asks g++ for its version)."""
    return cache_root() / "ecl-tests" / _build_key()


def _compile(src: Path, build: Path) -> Path:
    obj = build / "obj" / (str(src.relative_to(ECL)).replace("/", "_") + ".o")
    if not obj.exists():  # the key names the sources: an object there is of these bytes
        obj.parent.mkdir(parents=True, exist_ok=True)
        flags = [f if f != "-O1" or src.name not in UNOPTIMISED else "-O0" for f in FLAGS]
        tmp = obj.with_name(f"{obj.name}.{os.getpid()}.tmp")  # renamed once whole: a killed build leaves no object
        subprocess.run(["g++", *flags, "-c", str(src), "-o", str(tmp)], check=True, capture_output=True, text=True)
        os.replace(tmp, obj)
    return obj


def _build() -> Path:
    build = _build_dir()
    with concurrent.futures.ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
        objs = list(pool.map(lambda src: _compile(src, build), _sources()))
    exe = build / f"ECL_GTESTS.{os.getpid()}"  # linked every time, against the googletest installed now
    subprocess.run(["g++", *map(str, objs), "-lgtest", "-lpthread", "-o", str(exe)], check=True,
                   capture_output=True, text=True)
    return exe


@pytest.mark.slow
def test_ecl_unit_tests_pass(tmp_path):
    if not Path("/usr/include/gtest/gtest.h").exists():
        pytest.fail("googletest is missing: make install installs Debian's libgtest-dev")
    exe = _build()
    # the replay tests read ../../../test/replay_data and write ../../../test/change_indication
    run_dir = tmp_path / "run" / "a" / "b" / "c"
    run_dir.mkdir(parents=True, exist_ok=True)
    data = tmp_path / "run" / "test"
    (data / "change_indication").mkdir(parents=True, exist_ok=True)
    if (data / "replay_data").exists():
        shutil.rmtree(data / "replay_data")
    shutil.copytree(ECL / "test" / "replay_data", data / "replay_data")
    try:
        out = subprocess.run([str(exe)], cwd=run_dir, capture_output=True, text=True, timeout=600)
    finally:
        exe.unlink(missing_ok=True)
    tail = "\n".join(out.stdout.splitlines()[-15:])
    assert out.returncode == 0, tail
    assert "[  PASSED  ] 124 tests." in out.stdout, tail
