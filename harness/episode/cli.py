"""``harness run``: one episode, or the replay of a stored one (read through the run store)."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import click

from harness.campaign.store import RunStore
from harness.config import ConfigError, from_dict, read_toml
from harness.episode.spec import EpisodeSpec
from harness.errors import HarnessError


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


def _check_writable(path: Path) -> None:
    """Before an episode flies: ``path``'s folder exists (made if need be) and can be written."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise HarnessError(f"cannot write {path}: {e.strerror or e}") from None
    if path.is_dir() or not os.access(path.parent, os.W_OK):
        raise HarnessError(f"cannot write {path}: {'a folder' if path.is_dir() else 'its folder is not writable'}")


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
    for name, data in out.files.items():  # an external stack's output and its MAVLink traffic
        (out_dir / name).write_bytes(data)
        written.append(out_dir / name)
    if video and out.frames:
        written.append(write_video(out.frames, out_dir / "episode.mp4"))
    written.append(trajectory_plot(out.telemetry, out.row, out_dir / "trajectory.png"))
    return written


def _write_logs(out, ulog_path: str | None, mcap_path: str | None) -> list[Path]:
    """The episode in the field's formats where asked: a PX4 ULog, an MCAP for Foxglove."""
    written = []
    if ulog_path:
        from harness.episode.ulog import write_ulog

        written.append(write_ulog(out.telemetry, out.row, ulog_path))
    if mcap_path:
        from harness.episode.mcap_log import write_mcap

        written.append(write_mcap(out.telemetry, out.frames, out.scene, out.camera, mcap_path))
    return written


@click.command("run")
@click.argument("site_or_spec", required=False)
@click.option("--detector", help="frcnn | pem | aruco | gps | oracle | module:Class  [default: the spec's, frcnn]")
@click.option("--estimator", help="kalman | module:Class  [default: the spec's, kalman]")
@click.option("--controller", help="paper | improved | module:Class  [default: the spec's, paper]")
@click.option("--seed", type=click.IntRange(min=0), help="root seed of the episode's streams")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), help="write telemetry, result and media here")
@click.option("--video/--no-video", default=None, help="write episode.mp4 with overlays (default: on for --from)")
@click.option("--from", "from_dir", type=click.Path(exists=True, file_okay=False), help="replay an episode of this campaign run")
@click.option("--episode", "episode_id", help="the episode_id to replay (with --from)")
@click.option("--json", "as_json", is_flag=True, help="print the result row as one JSON object")
@click.option("--ulog", "ulog_path", type=click.Path(dir_okay=False), default=None,
              help="also write the episode's telemetry as a PX4 ULog (Flight Review, PlotJuggler, Foxglove)")
@click.option("--mcap", "mcap_path", type=click.Path(dir_okay=False), default=None,
              help="also write the episode as MCAP with Foxglove's schemas: camera frames with the detections "
                   "drawn, the vehicle, camera, pad and obstacles in 3D, every telemetry column")
@click.option("--set", "settings", multiple=True, metavar="NAME=VALUE",
              help="set a campaign parameter, validated like a spec (repeatable): --set nav=ideal --set gnss=none "
                   "--set illumination=2; `harness campaign --explain` lists them")
def run_cmd(site_or_spec, detector, estimator, controller, seed, out_dir, video, from_dir, episode_id, as_json, ulog_path,
            mcap_path, settings):
    """Fly one landing episode (SITE_OR_SPEC: a site name or an episode TOML), or replay a stored one."""
    from harness.episode.loop import run_episode
    from harness.episode.result import comparable

    stored = None
    for path in (ulog_path, mcap_path):
        if path:
            _check_writable(Path(path))
    if from_dir:
        if not episode_id:
            raise HarnessError("--from needs --episode ID")
        if site_or_spec:
            raise HarnessError("give either SITE_OR_SPEC or --from, not both")
        spec, stored = RunStore(from_dir).stored_episode(str(episode_id))
        out_dir = out_dir or str(Path(from_dir) / "replay" / str(episode_id))
        video = True if video is None else video
    else:
        if not site_or_spec:
            raise HarnessError("give a site name (e.g. L3), an episode TOML, or --from RUN_DIR --episode ID")
        spec = load_episode_spec(site_or_spec)
    changes = {}
    if detector:
        changes["detector"], changes["detector_options"] = detector, {}
    if estimator:
        changes["estimator"], changes["estimator_options"] = estimator, {}
    if controller:
        changes["controller"], changes["controller_options"] = controller, {}
    if seed is not None:
        changes["root_seed"] = seed
    if changes or settings:
        if stored is not None:
            raise HarnessError("a replay runs the stored spec as it was: drop --detector/--estimator/--controller/--seed/--set")
        spec = spec.replace(**changes)
    if settings:
        from harness.campaign.params import parse_settings, with_params

        spec = with_params(spec, parse_settings(settings))
    out = run_episode(spec, record_frames=bool(video) or bool(mcap_path))
    _print_row(out.row, as_json)
    written = _write_logs(out, ulog_path, mcap_path)
    if written and not as_json:
        click.echo(f"wrote {', '.join(str(p) for p in written)}")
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
