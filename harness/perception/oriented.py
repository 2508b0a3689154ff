"""Oriented pad corners inside an axis-aligned detection box.

The paper takes theta from the box corners, but an axis-aligned box has no
angle. Here the pad is segmented inside the box with Otsu's threshold, in
both polarities (a pad may be lighter or darker than its ground); regions
that run along most of the box's sides are ground and are dropped; of the
rest, the one whose minimum-area rectangle best explains the box wins, and
that rectangle's corners are the pad's corners. An axis-aligned pad fills
the box's sides, so it falls back to the box corners, which are then right. When nothing
fits (IoU of the rectangle's bounding box with the detection box below
``min_iou``) the caller falls back to the box corners.

Pixels: image frame, x right, y down, pixel centres at integers.
"""

from __future__ import annotations

import cv2
import numpy as np

from harness.perception.metrics import iou_xyxy

MAX_BORDER_SHARE = 0.5  # a region along more of the box's sides than this is ground
MIN_IOU = 0.6
MIN_CONTRAST = 12.0  # grey levels between Otsu's two classes


def order_corners(pts: np.ndarray) -> np.ndarray:
    """Corners in clockwise order (in image coordinates, y down) starting
    from the one with the smallest x + y (top-left-most)."""
    c = np.asarray(pts, float).reshape(4, 2)
    centre = c.mean(axis=0)
    ang = np.arctan2(c[:, 1] - centre[1], c[:, 0] - centre[0])
    c = c[np.argsort(ang)]  # increasing angle = clockwise on screen with y down
    start = int(np.argmin(c.sum(axis=1)))
    return np.roll(c, -start, axis=0)


def oriented_corners(gray: np.ndarray, box_xyxy, min_iou: float = MIN_IOU) -> np.ndarray | None:
    """(4, 2) pad corners inside ``box_xyxy`` of the grayscale image, or None."""
    h, w = gray.shape[:2]
    x0, y0, x1, y1 = (float(v) for v in box_xyxy)
    bx0, by0 = int(max(0, round(x0))), int(max(0, round(y0)))
    bx1, by1 = int(min(w, round(x1) + 1)), int(min(h, round(y1) + 1))
    if bx1 - bx0 < 4 or by1 - by0 < 4:
        return None
    crop = cv2.GaussianBlur(gray[by0:by1, bx0:bx1], (5, 5), 0)
    _, th = cv2.threshold(crop, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    hi, lo = crop[th > 0], crop[th == 0]
    if hi.size == 0 or lo.size == 0 or float(hi.mean()) - float(lo.mean()) < MIN_CONTRAST:
        return None  # nothing stands out inside the box
    ch, cw = crop.shape
    # The box's sides inside the image: a rotated pad touches them only at
    # its corners, while the ground around it runs along most of them.
    border = np.zeros((ch, cw), bool)
    border[0, :] = by0 > 0
    border[-1, :] = by1 < h
    border[:, 0] |= bx0 > 0
    border[:, -1] |= bx1 < w
    n_border = max(int(border.sum()), 1)
    kernel = np.ones((3, 3), np.uint8)
    best, best_score = None, -1.0
    for mask in (th, cv2.bitwise_not(th)):
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, kernel)
        contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        for c in sorted(contours, key=cv2.contourArea, reverse=True)[:2]:
            if cv2.contourArea(c) < 16:
                continue
            filled = np.zeros((ch, cw), np.uint8)
            cv2.drawContours(filled, [c], -1, 1, -1)
            if float(filled[border].sum()) / n_border > MAX_BORDER_SHARE:
                continue
            pts = cv2.boxPoints(cv2.minAreaRect(c)).astype(float) + (bx0, by0)
            rb = [max(pts[:, 0].min(), -0.5), max(pts[:, 1].min(), -0.5),
                  min(pts[:, 0].max(), w - 0.5), min(pts[:, 1].max(), h - 0.5)]
            score = iou_xyxy(rb, box_xyxy)
            if score > best_score:
                best, best_score = pts, score
    if best is None or best_score < min_iou:
        return None
    return order_corners(best)
