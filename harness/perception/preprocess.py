"""The paper's preprocessing: 8-bit grayscale, then CLAHE (OpenCV).

Input: an (H, W, 3) uint8 RGB image (or an (H, W) uint8 grayscale one).
Output: an (H, W) uint8 grayscale image with contrast-limited adaptive
histogram equalisation applied over ``tiles x tiles`` tiles.
"""

from __future__ import annotations

import cv2
import numpy as np

CLIP_LIMIT = 2.0
TILES = 8

_clahe_cache: dict[tuple[float, int], cv2.CLAHE] = {}


def _clahe(clip_limit: float, tiles: int):
    key = (float(clip_limit), int(tiles))
    c = _clahe_cache.get(key)
    if c is None:
        c = _clahe_cache[key] = cv2.createCLAHE(clipLimit=float(clip_limit), tileGridSize=(int(tiles), int(tiles)))
    return c


def to_gray(image: np.ndarray) -> np.ndarray:
    """8-bit grayscale (ITU-R 601 luma, as OpenCV computes it)."""
    img = np.asarray(image)
    if img.dtype != np.uint8:
        raise ValueError(f"expected a uint8 image, got {img.dtype}")
    if img.ndim == 2:
        return img
    if img.ndim == 3 and img.shape[2] == 3:
        return cv2.cvtColor(img, cv2.COLOR_RGB2GRAY)
    raise ValueError(f"expected an (H, W) or (H, W, 3) image, got shape {img.shape}")


def clahe_gray(image: np.ndarray, clip_limit: float = CLIP_LIMIT, tiles: int = TILES) -> np.ndarray:
    """Grayscale + CLAHE: the detector's input image, (H, W) uint8."""
    return _clahe(clip_limit, tiles).apply(to_gray(image))
