"""``harness bench episode``: the real-time factor of one oracle, one
full-perception (render + Faster R-CNN) and one perception-error-model
(``pem``: the Faster R-CNN's fitted model, no rendering) episode on one core (the process and
the renderer's threads pinned to it), both on the default navigation (EKF2),
and of the same oracle episode on the fast ``typical`` navigation (the ratio
of the two is what EKF2 costs), the oracle loop against bare JSBSim's F450
flown in the same process (``oracle_to_jsbsim_rtf_ratio``), with the wall time
per control step of each stage of the loop (harness.episode.timing.STAGES) and the
full loop's projected real-time factor with a detector of PROJECTED_DETECT_MS.
"""

from __future__ import annotations

import json

import click

from harness.episode.spec import EpisodeSpec

#: The detector time, ms per frame, at which ``harness bench episode``
#: projects the full loop's real-time factor: chosen here, the target of
#: the detector's move to ONNX Runtime, so the figure says whether
#: everything but the detector leaves room for 2x real time.
PROJECTED_DETECT_MS = 10.0


class _Timed:
    """A module-level function of a detector's module wrapped to add its wall
    time to ``total_s`` while the bench runs (``with``), and put back after.
    Why: the detector's own stages (CLAHE preprocessing inside frcnn's
    detect()) are split off without touching the detector or slowing any
    campaign; a module without the function leaves the split at None."""

    def __init__(self, module_name: str, attr: str):
        import importlib
        import time

        self.module = importlib.import_module(module_name)
        self.attr, self.total_s, self.calls, self._clock = attr, 0.0, 0, time.perf_counter
        self._orig = getattr(self.module, attr, None)

    @property
    def available(self) -> bool:
        return self._orig is not None

    def __enter__(self):
        if self._orig is not None:
            orig, clock = self._orig, self._clock

            def timed(*args, **kwargs):
                t0 = clock()
                try:
                    return orig(*args, **kwargs)
                finally:
                    self.total_s += clock() - t0
                    self.calls += 1

            setattr(self.module, self.attr, timed)
        return self

    def __exit__(self, *exc):
        if self._orig is not None:
            setattr(self.module, self.attr, self._orig)
        return False


def clock_read_s(n: int = 200_000) -> float:
    """Host cost of one ``time.perf_counter()`` read and accumulation, s (the
    stage timers' cost per read)."""
    import time

    clock, acc = time.perf_counter, 0.0
    t0 = clock()
    for _ in range(n):
        c = clock()
        acc += c - c
    return (time.perf_counter() - t0) / n


def _episode_figures(name: str, det: str, out, pre: _Timed, read_s: float) -> dict:
    """The bench's figures of one flown episode, keyed ``<name>_...``: its
    real-time factor, per-step stage times (the detector's preprocessing split
    off), set-up and timer overhead; for the full loop, the projection at
    PROJECTED_DETECT_MS."""
    from harness.episode.timing import STAGES

    res = {}
    row, st = out.row, out.stages
    res[f"{name}_real_time_factor"] = row["sim_time_s"] / row["wall_time_s"]
    res[f"{name}_sim_time_s"] = row["sim_time_s"]
    res[f"{name}_wall_time_s"] = row["wall_time_s"]
    res[f"{name}_outcome"] = row["outcome"]
    res[f"{name}_mean_frame_ms"] = row["mean_frame_ms"]
    per = st.per_step_ms()
    stage_ms = {"render": per["render"], "truth": per["truth"], "preprocess": None, "detect": per["detect"]}
    if pre.available and det == "frcnn":
        stage_ms["preprocess"] = 1e3 * pre.total_s / max(st.steps, 1)
        stage_ms["detect"] = max(0.0, per["detect"] - stage_ms["preprocess"])
    stage_ms.update({k: per[k] for k in STAGES if k not in stage_ms})
    res[f"{name}_stage_ms_per_step"] = stage_ms
    res[f"{name}_steps"] = st.steps
    res[f"{name}_setup_ms"] = 1e3 * st.setup_s
    res[f"{name}_finish_ms"] = 1e3 * st.finish_s
    res[f"{name}_timer_overhead_percent"] = 100.0 * st.clock_reads * read_s / row["wall_time_s"]
    if det == "frcnn":
        runs = row["frames"]  # detector jobs (no latency here: one per frame offered)
        detect_s = st.stage_s["detect"] - pre.total_s
        wall_at = row["wall_time_s"] - detect_s + runs * PROJECTED_DETECT_MS / 1e3
        res["full_detector_runs"] = runs
        res["full_real_time_factor_without_detector"] = row["sim_time_s"] / (row["wall_time_s"] - detect_s)
        res["full_real_time_factor_at_detect_10ms"] = row["sim_time_s"] / wall_at
        res["projected_detect_ms"] = PROJECTED_DETECT_MS
    return res


def episode_bench(site: str = "L3", seed: int = 0, repeat: int = 1) -> dict:
    """The --json object of ``harness bench episode`` (see its help)."""
    import os

    import torch

    from harness.bench_all import pin_one_core
    from harness.episode.loop import run_episode

    core = pin_one_core()  # before the renderer starts its threads
    os.environ.setdefault("LP_NUM_THREADS", "0")  # as in a campaign's one-core worker (campaign.executors)
    torch.set_num_threads(1)
    res = {}
    read_s = clock_read_s()
    from harness.dynamics.navigation import NavSpec

    # the default navigation (EKF2) for both, and the oracle on the fast typical level as well: its baseline
    for name, det, nav in (("oracle", "oracle", "ekf2"), ("oracle_typical", "oracle", "typical"),
                           ("pem", "pem", "ekf2"), ("full", "frcnn", "ekf2")):
        spec = EpisodeSpec(site=site, detector=det, root_seed=seed, nav=NavSpec(level=nav))
        # warm the per-process caches (imports, model, renderer) outside the timing
        run_episode(spec.replace(timeout_s=1.0))
        best = None
        for _ in range(repeat):  # the fastest of ``repeat`` runs: other processes only ever slow one down
            with _Timed("harness.perception.frcnn", "clahe_gray") as pre:
                out = run_episode(spec)
            if best is None or out.row["wall_time_s"] < best[0].row["wall_time_s"]:
                best = (out, pre)
        out, pre = best
        res.update(_episode_figures(name, det, out, pre, read_s))
    # bare JSBSim's F450 in the same process, the fastest of five: what the oracle loop is measured against
    from harness.dynamics.bench import _baseline_rtf

    res["jsbsim_f450_real_time_factor"] = max(_baseline_rtf(40.0, 240) for _ in range(5))
    res["oracle_to_jsbsim_rtf_ratio"] = res["oracle_real_time_factor"] / res["jsbsim_f450_real_time_factor"]
    res["clock_read_us"] = read_s * 1e6
    res["repeat"] = repeat
    res["pinned_core"] = core
    # the baseline of this bench is the image-free loop: what perception costs
    res["perception_slowdown"] = res["oracle_real_time_factor"] / res["full_real_time_factor"]
    # what the perception error model buys: the same episode without rendering or inference (its target: >= 50x)
    res["pem_to_full_speedup"] = res["pem_real_time_factor"] / res["full_real_time_factor"]
    # what EKF2 costs against the fast approximation, the same oracle episode flown on both (its target: >= 0.7)
    res["ekf2_to_typical_rtf_ratio"] = res["oracle_real_time_factor"] / res["oracle_typical_real_time_factor"]
    return res


@click.command("episode")
@click.option("--site", default="L3", show_default=True)
@click.option("--seed", default=0, show_default=True, type=click.IntRange(min=0))
@click.option("--repeat", default=1, show_default=True, type=click.IntRange(1, 20),
              help="Fly each episode this many times and report the fastest (a shared machine).")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
def bench_episode_cmd(site, seed, repeat, as_json):
    """Real-time factor of one full-perception (render + Faster R-CNN), one PEM and one oracle episode, one core,
    with the wall time per control step of each stage of the loop (render, truth, preprocess, detect,
    estimate, control, telemetry, physics, other) and the full loop's projected real-time factor with a
    10 ms detector."""
    res = episode_bench(site, seed, repeat)
    if as_json:
        click.echo(json.dumps(res))
        return
    for k, v in res.items():
        if isinstance(v, dict):
            click.echo(f"{k:28s} " + ", ".join(f"{s} {'-' if x is None else format(x, '.3f')}" for s, x in v.items()))
        else:
            click.echo(f"{k:28s} {v:.3f}" if isinstance(v, float) else f"{k:28s} {v}")
