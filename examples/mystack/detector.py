"""A colour-threshold landing-pad detector (no learning).

The pad is taken to be the largest bright, low-saturation blob in the image:
HSV value above ``min_value`` (after a global brightness normalisation so a
dark scene still works) and saturation below ``max_saturation``. Its
minimum-area rectangle gives oriented corners in pixels (image frame).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from harness.config import spec_field
from harness.plugins import DetectorBase
from harness.types import Detection, Frame


class ThresholdDetector(DetectorBase):
    """Only ``detect`` differs from DetectorBase's null defaults."""

    @dataclass(frozen=True)
    class Options:
        min_value: int = spec_field(170, lo=0, hi=255, doc="HSV value threshold after normalisation")
        max_saturation: int = spec_field(60, lo=0, hi=255)
        min_area_px: int = spec_field(40, lo=1)

    def __init__(self, options: ThresholdDetector.Options | None = None):
        self.opt = options or ThresholdDetector.Options()

    def detect(self, frame: Frame) -> Detection | None:
        hsv = cv2.cvtColor(frame.image, cv2.COLOR_RGB2HSV)
        v = cv2.normalize(hsv[..., 2], None, 0, 255, cv2.NORM_MINMAX)
        mask = ((v >= self.opt.min_value) & (hsv[..., 1] <= self.opt.max_saturation)).astype(np.uint8)
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
        contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        if not contours:
            return None
        best = max(contours, key=cv2.contourArea)
        area = cv2.contourArea(best)
        if area < self.opt.min_area_px:
            return None
        corners = cv2.boxPoints(cv2.minAreaRect(best)).astype(float)
        x0, y0 = corners.min(axis=0)
        x1, y1 = corners.max(axis=0)
        fill = area / max(cv2.contourArea(corners.astype(np.float32)), 1.0)
        return Detection(corners, np.array([x0, y0, x1, y1]), float(min(1.0, fill)))
