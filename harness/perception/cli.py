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


def _budget_options(f):
    """The recipe options stage 1 and stage 2 share (defaults: the stage's
    TrainConfig in harness.perception.train). No option reads the clock."""
    for opt in reversed([
        click.option("--seed", type=click.IntRange(0), default=None, help="weight-init, render and batch seed [default: 0]"),
        click.option("--epochs", type=click.IntRange(1, 10000), default=None,
                     help="the budget: passes over the training images [default: the stage's recipe]"),
        click.option("--schedule-epochs", type=click.IntRange(1, 10000), default=None,
                     help="epochs the cosine learning-rate decay spans, >= --epochs [default: the stage's recipe]"),
        click.option("--early-stop-loss", type=click.FloatRange(0.0, 100.0), default=None,
                     help="stop after the first epoch whose mean loss is at or below this [default: none]"),
        click.option("--threads", type=click.IntRange(1, 256), default=None,
                     help="torch threads (part of the recipe: another count, other last bits) [default: 1]"),
        click.option("--force", is_flag=True, help="replace a checkpoint at --out that was built from other inputs"),
        click.option("--quiet", is_flag=True, help="no progress bar"),
    ]):
        f = opt(f)
    return f


def _config(make, seed, epochs, schedule_epochs, early_stop_loss, threads):
    from harness.errors import HarnessError

    cfg = make(seed=seed, epochs=epochs, schedule_epochs=schedule_epochs, early_stop_loss=early_stop_loss,
               threads=threads)
    if cfg.horizon_epochs < cfg.epochs:
        raise HarnessError(f"--schedule-epochs {cfg.horizon_epochs} is less than --epochs {cfg.epochs}")
    return cfg


def _trained(h: dict) -> str:
    return (f"{h['epochs']} of {h.get('budget_epochs', h['epochs'])} epochs ({h['stop']}), loss {h['final_loss']:.3f}, "
            f"{h['train_s']:.0f} s ({h.get('s_per_iteration', 0):.3f} s/iteration)")


@train_cmd.command("stage1")
@click.option("--data", type=click.Path(file_okay=False), default="data/stage1", show_default=True)
@click.option("--out", type=click.Path(dir_okay=False), default=str(STAGE1_PATH), show_default=True)
@_budget_options
def stage1_cmd(data, out, seed, epochs, schedule_epochs, early_stop_loss, threads, force, quiet):
    """Train a fresh detector on the stage-1 dataset."""
    from harness.perception.stages import run_stage1, stage1_config

    cfg = _config(stage1_config, seed, epochs, schedule_epochs, early_stop_loss, threads)
    meta = run_stage1(data, out, cfg, command=_command(), progress=not quiet, force=force)
    click.echo(f"stage1: {_trained(meta['train'])}; eval {json.dumps(meta['eval'])}; "
               f"weights sha256 {meta['weights_sha256'][:16]}; saved {out}")


def _report_stage2(site: str, out: str, meta: dict) -> None:
    """What ``harness train stage2`` prints for one site: the training, the
    held-out figures, the readiness lines and warnings (readiness.assess)."""
    from harness.perception.readiness import assess

    msg = f"stage2 {site}: {_trained(meta['train'])}"
    if "heldout" in meta:
        o, p = meta["heldout"]["oriented"], meta["heldout"]["plain"]
        msg += (f"; held-out accuracy {o['accuracy']}, false {o['false_detections']}, {p['mean_ms']} ms/frame, "
                f"theta err {o['theta_err_deg_mean']} deg (oriented) vs {p['theta_err_deg_mean']} deg (box)")
    click.echo(msg + f"; saved {out}")
    same = meta.get("replaced_identical_weights")
    same_txt = "" if same is None else ("; the same inputs as the checkpoint it replaced, and the same weights" if same
                                        else "; the same inputs as the checkpoint it replaced, but OTHER weights")
    click.echo(f"  weights sha256 {meta['weights_sha256'][:16]}, inputs sha256 {meta['inputs_sha256'][:16]}{same_txt}")
    r = assess(meta)
    for line in r.lines:
        click.echo(f"  {line}")
    for w in r.warnings:
        click.echo(f"  warning: {site}: {w}")


@train_cmd.command("stage2")
@click.option("--site", "sites", required=True, multiple=True,
              help="a target site (a name in scenes/); give it again for more sites")
@click.option("--stage1", "stage1_path", type=click.Path(dir_okay=False), default=str(STAGE1_PATH), show_default=True)
@click.option("--out", type=click.Path(dir_okay=False), default=None,
              help="the checkpoint to write; with several sites a path holding {site} "
                   "[default: models/stage2/<site>.pt in the first HARNESS_PATH folder, else the shipped models/]")
@click.option("--images", type=click.IntRange(1, 10000), default=None, help="augmented images to fine-tune on "
              "[default: 50, the paper's 25: harness.perception.stages.STAGE2_IMAGES says why]")
@click.option("--base-views", type=click.IntRange(1, 1000), default=5, show_default=True,
              help="renders of the site they come from")
@click.option("--negatives", type=click.IntRange(0, 10000), default=0, show_default=True,
              help="images without the pad added to them, each its own render of the site with the pad out of view")
@click.option("--eval-frames", type=click.IntRange(0, 100000), default=100, show_default=True,
              help="held-out and unseen-condition renders to evaluate on (0: none)")
@click.option("--workers", type=click.IntRange(1, 256), default=1, show_default=True,
              help="sites fine-tuned at once, each in its own one-thread process (the same weights as one at a time)")
@_budget_options
def stage2_cmd(sites, stage1_path, out, images, base_views, negatives, eval_frames, workers, seed, epochs, schedule_epochs,
               early_stop_loss, threads, force, quiet):
    """Fine-tune the stage-1 detector on augmented images of one site or several."""
    from harness.camera.site import load_site
    from harness.errors import HarnessError
    from harness.perception.stages import STAGE2_IMAGES, run_stage2, run_stage2_many, stage2_config

    images = STAGE2_IMAGES if images is None else images
    sites = list(dict.fromkeys(sites))
    for s in sites:
        load_site(s)  # an unknown site is one clear error before any work
    if out and len(sites) > 1 and "{site}" not in out:
        raise HarnessError(f"--out {out!r} with {len(sites)} sites: give a path holding {{site}}, e.g. runs/{{site}}.pt")
    cfg = _config(stage2_config, seed, epochs, schedule_epochs, early_stop_loss, threads)
    outs = {s: out.replace("{site}", s) if out else str(paths.writable_root() / "models" / "stage2" / f"{s}.pt")
            for s in sites}
    jobs = [dict(site=s, stage1=stage1_path, out=outs[s], cfg=cfg, images=images, base_views=base_views,
                 negatives=negatives, eval_frames=eval_frames, command=_command(), force=force) for s in sites]
    if len(jobs) == 1 and workers == 1:
        meta = run_stage2(**jobs[0], progress=not quiet)
        _report_stage2(sites[0], outs[sites[0]], meta)
        return
    run_stage2_many(jobs, workers, on_done=lambda job, meta: _report_stage2(job["site"], job["out"], meta))


@train_cmd.command("contrast")
@click.option("--site", required=True, help="the site (a name in scenes/, or a .toml path)")
@click.option("--seed", type=click.IntRange(0), default=0, show_default=True, help="seed of the renders measured")
@click.option("--into", "into", type=click.Path(dir_okay=False, exists=True), default=None,
              help="also record the figure in this stage-2 checkpoint of the site (its weights untouched)")
def contrast_cmd(site, seed, into):
    """Measure a site's pad contrast against its ground in the detector's input, before fine-tuning on it."""
    import time

    from harness.camera.site import load_site
    from harness.errors import HarnessError
    from harness.perception.checkpoint import read_checkpoint, rewrite_meta
    from harness.perception.contrast import LOW_CONTRAST_KS, pad_contrast
    from harness.perception.readiness import assess

    name = load_site(site).name or site
    if into:
        meta = read_checkpoint(into)["meta"]
        if meta.get("stage") != "stage2" or meta.get("site") != name:
            raise HarnessError(f"--into {into}: not a stage-2 checkpoint of site {name!r} "
                               f"(it is {meta.get('stage')} of {meta.get('site')!r})")
    c = pad_contrast(site, seed)
    if c["ks"] is None:
        raise HarnessError(f"site {name}: no view showed the pad; nothing to measure")
    low = c["ks"] < LOW_CONTRAST_KS
    click.echo(f"{name}: pad contrast in {c['input']}: KS {c['ks']:.2f} over {c['views']} views (lowest {c['ks_min']:.2f}); "
               f"pad grey {c['pad_grey']:g}, ground grey {c['ground_grey']:g} of 255; "
               + (f"LOW (below {LOW_CONTRAST_KS:g}): a grayscale detector will hardly see this pad" if low
                  else f"not low (>= {LOW_CONTRAST_KS:g})"))
    if into:
        c["measured_by"] = _command()
        c["measured_utc"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
        meta = rewrite_meta(into, lambda m: {**m, "contrast": c})
        click.echo(f"recorded in {into} ({len(assess(meta).warnings)} readiness warning(s): `harness doctor` lists them)")


@train_cmd.command("card")
@click.option("--models", "models_dir", type=click.Path(file_okay=False), default=str(MODELS_DIR), show_default=True)
def card_cmd(models_dir):
    """Rewrite MODEL_CARD.md's tables from the checkpoints' own metadata."""
    from harness.perception.card import write_card

    path = write_card(Path(models_dir))
    click.echo(f"wrote {path}")
