"""``harness bench all`` (also ``harness bench --all``): every bench, one file.

Each bench of ``harness bench`` runs in its own fresh process
(``python -m harness.cli bench NAME --json``), one after another, so no bench
inherits another's caches, threads or GL context. The result is one JSON
object::

    {"measured": {"date", "command", "host", "cpus", "version", "git_commit", "git_dirty", "bench_args"},
     "benches": {name: the object that bench's --json prints, unchanged}}

``--out reports/baselines/bench.json`` writes it where ``harness docs`` reads
the README's speed table from. The defaults are the benches' own defaults;
``--arg NAME:OPTIONS`` passes smaller sizes to one bench (recorded in
``measured.command`` and ``measured.bench_args``).
"""

from __future__ import annotations

import datetime
import json
import os
import platform
import shlex
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import click

from harness import __version__, paths
from harness.errors import HarnessError
from harness.numerics import cpu_model, numeric_platform

#: The source checkout (its git state is recorded); the working folder for an installed wheel.
REPO = paths.CHECKOUT or Path.cwd()
DEFAULT_OUT = Path("reports/baselines/bench.json")


#: Benches ``bench all`` leaves out: ``train`` measures a fine-tune, a
#: figure of the model card and of `harness train stage2` itself, not of the
#: README's speed table that bench.json feeds (chosen here).
NOT_IN_ALL = ("all", "train")


def bench_names() -> list[str]:
    """The individual benches ``bench all`` runs, in the order of ``harness bench --help``'s table."""
    from harness.cli import BENCH_COMMANDS

    return [name for name in BENCH_COMMANDS if name not in NOT_IN_ALL]


def pin_one_core() -> int | None:
    """Pin this process, and the threads it starts later (llvmpipe's), to its
    last allowed core; the core, or None where affinity cannot be set. Why:
    "one core" must mean one core, not a renderer whose threads spread out
    (``bench render``'s and ``bench episode``'s processes)."""
    try:
        cpus = sorted(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {cpus[-1]})
    except (AttributeError, OSError):
        return None
    return cpus[-1]


def git_state(repo: Path = REPO) -> tuple[str | None, bool | None]:
    """(HEAD commit, whether tracked files differ from it); (None, None) outside a git checkout."""
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=repo, capture_output=True, text=True,
                              timeout=30, check=True).stdout.strip()
        status = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=repo,
                                capture_output=True, text=True, timeout=30, check=True).stdout
    except (OSError, subprocess.SubprocessError):
        return None, None
    return head or None, bool(status.strip())


def measurement_metadata(command: str, date: str | None = None) -> dict:
    """Where, when and by what a measurement was made: the ``measured`` object of a baseline file."""
    commit, dirty = git_state()
    return {
        "date": date or datetime.date.today().isoformat(),
        "command": command,
        "host": platform.node(),
        "cpus": os.cpu_count(),
        "cpu_model": cpu_model(),
        "numeric_platform": numeric_platform(),
        "version": __version__,
        "git_commit": commit,
        "git_dirty": dirty,
    }


def parse_bench_args(items: tuple[str, ...] | list[str], names: list[str]) -> dict[str, list[str]]:
    """``("render:--frames 20", ...)`` -> ``{"render": ["--frames", "20"]}``; unknown names are an error."""
    out: dict[str, list[str]] = {}
    for item in items:
        name, sep, opts = item.partition(":")
        if not sep or name not in names:
            raise HarnessError(f"--arg {item!r}: expected NAME:OPTIONS with NAME one of {', '.join(names)}")
        out.setdefault(name, []).extend(shlex.split(opts))
    return out


def bench_argv(name: str, extra: list[str]) -> list[str]:
    """The command line that runs one bench in a fresh interpreter and prints its JSON object."""
    return [sys.executable, "-m", "harness.cli", "bench", name, *extra, "--json"]


def parse_bench_output(name: str, stdout: str) -> dict:
    """The bench's JSON object: the last stdout line that is one (libraries may print before it)."""
    for line in reversed(stdout.splitlines()):
        line = line.strip()
        if line.startswith("{"):
            try:
                obj = json.loads(line)
            except json.JSONDecodeError:
                continue
            if isinstance(obj, dict):
                return obj
    raise HarnessError(f"bench {name}: printed no JSON object (stdout ended {stdout[-300:]!r})")


def run_bench_subprocess(name: str, extra: list[str], timeout_s: float | None = None) -> dict:
    """Run ``harness bench NAME --json`` in its own process; its object, or a HarnessError saying why not."""
    env = dict(os.environ)
    env.setdefault("PYOPENGL_PLATFORM", "osmesa")
    try:
        proc = subprocess.run(bench_argv(name, extra), cwd=REPO, env=env, capture_output=True, text=True,
                              timeout=timeout_s)
    except subprocess.TimeoutExpired:
        raise HarnessError(f"bench {name}: still running after {timeout_s:.0f} s") from None
    if proc.returncode != 0:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-1:] or ["(no output)"]
        raise HarnessError(f"bench {name}: exit {proc.returncode}: {tail[0]}")
    return parse_bench_output(name, proc.stdout)


def command_line(only: tuple[str, ...], args: tuple[str, ...], as_json: bool, out: str | None) -> str:
    """The canonical ``harness bench all ...`` line these options stand for (recorded in the file)."""
    parts = ["harness", "bench", "all"]
    for name in only:
        parts += ["--only", name]
    for a in args:
        parts += ["--arg", a]
    if as_json:
        parts.append("--json")
    if out:
        parts += ["--out", str(out)]
    return shlex.join(parts)


def run_all(names: list[str], bench_args: dict[str, list[str]], command: str,
            runner: Callable[[str, list[str]], dict] | None = None,
            progress: Callable[[str], None] = lambda msg: None) -> dict:
    """Every bench in ``names`` in turn (``runner``: run_bench_subprocess); the combined object.
    A failed bench fails the whole run (after the others have run), so no partial file is ever
    mistaken for a complete measurement."""
    runner = runner or run_bench_subprocess
    benches, failures = {}, []
    for name in names:
        progress(f"bench {name} ...")
        try:
            benches[name] = runner(name, bench_args.get(name, []))
        except HarnessError as e:
            failures.append(str(e))
    if failures:
        raise HarnessError("; ".join(failures))
    measured = measurement_metadata(command)
    measured["bench_args"] = {k: v for k, v in bench_args.items() if v}
    return {"measured": measured, "benches": benches}


def write_json(obj: dict, out: Path) -> Path:
    """Write ``obj`` as indented JSON (stable key order as built), creating the folder."""
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(obj, indent=1) + "\n")
    return out


def run_and_report(only: tuple[str, ...], args: tuple[str, ...], as_json: bool, out: str | None) -> dict:
    """What the command does: run, write ``out`` if given, print JSON or a summary."""
    names = bench_names()
    for name in only:
        if name not in names:
            raise HarnessError(f"--only {name!r}: no such bench (have {', '.join(names)})")
    chosen = [n for n in names if n in only] if only else names
    result = run_all(chosen, parse_bench_args(args, names), command_line(only, args, as_json, out),
                     progress=lambda msg: click.echo(msg, err=True))
    if out:
        write_json(result, Path(out))
    if as_json:
        click.echo(json.dumps(result))
    else:
        for name, obj in result["benches"].items():
            click.echo(f"{name:9s} {len(obj)} figures")
        if out:
            click.echo(f"wrote {out}")
    return result


@click.command("all")
@click.option("--json", "as_json", is_flag=True, help="Print the combined JSON object.")
@click.option("--out", type=click.Path(dir_okay=False), default=None,
              help=f"Also write it to FILE (the README's figures read {DEFAULT_OUT}).")
@click.option("--only", multiple=True, metavar="NAME", help="Run only this bench (repeatable).")
@click.option("--arg", "args", multiple=True, metavar="NAME:OPTIONS",
              help='Extra options for one bench, e.g. "render:--frames 20" (repeatable).')
def bench_all_cmd(as_json: bool, out: str | None, only: tuple[str, ...], args: tuple[str, ...]):
    """Every bench, each in a fresh process, into one JSON object with when/where it was measured."""
    run_and_report(only, args, as_json, out)
