"""Stage-2 image augmentation: the paper's list (horizontal and vertical
shift, rotation, zoom and brightness) and, beyond it, what the light and the
camera change on another day: contrast, gamma, sensor noise and motion blur
(chosen here, issue: the detector must hold across illumination 1-10 from a
fine-tune at one light).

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
    # chosen here: contrast and gamma as far as the sun's share and the
    # exposure move them between illumination 1 and 10; noise up to that of
    # the sensor at full gain in the dark (harness.camera.sensor: about 5
    # grey levels rms at middle grey, 8 in the shadows); blur up to a 10 ms
    # exposure at 0.5 rad/s
    contrast_min: float = spec_field(0.6, lo=0.1, hi=1.0, doc="min contrast about the mean")
    contrast_max: float = spec_field(1.4, lo=1.0, hi=4.0, doc="max contrast about the mean")
    gamma_min: float = spec_field(0.7, lo=0.2, hi=1.0, doc="min gamma on [0, 1] values")
    gamma_max: float = spec_field(1.4, lo=1.0, hi=5.0, doc="max gamma")
    noise_max: float = spec_field(8.0, lo=0.0, hi=50.0, doc="max rms of added Gaussian noise, grey levels")
    blur_max_px: float = spec_field(3.0, lo=0.0, hi=30.0, doc="max length of a random linear motion blur, px")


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
        return photometric(out, gain, rng, spec), moved, box
    # nothing kept the pad in view: photometric only
    gain = rng.uniform(spec.brightness_min, spec.brightness_max)
    out = photometric(image, gain, rng, spec)
    return out, corners, clipped_box(corners, w, h) if clipped_box(corners, w, h) is not None else full


def photometric(image: np.ndarray, gain: float, rng: np.random.Generator, spec: AugmentSpec = AugmentSpec()) -> np.ndarray:
    """Gain (the paper's brightness), then motion blur, contrast about the
    mean, gamma and Gaussian noise, each drawn from ``rng``; uint8 in and out."""
    from harness.camera.sensor import blur_kernel

    x = image.astype(np.float32) * np.float32(gain)
    length = rng.uniform(0.0, spec.blur_max_px)
    ang = rng.uniform(0.0, math.pi)
    k = blur_kernel(np.array([length * math.cos(ang), length * math.sin(ang)]))
    if k is not None:
        x = cv2.filter2D(x, -1, k, borderType=cv2.BORDER_REFLECT)
    c = rng.uniform(spec.contrast_min, spec.contrast_max)
    m = float(x.mean())
    x = np.clip((x - m) * np.float32(c) + np.float32(m), 0.0, 255.0) / np.float32(255.0)
    g = math.exp(rng.uniform(math.log(spec.gamma_min), math.log(spec.gamma_max)))
    x = np.power(x, np.float32(g)) * np.float32(255.0)
    sigma = rng.uniform(0.0, spec.noise_max)
    if sigma > 0.0:
        x += rng.standard_normal(x.shape, dtype=np.float32) * np.float32(sigma)
    return np.clip(x + 0.5, 0.0, 255.0).astype(np.uint8)
