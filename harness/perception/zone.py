"""Whether the pad's area is clear, from the downward depth image: the built-in
stack's hazard check (the idea of PX4's safe landing planner, which judged a
patch of its downward depth camera's point cloud landable by its height's
spread).

Frames and units: the depth camera's axes (OpenCV: x right, y down, z along
the optical axis; the colour camera's, harness.camera.depth), metres; boxes
in the colour image's pixels.

The check: the depth pixels become points in the camera's frame; the ground
plane is fitted to them (least squares, twice more without the points far
from the last fit, so obstacles do not tilt it); the detected pad's
corners are cast onto that plane, and each point whose foot on the plane
lies inside that quad (the detection's corners, oriented where the
detector gives them, so a yawed pad's box does not reach past its edges) and that stands above the plane by more than
HAZARD_M (and by more than NOISE_SIGMAS of the sensor's noise at the pad's
depth) is a hazard. ZONE_MIN_POINTS of them make the pad blocked. Too few valid depth
pixels over the pad: no verdict (None).
"""

from __future__ import annotations

import numpy as np

from harness.camera.depth import NOISE_PER_M, depth_camera_for
from harness.types import CameraModel

#: ALHAT's hazard: anything 0.30 m or more above the surface.
HAZARD_M = 0.30
#: Chosen here: hazard points that make a blocked pad (one stray noisy pixel does not).
ZONE_MIN_POINTS = 3
#: Chosen here: pad points needed for any verdict (a pad of a few depth pixels says nothing).
ZONE_MIN_PAD_POINTS = 6
#: Chosen here: a hazard stands this many of the sensor's noise sigmas above the plane (at the pad's depth),
#: so that with about 100 points over the pad three stray ones above it come once in some 10^8 frames.
NOISE_SIGMAS = 4.0
#: Chosen here: points further than this from the last plane fit leave the next one, m.
FIT_OUTLIER_M = 0.25


def _points(depth_m: np.ndarray, K: np.ndarray) -> np.ndarray:
    """The valid pixels' points in the camera's frame (N, 3), m."""
    v, u = np.nonzero(depth_m > 0.0)
    z = depth_m[v, u].astype(float)
    pix = np.stack([u, v, np.ones_like(u)], 1).astype(float)
    return (pix @ np.linalg.inv(K).T) * z[:, None]


def _plane(pts: np.ndarray) -> tuple[np.ndarray, float] | None:
    """(unit normal toward the camera, offset) of the plane n . p = -d fitted to ``pts``; None for too few."""
    keep = np.ones(len(pts), bool)
    n, d = None, 0.0
    for _ in range(3):
        p = pts[keep]
        if len(p) < 10:
            return None
        c = p.mean(axis=0)
        n = np.linalg.svd(p - c, full_matrices=False)[2][-1]
        if n[2] > 0:  # toward the camera (which looks along +z)
            n = -n
        d = -float(n @ c)
        keep = np.abs(pts @ n + d) < max(FIT_OUTLIER_M, 3 * NOISE_PER_M * float(np.median(p[:, 2])) ** 2)
    return n, d


def zone_clear(depth_m: np.ndarray, corners_px, camera: CameraModel, pad_height_m: float = 0.0) -> bool | None:
    """Whether the pad inside ``corners_px`` (its four corners in the colour image's pixels, in order around
    it: a detection's) is clear of hazards (see the module); ``pad_height_m``: its top above the ground (a
    site's prior), which is no hazard itself."""
    h, w = depth_m.shape
    cam = depth_camera_for(camera, w, h)
    pts = _points(depth_m, cam.K)
    fit = _plane(pts)
    if fit is None:
        return None
    n, d = fit
    s = w / camera.width_px
    cx_c, cy_c, cx_d, cy_d = float(camera.K[0, 2]), float(camera.K[1, 2]), float(cam.K[0, 2]), float(cam.K[1, 2])
    corners = np.array([[(float(x) - cx_c) * s + cx_d, (float(y) - cy_c) * s + cy_d, 1.0]
                        for x, y in np.asarray(corners_px, float)]) @ np.linalg.inv(cam.K).T
    denom = corners @ n
    if (np.abs(denom) < 1e-9).any():
        return None
    quad = corners * (-d / denom)[:, None]  # the box's corners on the plane
    height = pts @ n + d  # above the plane, toward the camera
    feet = pts - height[:, None] * n
    e1 = quad[1] - quad[0]
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    q2, f2 = (quad - quad[0]) @ np.stack([e1, e2], 1), (feet - quad[0]) @ np.stack([e1, e2], 1)
    inside = np.ones(len(f2), bool)
    for i in range(4):
        a, b = q2[i], q2[(i + 1) % 4]
        cross = (b[0] - a[0]) * (f2[:, 1] - a[1]) - (b[1] - a[1]) * (f2[:, 0] - a[0])
        inside &= cross >= 0 if _ccw(q2) else cross <= 0
    if inside.sum() < ZONE_MIN_PAD_POINTS:
        return None
    z = float(np.median(pts[inside, 2]))  # the pad's depth: the noise is judged there, not at each noisy point
    bar = pad_height_m + max(HAZARD_M, NOISE_SIGMAS * NOISE_PER_M * z * z)
    return int((inside & (height > bar)).sum()) < ZONE_MIN_POINTS


def _ccw(q: np.ndarray) -> bool:
    a, b = q[1] - q[0], q[2] - q[1]
    return float(a[0] * b[1] - a[1] * b[0]) >= 0.0
