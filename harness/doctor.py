"""``harness doctor``: is this installation able to fly, and if not, what to install or set.

Each check prints one line, ``ok``, ``warn`` or ``FAIL``, with what it found
and, where it did not pass, the fix. The exit status is 0 when the default
path works (the default GL backend renders a frame, torch and ONNX Runtime
load, every shipped checkpoint loads and is intact, sites and an aircraft are
found) and 1 otherwise; a non-default backend (egl when osmesa is the
default) or a missing optional extra is a ``warn``, never a failure.

GL: PyOpenGL binds its platform once per process, so each backend is probed
in a child process (``python -m harness.doctor --gl-probe BACKEND``) that
applies the harness's pyrender workarounds (harness/camera/gl_compat.py),
draws one triangle 2 m in front of the camera offscreen and checks its depth
and colour at the frame's centre against the empty corner.

``--quick`` imports no training framework (seconds less): torch is found, not
imported; a checkpoint is judged by its bytes (the wheel's sha256 where
installed, and the CRC of every member of its zip file) instead of loaded;
the readiness warnings come from the checkpoints' load records (harness/
perception/runtime.py) and are left out for a checkpoint without one.
"""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
from pathlib import Path

import click

from harness import paths
from harness.errors import HarnessError
from harness.perception.provenance import file_sha256

#: The probe frame, px, and the seconds a probe may take (a first Mesa start compiles shaders).
PROBE_W_PX, PROBE_H_PX = 64, 48
PROBE_TIMEOUT_S = 120.0
#: What each GL backend needs from Debian (the Makefile's SYSTEM_PKGS).
GL_PACKAGES = {"osmesa": "libosmesa6", "egl": "libegl1 libegl-mesa0 libgl1-mesa-dri"}
#: Optional extras: module -> (extra, what needs it).
EXTRAS = {"distributed": ("dask", "--executor dask"), "psutil": ("bench", "harness bench campaign"),
          "pytest": ("test", "the test suite")}


@dataclasses.dataclass(frozen=True)
class Check:
    """One line of the report. level: ok | warn | FAIL (only FAIL makes the exit status 1)."""

    level: str
    name: str
    detail: str
    fix: str = ""

    def line(self) -> str:
        text = f"{self.level:<5} {self.name}: {self.detail}"
        return text + (f"; fix: {self.fix}" if self.fix else "")


def default_backend() -> str:
    """The backend a renderer uses when none is named (harness/camera/renderer.py)."""
    return os.environ.get("HARNESS_GL", "osmesa")


# -- GL ------------------------------------------------------------------------------------------------------


def gl_probe(backend: str) -> str:
    """Render one triangle with ``backend`` in this process; returns the GL
    renderer's name. Raises HarnessError when no context can be made or the frame is wrong."""
    import numpy as np

    from harness.camera import gl_compat

    gl_compat.apply(backend)
    from harness._vendor import pyrender

    try:
        osr = pyrender.OffscreenRenderer(PROBE_W_PX, PROBE_H_PX)
    except Exception as e:
        raise HarnessError(f"cannot create a {backend} GL context ({type(e).__name__}: {e})") from None
    try:
        from OpenGL.GL import GL_RENDERER, glGetString

        name = glGetString(GL_RENDERER)
        name = name.decode() if isinstance(name, bytes) else str(name)
        tri = np.array([[-0.5, -0.5, -2.0], [0.5, -0.5, -2.0], [0.0, 0.5, -2.0]], np.float32)
        prim = pyrender.Primitive(positions=tri, indices=np.array([[0, 1, 2]]),
                                  material=pyrender.MetallicRoughnessMaterial(baseColorFactor=[1, 1, 1, 1]))
        scene = pyrender.Scene(bg_color=[0, 0, 0, 1], ambient_light=[1, 1, 1])
        scene.add(pyrender.Mesh([prim]))
        scene.add(pyrender.PerspectiveCamera(yfov=1.0), pose=np.eye(4))
        color, depth = osr.render(scene)
        c = (PROBE_H_PX // 2, PROBE_W_PX // 2)
        # the triangle lies 2 m in front of the camera and covers the centre, not the corner
        if not (abs(float(depth[c]) - 2.0) < 1e-3 and float(depth[0, 0]) == 0.0
                and color[c].tolist() != color[0, 0].tolist()):
            raise HarnessError(f"{backend} rendered a wrong frame (centre depth {float(depth[c]):.3f} m, "
                               f"colour {color[c].tolist()}; corner depth {float(depth[0, 0]):.3f} m, "
                               f"colour {color[0, 0].tolist()})")
    finally:
        osr.delete()
    return name


def check_gl(backend: str, default: str) -> Check:
    """Probe ``backend`` in a child process; FAIL for the default backend, warn for another."""
    # -P and PYTHONPATH: the child imports this very harness, whatever folder it runs in
    cmd = [sys.executable, "-P", "-m", "harness.doctor", "--gl-probe", backend]
    env = {k: v for k, v in os.environ.items() if k != "PYOPENGL_PLATFORM"}
    env["PYTHONPATH"] = str(Path(__file__).resolve().parents[1])
    role = "default" if backend == default else "optional"
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=PROBE_TIMEOUT_S, env=env)
        out = (proc.stdout.strip().splitlines() or [""])[-1]
        err = (proc.stderr.strip().splitlines() or [f"exit status {proc.returncode}"])[-1]
        ok = proc.returncode == 0
    except subprocess.TimeoutExpired:
        ok, out, err = False, "", f"no frame within {PROBE_TIMEOUT_S:.0f} s"
    if ok:
        return Check("ok", f"gl {backend} ({role})", f"rendered a {PROBE_W_PX}x{PROBE_H_PX} frame on {out}")
    fix = f"apt-get install {GL_PACKAGES[backend]}"
    if backend == default:
        other = next(b for b in GL_PACKAGES if b != backend)
        fix += f", or set HARNESS_GL={other} if that backend works"
    return Check("FAIL" if backend == default else "warn", f"gl {backend} ({role})", err.removeprefix("error: "),
                 fix)


# -- Python packages -----------------------------------------------------------------------------------------


def check_torch_installed() -> Check:
    """torch found and its version, without importing it (``--quick``)."""
    import importlib.util
    from importlib import metadata

    if importlib.util.find_spec("torch") is None:
        return Check("FAIL", "torch", "not installed", "pip install 'torch==2.14.1'")
    return Check("ok", "torch", f"{metadata.version('torch')} installed (not imported: --quick)")


def check_torch() -> Check:
    try:
        import torch
    except Exception as e:
        return Check("FAIL", "torch", f"cannot import ({type(e).__name__}: {e})", "pip install 'torch==2.14.1'")
    cores = os.cpu_count() or 1
    threads = torch.get_num_threads()
    detail = f"{torch.__version__}, {threads} intra-op thread(s) on {cores} core(s)"
    if threads > cores:
        return Check("warn", "torch", detail + ": more threads than cores", f"set OMP_NUM_THREADS={cores}")
    return Check("ok", "torch", detail + " (a campaign runs one episode per core, one thread each)")


def check_ekf2() -> Check:
    """The compiled EKF2 (harness.dynamics._ecl): it imports and a filter initialises on a still IMU."""
    try:
        from harness.dynamics import _ecl
    except Exception as e:
        return Check("FAIL", "ekf2", f"the compiled EKF2 does not import ({type(e).__name__}: {e})",
                     "reinstall harness (pip install . or make install): it compiles third_party/px4-ecl")
    ekf = _ecl.Ekf2({}, 1.0 / 240.0)
    rows = []
    for k in range(1, 2400):  # ten seconds still and level: the IMU at 240 Hz, barometer and compass at 20 Hz
        t_us = round(k * 1e6 / 240)
        rows.append([t_us, 0, 0, 0, 0, 0, 0, -9.80665] + [0] * 8)
        if k % 12 == 0:
            rows += [[t_us, 1, 0.0] + [0] * 13, [t_us, 2, 0.2, 0.0, 0.4] + [0] * 11]
    ekf.feed(__import__("numpy").array(rows, float))
    ok = ekf.status()["control_bits"] & 1  # tilt aligned
    detail = f"PX4 ECL {len(_ecl.Ekf2.parameter_names())} parameters; aligns on ten seconds of still sensors: " \
             + ("yes" if ok else "NO")
    return Check("ok" if ok else "FAIL", "ekf2", detail, "" if ok else "reinstall harness")


def check_onnxruntime() -> Check:
    try:
        import onnxruntime as ort
    except Exception as e:
        return Check("FAIL", "onnxruntime", f"cannot import ({type(e).__name__}: {e})",
                     "pip install 'onnxruntime==1.31.1', or run the detector with runtime = \"torch\"")
    from harness.perception.runtime import cache_dir

    cache = cache_dir()
    where = cache
    while not where.exists() and where != where.parent:
        where = where.parent
    detail = f"{ort.__version__}, providers {', '.join(ort.get_available_providers())}; export cache {cache}"
    if not os.access(where, os.W_OK):
        return Check("FAIL", "onnxruntime", detail + " is not writable", "set HARNESS_CACHE_DIR to a writable folder")
    return Check("ok", "onnxruntime", detail)


def check_extras() -> list[Check]:
    import importlib.util

    out = []
    for module, (extra, what) in EXTRAS.items():
        if importlib.util.find_spec(module) is not None:
            out.append(Check("ok", f"extra {extra}", f"{module} installed ({what})"))
        else:
            out.append(Check("warn", f"extra {extra}", f"{module} not installed, needed by {what} only",
                             f"pip install 'harness[{extra}]'"))
    return out


# -- data ----------------------------------------------------------------------------------------------------


def installed_hashes() -> dict[Path, str]:
    """sha256 (hex) of each file as the installed wheel's RECORD lists it; empty for a source checkout
    or an editable install (whose RECORD lists no data files)."""
    import base64
    from importlib import metadata

    try:
        dist = metadata.distribution("harness")
    except metadata.PackageNotFoundError:
        return {}
    out = {}
    for f in dist.files or []:
        if f.hash is not None and f.hash.mode == "sha256":
            digest = base64.urlsafe_b64decode(f.hash.value + "=" * (-len(f.hash.value) % 4)).hex()
            out[Path(f.locate()).resolve()] = digest
    return out


def _zip_intact(path: Path) -> None:
    """HarnessError unless ``path`` is a zip file (torch's checkpoint format) whose every member's CRC holds."""
    import zipfile

    try:
        with zipfile.ZipFile(path) as z:
            bad = z.testzip()
    except (zipfile.BadZipFile, OSError) as e:
        raise HarnessError(f"checkpoint {path}: not a torch checkpoint file ({e})") from None
    if bad is not None:
        raise HarnessError(f"checkpoint {path}: member {bad} is damaged (CRC)")


def check_checkpoints(quick: bool = False) -> list[Check]:
    """Every shipped checkpoint loads (``quick``: its zip file is intact), and
    (installed from a wheel) its bytes are the wheel's."""
    if quick:
        load_checkpoint = _zip_intact
    else:
        from harness.perception.checkpoint import load_checkpoint

    files = sorted(paths.SHIPPED_MODELS.glob("*.pt")) + sorted(paths.SHIPPED_MODELS.glob("stage2/*.pt"))
    if not files:
        return [Check("FAIL", "checkpoints", f"none in {paths.SHIPPED_MODELS}",
                      "reinstall harness (pip install --force-reinstall harness)")]
    record = installed_hashes()
    out = []
    for f in files:
        name = f"checkpoint {f.relative_to(paths.SHIPPED_MODELS)}"
        sha = file_sha256(f)
        expected = record.get(f.resolve())
        if expected is not None and expected != sha:
            out.append(Check("FAIL", name, f"sha256 {sha[:12]} differs from the installed {expected[:12]}",
                             "reinstall harness (pip install --force-reinstall harness)"))
            continue
        try:
            load_checkpoint(f)
        except HarnessError as e:
            out.append(Check("FAIL", name, str(e), "restore the file from the checkout or reinstall harness"))
            continue
        how = "as installed" if expected is not None else "no install record to compare (source checkout)"
        out.append(Check("ok", name, f"{'intact (not loaded: --quick)' if quick else 'loads'}; sha256 {sha[:12]} ({how})"))
    return out


def check_readiness(quick: bool = False) -> list[Check]:
    """The readiness warnings (harness.perception.readiness) of every site's
    detector checkpoint as a campaign would find it (HARNESS_PATH first):
    advice, never a failure. ``quick``: only checkpoints with a load record."""
    from harness.perception.readiness import checkpoint_warnings
    from harness.perception.runtime import checkpoint_record

    try:
        sites = paths.site_names()
    except HarnessError:
        return []  # check_data names a HARNESS_PATH that cannot be read
    out = []
    for site in sites:
        f = paths.checkpoint(f"stage2/{site}.pt")
        if not f.is_file() or (quick and checkpoint_record(f) is None):
            continue
        try:
            warnings = checkpoint_warnings(f)
        except HarnessError:
            continue  # check_checkpoints (shipped) or the campaign's preflight (a user's) names the fault
        name = f"detector {site}"
        if not warnings:
            out.append(Check("ok", name, f"{f}: no readiness warning"))
        out += [Check("warn", name, w) for w in warnings]
    return out


def _found(kind: str, dirs: list[Path], names_in) -> str:
    return "; ".join(f"{d} ({len(names_in(d))}: {' '.join(names_in(d))})" for d in dirs) or f"no {kind} folder"


def check_data() -> list[Check]:
    try:
        users = paths.user_roots()
    except HarnessError as e:
        return [Check("FAIL", paths.ENV_VAR, str(e), f"fix or unset {paths.ENV_VAR}")]
    out = [Check("ok", paths.ENV_VAR, ", ".join(map(str, users)) if users else
                 f"not set: only the shipped data (set {paths.ENV_VAR}=DIR, DIR holding scenes/, models/stage2/, "
                 "aircraft/)")]
    sites = paths.site_names()
    detail = _found("scenes", paths.site_dirs(), lambda d: sorted(p.stem for p in d.glob("*.toml")))
    out.append(Check("ok" if sites else "FAIL", "sites", f"{len(sites)} found: {detail}",
                     "" if sites else "reinstall harness, or add DIR/scenes/<site>.toml on HARNESS_PATH"))
    campaigns = paths.campaign_names()
    out.append(Check("ok" if campaigns else "warn", "campaigns", f"{len(campaigns)} found: {' '.join(campaigns)}"))
    aircraft = paths.aircraft_names()
    detail = _found("aircraft", paths.aircraft_dirs(),
                    lambda d: sorted(p.name for p in d.iterdir() if (p / f"{p.name}.xml").is_file()))
    out.append(Check("ok" if aircraft else "FAIL", "aircraft", detail,
                     "" if aircraft else "reinstall harness, or add DIR/aircraft/<name>/<name>.xml on HARNESS_PATH"))
    missing = [s for s in sites if not paths.checkpoint(f"stage2/{s}.pt").is_file()]
    out.append(Check("ok", "site detectors", f"{len(sites) - len(missing)} of {len(sites)} sites have "
                     f"models/stage2/<site>.pt (frcnn needs one; the others fly oracle, gps or fiducial, or "
                     f"`harness train stage2 --site SITE`){': none for ' + ' '.join(missing) if missing else ''}"))
    return out


def run_checks(quick: bool = False) -> list[Check]:
    """Every check, in the order printed (``quick``: the module docstring's)."""
    default = default_backend()
    checks = [Check("ok", "harness", f"{Path(__file__).resolve().parent} (data: {paths.SHIPPED_ROOT})")]
    if default not in GL_PACKAGES:
        checks.append(Check("FAIL", "gl", f"HARNESS_GL={default!r} is no backend", "set HARNESS_GL=osmesa or egl"))
    checks += [check_gl(b, default) for b in GL_PACKAGES]
    checks += [check_torch_installed() if quick else check_torch(), check_onnxruntime(), check_ekf2()]
    checks += check_data()
    checks += check_checkpoints(quick)
    checks += check_readiness(quick)
    checks += check_extras()
    return checks


@click.command("doctor")
@click.option("--quick", is_flag=True, help="Import no training framework: torch found, not imported; checkpoints "
              "checked by their bytes, not loaded.")
def doctor_cmd(quick: bool):
    """Check that this installation can render, detect and fly; say what to install or set for each failure.
    Exit status 0 when the default path works, 1 otherwise."""
    checks = run_checks(quick)
    for c in checks:
        click.echo(c.line())
    failed = [c for c in checks if c.level == "FAIL"]
    click.echo(f"{len(failed)} failure(s)" if failed else "the default path works")
    click.get_current_context().exit(1 if failed else 0)


def main(argv: list[str]) -> int:
    """``python -m harness.doctor --gl-probe BACKEND``: the child process of check_gl."""
    if len(argv) != 2 or argv[0] != "--gl-probe":
        print("usage: python -m harness.doctor --gl-probe osmesa|egl", file=sys.stderr)
        return 2
    try:
        print(gl_probe(argv[1]))
    except HarnessError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
