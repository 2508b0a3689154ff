"""The numeric platform: what decides the last bits of an episode's row.

The harness replays bit for bit on one machine, but three of its parts pick
their machine code from the CPU they run on: llvmpipe (the OSMesa renderer)
JIT-compiles its shaders for the host's SIMD width and FMA, ONNX Runtime's
MLAS and torch's kernels dispatch AVX2 or AVX-512 paths, and numpy's ufuncs
have per-ISA loops. Two machines with different CPUs (an AVX2 CI runner, an
AVX-512 workstation) therefore render a few edge pixels and score a few
boxes differently, and a closed loop carries that into the landing: measured
here, 1-2 mm of landing error and 0.1-0.3 points of detection accuracy on the
ci campaign's Faster R-CNN episodes between two machines.

``numeric_platform()`` names what decides those bits (architecture, the CPU's
SIMD level, the versions of the numeric libraries), so the regression gate
(harness.report.regress) compares rows exactly where the platform is the
baseline's and with tolerances measured for another platform where it is
not. ``OTHER_NUMERICS_ENV`` is how those tolerances are measured: the
environment under which the same episodes run through other machine code on
this machine -- llvmpipe limited to SSE4.1 (no AVX: other rasteriser and
texture-filter code) and numpy with its AVX-512 loops switched off -- so the
spread between the two replays stands in for the spread between two CPUs.
The platform recorded for a run is that of the process that started it; a
Dask cluster of unlike machines flies its episodes on mixed numerics.
ONNX Runtime has no such switch; its per-ISA differences are some 1e-6 of a
box (``harness bench detector``: runtime_box_iou_min), far below what one
changed edge pixel does to a box, so the rendered frames carry the larger part.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.metadata
import platform
import re

#: The SIMD levels named in a platform, most capable first (x86 /proc/cpuinfo flags).
SIMD_LEVELS = ("avx512f", "avx2", "avx", "sse4_1")
#: The libraries whose machine code decides a row's last bits.
NUMERIC_LIBRARIES = ("numpy", "onnxruntime", "torch", "opencv-contrib-python-headless", "jsbsim", "PyOpenGL")


def _cpu_flags() -> set[str]:
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as f:
            for line in f:
                if line.startswith("flags"):
                    return set(line.split(":", 1)[1].split())
    except OSError:
        pass
    return set()


#: The CPU flags that choose a numeric library's kernels (x86): two CPUs with
#: the same set run the same code paths.
_SIMD_FLAG = re.compile(r"^(sse|ssse|avx|fma|f16c|amx|vnni|bmi|vaes|vpclmulqdq|gfni)")


def simd_level() -> str:
    """The CPU's most capable SIMD level of SIMD_LEVELS (with ``+fma``) and a
    short hash of its whole set of SIMD flags (so two CPUs of one level that
    differ in, say, AVX-512 VNNI count as two platforms), or the machine's
    architecture where /proc/cpuinfo names none (not x86)."""
    flags = _cpu_flags()
    level = next((s for s in SIMD_LEVELS if s in flags), None)
    if level is None:
        return platform.machine() or "unknown"
    simd = " ".join(sorted(f for f in flags if _SIMD_FLAG.match(f)))
    return level + ("+fma" if "fma" in flags else "") + f" [{hashlib.sha1(simd.encode()).hexdigest()[:8]}]"


def cpu_model() -> str:
    """The CPU's model name (/proc/cpuinfo's first ``model name``), or the
    platform's processor string where there is none: the machine a figure was
    measured on, for a reader (numeric_platform is what decides the bits)."""
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as f:
            for line in f:
                if line.startswith("model name"):
                    return " ".join(line.split(":", 1)[1].split())
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


def _version(dist: str) -> str | None:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return None


def _mesa_version() -> str | None:
    """The installed Mesa (llvmpipe: OSMesa's and EGL's rasteriser), from the
    Debian package database; None where there is none (the line then leaves it out)."""
    import subprocess

    try:
        out = subprocess.run(["dpkg-query", "-W", "-f", "${Version}", "libosmesa6"], capture_output=True,
                             text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None if out.returncode == 0 else None


@functools.cache
def numeric_platform() -> str:
    """One line naming this machine's numeric platform, e.g.
    ``x86_64 avx512f+fma [15e32db9]; numpy 2.4.6, onnxruntime 1.31.1, ..., mesa 22.3.6-1+deb12u2``.
    Two runs with the same line compute the same bits."""
    libs = [f"{d} {v}" for d in NUMERIC_LIBRARIES if (v := _version(d)) is not None]
    mesa = _mesa_version()
    if mesa:
        libs.append(f"mesa {mesa}")
    return f"{platform.machine()} {simd_level()}; {', '.join(libs)}"


def other_numerics_env() -> dict[str, str]:
    """The environment under which this machine runs other machine code for
    the same computation (see the module docstring): llvmpipe at SSE4.1 and,
    where the CPU has them, numpy's AVX-512 loops switched off."""
    env = {"GALLIUM_OVERRIDE_CPU_CAPS": "sse4.1"}
    try:
        from numpy._core import _multiarray_umath as umath

        feats = umath.__cpu_features__
        wide = [k for k in umath.__cpu_dispatch__ if feats.get(k) and (k.startswith("AVX512") or k == "X86_V4")]
    except (ImportError, AttributeError):  # another numpy layout: leave numpy as it is
        wide = []
    if wide:
        env["NPY_DISABLE_CPU_FEATURES"] = " ".join(wide)
    return env
