"""Radial lens distortion (OpenCV's model, k1 and k2) for the camera and its truth.

A pinhole pixel p = K [x, y, 1] of normalised coordinates (x, y) is seen at
K [x f(r), y f(r), 1] with f(r) = 1 + k1 r^2 + k2 r^4, r^2 = x^2 + y^2. The
CameraModel carries (k1, k2) in ``dist_k``, as a calibrated camera's file
would, so a stack can undistort what it measures (``undistort_px``).

Rendering a distorted frame: the renderer draws a pinhole frame whose focal
length is scaled by ``render_scale`` (< 1 for barrel distortion, so the
pinhole view covers every ray the distorted image sees), then every output
pixel takes the value at its undistorted position (``remap_maps``, bilinear
for the image, nearest for the pad mask). Chosen here: resampling costs a
little sharpness (about what a real lens's MTF does); the scale is never
above 1, so pincushion distortion renders at the nominal resolution.

Ground truth: corners are distorted exactly; the boxes come from the pad's
outline sampled densely (OUTLINE_SAMPLES per edge) and distorted, so they
follow the curved edges within a fraction of a pixel; the in-frame fraction
counts a grid of the pad's area (GRID_SAMPLES^2 points, uniform in area).
"""

from __future__ import annotations

import functools

import numpy as np

from harness.types import CameraModel

#: chosen here: enough samples that the sampled outline's box is within 0.1 px of the curve's
OUTLINE_SAMPLES = 48
#: chosen here: the in-frame fraction to about 0.2 % of the pad's area
GRID_SAMPLES = 24
_UNDISTORT_ITERATIONS = 20
_BISECTIONS = 12  # a crossing to 1/4096 of a sample spacing


def is_distorted(camera: CameraModel) -> bool:
    k = getattr(camera, "dist_k", (0.0, 0.0))
    return bool(k[0] or k[1])


def _factor(x: np.ndarray, y: np.ndarray, k1: float, k2: float) -> np.ndarray:
    r2 = x * x + y * y
    return 1.0 + k1 * r2 + k2 * r2 * r2


def distort_px(px: np.ndarray, camera: CameraModel) -> np.ndarray:
    """Pinhole pixels (N, 2) -> where the distorted camera sees them (N, 2)."""
    px = np.asarray(px, float)
    if not is_distorted(camera):
        return px.copy()
    K = camera.K
    k1, k2 = camera.dist_k
    x = (px[:, 0] - K[0, 2]) / K[0, 0]
    y = (px[:, 1] - K[1, 2]) / K[1, 1]
    f = _factor(x, y, k1, k2)
    return np.column_stack([K[0, 0] * x * f + K[0, 2], K[1, 1] * y * f + K[1, 2]])


def undistort_normalised(px: np.ndarray, camera: CameraModel) -> np.ndarray:
    """Distorted pixels (N, 2) -> pinhole normalised coordinates (N, 2), by
    fixed-point iteration (converges for the |k| this harness accepts)."""
    px = np.asarray(px, float)
    K = camera.K
    k1, k2 = camera.dist_k
    xd = (px[:, 0] - K[0, 2]) / K[0, 0]
    yd = (px[:, 1] - K[1, 2]) / K[1, 1]
    x, y = xd.copy(), yd.copy()
    for _ in range(_UNDISTORT_ITERATIONS):
        f = _factor(x, y, k1, k2)
        x, y = xd / f, yd / f
    return np.column_stack([x, y])


def undistort_px(px: np.ndarray, camera: CameraModel) -> np.ndarray:
    """Distorted pixels (N, 2) -> the pinhole pixels of the same rays."""
    if not is_distorted(camera):
        return np.asarray(px, float).copy()
    n = undistort_normalised(px, camera)
    K = camera.K
    return np.column_stack([K[0, 0] * n[:, 0] + K[0, 2], K[1, 1] * n[:, 1] + K[1, 2]])


def _border(camera: CameraModel, n: int = 64) -> np.ndarray:
    W, H = camera.width_px, camera.height_px
    t = np.linspace(0.0, 1.0, n)
    lo_x, hi_x, lo_y, hi_y = -0.5, W - 0.5, -0.5, H - 0.5
    xs, ys = lo_x + t * (hi_x - lo_x), lo_y + t * (hi_y - lo_y)
    return np.concatenate([np.column_stack([xs, np.full(n, lo_y)]), np.column_stack([xs, np.full(n, hi_y)]),
                           np.column_stack([np.full(n, lo_x), ys]), np.column_stack([np.full(n, hi_x), ys])])


def render_scale(camera: CameraModel) -> float:
    """The focal-length scale (<= 1) of the pinhole frame to render so it
    holds every ray of the distorted image."""
    if not is_distorted(camera):
        return 1.0
    n = undistort_normalised(_border(camera), camera)
    K = camera.K
    half_x = (camera.width_px / 2.0) / K[0, 0]
    half_y = (camera.height_px / 2.0) / K[1, 1]
    need = max(np.abs(n[:, 0]).max() / half_x, np.abs(n[:, 1]).max() / half_y)
    return min(1.0, 0.998 / need)


@functools.lru_cache(maxsize=8)
def _maps(width_px: int, height_px: int, K_bytes: bytes, k1: float, k2: float) -> tuple:
    K = np.frombuffer(K_bytes, float).reshape(3, 3)
    cam = CameraModel(width_px, height_px, K, np.eye(3), np.zeros(3), dist_k=(k1, k2))
    s = render_scale(cam)
    us, vs = np.meshgrid(np.arange(width_px, dtype=float), np.arange(height_px, dtype=float))
    n = undistort_normalised(np.column_stack([us.ravel(), vs.ravel()]), cam)
    map_x = (s * K[0, 0] * n[:, 0] + K[0, 2]).reshape(height_px, width_px).astype(np.float32)
    map_y = (s * K[1, 1] * n[:, 1] + K[1, 2]).reshape(height_px, width_px).astype(np.float32)
    return s, map_x, map_y


def remap_maps(camera: CameraModel) -> tuple[float, np.ndarray, np.ndarray]:
    """(render_scale, map_x, map_y): for each distorted output pixel, its
    source position in the pinhole frame rendered at that scale (cached)."""
    K = np.ascontiguousarray(camera.K, float)
    return _maps(camera.width_px, camera.height_px, K.tobytes(), float(camera.dist_k[0]), float(camera.dist_k[1]))


def apply(image: np.ndarray, mask: np.ndarray, camera: CameraModel) -> tuple[np.ndarray, np.ndarray]:
    """The distorted image (bilinear) and pad mask (nearest) from the pinhole
    frame rendered at ``render_scale(camera)``."""
    import cv2

    _, mx, my = remap_maps(camera)
    img = cv2.remap(image, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    m = cv2.remap(mask.astype(np.uint8), mx, my, cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT, borderValue=0)
    return img, m.astype(bool)


def _seen_px(pc: np.ndarray, camera: CameraModel) -> tuple[np.ndarray, np.ndarray]:
    """(px, inside): camera-frame points (N, 3) in the distorted image
    (inf behind the camera) and whether each lands inside it."""
    from harness import frames

    W, H = camera.width_px, camera.height_px
    front = pc[:, 2] > 1e-3
    px = np.full((len(pc), 2), np.inf)
    if front.any():
        px[front] = distort_px(frames.project(pc[front], camera.K), camera)
    inside = front & (px[:, 0] >= -0.5) & (px[:, 0] <= W - 0.5) & (px[:, 1] >= -0.5) & (px[:, 1] <= H - 0.5)
    return px, inside


def _outline_in_image_px(outline: np.ndarray, px_out: np.ndarray, in_out: np.ndarray, camera: CameraModel,
                         R_WC: np.ndarray, t_WC: np.ndarray) -> np.ndarray:
    """The outline's samples inside the image and where it crosses the
    image's edge (bisected on the world segment between a sample inside and
    one outside), distorted pixels (M, 2)."""
    from harness import frames

    pts = [px_out[in_out]]
    nxt = np.roll(np.arange(len(outline)), -1)
    for i in np.nonzero(in_out != in_out[nxt])[0]:
        a, b = outline[i], outline[nxt[i]]
        if not in_out[i]:
            a, b = b, a
        for _ in range(_BISECTIONS):
            m = 0.5 * (a + b)
            _, inm = _seen_px(frames.world_to_camera(m[None, :], R_WC, t_WC), camera)
            if inm[0]:
                a = m
            else:
                b = m
        pts.append(_seen_px(frames.world_to_camera(a[None, :], R_WC, t_WC), camera)[0])
    return np.concatenate(pts)


def distorted_truth(truth, camera: CameraModel, corners_w: np.ndarray, R_WC: np.ndarray, t_WC: np.ndarray):
    """The FrameTruth of a distorted camera from its pinhole truth: corners
    distorted, boxes from the densely sampled outline, the in-frame fraction
    from a grid over the pad; the visible fraction scaled by the change of
    the in-frame fraction (the renderer measures it on the mask instead)."""
    from harness import frames
    from harness.types import FrameTruth

    c = np.asarray(corners_w, float)
    t = np.linspace(0.0, 1.0, OUTLINE_SAMPLES, endpoint=False)
    outline = np.concatenate([c[i] + t[:, None] * (c[(i + 1) % 4] - c[i]) for i in range(4)])
    g = (np.arange(GRID_SAMPLES) + 0.5) / GRID_SAMPLES
    a, b = np.meshgrid(g, g)
    a, b = a.ravel()[:, None], b.ravel()[:, None]
    grid = c[0] + a * (c[1] - c[0]) + b * (c[3] - c[0])
    px_out, in_out = _seen_px(frames.world_to_camera(outline, R_WC, t_WC), camera)
    _, in_grid = _seen_px(frames.world_to_camera(grid, R_WC, t_WC), camera)
    corners = np.full((4, 2), np.inf)
    finite = np.all(np.isfinite(truth.corners_px), axis=1)
    corners[finite] = distort_px(truth.corners_px[finite], camera)
    front = np.all(np.isfinite(px_out), axis=1)
    bbox = (np.concatenate([px_out[front].min(0), px_out[front].max(0)]) if front.all()
            else np.asarray(truth.bbox_xyxy, float))
    in_frac = float(in_grid.mean())
    lo, hi = np.array([-0.5, -0.5]), np.array([camera.width_px - 0.5, camera.height_px - 0.5])
    clipped = None
    if in_out.any():
        pts = _outline_in_image_px(outline, px_out, in_out, camera, R_WC, t_WC)
        clipped = np.concatenate([np.clip(pts.min(0), lo, hi), np.clip(pts.max(0), lo, hi)])
    elif in_frac > 0.0:  # the pad fills the view: its outline is all outside
        clipped = np.concatenate([lo, hi])
    vis = truth.visible_fraction * (in_frac / truth.in_frame_fraction) if truth.in_frame_fraction > 0 else 0.0
    return FrameTruth(corners, bbox, clipped, in_frac, float(min(vis, in_frac)))
