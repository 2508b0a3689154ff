"""``harness bench detector``: time per 640x480 frame of the Faster R-CNN
detector (CLAHE preprocessing + inference) on one core, on both inference
runtimes in the same run (torch and onnx, frame by frame on the same CLAHE
images, so the machine's load falls on both alike), against torchvision's
``fasterrcnn_mobilenet_v3_large_320_fpn`` (untrained, same input) as the
reference. Frames are real renders of a site.

Figures: median and 90th-percentile ms per frame; ``ms_per_frame`` is the
detector as it runs by default (``runtime``: onnx), ``torch_ms_per_frame``
and ``onnx_ms_per_frame`` each runtime's, ``onnx_speedup_vs_torch`` their
ratio; ``export_s`` the time to export the checkpoint to ONNX (done afresh
here, bypassing the cache), ``onnx_session_s`` to load it into ONNX Runtime;
``runtime_box_iou_min`` the smallest IoU between the two runtimes' accepted
boxes and ``runtime_accepted_agree`` the frames on which both accept the
same boxes (score >= 0.5). ``clahe_ms`` and ``oriented_ms`` are the rest of
``detect()``. ``--json`` prints one object.
"""

from __future__ import annotations

import json
import statistics
import time
from dataclasses import dataclass, field
from pathlib import Path

import click
import numpy as np
import torch

SCORE_THRESHOLD = 0.5  # the detector's default Options.score_threshold


def _median_p90(ts: list[float]) -> tuple[float, float]:
    return statistics.median(ts), float(np.percentile(ts, 90))


def _agreement(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]) -> tuple[bool, float]:
    """(the same boxes accepted at SCORE_THRESHOLD, the smallest IoU between them, in score order)."""
    from harness.perception.metrics import iou_xyxy

    ka, kb = a[1] >= SCORE_THRESHOLD, b[1] >= SCORE_THRESHOLD
    if ka.sum() != kb.sum():
        return False, 0.0
    ious = [iou_xyxy(x, y) for x, y in zip(a[0][ka], b[0][kb])]
    return True, min(ious, default=1.0)


def bench_detector(checkpoint: str | None = None, site: str = "L3", frames: int = 30, baseline: bool = True,
                   threads: int = 1, runtimes: tuple[str, ...] = ("torch", "onnx")) -> dict:
    """The figures of ``harness bench detector`` as a dict (ms, per frame)."""
    from harness.perception.dataset import site_frames
    from harness.perception.model import parameter_count

    torch.set_num_threads(threads)
    model, source = _bench_model(checkpoint)
    shots, _ = site_frames(site, frames, 0, "bench")
    images = [f.image for f in shots]
    h, w = images[0].shape[:2]
    runners, out_rt = _runners(model, runtimes, h, w, threads)
    t = _time_frames(images, runners)
    default = "onnx" if "onnx" in runners else "torch"
    med, p90 = _median_p90(t.total_ms[default])
    out = {
        "ms_per_frame": round(med, 2), "ms_p90": round(p90, 2), "runtime": default,
        "clahe_ms": round(statistics.median(t.clahe_ms), 3),
        "oriented_ms": round(statistics.median(t.oriented_ms), 3) if t.oriented_ms else None, "frames": len(images),
        "frames_with_detection": t.found, "threads": threads, "image": f"{w}x{h}",
        "site": site, "checkpoint": source, "parameters": parameter_count(model),
    }
    for k in runners:
        m, q = _median_p90(t.total_ms[k])
        out[f"{k}_ms_per_frame"], out[f"{k}_ms_p90"] = round(m, 2), round(q, 2)
    out.update(out_rt)
    if len(runners) == 2:
        out["onnx_speedup_vs_torch"] = round(out["torch_ms_per_frame"] / out["onnx_ms_per_frame"], 2)
        out["runtime_box_iou_min"] = round(t.iou_min, 6)
        out["runtime_accepted_agree"] = f"{t.agree}/{len(images)}"
    if baseline:
        out["baseline"] = "torchvision fasterrcnn_mobilenet_v3_large_320_fpn (untrained, 3-channel CLAHE gray)"
        out["baseline_ms_per_frame"] = round(statistics.median(_time_baseline(images)), 2)
        out["speedup_vs_baseline"] = round(out["baseline_ms_per_frame"] / med, 2)
    return out


def _bench_model(checkpoint: str | None) -> tuple[torch.nn.Module, str]:
    """(the model timed, where it came from): ``checkpoint``, else the shipped
    stage-1 checkpoint, else an untrained model of the default configuration."""
    from harness.perception.checkpoint import cached_model
    from harness.perception.frcnn import MODELS_DIR
    from harness.perception.model import ModelConfig
    from harness.perception.train import new_model

    path = Path(checkpoint) if checkpoint else MODELS_DIR / "stage1.pt"
    if checkpoint or path.is_file():
        model, _, _ = cached_model(path)
        return model, str(path)
    return new_model(ModelConfig(), 0).eval(), "untrained (no models/stage1.pt)"


def _runners(model: torch.nn.Module, runtimes: tuple[str, ...], h: int, w: int, threads: int) -> tuple[dict, dict]:
    """({runtime: runner} for the runtimes asked for, the ONNX export and
    session-load figures, s, when onnx is one of them)."""
    from harness.perception.runtime import OnnxRunner, TorchRunner

    runners, out_rt = {}, {}
    if "torch" in runtimes:
        runners["torch"] = TorchRunner(model)
    if "onnx" in runtimes:
        from harness.perception.onnx_export import export_onnx, input_table

        graph, export_s = export_onnx(model, h, w)
        runners["onnx"] = OnnxRunner(graph, input_table(model), h, w, threads)
        out_rt = {"export_s": round(export_s, 2), "onnx_session_s": round(runners["onnx"].session_s, 3)}
    return runners, out_rt


@dataclass
class _FrameTimes:
    """Per-frame times, ms: CLAHE, CLAHE + inference per runtime, the oriented
    corner fit (frames with a detection); and the two runtimes' agreement."""

    clahe_ms: list[float] = field(default_factory=list)
    total_ms: dict[str, list[float]] = field(default_factory=dict)
    oriented_ms: list[float] = field(default_factory=list)
    found: int = 0
    agree: int = 0
    iou_min: float = 1.0


def _time_frames(images: list[np.ndarray], runners: dict) -> _FrameTimes:
    """Time every runner frame by frame on the same CLAHE images (after three
    warm-up frames), and the oriented fit on the first runtime's best box."""
    from harness.perception.frcnn import best_box
    from harness.perception.oriented import oriented_corners
    from harness.perception.preprocess import clahe_gray

    for img in images[:3]:  # warm-up
        for r in runners.values():
            r(clahe_gray(img))
    t = _FrameTimes(total_ms={k: [] for k in runners})
    for img in images:
        t0 = time.perf_counter()
        gray = clahe_gray(img)
        t1 = time.perf_counter()
        t.clahe_ms.append(1000 * (t1 - t0))
        outs = {}
        for k, r in runners.items():
            t2 = time.perf_counter()
            outs[k] = r(gray)
            t.total_ms[k].append(1000 * (t1 - t0) + 1000 * (time.perf_counter() - t2))
        first = next(iter(outs.values()))
        hit = best_box(lambda _g, out=first: out, gray, SCORE_THRESHOLD)
        if hit is not None:
            t.found += 1
            t3 = time.perf_counter()
            oriented_corners(gray, hit[0])
            t.oriented_ms.append(1000 * (time.perf_counter() - t3))
        if len(outs) == 2:
            same, iou = _agreement(outs["torch"], outs["onnx"])
            t.agree += same
            t.iou_min = min(t.iou_min, iou)
    return t


def _time_baseline(images: list[np.ndarray]) -> list[float]:
    """ms per frame (CLAHE + inference) of torchvision's untrained mobilenet-v3
    Faster R-CNN on the first third of the frames (at least 5), the first call
    left out as warm-up."""
    from torchvision.models.detection import fasterrcnn_mobilenet_v3_large_320_fpn

    from harness.perception.preprocess import clahe_gray
    from harness.perception.runtime import image_tensor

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
    return ts


@click.command("detector")
@click.option("--checkpoint", type=click.Path(dir_okay=False), default=None, help="[default: models/stage1.pt]")
@click.option("--site", default="L3", show_default=True, help="site whose renders are timed")
@click.option("--frames", type=int, default=30, show_default=True)
@click.option("--baseline/--no-baseline", default=True, show_default=True, help="also time torchvision's mobilenet-v3 Faster R-CNN")
@click.option("--threads", type=int, default=1, show_default=True, help="runtime threads (a campaign worker is one core)")
@click.option("--runtime", type=click.Choice(["both", "onnx", "torch"]), default="both", show_default=True,
              help="inference runtime(s) timed")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
def bench_detector_cmd(checkpoint, site, frames, baseline, threads, runtime, as_json):
    """Median ms per 640x480 frame: CLAHE + Faster R-CNN inference, torch and onnx."""
    runtimes = ("torch", "onnx") if runtime == "both" else (runtime,)
    r = bench_detector(checkpoint, site, frames, baseline, threads, runtimes)
    if as_json:
        click.echo(json.dumps(r))
        return
    click.echo(f"detector ({r['checkpoint']}, {r['parameters']} params, {r['threads']} thread(s), {r['image']}, "
               f"{r['frames']} frames of {r['site']})")
    for k in runtimes:
        click.echo(f"  {k:5s} ms per frame (CLAHE + inference): median {r[f'{k}_ms_per_frame']}  p90 {r[f'{k}_ms_p90']}")
    if "onnx_speedup_vs_torch" in r:
        click.echo(f"  onnx {r['onnx_speedup_vs_torch']}x faster than torch; boxes: min IoU {r['runtime_box_iou_min']}, "
                   f"same accepted set on {r['runtime_accepted_agree']} frames")
    if "export_s" in r:
        click.echo(f"  ONNX export {r['export_s']} s, session load {r['onnx_session_s']} s")
    click.echo(f"  CLAHE alone: {r['clahe_ms']} ms; oriented corners: {r['oriented_ms']} ms")
    if "baseline_ms_per_frame" in r:
        click.echo(f"  {r['baseline']}: {r['baseline_ms_per_frame']} ms  -> {r['speedup_vs_baseline']}x faster")
