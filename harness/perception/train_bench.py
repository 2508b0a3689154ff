"""``harness bench train``: how long a stage-2 fine-tune takes on this machine.

Wall time is a figure of a fine-tune, never its stopping rule
(harness.perception.train): this bench measures it. It renders and augments
the stage-2 images of a site, as ``harness train stage2`` does, and runs a
few epochs of the recipe on one thread, pinned to one core
(bench_all.pin_one_core), then projects the recipe's whole budget from the
measured seconds per iteration. The anchor is the paper's own figure, 623 s
for 50 epochs of its 25 images on its processor, given per image and epoch
so that the two budgets compare; it is quoted, not measured here.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time

import click

#: the paper's training time: "an average of 623 s for 50 epochs" on 25 images
PAPER_S, PAPER_EPOCHS, PAPER_IMAGES = 623.0, 50, 25


def bench_train(site: str = "L3", epochs: int = 3, images: int | None = None) -> dict:
    """Render + augment the stage-2 images of ``site`` (``images``, default
    the recipe's) and train ``epochs`` epochs of the stage-2 recipe from the
    shipped stage-1 checkpoint; the projection is for the recipe's image count."""
    from harness.bench_all import pin_one_core
    from harness.numerics import cpu_model, numeric_platform
    from harness.perception.checkpoint import load_checkpoint
    from harness.perception.cli import STAGE1_PATH
    from harness.perception.stages import STAGE2_IMAGES, stage2_samples
    from harness.perception.train import STAGE2, train

    core = pin_one_core()
    cfg = dataclasses.replace(STAGE2, epochs=epochs, schedule_epochs=STAGE2.horizon_epochs)
    model, _, _ = load_checkpoint(STAGE1_PATH)
    t0 = time.perf_counter()
    samples = stage2_samples(site, images or STAGE2_IMAGES, 5, cfg.seed)
    prep_s = time.perf_counter() - t0
    h = train(model, samples, cfg, progress=False)
    per_epoch = math.ceil(len(samples) / cfg.batch_size)
    s_it = h["train_s"] / h["iterations"]
    recipe_per_epoch = math.ceil(STAGE2_IMAGES / cfg.batch_size)
    recipe_s = prep_s + s_it * recipe_per_epoch * STAGE2.epochs  # render + augment as measured: a second or two
    ours_per_image_epoch = s_it * per_epoch / len(samples)
    paper_per_image_epoch = PAPER_S / (PAPER_EPOCHS * PAPER_IMAGES)
    return {
        "site": site, "epochs_timed": h["epochs"], "iterations_timed": h["iterations"], "images": len(samples),
        "threads": cfg.threads, "pinned_core": core, "render_augment_s": round(prep_s, 2),
        "s_per_iteration": round(s_it, 4), "s_per_epoch": round(s_it * per_epoch, 2),
        "recipe_images": STAGE2_IMAGES, "recipe_epochs": STAGE2.epochs, "recipe_iterations": recipe_per_epoch * STAGE2.epochs,
        "recipe_projected_s": round(recipe_s, 1),
        "s_per_image_epoch": round(ours_per_image_epoch, 4), "paper_s_per_image_epoch": round(paper_per_image_epoch, 4),
        "speedup_vs_paper": round(paper_per_image_epoch / ours_per_image_epoch, 2),
        "cpu_model": cpu_model(), "numeric_platform": numeric_platform(),
    }


@click.command("train")
@click.option("--site", default="L3", show_default=True, help="site whose stage-2 images are trained on")
@click.option("--epochs", type=click.IntRange(1, 1000), default=3, show_default=True, help="epochs timed")
@click.option("--images", type=click.IntRange(1, 10000), default=None,
              help="images timed [default: the recipe's 50]; the projection is for the recipe's")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
def bench_train_cmd(site, epochs, images, as_json):
    """Seconds per iteration of a stage-2 fine-tune on one core, and the recipe's projected time against the paper's 623 s."""
    r = bench_train(site, epochs, images)
    if as_json:
        click.echo(json.dumps(r))
        return
    click.echo(f"stage-2 fine-tune of {r['site']} ({r['images']} images, {r['threads']} thread, core {r['pinned_core']}; "
               f"{r['cpu_model']}): render + augment {r['render_augment_s']} s, {r['s_per_iteration']} s per iteration, "
               f"{r['s_per_epoch']} s per epoch ({r['iterations_timed']} iterations timed)")
    click.echo(f"  the recipe ({r['recipe_images']} images, {r['recipe_epochs']} epochs, {r['recipe_iterations']} iterations): "
               f"{r['recipe_projected_s']} s projected (evaluation not included)")
    click.echo(f"  per image and epoch: {r['s_per_image_epoch']} s here, {r['paper_s_per_image_epoch']} s in the paper "
               f"(623 s for 50 epochs of 25 images, quoted): {r['speedup_vs_paper']}x")
