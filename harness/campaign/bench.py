"""``harness bench campaign``: campaign throughput with 1 and with 2 worker processes.

The same small oracle campaign (no rendering, every episode alike) runs in a
spawn process pool of 1 and then of 2 workers. Each pool is warmed first (one
short episode per worker: imports, JSBSim model load), so the figure is the
steady-state rate a long campaign sees; pool start-up is reported apart.
Episodes per minute = episodes / wall time of the timed batch * 60. On a
shared machine the batches alternate (1, 2, 1, 2, ...) ``--repeat`` times and
the best rate of each is kept, so a burst of someone else's load does not
decide the ratio; the cores other processes used meanwhile are reported too
(on 2 cores, a speedup near 2 needs both free).
"""

from __future__ import annotations

import json
import os
import time

import click

from harness.campaign.executors import make_pool, run_pool, run_task
from harness.campaign.sampler import sample_episodes
from harness.campaign.spec import campaign_from_dict
from harness.errors import require_extra


def bench_specs(episodes: int, timeout_s: float = 120.0):
    spec = campaign_from_dict({"campaign": {
        "name": "bench", "root_seed": 3, "episodes": episodes, "sites": ["L3"], "detectors": ["oracle"],
        "controllers": ["paper"], "timeout_s": timeout_s}}, source="<bench>")
    return sample_episodes(spec)


def _warm(delay_s: float) -> int:
    """One short episode in this worker (imports, model load), then a pause so
    every worker of the pool takes one warm-up task."""
    spec = bench_specs(1, timeout_s=2.0)[0]
    run_task(spec)
    time.sleep(delay_s)
    return os.getpid()


def throughput(workers: int, episodes: int) -> dict:
    psutil = require_extra("psutil", "bench", "harness bench campaign")
    t0 = time.perf_counter()
    pool = make_pool(workers)
    try:
        pids = set(pool.map(_warm, [1.0] * workers))
        warm_s = time.perf_counter() - t0
        rows = []
        procs = [psutil.Process(p) for p in pids] + [psutil.Process()]
        ours0 = sum(sum(p.cpu_times()[:2]) for p in procs)
        sys0 = psutil.cpu_times()
        t1 = time.perf_counter()
        run_pool(bench_specs(episodes), rows.append, task=run_task, pool=pool)
        wall = time.perf_counter() - t1
        sys1 = psutil.cpu_times()
        ours = sum(sum(p.cpu_times()[:2]) for p in procs) - ours0
        busy = (sum(sys1) - sys1.idle - getattr(sys1, "iowait", 0.0)) - (sum(sys0) - sys0.idle - getattr(sys0, "iowait", 0.0))
    finally:
        pool.shutdown(wait=True)
    outcomes = sorted({r.row["outcome"] for r in rows})
    return {"workers": workers, "warm_workers": len(pids), "episodes": len(rows), "wall_s": wall,
            "episodes_per_min": 60.0 * len(rows) / wall, "startup_s": warm_s, "outcomes": outcomes,
            "our_cores": ours / wall, "other_cores": max(0.0, busy - ours) / wall}


@click.command("campaign")
@click.option("--episodes", type=click.IntRange(2, 10_000), default=24, show_default=True,
              help="Episodes in each timed batch (even numbers share 2 workers evenly).")
@click.option("--repeat", type=click.IntRange(1, 20), default=2, show_default=True,
              help="Alternating batches per worker count; the best of each is reported.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def bench_campaign_cmd(episodes, repeat, as_json):
    """Episodes per minute with 1 and 2 workers (process pool, oracle detector)."""
    runs = {1: [], 2: []}
    for _ in range(repeat):
        for w in (1, 2):
            runs[w].append(throughput(w, episodes))
    one = max(runs[1], key=lambda r: r["episodes_per_min"])
    two = max(runs[2], key=lambda r: r["episodes_per_min"])
    out = {
        "episodes": episodes,
        "episodes_per_min_1_worker": one["episodes_per_min"],
        "episodes_per_min_2_workers": two["episodes_per_min"],
        "speedup_2_workers": two["episodes_per_min"] / one["episodes_per_min"],
        "wall_s_1_worker": one["wall_s"],
        "wall_s_2_workers": two["wall_s"],
        "pool_startup_s_1_worker": one["startup_s"],
        "pool_startup_s_2_workers": two["startup_s"],
        "all_episodes_per_min_1_worker": [r["episodes_per_min"] for r in runs[1]],
        "all_episodes_per_min_2_workers": [r["episodes_per_min"] for r in runs[2]],
        "cores_used_by_bench_2_workers": two["our_cores"],
        "cores_used_by_other_processes_2_workers": two["other_cores"],
        "cpu_count": os.cpu_count(),
        "load_avg_1min": os.getloadavg()[0],
        "outcomes": sorted(set(one["outcomes"]) | set(two["outcomes"])),
    }
    if as_json:
        click.echo(json.dumps(out))
        return
    click.echo(f"campaign throughput ({episodes} oracle episodes at L3, spawn pool, warmed):")
    click.echo(f"  1 worker : {out['episodes_per_min_1_worker']:7.1f} episodes/min ({one['wall_s']:.1f} s)")
    click.echo(f"  2 workers: {out['episodes_per_min_2_workers']:7.1f} episodes/min ({two['wall_s']:.1f} s)")
    click.echo(f"  speedup_2_workers: {out['speedup_2_workers']:.2f}  (cores {out['cpu_count']}, load {out['load_avg_1min']:.2f})")
    click.echo(f"  during the 2-worker batch: this bench used {two['our_cores']:.2f} cores, "
               f"other processes {two['other_cores']:.2f} cores")
