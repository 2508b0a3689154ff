"""Corners to the paper's image states (Xc, Yc, theta, W, H).

Input corners are (4, 2) pixels in order around the pad: B0, B1, B2, B3 (the
plain-box path gives top-left, top-right, bottom-right, bottom-left). With
that order the paper's pairs of parallel edges are B0B1 / B3B2 (width) and
B1B2 / B0B3 (height):

    W = (|B0 B1| + |B3 B2|) / 2,   H = (|B1 B2| + |B0 B3|) / 2
    theta = angle of B1 - B0 to the image horizontal, folded into [-pi/4, pi/4)

theta is folded because a rectangle looks the same after a 90 deg turn: the
closest direction parallel to the edges counts as zero (the paper's rule).
Image x is right and y is down, so a positive theta is a clockwise turn of
the pad as seen in the image.
"""

from __future__ import annotations

import math

import numpy as np

from harness.types import ImageStates

QUARTER = math.pi / 2.0


def fold_quarter(angle_rad: float) -> float:
    """Fold an angle into [-pi/4, pi/4) (period pi/2)."""
    return (angle_rad + math.pi / 4.0) % QUARTER - math.pi / 4.0


def states_from_corners(corners_px: np.ndarray) -> ImageStates:
    c = np.asarray(corners_px, dtype=float)
    if c.shape != (4, 2):
        raise ValueError(f"corners must be a finite (4, 2) array, got shape {c.shape}")
    (x0, y0), (x1, y1), (x2, y2), (x3, y3) = v = c.tolist()  # scalar math: called at 20 Hz per role
    if not all(math.isfinite(a) and math.isfinite(b) for a, b in v):
        raise ValueError(f"corners must be a finite (4, 2) array, got shape {c.shape}")
    theta = fold_quarter(math.atan2(y1 - y0, x1 - x0))
    w = 0.5 * (math.hypot(x1 - x0, y1 - y0) + math.hypot(x2 - x3, y2 - y3))
    h = 0.5 * (math.hypot(x2 - x1, y2 - y1) + math.hypot(x3 - x0, y3 - y0))
    return ImageStates(0.25 * (x0 + x1 + x2 + x3), 0.25 * (y0 + y1 + y2 + y3), theta, w, h)
