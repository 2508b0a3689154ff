"""The two training stages end to end, as the CLI runs them (and tests call).

Stage 1: a fresh model trained on a rendered stage-1 dataset directory,
evaluated on its val and test splits, saved with its config and history.
Stage 2: a stage-1 checkpoint fine-tuned on ``images`` (50; the paper's 25)
augmented views of one site, rendered from ``base_views`` frames of the site
as it is, at a spread of altitudes (1-12 m in bins equal in log); then evaluated
on ``eval_frames`` held-out renders of that site
(other poses, the site's own illumination and textures).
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
from harness.perception.augment import AugmentSpec, augment
from harness.perception.checkpoint import load_checkpoint, round_to_stored_precision, save_checkpoint
from harness.perception.dataset import SiteViews, load_dataset, site_frames, split_samples
from harness.perception.evaluation import evaluate_frames
from harness.perception.model import ModelConfig, parameter_count
from harness.perception.preprocess import clahe_gray
from harness.perception.train import STAGE1, STAGE2, TrainConfig, evaluate, new_model, train
from harness.seeding import Streams


def _provenance(command: str) -> dict:
    return {"harness_version": __version__, "torch": torch.__version__, "host_cpu": platform.processor() or platform.machine(),
            "command": command, "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}


def _stats_row(stats) -> dict:
    return {"accuracy": round(stats.accuracy, 4) if stats.frames_visible else None,
            "false_detections": stats.false_detections, "frames": stats.frames,
            "frames_visible": stats.frames_visible, "mean_ms": round(stats.mean_ms, 2)}


def run_stage1(data_dir: str | Path, out: str | Path, cfg: TrainConfig = STAGE1, model_cfg: ModelConfig = ModelConfig(),
               command: str = "", progress: bool = True) -> dict:
    """Train stage 1 on ``data_dir``; writes the checkpoint ``out``; returns its meta."""
    doc = load_dataset(data_dir)
    train_s, _ = split_samples(data_dir, "train")
    if not train_s:
        raise HarnessError(f"dataset {data_dir}: no training images")
    model = new_model(model_cfg, cfg.seed)
    hist = train(model, train_s, cfg, desc="stage1", progress=progress)
    del train_s
    round_to_stored_precision(model)
    evals = {}
    for split in ("val", "test"):
        _, items = split_samples(data_dir, split)
        if items:
            evals[split] = _stats_row(evaluate(model, items))
    meta = {"stage": "stage1", "train": hist, "train_config": to_dict(cfg), "eval": evals,
            "dataset": {"dir": str(data_dir), "info": doc["info"]}, "parameters": parameter_count(model),
            **_provenance(command)}
    save_checkpoint(out, model, model_cfg, meta)
    return meta


def stage2_samples(site: str, images: int, base_views: int, seed: int, views: SiteViews = SiteViews(),
                   aug: AugmentSpec = AugmentSpec()) -> list:
    """``images`` augmented (gray, boxes) samples from ``base_views`` renders of ``site``."""
    frames, _ = site_frames(site, base_views, seed, "stage2", views, stratify_alt=True)
    rng = Streams.from_seed(seed).rng(f"augment:{site}")
    samples = []
    for k in range(images):
        f = frames[k % len(frames)]
        img, _, box = augment(f.image, f.truth.corners_px, rng, aug)
        samples.append((clahe_gray(img), np.asarray(box, np.float32).reshape(1, 4)))
    return samples


#: chosen here (issue #15), on development frames (seed 4711, never a reported
#: one): 50 augmented images of the same 5 renders, where the paper has 25.
#: With the renders in log bins, L1's detector on 50 boxed the long pad whole
#: near the ground (box-centre error 0.11 m, 0.14 on 25, 0.20 on 25 in bins
#: equal in metres) and L4's found its box at illumination 1 (unseen accuracy
#: 96.7 %, 92.2 % before); L3, L5 and N1 held or gained
STAGE2_IMAGES = 50


def _stratified_altitudes(v: SiteViews) -> str:
    """How the stage-2 renders' altitudes are drawn (site_frames, stratify_alt), for the meta."""
    return f"stratified {v.alt_min_m:g}-{v.alt_max_m:g} m, bins equal in log"


def run_stage2(site: str, stage1: str | Path, out: str | Path, cfg: TrainConfig = STAGE2, images: int = STAGE2_IMAGES,
               base_views: int = 5, eval_frames: int = 100, command: str = "", progress: bool = True) -> dict:
    """Fine-tune ``stage1`` on one site; writes ``out``; returns its meta."""
    model, model_cfg, meta1 = load_checkpoint(stage1)
    t0 = time.perf_counter()
    samples = stage2_samples(site, images, base_views, cfg.seed)
    prep_s = time.perf_counter() - t0
    hist = train(model, samples, cfg, desc=f"stage2 {site}", progress=progress)
    round_to_stored_precision(model)  # evaluate the model the file holds
    meta = {"stage": "stage2", "site": site, "stage1": {"path": str(stage1), "train": meta1.get("train", {}),
                                                        "dataset_seed": meta1.get("dataset", {}).get("info", {}).get("seed")},
            "train": hist, "train_config": to_dict(cfg), "images": images, "base_views": base_views,
            "render_augment_s": round(prep_s, 2), "base_altitudes": _stratified_altitudes(SiteViews()), "augment": to_dict(AugmentSpec()),
            "parameters": parameter_count(model), **_provenance(command)}
    if eval_frames:
        frames, _ = site_frames(site, eval_frames, cfg.seed, "heldout")
        meta["heldout"] = evaluate_frames(model, frames)
        meta["heldout"]["views"] = to_dict(SiteViews())
        from harness.perception.unseen import evaluate_unseen, unseen_frames

        meta["unseen"] = evaluate_unseen(model, unseen_frames(site, eval_frames))
    save_checkpoint(out, model, model_cfg, meta)
    return meta


def stage2_config(**overrides) -> TrainConfig:
    return dataclasses.replace(STAGE2, **{k: v for k, v in overrides.items() if v is not None})


def stage1_config(**overrides) -> TrainConfig:
    return dataclasses.replace(STAGE1, **{k: v for k, v in overrides.items() if v is not None})
