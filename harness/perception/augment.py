"""Stage-2 image augmentation, the paper's list: horizontal and vertical
shift, rotation, zoom and brightness.

One random affine map (rotation about the image centre, zoom, shift) is applied
to the image and to the pad's corners; the label box is the axis-aligned box of
the moved corners clipped to the image. Pixels: image frame, x right, y down.
Randomness comes only from the Generator passed in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from harness.config import spec_field
from harness.perception.baselines import clipped_box


@dataclass(frozen=True)
class AugmentSpec:
    """Ranges of the random augmentation (uniform draws)."""

    shift_frac: float = spec_field(0.2, lo=0.0, hi=0.5, doc="max shift, share of the image width/height")
    rotation_deg: float = spec_field(180.0, lo=0.0, hi=180.0, doc="max rotation either way, deg")
    zoom_min: float = spec_field(0.7, lo=0.1, hi=1.0)
    zoom_max: float = spec_field(1.4, lo=1.0, hi=10.0)
    brightness_min: float = spec_field(0.5, lo=0.0, hi=1.0, doc="min gain on pixel values")
    brightness_max: float = spec_field(1.5, lo=1.0, hi=4.0, doc="max gain on pixel values")
    min_visible: float = spec_field(0.5, lo=0.0, hi=1.0, doc="redraw until this share of the pad's box stays in the image")


def _box_area(b) -> float:
    return max(b[2] - b[0], 0.0) * max(b[3] - b[1], 0.0)


def augment(
    image: np.ndarray, corners_px: np.ndarray, rng: np.random.Generator, spec: AugmentSpec = AugmentSpec(), tries: int = 20
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(image, corners (4, 2), clipped box) after one random augmentation.

    The image is (H, W) or (H, W, 3) uint8. Borders are filled with the
    image's mean colour so no copy of the pad appears.
    """
    h, w = image.shape[:2]
    corners = np.asarray(corners_px, float)
    full = np.concatenate([corners.min(0), corners.max(0)])
    for _ in range(tries):
        ang = rng.uniform(-spec.rotation_deg, spec.rotation_deg)
        zoom = math.exp(rng.uniform(math.log(spec.zoom_min), math.log(spec.zoom_max)))
        dx = rng.uniform(-spec.shift_frac, spec.shift_frac) * w
        dy = rng.uniform(-spec.shift_frac, spec.shift_frac) * h
        gain = rng.uniform(spec.brightness_min, spec.brightness_max)
        M = cv2.getRotationMatrix2D(((w - 1) / 2.0, (h - 1) / 2.0), ang, zoom)
        M[:, 2] += (dx, dy)
        moved = corners @ M[:, :2].T + M[:, 2]
        box = clipped_box(moved, w, h)
        whole = np.concatenate([moved.min(0), moved.max(0)])
        if box is None or _box_area(box) < spec.min_visible * _box_area(whole):
            continue
        fill = tuple(float(v) for v in np.asarray(image).reshape(-1, image.shape[2] if image.ndim == 3 else 1).mean(0))
        out = cv2.warpAffine(image, M, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=fill)
        out = np.clip(out.astype(np.float32) * gain, 0, 255).astype(np.uint8)
        return out, moved, box
    # nothing kept the pad in view: brightness only
    gain = rng.uniform(spec.brightness_min, spec.brightness_max)
    out = np.clip(image.astype(np.float32) * gain, 0, 255).astype(np.uint8)
    return out, corners, clipped_box(corners, w, h) if clipped_box(corners, w, h) is not None else full
