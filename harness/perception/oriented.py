"""Oriented pad corners inside an axis-aligned detection box.

The paper takes theta from the box corners, but an axis-aligned box has no
angle. Here the pad is segmented inside the (slightly enlarged) box with
Otsu's threshold, in both polarities (a pad may be lighter or darker than its
ground); the larger contour whose minimum-area rectangle best explains the
box wins, and that rectangle's corners are the pad's corners. When nothing
fits (IoU of the rectangle's bounding box with the detection box below
``min_iou``) the caller falls back to the box corners.

Pixels: image frame, x right, y down, pixel centres at integers.
"""

from __future__ import annotations

import cv2
import numpy as np

from harness.perception.metrics import iou_xyxy

MARGIN = 0.08  # enlarge the box by this share of its size on each side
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
    bw, bh = x1 - x0, y1 - y0
    if bw < 4 or bh < 4:
        return None
    mx, my = MARGIN * bw, MARGIN * bh
    cx0, cy0 = int(max(0, np.floor(x0 - mx))), int(max(0, np.floor(y0 - my)))
    cx1, cy1 = int(min(w, np.ceil(x1 + mx) + 1)), int(min(h, np.ceil(y1 + my) + 1))
    crop = gray[cy0:cy1, cx0:cx1]
    if crop.size < 16:
        return None
    crop = cv2.GaussianBlur(crop, (5, 5), 0)
    level, th = cv2.threshold(crop, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    hi, lo = crop[th > 0], crop[th == 0]
    if hi.size == 0 or lo.size == 0 or float(hi.mean()) - float(lo.mean()) < MIN_CONTRAST:
        return None  # nothing stands out inside the box
    # crop edges that are inside the image: a region reaching two of them
    # extends past the enlarged box, so it is ground, not the pad
    inner = (cx0 > 0, cy0 > 0, cx1 < w, cy1 < h)
    ch, cw = crop.shape
    kernel = np.ones((3, 3), np.uint8)
    best, best_score = None, -1.0
    for mask in (th, cv2.bitwise_not(th)):
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, kernel)
        contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        if not contours:
            continue
        c = max(contours, key=cv2.contourArea)
        if cv2.contourArea(c) < 16:
            continue
        bx, by, bw_, bh_ = cv2.boundingRect(c)
        touches = (bx <= 0, by <= 0, bx + bw_ >= cw, by + bh_ >= ch)
        if sum(t and i for t, i in zip(touches, inner)) >= 2:
            continue
        pts = cv2.boxPoints(cv2.minAreaRect(c)).astype(float) + (cx0, cy0)
        rb = [pts[:, 0].min(), pts[:, 1].min(), pts[:, 0].max(), pts[:, 1].max()]
        rb = [max(rb[0], -0.5), max(rb[1], -0.5), min(rb[2], w - 0.5), min(rb[3], h - 0.5)]
        score = iou_xyxy(rb, box_xyxy)
        if score > best_score:
            best, best_score = pts, score
    if best is None or best_score < min_iou:
        return None
    return order_corners(best)
