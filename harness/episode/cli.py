"""`harness run` (one episode, or a replay of a stored one) and `harness bench episode`."""

from __future__ import annotations

import json
import math
from pathlib import Path

import click

from harness.config import ConfigError, from_dict, read_toml
from harness.errors import HarnessError
from harness.episode.spec import EpisodeSpec


def load_episode_spec(site_or_spec: str) -> EpisodeSpec:
    """A site name (L1..L5, ...) gives the default episode at that site; a
    .toml path gives the [episode] table of that file."""
    p = Path(site_or_spec)
    if p.suffix == ".toml":
        data = read_toml(p)
        extra = sorted(set(data) - {"episode"})
        if extra:
            raise ConfigError(p.name, extra[0], "unknown key (expected only [episode])")
        return from_dict(EpisodeSpec, data.get("episode", {}), source=p.name, path="episode")
    return EpisodeSpec(site=site_or_spec)


def stored_spec(run_dir: str, episode_id: str) -> tuple[EpisodeSpec, dict]:
    """The recorded spec and row of one episode of a campaign run."""
    from harness.campaign.store import RunStore

    store = RunStore(run_dir)
    store.manifest()  # a clear error where run_dir is no campaign run
    if not store.row_path(str(episode_id)).is_file():
        some = ", ".join(sorted(store.done_ids())[:5]) or "none stored"
        raise HarnessError(f"{run_dir}: no episode {episode_id!r} (stored: {some})")
    row = json.loads(store.row_path(str(episode_id)).read_text())
    return EpisodeSpec.from_json(row["spec_json"], source=f"{run_dir}:{episode_id}"), row


def _print_row(row: dict, as_json: bool) -> None:
    if as_json:
        click.echo(json.dumps({k: _jsonable(v) for k, v in row.items() if k not in ("spec_json", "traceback")}))
        return
    def f(v, fmt):
        return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, fmt)
    click.echo(
        f"{row['site']} {row['detector']}/{row['controller']} seed {row['root_seed']}:{row['index']}: "
        f"{'SUCCESS' if row.get('success') else 'FAILED' + (': ' + row['verdict_reason'] if row.get('verdict_reason') else '')}, "
        f"{row['outcome']} ({row['reason']}); error {f(row['landing_error_m'], '.3f')} m, "
        f"time {f(row['landing_time_s'], '.1f')} s, descent {f(row['mean_descent_speed_mps'], '.2f')} m/s, "
        f"touchdown {f(row['touchdown_speed_mps'], '.2f')} m/s, detection {f(row['detection_accuracy'], '.1%')} (paper's definition {f(row.get('detection_accuracy_paper'), '.1%')}), "
        f"{f(row['mean_frame_ms'], '.1f')} ms/frame; sim {row['sim_time_s']:.1f} s in {row['wall_time_s']:.1f} s wall"
    )


def _jsonable(v):
    if isinstance(v, float) and math.isnan(v):
        return None
    if hasattr(v, "item"):
        return v.item()
    return v


def write_outputs(out, out_dir: Path, video: bool) -> list[Path]:
    """Telemetry (Parquet + CSV), the result row (JSON), and optionally a video
    of the frames with detections, truth and estimates, and a trajectory plot."""
    from harness.episode.media import trajectory_plot, write_video

    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    out.telemetry.to_parquet(out_dir / "telemetry.parquet", index=False)
    out.telemetry.to_csv(out_dir / "telemetry.csv", index=False)
    (out_dir / "result.json").write_text(json.dumps({k: _jsonable(v) for k, v in out.row.items()}, indent=1))
    written += [out_dir / "telemetry.parquet", out_dir / "result.json"]
    if video and out.frames:
        written.append(write_video(out.frames, out_dir / "episode.mp4"))
    written.append(trajectory_plot(out.telemetry, out.row, out_dir / "trajectory.png"))
    return written


@click.command("run")
@click.argument("site_or_spec", required=False)
@click.option("--detector", help="frcnn | aruco | gps | oracle | module:Class  [default: the spec's, frcnn]")
@click.option("--controller", help="paper | improved | module:Class  [default: the spec's, paper]")
@click.option("--seed", type=click.IntRange(min=0), help="root seed of the episode's streams")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), help="write telemetry, result and media here")
@click.option("--video/--no-video", default=None, help="write episode.mp4 with overlays (default: on for --from)")
@click.option("--from", "from_dir", type=click.Path(exists=True, file_okay=False), help="replay an episode of this campaign run")
@click.option("--episode", "episode_id", help="the episode_id to replay (with --from)")
@click.option("--json", "as_json", is_flag=True, help="print the result row as one JSON object")
def run_cmd(site_or_spec, detector, controller, seed, out_dir, video, from_dir, episode_id, as_json):
    """Fly one landing episode (SITE_OR_SPEC: a site name or an episode TOML), or replay a stored one."""
    from harness.episode.loop import run_episode
    from harness.episode.result import comparable

    stored = None
    if from_dir:
        if not episode_id:
            raise HarnessError("--from needs --episode ID")
        if site_or_spec:
            raise HarnessError("give either SITE_OR_SPEC or --from, not both")
        spec, stored = stored_spec(from_dir, episode_id)
        out_dir = out_dir or str(Path(from_dir) / "replay" / str(episode_id))
        video = True if video is None else video
    else:
        if not site_or_spec:
            raise HarnessError("give a site name (e.g. L3), an episode TOML, or --from RUN_DIR --episode ID")
        spec = load_episode_spec(site_or_spec)
    changes = {}
    if detector:
        changes["detector"], changes["detector_options"] = detector, {}
    if controller:
        changes["controller"], changes["controller_options"] = controller, {}
    if seed is not None:
        changes["root_seed"] = seed
    if changes:
        if stored is not None:
            raise HarnessError("a replay runs the stored spec as it was: drop --detector/--controller/--seed")
        spec = spec.replace(**changes)
    out = run_episode(spec, record_frames=bool(video))
    _print_row(out.row, as_json)
    if out_dir:
        paths = write_outputs(out, Path(out_dir), bool(video))
        if not as_json:
            click.echo(f"wrote {', '.join(str(p) for p in paths)}")
    if stored is not None:
        same = comparable({k: _jsonable(v) for k, v in out.row.items()}) == comparable(
            {k: _jsonable(stored.get(k)) for k in out.row})
        if not as_json:
            click.echo("replay matches the stored row" if same else "replay DIFFERS from the stored row")
        if not same:
            raise SystemExit(1)


#: The detector time, ms per frame, at which ``harness bench episode``
#: projects the full loop's real-time factor: chosen here, the target of
#: the detector's move to ONNX Runtime (issue #16), so the figure says whether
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


def episode_bench(site: str = "L3", seed: int = 0, repeat: int = 1) -> dict:
    """The --json object of ``harness bench episode`` (see its help)."""
    import torch

    from harness.episode.loop import STAGES, run_episode

    torch.set_num_threads(1)
    res = {}
    read_s = clock_read_s()
    for name, det in (("oracle", "oracle"), ("full", "frcnn")):
        spec = EpisodeSpec(site=site, detector=det, root_seed=seed)
        # warm the per-process caches (imports, model, renderer) outside the timing
        run_episode(spec.replace(timeout_s=1.0))
        best = None
        for _ in range(repeat):  # the fastest of ``repeat`` runs: other processes only ever slow one down
            with _Timed("harness.perception.frcnn", "clahe_gray") as pre:
                out = run_episode(spec)
            if best is None or out.row["wall_time_s"] < best[0].row["wall_time_s"]:
                best = (out, pre)
        out, pre = best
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
    res["clock_read_us"] = read_s * 1e6
    res["repeat"] = repeat
    # the baseline of this bench is the image-free loop: what perception costs
    res["perception_slowdown"] = res["oracle_real_time_factor"] / res["full_real_time_factor"]
    return res


@click.command("episode")
@click.option("--site", default="L3", show_default=True)
@click.option("--seed", default=0, show_default=True, type=click.IntRange(min=0))
@click.option("--repeat", default=1, show_default=True, type=click.IntRange(1, 20),
              help="Fly each episode this many times and report the fastest (a shared machine).")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
def bench_episode_cmd(site, seed, repeat, as_json):
    """Real-time factor of one full-perception (render + Faster R-CNN) and one oracle episode, one core,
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
