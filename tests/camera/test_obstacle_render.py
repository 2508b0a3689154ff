"""Solid obstacles as rendered against their truth: the pad's rendered mask,
less what an obstacle hides, agrees with the analytic pad and the obstacle's
projected silhouette to within a pixel of their edges, and the visible
fraction measured on the render with the truth's (OSMesa)."""


import cv2
import numpy as np
import pytest
from camera_helpers import state_at, write_site

from harness.camera.scene import build_scene
from harness.camera.site import load_site
from harness.dynamics.obstacles import ObstaclePlacement


def _inside(poly: np.ndarray, pts: np.ndarray) -> np.ndarray:
    return np.array([cv2.pointPolygonTest(poly.astype(np.float32), (float(x), float(y)), False) >= 0
                     for x, y in pts])


def _edge_distance(pts: np.ndarray, polys: list) -> np.ndarray:
    return np.min([np.abs([cv2.pointPolygonTest(p.astype(np.float32), (float(x), float(y)), True) for x, y in pts])
                   for p in polys], axis=0)


@pytest.mark.parametrize("placement,poses", [
    (ObstaclePlacement(kind="box", on_pad=True), [(0.0, 0.0, 5.0, 0.0), (1.5, -0.8, 4.0, 0.6)]),
    (ObstaclePlacement(kind="pole", distance_m=0.2, bearing_deg=0.0, height_m=3.0), [(2.5, 0.3, 6.0, 0.3)]),
    # a tree beside the pad whose canopy (a ball, drawn as its mesh) hides part of it, seen from above the canopy
    (ObstaclePlacement(kind="tree", distance_m=0.0, bearing_deg=90.0, height_m=4.0), [(0.0, 1.2, 6.0, 0.0)]),
])
def test_an_obstacle_hides_what_its_truth_says(renderer, tmp_path, placement, poses):
    site = load_site(str(write_site(tmp_path, 'ground = "road"\n[pad]\nlength_m = 1.2\nwidth_m = 1.0\n')))
    sc = build_scene(site, rng=np.random.default_rng(0), obstacle=placement)
    for n, e, alt, yaw in poses:
        st = state_at(north_m=n, east_m=e, alt_m=alt, yaw=yaw)
        frame = renderer.render(sc, st)
        truth, mask = sc.truth(renderer.camera, st), renderer.last_mask
        shapes = sc.solid_silhouettes_px(renderer.camera, st)
        assert shapes and truth.visible_fraction < 0.999  # the obstacle hides part of the pad here
        # the pad mask is the pad polygon less the silhouettes, except within a pixel of an edge
        ys, xs = np.nonzero(cv2.dilate(mask.astype(np.uint8), np.ones((9, 9), np.uint8)))
        pts = np.column_stack([xs, ys]).astype(float)
        expected = _inside(truth.corners_px, pts) & ~np.any([_inside(s, pts) for s in shapes], axis=0)
        diff = expected != mask[ys, xs]
        assert diff.sum() < 0.03 * mask.sum()
        if diff.any():
            assert _edge_distance(pts[diff], [truth.corners_px, *shapes]).max() <= 1.0
        assert frame.truth.visible_fraction == pytest.approx(truth.visible_fraction, abs=0.02)


def test_obstacles_come_last_and_leave_the_rest_of_a_scene_as_it_was():
    site = load_site("L3")
    plain = build_scene(site)
    more = build_scene(site, obstacle=ObstaclePlacement(kind="tree", count=3, distance_m=1.5))
    assert [m.name for m in more.meshes[:len(plain.meshes)]] == [m.name for m in plain.meshes]
    for a, b in zip(plain.meshes, more.meshes):
        assert np.array_equal(a.positions_m, b.positions_m) and np.array_equal(a.image(), b.image())
    names = {m.name.split(".")[0] for m in more.meshes[len(plain.meshes):]}
    assert names == {"tree0", "tree1", "tree2"} and plain.key != more.key
