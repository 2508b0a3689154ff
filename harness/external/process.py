"""The stack's process: started per episode, never outliving it.

The process is started with the episode's ports in its environment, in a
session of its own (so its process group can be signalled as one), with
``PR_SET_PDEATHSIG`` set to SIGKILL (Linux): if the harness process that
started it dies, SIGKILL included, the kernel kills the stack too. ``close``
sends SIGTERM to the group, waits ``TERM_GRACE_S``, then SIGKILL. Its
standard output and error go to a log file; ``tail`` gives the last lines
for a STACK_ERROR's reason.

Descendants: a child in the stack's process group dies with the group's
SIGKILL, one that ignores SIGTERM included. One that leaves the group (a
double fork and ``setsid``, as a daemon does) is found by the token the
stack's environment carries (``HARNESS_STACK_TOKEN``, inherited by every
descendant): ``close`` kills every process whose environment has it. A
descendant that scrubs its own environment is not found.

Limits (``Limits``, from the stack's ``memory_limit_mb``,
``open_files_limit`` and ``cpu_limit_s``): set with setrlimit in the child before it runs, so
its children inherit them; a stack that runs out is a STACK_ERROR whose
reason names the limit.

The episode's folder (``stack_dir``) is named by the harness process that
made it; ``sweep_stale_dirs`` removes those of processes no longer alive
(a campaign killed by SIGKILL cannot remove its own).
"""

from __future__ import annotations

import ctypes
import dataclasses
import itertools
import os
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

#: how long a stack has to exit after SIGTERM before it is killed, s. Chosen
#: here: enough for a Python stack to close its sockets, short beside an episode.
TERM_GRACE_S = 2.0
PR_SET_PDEATHSIG = 1  # <linux/prctl.h>
_PYTHONS = ("python", "python3", f"python3.{sys.version_info.minor}")
#: The environment variable every process of a stack inherits (module docstring).
TOKEN_VAR = "HARNESS_STACK_TOKEN"
DIR_PREFIX = "harness-stack-"
_tokens = itertools.count()


def stack_dir() -> Path:
    """A new folder for one episode's stack files, named ``harness-stack-<pid>-...`` by this process."""
    return Path(tempfile.mkdtemp(prefix=f"{DIR_PREFIX}{os.getpid()}-"))


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def sweep_stale_dirs(root: str | Path | None = None) -> list[Path]:
    """Remove the stack folders under ``root`` (the temporary folder) whose making process is not alive; the
    ones removed. A folder of a live process, or not named as ``stack_dir`` names them, is left alone."""
    removed = []
    for d in Path(root or tempfile.gettempdir()).glob(f"{DIR_PREFIX}*-*"):
        pid = d.name[len(DIR_PREFIX):].split("-", 1)[0]
        if d.is_dir() and pid.isdigit() and not _alive(int(pid)):
            shutil.rmtree(d, ignore_errors=True)
            removed.append(d)
    return removed


def processes_with_token(token: str) -> list[int]:
    """Pids of the live processes whose environment carries ``TOKEN_VAR=token`` (Linux /proc)."""
    needle = f"{TOKEN_VAR}={token}".encode()
    out = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            if needle in (entry / "environ").read_bytes().split(b"\0") and _state(entry) != "Z":
                out.append(int(entry.name))
        except OSError:  # gone, or not ours to read
            continue
    return out


def _state(proc_dir: Path) -> str:
    """A /proc entry's process state letter (Z: a zombie, dead but not reaped)."""
    stat = (proc_dir / "stat").read_text()
    return stat[stat.rindex(")") + 2]


def _die_with_parent() -> None:  # pragma: no cover - runs in the child between fork and exec
    try:
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    except (OSError, AttributeError):
        pass


#: Chosen here: the seconds of CPU between RLIMIT_CPU's SIGXCPU and its SIGKILL (a stack may catch the first).
CPU_GRACE_S = 2


@dataclasses.dataclass(frozen=True)
class Limits:
    """What a stack process may use (set between fork and exec, inherited by
    its children): address space, MiB (RLIMIT_AS), open files and sockets
    (RLIMIT_NOFILE), CPU time, s (RLIMIT_CPU: SIGXCPU at the limit,
    SIGKILL CPU_GRACE_S later), and the size of any file it writes, MiB
    (RLIMIT_FSIZE: its output, which goes to a file, and its own files;
    SIGXFSZ at the limit, and writes past it fail). None: not limited."""

    memory_mb: int | None = None
    open_files: int | None = None
    cpu_s: int | None = None
    output_mb: int | None = None

    def apply(self) -> None:  # pragma: no cover - runs in the child between fork and exec
        if self.memory_mb is not None:
            n = int(self.memory_mb) * 1024 * 1024
            resource.setrlimit(resource.RLIMIT_AS, (n, n))
        if self.open_files is not None:
            hard = resource.getrlimit(resource.RLIMIT_NOFILE)[1]
            n = int(self.open_files) if hard == resource.RLIM_INFINITY else min(int(self.open_files), hard)
            resource.setrlimit(resource.RLIMIT_NOFILE, (n, n))
        if self.cpu_s is not None:
            resource.setrlimit(resource.RLIMIT_CPU, (int(self.cpu_s), int(self.cpu_s) + CPU_GRACE_S))
        if self.output_mb is not None:
            n = int(self.output_mb) * 1024 * 1024
            resource.setrlimit(resource.RLIMIT_FSIZE, (n, n))

    def hint(self, returncode: int, tail: str, output_bytes: int = 0) -> str:
        """The limit a stack that exited with ``returncode``, last printed
        ``tail`` and printed ``output_bytes`` in all most likely ran into, as a
        clause of its STACK_ERROR's reason ("" where nothing points to one). A
        Python stack ignores SIGXFSZ (the interpreter does) and exits on the
        write that failed, with no room left to say so: its output's size
        tells."""
        if self.memory_mb is not None and ("MemoryError" in tail or "std::bad_alloc" in tail
                                           or "Cannot allocate memory" in tail):
            return f" (out of memory: its memory_limit_mb is {self.memory_mb} MiB of address space)"
        if self.open_files is not None and "Too many open files" in tail:
            return f" (out of file descriptors: its open_files_limit is {self.open_files})"
        if self.cpu_s is not None and returncode in (-signal.SIGXCPU, -signal.SIGKILL, 128 + signal.SIGXCPU):
            return f" (out of CPU time: its cpu_limit_s is {self.cpu_s} s)"
        if self.output_mb is not None and (returncode in (-signal.SIGXFSZ, 128 + signal.SIGXFSZ)
                                           or "File too large" in tail
                                           or output_bytes >= self.output_mb * 1024 * 1024):
            return (f" (it wrote past its output_limit_mb of {self.output_mb} MiB: what it printed, or a file "
                    "of its own)")
        return ""


def _child_setup(limits: Limits):
    """The ``preexec_fn`` of a stack: die with the harness, then take its limits."""

    def setup() -> None:  # pragma: no cover - runs in the child between fork and exec
        _die_with_parent()
        limits.apply()

    return setup


def resolve_argv(argv: tuple[str, ...]) -> list[str]:
    """The command as it is run: "python" (or python3) is the harness's own
    interpreter, so a stack written in Python imports what the harness's
    environment has; another program is looked up on PATH."""
    first = argv[0]
    if first in _PYTHONS:
        return [sys.executable, *argv[1:]]
    return [shutil.which(first) or first, *argv[1:]]


def command_problem(argv: tuple[str, ...]) -> str | None:
    """Why ``argv`` cannot be started (None: it can): for a spec's preflight."""
    if not argv or not argv[0]:
        return "the process is an empty command"
    exe = resolve_argv(argv)[0]
    if os.sep not in exe and shutil.which(exe) is None:
        return f"{argv[0]!r} is not a program on PATH"
    if os.sep in exe and not os.access(exe, os.X_OK):
        return f"{exe!r} is not an executable file"
    if exe == sys.executable and len(argv) >= 2 and argv[1] not in ("-m", "-c") and not argv[1].startswith("-"):
        if not Path(argv[1]).is_file():
            return f"no such script: {argv[1]}"
    return None


class StackProcess:
    """One running stack. ``env``: added to the harness's environment."""

    def __init__(self, argv: tuple[str, ...], env: dict[str, str], log_path: Path, cwd: str | None = None,
                 limits: Limits = Limits()):
        self.log_path, self.limits = log_path, limits
        self.token = f"{os.getpid()}.{next(_tokens)}"
        self._log = open(log_path, "wb")
        try:
            self.proc = subprocess.Popen(
                resolve_argv(argv), env={**os.environ, **env, TOKEN_VAR: self.token}, cwd=cwd, stdin=subprocess.DEVNULL,
                stdout=self._log, stderr=subprocess.STDOUT, start_new_session=True,
                preexec_fn=_child_setup(limits))
        except BaseException:
            self._log.close()
            raise
        self.pid = self.proc.pid

    def returncode(self) -> int | None:
        """The exit status, None while it runs."""
        return self.proc.poll()

    def output_bytes(self) -> int:
        """How much it has printed so far."""
        try:
            return self.log_path.stat().st_size
        except OSError:
            return 0

    def tail(self, lines: int = 12) -> str:
        """The last ``lines`` lines of what it printed."""
        self._log.flush()
        try:
            text = self.log_path.read_bytes()[-16384:].decode("utf-8", "replace")
        except OSError:
            return ""
        return "\n".join(text.splitlines()[-lines:])

    def close(self) -> int | None:
        """Stop it (SIGTERM to its group, then SIGKILL) and reap it, kill its descendants that left the group
        (module docstring); its exit status."""
        try:
            if self.proc.poll() is None:
                _signal_group(self.pid, signal.SIGTERM)
                try:
                    self.proc.wait(TERM_GRACE_S)
                except subprocess.TimeoutExpired:
                    pass
            _signal_group(self.pid, signal.SIGKILL)  # whatever of its group is left
            return self.proc.wait()
        finally:
            self._log.close()
            kill_descendants(self.token)


def kill_descendants(token: str, rounds: int = 3) -> None:
    """SIGKILL every process carrying ``token``; a few rounds, for one that forked while the last was sent."""
    for _ in range(rounds):
        pids = processes_with_token(token)
        if not pids:
            return
        for pid in pids:
            try:
                os.kill(pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass


def _signal_group(pid: int, sig: int) -> None:
    try:
        os.killpg(pid, sig)
    except (ProcessLookupError, PermissionError):
        pass
