"""Helpers of the camera tests (poses, sites written to a temporary folder)."""

import cv2
import numpy as np

from harness.types import VehicleState


def state_at(north_m=0.0, east_m=0.0, alt_m=5.0, roll=0.0, pitch=0.0, yaw=0.0, t_s=0.0) -> VehicleState:
    """A hovering vehicle: position (north, east, altitude) in m, attitude in rad."""
    return VehicleState(t_s, np.array([north_m, east_m, -alt_m], float), np.zeros(3),
                        np.array([roll, pitch, yaw], float), np.zeros(3))


def write_site(tmp_path, text: str, name: str = "site.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def render_digests(site: str, seed: int, poses: list) -> list:
    """Render poses (north, east, alt, roll, pitch, yaw) of a site in this
    process; returns a SHA-256 per image (used in spawn workers)."""
    import hashlib

    from harness.camera.renderer import get_renderer
    from harness.camera.scene import build_scene
    from harness.camera.site import load_site

    r = get_renderer("osmesa")
    sc = build_scene(load_site(site), rng=np.random.default_rng(seed))
    out = []
    for n, e, a, ro, pi, ya in poses:
        f = r.render(sc, state_at(n, e, a, ro, pi, ya))
        out.append((hashlib.sha256(f.image.tobytes()).hexdigest(), f.truth.visible_fraction))
    return out


def edge_distance(points: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Distance of each point (N, 2) to the boundary of polygon (4, 2)."""
    d = np.full(len(points), np.inf)
    for i in range(len(poly)):
        a, b = poly[i], poly[(i + 1) % len(poly)]
        ab = b - a
        t = np.clip(((points - a) @ ab) / (ab @ ab), 0.0, 1.0)
        d = np.minimum(d, np.linalg.norm(points - (a + t[:, None] * ab), axis=1))
    return d


def rendered_corners(mask: np.ndarray, guess: np.ndarray) -> np.ndarray:
    """Corners of the rendered pad: a line fitted to each side's boundary
    pixels (moved out by half a pixel, as boundary pixel centres lie on
    average half a pixel inside the edge), adjacent lines intersected.
    ``guess`` only assigns boundary pixels to sides."""
    m8 = mask.astype(np.uint8)
    boundary = mask & ~cv2.erode(m8, np.ones((3, 3), np.uint8)).astype(bool)
    pts = np.column_stack(np.nonzero(boundary)[::-1]).astype(float)
    centre = guess.mean(axis=0)
    lines = []
    for i in range(4):
        a, b = guess[i], guess[(i + 1) % 4]
        d = edge_distance(pts, np.array([a, b]))
        others = [edge_distance(pts, np.array([guess[j], guess[(j + 1) % 4]])) for j in range(4) if j != i]
        corner_d = np.min(np.linalg.norm(pts[:, None, :] - guess[None], axis=2), axis=1)
        mine = (d < np.min(others, axis=0)) & (corner_d > 3.0)
        vx, vy, x0, y0 = cv2.fitLine(pts[mine].astype(np.float32), cv2.DIST_L2, 0, 0.01, 0.01).ravel()
        n = np.array([-vy, vx])
        p0 = np.array([x0, y0])
        if n @ (p0 - centre) < 0:
            n = -n
        lines.append((p0 + 0.5 * n, np.array([vx, vy])))
    out = []
    for i in range(4):  # corner i is where side i-1 meets side i
        (p, u), (q, v) = lines[i - 1], lines[i]
        t = np.linalg.solve(np.column_stack([u, -v]), q - p)
        out.append(p + t[0] * u)
    return np.array(out)
