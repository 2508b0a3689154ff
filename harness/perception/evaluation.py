"""Held-out evaluation of a detector checkpoint: the paper's Table II figures
(accuracy, false detections, ms per frame, CPU %) for both corner paths, and
the theta error each path makes.

theta (rad) is the paper's image state: the angle of the pad's first edge to
the image horizontal, folded into [-pi/4, pi/4) (harness.guidance.states).
The plain-box path always reports theta = 0; the oriented path measures it.
Timing covers CLAHE preprocessing and inference (plus corner recovery on the
oriented path), on ``threads`` torch threads. The model is a torch model or a
runner of runtime.py; the result's ``runtime`` says which ran ("torch" for a
torch model: training evaluates the model it has just trained), so the model
card can say which runtime measured its figures.
"""

from __future__ import annotations

import math
import time

import numpy as np
import torch

from harness.guidance.states import fold_quarter, states_from_corners
from harness.perception.frcnn import best_box
from harness.perception.metrics import DetectionStats, iou_xyxy
from harness.perception.oriented import oriented_corners
from harness.perception.preprocess import clahe_gray
from harness.types import Detection


def _theta_err(det: Detection, truth) -> float:
    t_true = states_from_corners(truth.corners_px).theta_rad
    t_det = states_from_corners(det.corners_px).theta_rad
    return abs(fold_quarter(t_det - t_true))


def evaluate_frames(model: torch.nn.Module, frames: list, score_threshold: float = 0.5, threads: int = 1) -> dict:
    """Metrics of ``model`` (torch model or runner) on rendered ``frames`` (harness Frames with truth)."""
    old = torch.get_num_threads()
    torch.set_num_threads(threads)
    plain, orient = DetectionStats(), DetectionStats()
    th_plain, th_orient, fallbacks = [], [], 0
    try:
        for f in frames:
            t0, c0 = time.perf_counter(), time.process_time()
            gray = clahe_gray(f.image)
            hit = best_box(model, gray, score_threshold)
            t1, c1 = time.perf_counter(), time.process_time()
            det_p = det_o = None
            if hit is not None:
                box, score = hit
                det_p = Detection.from_box(box, score)
                corners = oriented_corners(gray, box)
                if corners is None:
                    fallbacks += 1
                det_o = Detection(corners, box, score) if corners is not None else det_p
            t2, c2 = time.perf_counter(), time.process_time()
            plain.add(f.truth, det_p, 1000 * (t1 - t0), 1000 * (c1 - c0))
            orient.add(f.truth, det_o, 1000 * (t2 - t0), 1000 * (c2 - c0))
            if det_p is not None and f.truth.bbox_clipped_xyxy is not None and f.truth.in_frame_fraction >= 0.999:
                if iou_xyxy(det_p.bbox_xyxy, f.truth.bbox_clipped_xyxy) >= 0.5:
                    th_plain.append(_theta_err(det_p, f.truth))
                    th_orient.append(_theta_err(det_o, f.truth))
    finally:
        torch.set_num_threads(old)

    def row(s: DetectionStats, th: list) -> dict:
        return {
            "accuracy": round(s.accuracy, 4) if s.frames_visible else None,
            "false_detections": s.false_detections,
            "misses": s.misses,
            "frames": s.frames,
            "frames_visible": s.frames_visible,
            "mean_iou": round(s.mean_iou, 4) if s.ious else None,
            "mean_ms": round(s.mean_ms, 2),
            "cpu_percent": round(s.cpu_percent, 1) if not math.isnan(s.cpu_percent) else None,
            "theta_err_deg_mean": round(math.degrees(float(np.mean(th))), 2) if th else None,
            "theta_err_deg_p90": round(math.degrees(float(np.percentile(th, 90))), 2) if th else None,
        }

    return {"plain": row(plain, th_plain), "oriented": row(orient, th_orient), "oriented_fallbacks": fallbacks,
            "threads": threads, "score_threshold": score_threshold,
            "runtime": "torch" if isinstance(model, torch.nn.Module) else model.name}
