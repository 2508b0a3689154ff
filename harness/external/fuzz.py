"""``harness fuzz-stacks``: fly hostile stacks (harness.external.hostile_stack) and check the harness.

A campaign of short episodes whose stack is the hostile program, each with
its own behaviour from the episode's "stack" stream (so the run is seeded,
and each episode replayable, though a hostile stack's timing is its own).
What must hold, whatever the stack did (the issue's list of what a broken or
hostile stack must not do to the harness):

- every episode ends as a row: a landing verdict, a failure or a
  STACK_ERROR, never a HARNESS_ERROR;
- the campaign finishes;
- no stack process is left (none carries this run's mark, RUN_VAR, whichever
  worker started it) and no stack folder of this process or of a dead one is
  left in the temporary folder.

It prints the outcomes, the MAVLink messages the vehicle ignored and the
counts of the three checks, and exits 1 when any check fails.
"""

from __future__ import annotations

import collections
import os
import sys
import tempfile
import time
from pathlib import Path

import click

from harness.external.process import DIR_PREFIX

#: Chosen here: a fuzzed episode's simulated seconds (a hostile stack ends its way within 6 s of wall time)
EPISODE_S = 8.0
#: Chosen here: wall seconds a hostile stack has to connect and to answer a frame (the defaults are minutes)
CONNECT_S, ANSWER_S = 3.0, 2.0


#: Chosen here: simulated seconds per wall second of the episodes without video (paced by the wall clock)
NO_VIDEO_PACE = 4.0


def fuzz_campaign(episodes: int, seed: int, run_id: str = "") -> dict:
    """The campaign document of hostile-stack episodes at ``seed``: ``episodes`` per group, one group
    with the raw frame stream (lockstep) and one without video (paced by the wall clock)."""
    stack = {"process": [sys.executable, "-m", "harness.external.hostile_stack"], "name": "hostile",
             "connect_timeout_s": CONNECT_S, "answer_timeout_s": ANSWER_S, "env": {RUN_VAR: run_id}}
    return {"campaign": {
        "name": "fuzz-stacks", "root_seed": int(seed), "episodes": int(episodes), "sites": ["L3"],
        "timeout_s": EPISODE_S, "stack": stack,
        "groups": [{"stack": {**stack, "name": "hostile-no-video", "video": "none",
                              "realtime_factor": NO_VIDEO_PACE}}],
        "params": {"start_alt_m": {"uniform": [3.0, 8.0]}, "start_north_m": {"uniform": [-1.0, 1.0]}}}}


#: The variable that marks this run's stack processes (and, by inheritance, their descendants)
RUN_VAR = "HARNESS_FUZZ_RUN"


def _run_processes(run_id: str) -> int:
    """Live processes that carry this run's mark, whichever worker started them."""
    needle = f"{RUN_VAR}={run_id}".encode()
    n = 0
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                n += needle in (d / "environ").read_bytes()
            except OSError:
                pass
    return n


def _orphan_folders() -> int:
    """Stack folders left in the temporary folder by this process or by a process no longer alive
    (a live campaign's own are not this run's business)."""
    from harness.external.process import _alive

    mine = str(os.getpid())
    n = 0
    for d in Path(tempfile.gettempdir()).glob(f"{DIR_PREFIX}*-*"):
        pid = d.name[len(DIR_PREFIX):].split("-", 1)[0]
        n += pid.isdigit() and (pid == mine or not _alive(int(pid)))
    return n


def fuzz_stacks(episodes: int, seed: int, out: Path, workers: int = 1) -> dict:
    """Fly the hostile campaign into ``out``; its figures (see the module)."""
    from harness.campaign.runner import run_campaign
    from harness.campaign.spec import campaign_from_dict

    run_id = f"{os.getpid()}-{time.time_ns()}"
    spec = campaign_from_dict(fuzz_campaign(episodes, seed, run_id), "fuzz-stacks")
    run = run_campaign(spec, out, executor="serial" if workers == 1 else "pool", workers=workers, progress=False)
    rows = run.table
    outcomes = collections.Counter(rows["outcome"])
    ignored = int(rows["mavlink_ignored"].fillna(0).sum()) + int(rows["landing_targets_ignored"].fillna(0).sum())
    return {"episodes": len(rows), "outcomes": dict(sorted(outcomes.items())),
            "harness_errors": int(outcomes.get("HARNESS_ERROR", 0)), "mavlink_ignored": ignored,
            "leftover_processes": _run_processes(run_id), "leftover_folders": _orphan_folders()}


@click.command("fuzz-stacks")
@click.option("--episodes", type=click.IntRange(min=1), default=20, show_default=True,
              help="episodes with video, and as many without")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True)
@click.option("--out", type=click.Path(file_okay=False), required=True, help="the campaign's run folder (new)")
@click.option("--workers", type=click.IntRange(min=1), default=1, show_default=True)
def fuzz_stacks_cmd(episodes, seed, out, workers):
    """Fly hostile external stacks (random traffic, timing and ends) and check that the harness holds."""
    f = fuzz_stacks(episodes, seed, Path(out), workers)
    click.echo(f"{f['episodes']} episodes of hostile stacks at seed {seed}: "
               + ", ".join(f"{o} {n}" for o, n in f["outcomes"].items()))
    click.echo(f"MAVLink messages and targets the vehicle ignored: {f['mavlink_ignored']}")
    click.echo(f"harness errors {f['harness_errors']}, stack processes left {f['leftover_processes']}, "
               f"stack folders left {f['leftover_folders']}")
    if f["harness_errors"] or f["leftover_processes"] or f["leftover_folders"]:
        raise SystemExit(1)
