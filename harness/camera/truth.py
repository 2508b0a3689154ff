"""Exact per-frame ground truth of the pad, without OpenGL.

All areas are measured on the pad's own plane (z = pad top, NED world frame),
so fractions are shares of the pad's physical area, not of its pixel area:

- in_frame_fraction: the pad polygon clipped by the camera's viewing pyramid.
  Each image edge (pixel centres at integers, so the image spans
  [-0.5, W-0.5] x [-0.5, H-0.5]) and the plane just in front of the camera
  are half-spaces; on the pad plane each is a half-plane, so clipping is exact
  (Sutherland-Hodgman on a convex polygon).
- visible_fraction: the in-frame part minus the union of the occluders'
  footprints, where a footprint is the occluder's top face projected from the
  camera centre onto the pad plane (what it hides from this viewpoint). The
  union is exact by inclusion-exclusion over the (few) occluders touching the
  pad. A solid obstacle (``solids_w``: the vertices of a convex mesh as
  rendered) hides the convex hull of its vertices so projected: exact for the
  drawn mesh between the camera and the pad's plane; what lies above the
  camera or below the plane hides nothing of it, so those vertices are
  brought to the camera's height or to the plane (exact for the upright
  prisms and boxes; a sphere straddling either height hides a little less
  than this says).
- corners_px: the pad's corners projected with docs/architecture.md's pinhole; a corner
  behind the camera projects to inf.
- bbox_clipped_xyxy: the box of the in-frame part of the pad, in pixels.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from harness import frames
from harness.types import CameraModel, FrameTruth, VehicleState

_NEAR_M = 1e-3  # points closer than this to the camera plane count as out of frame


def polygon_area(poly) -> float:
    """Unsigned shoelace area of a polygon given as a sequence of (x, y); 0 for fewer than 3 points."""
    n = len(poly)
    if n < 3:
        return 0.0
    acc = 0.0
    x0, y0 = poly[-1]
    for x1, y1 in poly:
        acc += x0 * y1 - x1 * y0
        x0, y0 = x1, y1
    return 0.5 * abs(acc)


def clip_halfplane(poly: list, a: float, b: float, c: float) -> list:
    """Keep the part of a polygon (list of (x, y)) where a x + b y + c >= 0.

    Plain Python floats: for the 4..8 vertices here this is several times
    faster than numpy, which matters because truth runs at 20 Hz in every
    episode, rendered or not."""
    n = len(poly)
    if n == 0:
        return poly
    d = [a * x + b * y + c for x, y in poly]
    if min(d) >= 0.0:
        return poly
    if max(d) < 0.0:
        return []
    out = []
    for i in range(n):
        j = i + 1 if i + 1 < n else 0
        di, dj = d[i], d[j]
        if di >= 0.0:
            out.append(poly[i])
        if (di >= 0.0) != (dj >= 0.0):
            t = di / (di - dj)
            xi, yi = poly[i]
            xj, yj = poly[j]
            out.append((xi + t * (xj - xi), yi + t * (yj - yi)))
    return out


def _signed_area2(poly) -> float:
    acc = 0.0
    x0, y0 = poly[-1]
    for x1, y1 in poly:
        acc += x0 * y1 - x1 * y0
        x0, y0 = x1, y1
    return acc


def clip_convex(poly: list, clipper: list) -> list:
    """Intersection of polygon ``poly`` with convex polygon ``clipper`` (lists of (x, y))."""
    if len(poly) < 3 or len(clipper) < 3:
        return []
    sign = 1.0 if _signed_area2(clipper) > 0 else -1.0
    out = poly
    m = len(clipper)
    for i in range(m):
        px, py = clipper[i]
        qx, qy = clipper[i + 1 if i + 1 < m else 0]
        # left of p->q (for a counter-clockwise clipper) is inside
        a, b = -(qy - py) * sign, (qx - px) * sign
        out = clip_halfplane(out, a, b, -(a * px + b * py))
        if len(out) < 3:
            return []
    return out


class _CameraCache:
    """Per-camera constants: the image-edge plane normals in the camera frame."""

    def __init__(self, camera: CameraModel):
        W, H = camera.width_px, camera.height_px
        Kinv = np.linalg.inv(camera.K)
        px = np.array([[-0.5, -0.5, 1.0], [W - 0.5, -0.5, 1.0], [W - 0.5, H - 0.5, 1.0], [-0.5, H - 0.5, 1.0]])
        rays = px @ Kinv.T
        normals = [np.cross(rays[i], rays[(i + 1) % 4]) for i in range(4)]
        normals = [n if n[2] > 0 else -n for n in normals]  # the optical axis is inside
        self.normals_c = np.array(normals + [np.array([0.0, 0.0, 1.0])])  # last: in front of the camera
        self.offsets = np.array([0.0, 0.0, 0.0, 0.0, -_NEAR_M])
        self.lo_px = np.array([-0.5, -0.5])  # the image's pixel borders, for clipping boxes
        self.hi_px = np.array([W - 0.5, H - 0.5])


_CAM_CACHE: dict[int, tuple[CameraModel, _CameraCache]] = {}


def _camera_cache(camera: CameraModel) -> _CameraCache:
    hit = _CAM_CACHE.get(id(camera))
    if hit is not None and hit[0] is camera:
        return hit[1]
    cc = _CameraCache(camera)
    if len(_CAM_CACHE) > 16:
        _CAM_CACHE.clear()
    _CAM_CACHE[id(camera)] = (camera, cc)
    return cc


class _PadCache:
    """Per-pad constants (the pad does not move within an episode): its
    plane, its outline on that plane as (north, east) tuples, and its area."""

    def __init__(self, pad_corners_w: np.ndarray):
        self.plane_z = float(pad_corners_w[0, 2])
        self.pad2 = [tuple(p) for p in pad_corners_w[:, :2].tolist()]
        self.area = polygon_area(self.pad2)
        # the corners all lie on the plane: then a pad wholly in frame is its own clipped polygon
        self.flat = bool(np.all(pad_corners_w[:, 2] == pad_corners_w[0, 2]))


_PAD_CACHE: dict[int, tuple[np.ndarray, bytes, _PadCache]] = {}


def _pad_cache(pad_corners_w: np.ndarray) -> _PadCache:
    """The pad's constants, computed once per corner array and checked
    against its bytes, so an array changed in place is never served stale."""
    hit = _PAD_CACHE.get(id(pad_corners_w))
    if hit is not None and hit[0] is pad_corners_w and hit[1] == pad_corners_w.tobytes():
        return hit[2]
    pc = _PadCache(pad_corners_w)
    if len(_PAD_CACHE) > 16:
        _PAD_CACHE.clear()
    _PAD_CACHE[id(pad_corners_w)] = (pad_corners_w, pad_corners_w.tobytes(), pc)
    return pc


def frustum_halfplanes(camera: CameraModel, R_WC: np.ndarray, t_WC: np.ndarray, plane_z_m: float) -> np.ndarray:
    """(5, 3) half-planes (a, b, c): a*north + b*east + c >= 0 on the plane
    z = plane_z_m for points inside the image and in front of the camera."""
    cc = _camera_cache(camera)
    m = cc.normals_c @ R_WC.T  # each row: the normal in world axes
    c = m[:, 2] * plane_z_m - m @ t_WC + cc.offsets
    return np.column_stack([m[:, 0], m[:, 1], c])


#: How far inside the image (px) and in front of the near plane (m) every
#: corner must be for ``compute_truth`` to skip clipping the pad to the view.
#: Chosen here: some nine orders of magnitude above the rounding of either
#: test, so a pad this far inside is one the exact clipping keeps whole, and
#: negligible beside a pixel, so the shortcut serves nearly every frame.
_INSIDE_MARGIN_PX = 1e-3
_INSIDE_MARGIN_M = 1e-6


def _well_inside(corners_c: np.ndarray, corners_px: np.ndarray, camera: CameraModel) -> bool:
    """Every corner at least the margins inside the image and in front of the
    camera's near plane: then the pad lies wholly inside the viewing pyramid
    (each side of the pyramid is an image edge), which clipping would find
    at several times the cost."""
    m = _INSIDE_MARGIN_PX
    lo, hi_x, hi_y = -0.5 + m, camera.width_px - 0.5 - m, camera.height_px - 0.5 - m
    if not all(z > _NEAR_M + _INSIDE_MARGIN_M for z in corners_c[:, 2].tolist()):
        return False
    return all(lo <= x <= hi_x and lo <= y <= hi_y for x, y in corners_px.tolist())


def footprint_on_plane(points_w: np.ndarray, t_WC: np.ndarray, plane_z_m: float) -> list | None:
    """Project world points (N, 3) from the camera centre onto z = plane_z_m,
    giving a list of (north, east); None if any point is not between camera and plane."""
    tx, ty, tz = float(t_WC[0]), float(t_WC[1]), float(t_WC[2])
    out = []
    for x, y, z in points_w.tolist():
        dz = z - tz
        if dz <= 1e-9:
            return None
        s = (plane_z_m - tz) / dz
        if s < 1.0 - 1e-9:
            return None
        out.append((tx + (x - tx) * s, ty + (y - ty) * s))
    return out


def _bbox_px(corners_px: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    """(bbox, finite): the box (x0, y0, x1, y1) of the finite projected
    corners (NaN if none is), and which corners are finite -- None when all
    are (the usual case, where the box is taken in plain floats)."""
    xy = corners_px.tolist()
    finite = np.isfinite(corners_px).all(axis=1) if not all(map(math.isfinite, itertools.chain(*xy))) else None
    if finite is None:  # every corner finite (the usual case): the box in plain floats, the same min and max
        xs, ys = [x for x, _ in xy], [y for _, y in xy]
        return np.array([min(xs), min(ys), max(xs), max(ys)]), None
    if finite.all():
        return np.concatenate([corners_px.min(axis=0), corners_px.max(axis=0)]), finite
    if finite.any():
        c = corners_px[finite]
        return np.concatenate([c.min(axis=0), c.max(axis=0)]), finite
    return np.full(4, np.nan), finite


def _in_frame_polygon(pc, camera: CameraModel, R_WC: np.ndarray, t_WC: np.ndarray, inside: bool):
    """The part of the pad's top (north/east on its plane) inside the view
    frustum: the cached pad polygon itself (the same object) when nothing is
    clipped, [] when none is in view."""
    if float(t_WC[2]) >= pc.plane_z:  # camera at or below the pad's plane sees none of its top
        return []
    if inside:  # every corner inside the frustum: clipping would return the pad as it is
        return pc.pad2
    poly = pc.pad2
    for a, b, c in frustum_halfplanes(camera, R_WC, t_WC, pc.plane_z).tolist():
        poly = clip_halfplane(poly, a, b, c)
        if len(poly) < 3:
            return []
    return poly


def solid_footprint(points_w: np.ndarray, t_WC: np.ndarray, plane_z: float) -> list | None:
    """What a convex solid (its vertices (N, 3)) hides on the plane z =
    plane_z seen from the camera centre: the convex hull of its vertices
    projected there, in order; None where nothing of it lies between."""
    from scipy.spatial import ConvexHull, QhullError

    tz = float(t_WC[2])
    pts = np.asarray(points_w, float)
    below = pts[:, 2] > tz + 1e-6  # NED: between the camera and the ground
    if not below.any():
        return None
    # what lies above the camera or below the plane hides nothing of the plane: brought to the camera's
    # height and to the plane (exact for a prism, whose sides are vertical)
    pts = pts.copy()
    pts[:, 2] = np.clip(pts[:, 2], tz + 1e-6, plane_z)
    fp = footprint_on_plane(pts, t_WC, plane_z) if tz + 1e-6 < plane_z else None
    if fp is None or len(fp) < 3:
        return None
    try:
        hull = ConvexHull(np.asarray(fp))
    except QhullError:  # flat to the eye: it hides no area
        return None
    return [tuple(fp[i]) for i in hull.vertices]


def _hidden_area(poly, occluders_w: list[np.ndarray], t_WC: np.ndarray, plane_z: float, solids_w=()) -> float:
    """Area of the in-frame pad ``poly`` that the occluders and solids hide,
    seen from the camera centre: their footprints on the pad's plane, by
    inclusion-exclusion (all convex)."""
    feet = []
    for fp in [footprint_on_plane(o, t_WC, plane_z) for o in occluders_w] + \
            [solid_footprint(s, t_WC, plane_z) for s in solids_w]:
        if fp is None:
            continue
        part = clip_convex(poly, fp)
        if len(part) >= 3:
            feet.append(part)
    hidden = 0.0
    for k in range(1, len(feet) + 1):
        for combo in itertools.combinations(feet, k):
            inter = combo[0]
            for other in combo[1:]:
                inter = clip_convex(inter, other)
                if len(inter) < 3:
                    break
            hidden += (-1) ** (k + 1) * polygon_area(inter)
    return hidden


def _clipped_box_px(poly, pc, corners_px: np.ndarray, bbox: np.ndarray, inside: bool, camera: CameraModel,
                    R_WC: np.ndarray, t_WC: np.ndarray) -> np.ndarray:
    """The box of the in-frame pad ``poly`` in the image, clipped to it."""
    if poly is pc.pad2 and pc.flat:  # nothing clipped: the in-frame part is the pad, already projected
        ppx = corners_px
    else:
        pts = np.array([(x, y, pc.plane_z) for x, y in poly])
        ppx = frames.project_world(pts, camera.K, R_WC, t_WC)
    if ppx is corners_px and inside:
        return bbox.copy()  # inside the image: clipping the box to it changes nothing
    cc = _camera_cache(camera)
    lo, hi = cc.lo_px, cc.hi_px
    return np.concatenate([np.clip(ppx.min(axis=0), lo, hi), np.clip(ppx.max(axis=0), lo, hi)])


def compute_truth(
    camera: CameraModel,
    state: VehicleState,
    pad_corners_w: np.ndarray,
    occluders_w: list[np.ndarray],
    solids_w: tuple = (),
) -> FrameTruth:
    """Ground truth of one frame (see the module docstring)."""
    R_WC, t_WC = frames.camera_pose_world(state.pos_ned_m, state.euler_rad, camera.R_BC, camera.t_BC_m)
    corners_c = frames.world_to_camera(pad_corners_w, R_WC, t_WC)
    corners_px = frames.project(corners_c, camera.K)  # = frames.project_world(pad_corners_w, K, R_WC, t_WC)
    bbox, finite = _bbox_px(corners_px)

    pc = _pad_cache(pad_corners_w)
    pad_area = pc.area
    inside = pc.flat and finite is None and _well_inside(corners_c, corners_px, camera)
    poly = _in_frame_polygon(pc, camera, R_WC, t_WC, inside)
    in_area = pad_area if poly is pc.pad2 else polygon_area(poly)
    in_frac = min(1.0, in_area / pad_area) if pad_area > 0 else 0.0
    hidden = 0.0
    if in_area > 0 and (occluders_w or solids_w):
        hidden = _hidden_area(poly, occluders_w, t_WC, pc.plane_z, solids_w)
    vis_frac = max(0.0, min(in_frac, (in_area - hidden) / pad_area)) if pad_area > 0 else 0.0
    clipped = _clipped_box_px(poly, pc, corners_px, bbox, inside, camera, R_WC, t_WC) if in_frac > 0 else None
    truth = FrameTruth(corners_px, bbox, clipped, float(in_frac), float(vis_frac))
    if camera.dist_k[0] or camera.dist_k[1]:  # a distorted camera (harness.camera.distortion)
        from harness.camera.distortion import distorted_truth

        return distorted_truth(truth, camera, pad_corners_w, R_WC, t_WC)
    return truth
