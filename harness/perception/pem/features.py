"""A frame's conditions as a perception error model sees them.

Computed from the harness's truth of the frame (FrameTruth), the vehicle's
true state and the episode's illumination, the same way when the model is
fitted on rendered frames and when it is flown in their place, so the two
cannot drift apart. Image quantities are pixels of the camera's image
(OpenCV axes, pixel centres at integers).

Features (all floats; an out-of-view frame has the view features at 0):
- ``in_view``: 1 when the pad overlaps the image with some of it visible;
- ``visible_fraction``: share of the pad's area in frame and not occluded;
- ``in_frame_fraction``: share of the pad's area inside the image;
- ``occluded_share``: share of the in-frame pad hidden by occluders,
  1 - visible / in-frame (what an occluder does, apart from the image's edge);
- ``log_size_px``: log of the square root of the clipped truth box's area, px;
- ``edge_r``: the clipped box centre's distance from the image centre over
  the half-diagonal (0 centre, 1 corner);
- ``illumination``: the episode's level, 1 (dark) to 10 (bright);
- ``flow_px_s``: the ground's image speed at the principal point, px/s (the
  motion blur's driver, harness.camera.sensor.image_flow_px_s).
"""

from __future__ import annotations

import math

import numpy as np

from harness.types import CameraModel, FrameTruth, VehicleState

NAMES = ("in_view", "visible_fraction", "in_frame_fraction", "occluded_share", "log_size_px", "edge_r", "illumination",
         "flow_px_s")

#: Each feature's column in NAMES order (looked up per detector run: a dict, not NAMES.index).
INDEX = {name: i for i, name in enumerate(NAMES)}

#: Features binned (quantile bins) for the outcome model; ``in_view`` enters as it is.
BINNED = ("visible_fraction", "in_frame_fraction", "occluded_share", "log_size_px", "edge_r", "illumination",
          "flow_px_s")

#: The view features: their bins count only when the pad is in view.
VIEW_FEATURES = ("visible_fraction", "in_frame_fraction", "occluded_share", "log_size_px", "edge_r")

#: Below this share of the image's area in frame, a box counts as clipped by
#: the image (chosen here: a pad wholly inside has in_frame_fraction 1 to rounding).
CLIPPED_BELOW = 0.999


def frame_features(truth: FrameTruth, state: VehicleState, camera: CameraModel, illumination: float) -> dict:
    """The features of the module docstring for one frame."""
    from harness.camera.sensor import image_flow_px_s

    flow = image_flow_px_s(state, camera)
    out = dict.fromkeys(NAMES, 0.0)
    out["illumination"] = float(illumination)
    out["flow_px_s"] = float(math.hypot(float(flow[0]), float(flow[1])))
    if not truth.visible:
        return out
    x0, y0, x1, y1 = (float(v) for v in truth.bbox_clipped_xyxy)
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    half_w, half_h = 0.5 * camera.width_px, 0.5 * camera.height_px
    out.update(
        in_view=1.0, visible_fraction=float(truth.visible_fraction), in_frame_fraction=float(truth.in_frame_fraction),
        occluded_share=occluded_share(truth.visible_fraction, truth.in_frame_fraction),
        log_size_px=math.log(max(1.0, math.sqrt(max(0.0, (x1 - x0) * (y1 - y0))))),
        edge_r=math.hypot((cx - (half_w - 0.5)) / half_w, (cy - (half_h - 0.5)) / half_h) / math.sqrt(2.0),
    )
    return out


def occluded_share(visible_fraction, in_frame_fraction):
    """1 - visible / in-frame, in [0, 1] (0 where nothing is in frame); works on floats and arrays."""
    vis, inf = np.asarray(visible_fraction, float), np.asarray(in_frame_fraction, float)
    out = np.clip(1.0 - vis / np.where(inf > 0.0, inf, 1.0), 0.0, 1.0) * (inf > 0.0)
    return float(out) if out.ndim == 0 else out


def with_derived(table):
    """A frame table with the features derived from its other columns added
    where it lacks them (a table collected before they were features)."""
    if "occluded_share" not in table:
        table = table.assign(occluded_share=occluded_share(table["visible_fraction"], table["in_frame_fraction"]))
    return table


def box_size_px(box_xyxy) -> float:
    """Square root of a box's area, px (the scale the box errors are measured in)."""
    x0, y0, x1, y1 = (float(v) for v in box_xyxy)
    return math.sqrt(max(1.0, (x1 - x0) * (y1 - y0)))


def seen_corners(corners_px, camera: CameraModel) -> np.ndarray:
    """(8,) the true corners clipped to the image (edges at -0.5, W - 0.5) in
    harness.perception.oriented's clockwise order: what a detector's oriented
    corners of the visible pad are measured against (for a pad partly out of
    the image the corners themselves are not in it to be found)."""
    from harness.perception.oriented import order_corners

    c = np.asarray(corners_px, float)
    c = np.stack([np.clip(c[:, 0], -0.5, camera.width_px - 0.5), np.clip(c[:, 1], -0.5, camera.height_px - 0.5)], -1)
    return order_corners(c).ravel()
