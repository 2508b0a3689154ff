"""One episode's detections drawn from a perception error model.

Per detector run (what the rendered detector would be given, at the same
steps: the processing latency's schedule is the pipeline's, not this
module's), from the frame's truth and conditions: the outcome from the
Markov chain of harness.perception.pem.fit, then for a hit the box (true
clipped box plus the band's bias and an AR(1) error), the corners (the true
corners plus the band's corner error where the band's share of oriented
recoveries comes up, else the box's corners) and the score; for a false
detection, a stored false box (kept through a run of them).

Random numbers: 16 per run from the generator given, in a fixed layout
(outcome, oriented, score, false box; 4 box and 8 corner normals), drawn
whatever the outcome.
"""

from __future__ import annotations

import math

import numpy as np

from harness.perception.pem import features
from harness.perception.pem.collect import FALSE, HIT, NONE
from harness.perception.pem.model import PemModel
from harness.types import CameraModel, Detection, FrameTruth


def _clip_box(box: np.ndarray, camera: CameraModel) -> np.ndarray | None:
    """A box inside the image (edges at -0.5 and W - 0.5), None when it has no area left."""
    x0, y0 = max(float(box[0]), -0.5), max(float(box[1]), -0.5)
    x1, y1 = min(float(box[2]), camera.width_px - 0.5), min(float(box[3]), camera.height_px - 0.5)
    if not (x1 - x0 >= 1.0 and y1 - y0 >= 1.0):
        return None
    return np.array([x0, y0, x1, y1])


class PemSampler:
    """The chain's state for one episode; ``draw`` gives one run's detection."""

    def __init__(self, model: PemModel, rng: np.random.Generator, camera: CameraModel):
        self.model, self.rng, self.camera = model, rng, camera
        self.prev = NONE
        self.prev_dev: np.ndarray | None = None  # the previous hit's box error less its band's bias
        self.false_item: np.ndarray | None = None  # the stored false box of the current run of them

    def draw(self, truth: FrameTruth, f: np.ndarray) -> Detection | None:
        u = self.rng.random(4)
        z = self.rng.standard_normal(12)
        p = self.model.outcome_p(f, self.prev)
        cls = int(min(2, np.searchsorted(np.cumsum(p), u[0], side="right")))
        det = None
        if cls == HIT:
            det = self._hit(truth, f, u, z)
        elif cls == FALSE:
            det = self._false(truth, f, u)
        if det is None:  # a box that left the image: nothing detected
            cls = NONE
        if cls != HIT:
            self.prev_dev = None
        if cls != FALSE:
            self.false_item = None
        self.prev = cls
        return det

    def _hit(self, truth: FrameTruth, f: np.ndarray, u: np.ndarray, z: np.ndarray) -> Detection | None:
        band = self.model.band(f)
        fresh = band["chol"] @ z[:4]
        rho = self.model.rho
        dev = fresh if self.prev_dev is None else rho * self.prev_dev + np.sqrt(1.0 - rho ** 2) * fresh
        tb = np.asarray(truth.bbox_clipped_xyxy, float)
        size = features.box_size_px(tb)
        box = _clip_box(tb + (band["mean"] + dev) * size, self.camera)
        if box is None:
            return None
        self.prev_dev = dev
        levels = np.linspace(0.0, 1.0, len(band["score_q"]))
        score = float(np.clip(np.interp(u[2], levels, band["score_q"]), 0.0, 1.0))
        if u[1] < band["oriented_p"]:
            tc = features.seen_corners(truth.corners_px, self.camera)
            corners = (tc + (band["corner_mean"] + band["corner_std"] * z[4:]) * size).reshape(4, 2)
            return Detection(corners, box, score)
        return Detection.from_box(box, score)

    def _false(self, truth: FrameTruth, f: np.ndarray, u: np.ndarray) -> Detection | None:
        in_view = f[0] > 0.5
        item = self.false_item
        if item is None or (item[0] == 1.0 and not in_view):
            pool = self.model.false["in_view" if in_view else "out_of_view"] or self.model.false[
                "out_of_view" if in_view else "in_view"]
            pool = [b for b in pool if in_view or b[0] == 0.0]
            if not pool:
                return None
            item = pool[min(len(pool) - 1, int(math.floor(u[3] * len(pool))))]
        if item[0] == 1.0:  # relative to the true box
            tb = np.asarray(truth.bbox_clipped_xyxy, float)
            box = _clip_box(tb + item[1:5] * features.box_size_px(tb), self.camera)
        else:
            box = _clip_box(item[1:5], self.camera)
        if box is None:
            return None
        self.false_item = item
        return Detection.from_box(box, float(item[5]))
