"""``harness bench detector``: time per 640x480 frame of the Faster R-CNN
detector (CLAHE preprocessing + inference) on one core, against torchvision's
``fasterrcnn_mobilenet_v3_large_320_fpn`` (untrained, same input) as the
reference in the same run. Frames are real renders of a site.
Figures: median and 90th-percentile ms per frame; ``--json`` prints one object.
"""

from __future__ import annotations

import json
import statistics
import time
from pathlib import Path

import click
import numpy as np
import torch


def _median_p90(ts: list[float]) -> tuple[float, float]:
    return statistics.median(ts), float(np.percentile(ts, 90))


def bench_detector(checkpoint: str | None = None, site: str = "L3", frames: int = 30, baseline: bool = True,
                   threads: int = 1) -> dict:
    """The figures of ``harness bench detector`` as a dict (ms, per frame)."""
    from harness.perception.checkpoint import cached_model
    from harness.perception.dataset import site_frames
    from harness.perception.frcnn import MODELS_DIR, best_box, image_tensor
    from harness.perception.model import ModelConfig, parameter_count
    from harness.perception.oriented import oriented_corners
    from harness.perception.preprocess import clahe_gray
    from harness.perception.train import new_model

    torch.set_num_threads(threads)
    path = Path(checkpoint) if checkpoint else MODELS_DIR / "stage1.pt"
    if checkpoint or path.is_file():
        model, _, _ = cached_model(path)
        source = str(path)
    else:
        model, source = new_model(ModelConfig(), 0).eval(), "untrained (no models/stage1.pt)"
    shots, _ = site_frames(site, frames, 0, "bench")
    images = [f.image for f in shots]
    for img in images[:3]:  # warm-up
        best_box(model, clahe_gray(img), 0.5)
    total, clahe, orient = [], [], []
    found = 0
    for img in images:
        t0 = time.perf_counter()
        gray = clahe_gray(img)
        t1 = time.perf_counter()
        hit = best_box(model, gray, 0.5)
        t2 = time.perf_counter()
        if hit is not None:
            found += 1
            oriented_corners(gray, hit[0])
            orient.append(1000 * (time.perf_counter() - t2))
        total.append(1000 * (t2 - t0))
        clahe.append(1000 * (t1 - t0))
    med, p90 = _median_p90(total)
    out = {
        "ms_per_frame": round(med, 2), "ms_p90": round(p90, 2), "clahe_ms": round(statistics.median(clahe), 3),
        "oriented_ms": round(statistics.median(orient), 3) if orient else None, "frames": len(images),
        "frames_with_detection": found, "threads": threads, "image": f"{images[0].shape[1]}x{images[0].shape[0]}",
        "site": site, "checkpoint": source, "parameters": parameter_count(model),
    }
    if baseline:
        from torchvision.models.detection import fasterrcnn_mobilenet_v3_large_320_fpn

        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(0)
            ref = fasterrcnn_mobilenet_v3_large_320_fpn(weights=None, weights_backbone=None, num_classes=2).eval()
        ts = []
        with torch.inference_mode():
            for k, img in enumerate(images[: max(5, len(images) // 3)]):
                t0 = time.perf_counter()
                g = clahe_gray(img)
                x = image_tensor(g).expand(3, -1, -1)
                ref([x])
                if k:  # the first call is warm-up
                    ts.append(1000 * (time.perf_counter() - t0))
        out["baseline"] = "torchvision fasterrcnn_mobilenet_v3_large_320_fpn (untrained, 3-channel CLAHE gray)"
        out["baseline_ms_per_frame"] = round(statistics.median(ts), 2)
        out["speedup_vs_baseline"] = round(out["baseline_ms_per_frame"] / med, 2)
    return out


@click.command("detector")
@click.option("--checkpoint", type=click.Path(dir_okay=False), default=None, help="[default: models/stage1.pt]")
@click.option("--site", default="L3", show_default=True, help="site whose renders are timed")
@click.option("--frames", type=int, default=30, show_default=True)
@click.option("--baseline/--no-baseline", default=True, show_default=True, help="also time torchvision's mobilenet-v3 Faster R-CNN")
@click.option("--threads", type=int, default=1, show_default=True, help="torch threads (a campaign worker is one core)")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
def bench_detector_cmd(checkpoint, site, frames, baseline, threads, as_json):
    """Median ms per 640x480 frame: CLAHE + Faster R-CNN inference."""
    r = bench_detector(checkpoint, site, frames, baseline, threads)
    if as_json:
        click.echo(json.dumps(r))
        return
    click.echo(f"detector ({r['checkpoint']}, {r['parameters']} params, {r['threads']} thread(s), {r['image']}, "
               f"{r['frames']} frames of {r['site']})")
    click.echo(f"  ms per frame (CLAHE + inference): median {r['ms_per_frame']}  p90 {r['ms_p90']}")
    click.echo(f"  CLAHE alone: {r['clahe_ms']} ms; oriented corners: {r['oriented_ms']} ms")
    if "baseline_ms_per_frame" in r:
        click.echo(f"  {r['baseline']}: {r['baseline_ms_per_frame']} ms  -> {r['speedup_vs_baseline']}x faster")
