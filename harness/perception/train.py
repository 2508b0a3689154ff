"""Two-stage training of the detector (the paper's "Training" section).

Stage 1 trains a fresh model on the rendered stage-1 dataset; stage 2
fine-tunes a stage-1 checkpoint on a few augmented images of the one target
site. Both minimise torchvision's Faster R-CNN loss (the sum of RPN
objectness, RPN box regression, box classification and box regression) with
AdamW, a linear warm-up and a cosine decay over ``schedule_epochs``, for a
budget of ``epochs`` passes over the samples, or fewer where an optional
``early_stop_loss`` is reached.

Nothing here reads the clock to decide anything: a stage's weights are a
function of its samples, its TrainConfig and the numeric platform
(harness.numerics), so the same command gives the same detector on an idle
machine, a busy one or a slow one. Wall time is measured and reported
(``train_s``, ``s_per_iteration``), never a stopping rule.

Determinism: weights are initialised and batches drawn from ``seed`` inside
``torch.random.fork_rng``, so torch's global generator is untouched; torch
runs on ``threads`` intra-op threads (part of the recipe: another count may
sum a gradient in another order).
Training samples are ``(gray, boxes_xyxy)``: the CLAHE grayscale image (H, W)
uint8 and an (N, 4) float array of pad boxes in pixels (N may be 0).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import torch
from tqdm import tqdm

from harness.config import spec_field
from harness.perception.frcnn import best_box
from harness.perception.metrics import DetectionStats
from harness.perception.model import ModelConfig, build_model
from harness.perception.oriented import oriented_corners
from harness.types import Detection, FrameTruth


@dataclass(frozen=True)
class TrainConfig:
    """How one training stage runs: its budget, schedule, optimiser and seed."""

    epochs: int = spec_field(20, lo=1, hi=10000, doc="the budget: passes over the training samples")
    schedule_epochs: int | None = spec_field(None, lo=1, hi=10000,
                                             doc="epochs the cosine decay spans; None: epochs (it ends at the budget's last step)")
    early_stop_loss: float | None = spec_field(None, lo=0.0, hi=100.0,
                                               doc="stop after the first epoch (from min_epochs on) whose mean loss is at or below this; "
                                                   "None: run the whole budget")
    min_epochs: int = spec_field(1, lo=0, hi=10000, doc="with early_stop_loss: epochs run before it may stop")
    reference_loss: float = spec_field(1.0, lo=0.0, hi=100.0,
                                       doc="a loss whose first epoch the history reports (the paper's ~1); it stops nothing")
    lr: float = spec_field(2e-3, lo=1e-7, hi=1.0)
    weight_decay: float = spec_field(1e-4, lo=0.0, hi=1.0)
    batch_size: int = spec_field(4, lo=1, hi=256)
    warmup_iters: int = spec_field(30, lo=0, hi=100000)
    flips: bool = spec_field(True, doc="random horizontal/vertical flips (a pad seen from above is symmetric)")
    seed: int = spec_field(0, lo=0)
    threads: int = spec_field(2, lo=1, hi=256, doc="torch intra-op threads while training (part of the recipe)")

    @property
    def horizon_epochs(self) -> int:
        """The epochs the learning-rate schedule is computed for."""
        return self.epochs if self.schedule_epochs is None else self.schedule_epochs


#: The recipes. Stage 1: 18 epochs, the cosine over those 18 (chosen
#: here: the loss of about 1 the paper trains to is reached in the first
#: epoch, long before the boxes are accurate). Stage 2: 40 epochs, the cosine
#: over those 40 (chosen with the record of inputs). The shipped stage-2 checkpoints were trained
#: before the record of inputs under a rule "at most 50 epochs, at least 40, then stop
#: at mean loss 0.5"; each stopped at 40 on a cosine computed for 50
#: (``--schedule-epochs 50`` is that recipe; models/MODEL_CARD.md says which
#: recipe each checkpoint ran).
STAGE1 = TrainConfig(epochs=18, lr=2e-3, batch_size=4, warmup_iters=40, threads=1)
STAGE2 = TrainConfig(epochs=40, reference_loss=0.5, lr=5e-4, batch_size=5, warmup_iters=5, threads=1)


def new_model(cfg: ModelConfig, seed: int) -> torch.nn.Module:
    """A freshly initialised model, its weights drawn from ``seed``."""
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        return build_model(cfg)


def _batch(samples, idx, rng: np.random.Generator, flips: bool):
    imgs, targets = [], []
    for i in idx:
        gray, boxes = samples[i]
        h, w = gray.shape
        b = np.asarray(boxes, np.float32).reshape(-1, 4).copy()
        g = gray
        if flips and rng.random() < 0.5:
            g = g[:, ::-1]
            b[:, [0, 2]] = (w - 1) - b[:, [2, 0]]
        if flips and rng.random() < 0.5:
            g = g[::-1, :]
            b[:, [1, 3]] = (h - 1) - b[:, [3, 1]]
        imgs.append(torch.from_numpy(np.ascontiguousarray(g)).to(torch.float32).div_(255.0).unsqueeze(0))
        targets.append({"boxes": torch.from_numpy(b), "labels": torch.ones(len(b), dtype=torch.int64)})
    return imgs, targets


def train(model: torch.nn.Module, samples: list, cfg: TrainConfig, desc: str = "train", progress: bool = True) -> dict:
    """Train ``model`` in place on ``samples``; returns the history:
    epochs, per-epoch mean losses, train_s, stop reason, iterations."""
    if not samples:
        raise ValueError("no training samples")
    if cfg.horizon_epochs < cfg.epochs:
        raise ValueError(f"schedule_epochs {cfg.schedule_epochs} < epochs {cfg.epochs}: the learning rate would be 0 "
                         "for the last epochs")
    old_threads = torch.get_num_threads()
    torch.set_num_threads(cfg.threads)
    rng = np.random.Generator(np.random.PCG64(cfg.seed))
    n = len(samples)
    per_epoch = math.ceil(n / cfg.batch_size)
    budget, horizon = per_epoch * cfg.epochs, per_epoch * cfg.horizon_epochs
    params = [p for p in model.parameters() if p.requires_grad]
    opt = torch.optim.AdamW(params, lr=cfg.lr, weight_decay=cfg.weight_decay)
    sched = torch.optim.lr_scheduler.LambdaLR(opt, _lr_factor(cfg, horizon))
    step = _Step(model, params, opt, sched)
    losses: list[float] = []
    epoch_end_s: list[float] = []
    parts_last: dict = {}
    stop = "budget"
    t0 = time.perf_counter()
    model.train()
    try:
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(cfg.seed)
            bar = tqdm(total=budget, desc=desc, unit="it", disable=not progress, leave=False)
            for epoch in range(cfg.epochs):
                order = rng.permutation(n)
                batches = (_batch(samples, order[k * cfg.batch_size:(k + 1) * cfg.batch_size], rng, cfg.flips)
                           for k in range(per_epoch))
                mean, parts_last = step.epoch(batches, per_epoch, bar, epoch)
                losses.append(mean)
                epoch_end_s.append(round(time.perf_counter() - t0, 2))
                early = cfg.early_stop_loss is not None and epoch + 1 >= cfg.min_epochs
                if early and mean <= cfg.early_stop_loss and epoch + 1 < cfg.epochs:
                    stop = "early_stop_loss"
                    break
            bar.close()
    finally:
        torch.set_num_threads(old_threads)
        model.eval()
    return _history(losses, epoch_end_s, parts_last, cfg, step.iterations, horizon, stop,
                    time.perf_counter() - t0, n)


def _lr_factor(cfg: TrainConfig, total: int):
    """The learning-rate factor by iteration: a linear warm-up over
    ``cfg.warmup_iters``, then a cosine decay to 0 at iteration ``total``."""

    def lr_at(it: int) -> float:
        if it < cfg.warmup_iters:
            return (it + 1) / cfg.warmup_iters
        return 0.5 * (1.0 + math.cos(math.pi * min(1.0, (it - cfg.warmup_iters) / max(1, total - cfg.warmup_iters))))

    return lr_at


class _Step:
    """One optimiser step per batch (loss = the sum of torchvision's parts,
    gradients clipped at norm 10), counting the iterations."""

    def __init__(self, model, params, opt, sched):
        self.model, self.params, self.opt, self.sched = model, params, opt, sched
        self.iterations = 0

    def epoch(self, batches, per_epoch: int, bar, epoch: int) -> tuple[float, dict]:
        """Train on ``batches`` (``per_epoch`` of them); returns the epoch's
        mean loss and the mean of each loss part."""
        acc, parts = 0.0, {}
        for k, (imgs, targets) in enumerate(batches):
            out = self.model(imgs, targets)
            loss = sum(out.values())
            self.opt.zero_grad(set_to_none=True)
            loss.backward()
            torch.nn.utils.clip_grad_norm_(self.params, 10.0)
            self.opt.step()
            self.sched.step()
            self.iterations += 1
            acc += float(loss.detach())
            for name, v in out.items():
                parts[name] = parts.get(name, 0.0) + float(v.detach())
            bar.update(1)
            bar.set_postfix(epoch=epoch + 1, loss=f"{acc / (k + 1):.3f}")
        return acc / per_epoch, {name: v / per_epoch for name, v in parts.items()}


def _history(losses: list[float], epoch_end_s: list[float], parts_last: dict, cfg: TrainConfig, iterations: int,
             horizon: int, stop: str, train_s: float, n: int) -> dict:
    """The training history ``train`` returns (and the checkpoints keep).
    Everything but the ``*_s`` figures is a function of the inputs."""
    return {
        "epochs": len(losses),
        "budget_epochs": cfg.epochs,
        "iterations": iterations,
        "schedule_iterations": horizon,
        "epoch_losses": [round(v, 5) for v in losses],
        "final_loss": losses[-1],
        "final_loss_parts": {k: round(v, 5) for k, v in parts_last.items()},
        "reference_loss": cfg.reference_loss,
        "first_epoch_at_reference": next((i + 1 for i, v in enumerate(losses) if v <= cfg.reference_loss), None),
        "seconds_to_reference": next((epoch_end_s[i] for i, v in enumerate(losses) if v <= cfg.reference_loss), None),
        "epoch_end_s": epoch_end_s,
        "stop": stop,
        "train_s": round(train_s, 2),
        "s_per_iteration": round(train_s / max(1, iterations), 4),
        "images": n,
    }


def evaluate(
    model: torch.nn.Module, items: list, score_threshold: float = 0.5, oriented: bool = False, threads: int = 1
) -> DetectionStats:
    """Table II metrics of ``model`` on ``items``: (gray, FrameTruth) pairs."""
    old = torch.get_num_threads()
    torch.set_num_threads(threads)
    stats = DetectionStats()
    model.eval()
    try:
        for gray, truth in items:
            t, c = time.perf_counter(), time.process_time()
            hit = best_box(model, gray, score_threshold)
            det = None
            if hit is not None:
                box, score = hit
                corners = oriented_corners(gray, box) if oriented else None
                det = Detection(corners, box, score) if corners is not None else Detection.from_box(box, score)
            stats.add(truth, det, 1000 * (time.perf_counter() - t), 1000 * (time.process_time() - c))
    finally:
        torch.set_num_threads(old)
    return stats


def truth_from_record(rec: dict) -> FrameTruth:
    """A FrameTruth from a dataset annotation record (harness.perception.dataset)."""
    clipped = rec.get("bbox_clipped_xyxy")
    return FrameTruth(
        np.asarray(rec["corners_px"], float),
        np.asarray(rec["bbox_xyxy"], float),
        None if clipped is None else np.asarray(clipped, float),
        float(rec["in_frame_fraction"]),
        float(rec["visible_fraction"]),
    )
