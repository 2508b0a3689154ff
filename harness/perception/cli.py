"""``harness dataset`` and ``harness train stage1|stage2|card``: thin shells
over harness.perception.dataset / stages (which the tests call directly)."""

from __future__ import annotations

import json
import shlex
import sys
from pathlib import Path

import click

from harness import paths
from harness.perception.frcnn import MODELS_DIR

STAGE1_PATH = MODELS_DIR / "stage1.pt"


def _command() -> str:
    return "harness " + " ".join(shlex.quote(a) for a in sys.argv[1:])


@click.command("dataset")
@click.option("--out", type=click.Path(file_okay=False), default="data/stage1", show_default=True,
              help="directory to write images/ and annotations.json into")
@click.option("--images", type=int, default=900, show_default=True, help="number of images")
@click.option("--seed", type=int, default=0, show_default=True, help="root seed of scenes, poses and splits")
@click.option("--sites", default="", help="comma-separated site names (default: every site in scenes/)")
@click.option("--quiet", is_flag=True, help="no progress bar")
def dataset_cmd(out, images, seed, sites, quiet):
    """Render the stage-1 detector dataset (COCO-style JSON, 70:20:10 split)."""
    from harness.config import from_dict
    from harness.perception.dataset import DatasetSpec, render_dataset

    spec = from_dict(DatasetSpec, {"images": images, "seed": seed,
                                   "sites": [s for s in sites.split(",") if s]}, source="harness dataset")
    info = render_dataset(spec, out, progress=not quiet)
    click.echo(f"wrote {info['images']} images ({info['counts']}) and {info['annotations']} boxes to {out}")


@click.group("train")
def train_cmd():
    """Two-stage detector training (the paper's): stage1 on the dataset, stage2 on one site."""


@train_cmd.command("stage1")
@click.option("--data", type=click.Path(file_okay=False), default="data/stage1", show_default=True)
@click.option("--out", type=click.Path(dir_okay=False), default=str(STAGE1_PATH), show_default=True)
@click.option("--seed", type=int, default=None, help="weight-init and batch seed [default: 0]")
@click.option("--max-epochs", type=int, default=None, help="[default: harness.perception.train.STAGE1]")
@click.option("--min-epochs", type=int, default=None)
@click.option("--target-loss", type=float, default=None)
@click.option("--max-time-s", type=float, default=None)
@click.option("--threads", type=int, default=None)
@click.option("--quiet", is_flag=True)
def stage1_cmd(data, out, seed, max_epochs, min_epochs, target_loss, max_time_s, threads, quiet):
    """Train a fresh detector on the stage-1 dataset."""
    from harness.perception.stages import run_stage1, stage1_config

    cfg = stage1_config(seed=seed, max_epochs=max_epochs, min_epochs=min_epochs, target_loss=target_loss,
                        max_time_s=max_time_s, threads=threads)
    meta = run_stage1(data, out, cfg, command=_command(), progress=not quiet)
    h = meta["train"]
    click.echo(f"stage1: {h['epochs']} epochs, loss {h['final_loss']:.3f} ({h['stop']}), {h['train_s']:.0f} s; "
               f"eval {json.dumps(meta['eval'])}; saved {out}")


@train_cmd.command("stage2")
@click.option("--site", required=True, help="the target site (a name in scenes/)")
@click.option("--stage1", "stage1_path", type=click.Path(dir_okay=False), default=str(STAGE1_PATH), show_default=True)
@click.option("--out", type=click.Path(dir_okay=False), default=None,
              help="[default: models/stage2/<site>.pt in the first HARNESS_PATH folder, else the shipped models/]")
@click.option("--images", type=click.IntRange(1, 10000), default=None, help="augmented images to fine-tune on "
              "[default: 50, the paper's 25: harness.perception.stages.STAGE2_IMAGES says why]")
@click.option("--base-views", type=click.IntRange(1, 1000), default=5, show_default=True,
              help="renders of the site they come from")
@click.option("--eval-frames", type=click.IntRange(0, 100000), default=100, show_default=True,
              help="held-out renders to evaluate on (0: none)")
@click.option("--seed", type=int, default=None, help="[default: 0]")
@click.option("--max-epochs", type=int, default=None, help="[default: harness.perception.train.STAGE2]")
@click.option("--target-loss", type=float, default=None)
@click.option("--max-time-s", type=float, default=None)
@click.option("--threads", type=int, default=None)
@click.option("--quiet", is_flag=True)
def stage2_cmd(site, stage1_path, out, images, base_views, eval_frames, seed, max_epochs, target_loss, max_time_s,
               threads, quiet):
    """Fine-tune the stage-1 detector on augmented images of one site."""
    from harness.camera.site import load_site
    from harness.perception.stages import STAGE2_IMAGES, run_stage2, stage2_config

    images = STAGE2_IMAGES if images is None else images
    load_site(site)  # an unknown site is one clear error before any work
    out = out or str(paths.writable_root() / "models" / "stage2" / f"{site}.pt")
    cfg = stage2_config(seed=seed, max_epochs=max_epochs, target_loss=target_loss, max_time_s=max_time_s,
                        threads=threads)
    meta = run_stage2(site, stage1_path, out, cfg, images, base_views, eval_frames, command=_command(),
                      progress=not quiet)
    h = meta["train"]
    msg = f"stage2 {site}: {h['epochs']} epochs, loss {h['final_loss']:.3f} ({h['stop']}), {h['train_s']:.0f} s"
    if "heldout" in meta:
        o, p = meta["heldout"]["oriented"], meta["heldout"]["plain"]
        msg += (f"; held-out accuracy {o['accuracy']}, false {o['false_detections']}, {p['mean_ms']} ms/frame, "
                f"theta err {o['theta_err_deg_mean']} deg (oriented) vs {p['theta_err_deg_mean']} deg (box)")
    click.echo(msg + f"; saved {out}")


@train_cmd.command("card")
@click.option("--models", "models_dir", type=click.Path(file_okay=False), default=str(MODELS_DIR), show_default=True)
def card_cmd(models_dir):
    """Rewrite MODEL_CARD.md's tables from the checkpoints' own metadata."""
    from harness.perception.card import write_card

    path = write_card(Path(models_dir))
    click.echo(f"wrote {path}")
