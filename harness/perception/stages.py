"""The two training stages end to end, as the CLI runs them (and tests call).

Stage 1: a fresh model trained on a rendered stage-1 dataset directory,
evaluated on its val and test splits, saved with its config and history.
Stage 2: a stage-1 checkpoint fine-tuned on ``images`` (50; the paper's 25)
augmented views of one site, rendered from ``base_views`` frames of the site
as it is, at a spread of altitudes (1-12 m in bins equal in log); then evaluated
on ``eval_frames`` held-out renders of that site
(other poses, the site's own illumination and textures), on unseen
conditions (harness.perception.unseen) and for the pad's contrast
(harness.perception.contrast); harness.perception.readiness says, in words,
what of that a user should know before the detector flies.

Each checkpoint records its inputs (harness.perception.provenance) and the
hash of its weights; training into a file that holds a checkpoint of other
inputs is refused unless ``force``. ``run_stage2_many`` fine-tunes several
sites on a pool of one-thread worker processes: each result is the one the
same site gives alone (its weights depend on nothing the others do).
"""

from __future__ import annotations

import dataclasses
import platform
import time
from pathlib import Path

import numpy as np
import torch

from harness import __version__
from harness.config import to_dict
from harness.errors import HarnessError
from harness.perception.augment import AugmentSpec, augment, photometric
from harness.perception.checkpoint import load_checkpoint, round_to_stored_precision, save_checkpoint
from harness.perception.dataset import SiteViews, load_dataset, site_frames, split_samples
from harness.perception.evaluation import evaluate_frames
from harness.perception.model import ModelConfig, parameter_count
from harness.perception.preprocess import clahe_gray
from harness.perception.provenance import (
    canonical_sha256,
    check_overwrite,
    code_sha256,
    stage1_inputs,
    stage2_inputs,
    weights_sha256,
)
from harness.perception.train import STAGE1, STAGE2, TrainConfig, evaluate, new_model, train
from harness.seeding import Streams


def _provenance(command: str) -> dict:
    from harness.numerics import cpu_model

    return {"harness_version": __version__, "torch": torch.__version__, "host_cpu": platform.processor() or platform.machine(),
            "cpu_model": cpu_model(), "code_sha256": code_sha256(),
            "command": command, "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}


def _save(out, model, model_cfg, meta: dict, inputs: dict, old: dict | None) -> dict:
    """Record inputs and weight hash in ``meta``, and whether the checkpoint
    this one replaces (same inputs) had the same weights; then save."""
    round_to_stored_precision(model)
    meta["inputs"] = inputs
    meta["inputs_sha256"] = canonical_sha256(inputs)
    meta["weights_sha256"] = weights_sha256({k: (v.half() if v.is_floating_point() else v)
                                             for k, v in model.state_dict().items()})
    if old is not None and old.get("inputs_sha256") == meta["inputs_sha256"]:
        meta["replaced_identical_weights"] = old.get("weights_sha256") == meta["weights_sha256"]
    save_checkpoint(out, model, model_cfg, meta)
    return meta


def _stats_row(stats) -> dict:
    return {"accuracy": round(stats.accuracy, 4) if stats.frames_visible else None,
            "false_detections": stats.false_detections, "frames": stats.frames,
            "frames_visible": stats.frames_visible, "mean_ms": round(stats.mean_ms, 2)}


def run_stage1(data_dir: str | Path, out: str | Path, cfg: TrainConfig = STAGE1, model_cfg: ModelConfig = ModelConfig(),
               command: str = "", progress: bool = True, force: bool = False) -> dict:
    """Train stage 1 on ``data_dir``; writes the checkpoint ``out``; returns its meta."""
    doc = load_dataset(data_dir)
    inputs = stage1_inputs(data_dir, {"train": to_dict(cfg), "model": to_dict(model_cfg)})
    old = check_overwrite(out, inputs, force)
    train_s, _ = split_samples(data_dir, "train")
    if not train_s:
        raise HarnessError(f"dataset {data_dir}: no training images")
    model = new_model(model_cfg, cfg.seed)
    hist = train(model, train_s, cfg, desc="stage1", progress=progress)
    del train_s
    round_to_stored_precision(model)  # evaluate the model the file holds
    evals = {}
    for split in ("val", "test"):
        _, items = split_samples(data_dir, split)
        if items:
            evals[split] = _stats_row(evaluate(model, items))
    meta = {"stage": "stage1", "train": hist, "train_config": to_dict(cfg), "eval": evals,
            "dataset": {"dir": str(data_dir), "info": doc["info"]}, "parameters": parameter_count(model),
            **_provenance(command)}
    return _save(out, model, model_cfg, meta, inputs, old)


def stage2_samples(site: str, images: int, base_views: int, seed: int, views: SiteViews = SiteViews(),
                   aug: AugmentSpec = AugmentSpec(), negatives: int = 0) -> list:
    """``images`` augmented (gray, boxes) samples from ``base_views`` renders of
    ``site``, then ``negatives`` samples without a box, each its own render:
    half (rounded down) of the site with its pad wholly out of view, the rest
    of the site with its pad taken away, from views that would show it
    (site_frames' ``negative`` and ``without_pad``; chosen here, on
    development frames of the truck: the first half took away its boxes round
    the whole frame over a bare road, the second its boxes on the truck's
    white cab), photometric augmentation only (no box for the geometry to keep)."""
    frames, _ = site_frames(site, base_views, seed, "stage2", views, stratify_alt=True)
    rng = Streams.from_seed(seed).rng(f"augment:{site}")
    samples = []
    for k in range(images):
        f = frames[k % len(frames)]
        img, _, box = augment(f.image, f.truth.corners_px, rng, aug)
        samples.append((clahe_gray(img), np.asarray(box, np.float32).reshape(1, 4)))
    if negatives:
        empty = []
        if negatives // 2:
            empty += site_frames(site, negatives // 2, seed, "stage2-negative", views, stratify_alt=True,
                                 negative=True)[0]
        empty += site_frames(site, negatives - negatives // 2, seed, "stage2-without-pad", views,
                             stratify_alt=True, without_pad=True)[0]
        rng_neg = Streams.from_seed(seed).rng(f"augment-negative:{site}")
        for f in empty:
            img = photometric(f.image, rng_neg.uniform(aug.brightness_min, aug.brightness_max), rng_neg, aug)
            samples.append((clahe_gray(img), np.zeros((0, 4), np.float32)))
    return samples


#: chosen here, on development frames (seed 4711, never a reported
#: one): 50 augmented images of the same 5 renders, where the paper has 25.
#: With the renders in log bins, L1's detector on 50 boxed the long pad whole
#: near the ground (box-centre error 0.11 m, 0.14 on 25, 0.20 on 25 in bins
#: equal in metres) and L4's found its box at illumination 1 (unseen accuracy
#: 96.7 %, 92.2 % before); L3, L5 and N1 held or gained
STAGE2_IMAGES = 50


def _stratified_altitudes(v: SiteViews) -> str:
    """How the stage-2 renders' altitudes are drawn (site_frames, stratify_alt), for the meta."""
    return f"stratified {v.alt_min_m:g}-{v.alt_max_m:g} m, bins equal in log"


def stage2_recipe(cfg: TrainConfig, images: int, base_views: int, negatives: int = 0) -> dict:
    """Everything of a stage-2 run's method that its weights depend on
    (``negatives`` only when there are some: a recipe without them is the one
    the checkpoints before the option recorded)."""
    recipe = {"train": to_dict(cfg), "images": images, "base_views": base_views, "augment": to_dict(AugmentSpec()),
              "views": to_dict(SiteViews()), "base_altitudes": _stratified_altitudes(SiteViews())}
    if negatives:
        recipe["negatives"] = {"images": negatives, "pad_out_of_view": negatives // 2,
                               "pad_taken_away": negatives - negatives // 2}
    return recipe


def stage2_plan(site: str, stage1: str | Path, out: str | Path, cfg: TrainConfig = STAGE2, images: int = STAGE2_IMAGES,
                base_views: int = 5, force: bool = False, negatives: int = 0) -> tuple[dict, dict | None]:
    """(inputs, meta of the checkpoint ``out`` replaces): checks, before any
    work, that ``out`` may be written (provenance.check_overwrite)."""
    from harness.camera.site import load_site
    from harness.perception.checkpoint import read_checkpoint

    read_checkpoint(stage1)  # a missing or corrupt stage-1 checkpoint is one error naming it, before it is hashed
    inputs = stage2_inputs(load_site(site), stage1, stage2_recipe(cfg, images, base_views, negatives))
    return inputs, check_overwrite(out, inputs, force)


def run_stage2(site: str, stage1: str | Path, out: str | Path, cfg: TrainConfig = STAGE2, images: int = STAGE2_IMAGES,
               base_views: int = 5, eval_frames: int = 100, command: str = "", progress: bool = True,
               force: bool = False, negatives: int = 0) -> dict:
    """Fine-tune ``stage1`` on one site; writes ``out``; returns its meta."""
    inputs, old = stage2_plan(site, stage1, out, cfg, images, base_views, force, negatives)
    model, model_cfg, meta1 = load_checkpoint(stage1)
    t0 = time.perf_counter()
    samples = stage2_samples(site, images, base_views, cfg.seed, negatives=negatives)
    prep_s = time.perf_counter() - t0
    hist = train(model, samples, cfg, desc=f"stage2 {site}", progress=progress)
    round_to_stored_precision(model)  # evaluate the model the file holds
    meta = {"stage": "stage2", "site": site, "stage1": {"path": str(stage1), "train": meta1.get("train", {}),
                                                        "dataset_seed": meta1.get("dataset", {}).get("info", {}).get("seed")},
            "train": hist, "train_config": to_dict(cfg), "images": images, "base_views": base_views,
            **({"negatives": negatives} if negatives else {}), "render_augment_s": round(prep_s, 2),
            "base_altitudes": _stratified_altitudes(SiteViews()), "augment": to_dict(AugmentSpec()),
            "parameters": parameter_count(model), **_provenance(command)}
    if eval_frames:
        frames, _ = site_frames(site, eval_frames, cfg.seed, "heldout")
        meta["heldout"] = evaluate_frames(model, frames)
        meta["heldout"]["views"] = to_dict(SiteViews())
        from harness.perception.unseen import evaluate_unseen, unseen_frames

        meta["unseen"] = evaluate_unseen(model, unseen_frames(site, eval_frames))
    from harness.perception.contrast import pad_contrast

    meta["contrast"] = pad_contrast(site, cfg.seed)
    return _save(out, model, model_cfg, meta, inputs, old)


def _stage2_job(kwargs: dict) -> dict:
    """One site of run_stage2_many, in a pool worker."""
    return run_stage2(**kwargs, progress=False)


def run_stage2_many(jobs: list[dict], workers: int, on_done=None) -> list[dict]:
    """run_stage2 for each of ``jobs`` (its keyword arguments) on a pool of
    ``workers`` one-thread processes (harness.campaign.executors.make_pool:
    they exit with this process); returns the metas in the order of ``jobs``,
    calling ``on_done(job, meta)`` as each finishes. Every job's ``out`` is
    checked (stage2_plan) before the first starts."""
    from concurrent.futures import as_completed

    from harness.campaign.executors import make_pool

    for job in jobs:
        stage2_plan(job["site"], job["stage1"], job["out"], job.get("cfg", STAGE2), job.get("images", STAGE2_IMAGES),
                    job.get("base_views", 5), job.get("force", False), job.get("negatives", 0))
    if workers <= 1 or len(jobs) == 1:
        metas = []
        for job in jobs:
            metas.append(run_stage2(**job, progress=False))
            if on_done:
                on_done(job, metas[-1])
        return metas
    pool = make_pool(min(workers, len(jobs)))
    try:
        futures = {pool.submit(_stage2_job, job): i for i, job in enumerate(jobs)}
        metas: list = [None] * len(jobs)
        for fut in as_completed(futures):
            i = futures[fut]
            metas[i] = fut.result()
            if on_done:
                on_done(jobs[i], metas[i])
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)
    return metas


def stage2_config(**overrides) -> TrainConfig:
    return dataclasses.replace(STAGE2, **{k: v for k, v in overrides.items() if v is not None})


def stage1_config(**overrides) -> TrainConfig:
    return dataclasses.replace(STAGE1, **{k: v for k, v in overrides.items() if v is not None})
