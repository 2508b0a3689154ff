"""Detection metrics as in the paper's Table II, accumulated frame by frame.

All boxes are axis-aligned ``(x0, y0, x1, y1)`` in pixels (image frame,
pixel centres at integers). A frame counts towards accuracy when the pad is
visible: in frame and at least ``min_visible_fraction`` of its area unhidden
(FrameTruth.visible_fraction). It is a hit when the detection's box has
IoU >= ``iou_threshold`` with the truth box clipped to the image.

- accuracy (IoU definition): hits / frames with the pad visible (nan when
  there were none). Frames without the pad do not count.
- paper_accuracy (the paper's definition: correct detections over all
  frames): a frame with the pad visible is correct when the detection hits;
  a frame with no pad in view at all is correct only when there is no
  detection; a frame where the pad is in view but mostly hidden or cut off
  (under ``min_visible_fraction``) is correct with no detection or a hit.
  Every false detection therefore costs accuracy. nan without frames.
- false_detections: detections whose box has IoU < threshold with the truth
  box, plus every detection made while the pad was not visible at all.
- mean_ms: mean detector time per frame, ms (every frame counts).
- cpu_percent: process CPU time over wall time of the detector calls, when the
  caller passes ``cpu_ms`` (100 = one core busy).
"""

from __future__ import annotations

import math

import numpy as np

from harness.types import Detection, FrameTruth

IOU_THRESHOLD = 0.5
MIN_VISIBLE_FRACTION = 0.3


def iou_xyxy(a, b) -> float:
    """Intersection over union of two (x0, y0, x1, y1) boxes; 0 for empty boxes."""
    # plain floats (an array's tolist, at 20 Hz): the same values as float() of each element
    ax0, ay0, ax1, ay1 = map(float, a.tolist() if isinstance(a, np.ndarray) else a)
    bx0, by0, bx1, by1 = map(float, b.tolist() if isinstance(b, np.ndarray) else b)
    iw = min(ax1, bx1) - max(ax0, bx0)
    ih = min(ay1, by1) - max(ay0, by0)
    if iw <= 0.0 or ih <= 0.0:
        return 0.0
    inter = iw * ih
    union = max(ax1 - ax0, 0.0) * max(ay1 - ay0, 0.0) + max(bx1 - bx0, 0.0) * max(by1 - by0, 0.0) - inter
    return inter / union if union > 0.0 else 0.0


class DetectionStats:
    """Per-frame accumulator of the Table II metrics of one detector run."""

    def __init__(self, iou_threshold: float = IOU_THRESHOLD, min_visible_fraction: float = MIN_VISIBLE_FRACTION):
        self.iou_threshold = float(iou_threshold)
        self.min_visible_fraction = float(min_visible_fraction)
        self.frames = 0
        self.frames_visible = 0
        self.hits = 0
        self.misses = 0
        self.false_detections = 0
        self.detections = 0
        self.paper_correct = 0
        self.total_ms = 0.0
        self.total_cpu_ms = 0.0
        self._cpu_frames = 0
        self.ious: list[float] = []

    def add(self, truth: FrameTruth, det: Detection | None, ms: float, cpu_ms: float | None = None) -> None:
        """Account one frame: its truth, the detection (None: nothing found)
        and the detector's wall time ``ms`` (and optionally CPU time ``cpu_ms``)."""
        self.frames += 1
        self.total_ms += float(ms)
        if cpu_ms is not None:
            self.total_cpu_ms += float(cpu_ms)
            self._cpu_frames += 1
        in_view = truth.bbox_clipped_xyxy is not None and truth.visible_fraction > 0.0
        counted = in_view and truth.visible_fraction >= self.min_visible_fraction
        iou = 0.0
        if det is not None:
            self.detections += 1
            if in_view:
                iou = iou_xyxy(det.bbox_xyxy, truth.bbox_clipped_xyxy)
            if iou < self.iou_threshold:
                self.false_detections += 1
        hit = det is not None and iou >= self.iou_threshold
        if not in_view:
            self.paper_correct += det is None
        elif counted:
            self.paper_correct += hit
        else:
            self.paper_correct += det is None or hit
        if counted:
            self.frames_visible += 1
            self.ious.append(iou)
            if det is None:
                self.misses += 1
            elif iou >= self.iou_threshold:
                self.hits += 1

    @property
    def accuracy(self) -> float:
        """Share of frames with the pad visible where the detection hit (0..1)."""
        return self.hits / self.frames_visible if self.frames_visible else math.nan

    @property
    def paper_accuracy(self) -> float:
        """Correct frames over all frames, the paper's definition (0..1)."""
        return self.paper_correct / self.frames if self.frames else math.nan

    @property
    def mean_ms(self) -> float:
        return self.total_ms / self.frames if self.frames else math.nan

    @property
    def cpu_percent(self) -> float:
        if not self._cpu_frames or self.total_ms <= 0.0:
            return math.nan
        return 100.0 * self.total_cpu_ms / self.total_ms

    @property
    def mean_iou(self) -> float:
        """Mean IoU over the counted frames (a miss counts as 0)."""
        return float(np.mean(self.ious)) if self.ious else math.nan

    def as_dict(self) -> dict:
        """The result-row columns (harness.episode.result) this accumulator fills."""
        return {
            "detection_accuracy": self.accuracy,
            "detection_accuracy_paper": self.paper_accuracy,
            "false_detections": self.false_detections,
            "frames": self.frames,
            "frames_visible": self.frames_visible,
            "mean_frame_ms": self.mean_ms,
            "cpu_percent": self.cpu_percent,
        }
