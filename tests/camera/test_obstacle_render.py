"""Solid obstacles as rendered against their truth: the pad's rendered mask,
less what an obstacle hides, agrees with the analytic pad and the obstacle's
projected silhouette to within a pixel of their edges, and the visible
fraction measured on the render with the truth's; where a site turns
shadows on, an obstacle's shadow falls where the sun puts it (OSMesa)."""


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


def test_an_obstacle_casts_its_shadow_away_from_the_sun(renderer, tmp_path):
    """With a site's shadows on, a 3 m pole under a sun 45 degrees up in the east darkens the ground along
    the segment from its foot 3 m to the west (and nowhere far from it); without shadows nothing darkens."""
    from harness import frames

    pole = ObstaclePlacement(kind="pole", distance_m=1.5, bearing_deg=0.0, height_m=3.0)
    text = ('ground = "road"\nsun_elevation_deg = 45.0\nsun_azimuth_deg = 90.0\nshadows = {}\n'
            '[pad]\nlength_m = 1.2\nwidth_m = 1.0\n')
    grey = {}
    for shadows in ("true", "false"):
        site = load_site(str(write_site(tmp_path, text.format(shadows), f"{shadows}.toml")))
        sc = build_scene(site, rng=np.random.default_rng(0), obstacle=pole)
        (foot,) = [s.centre_ne for o in sc.obstacles for s in o.solids]
        st = state_at(north_m=float(foot[0]), east_m=float(foot[1]) - 1.5, alt_m=9.0, yaw=0.0)
        for with_pole in (True, False):
            scene = sc if with_pole else build_scene(site, rng=np.random.default_rng(0))
            img = renderer.render(scene, st).image
            grey[shadows, with_pole] = cv2.cvtColor(img, cv2.COLOR_RGB2GRAY).astype(float)
    cam = renderer.camera
    R_WC, t_WC = frames.camera_pose_world(st.pos_ned_m, st.euler_rad, cam.R_BC, cam.t_BC_m)
    # the ground's points along the shadow (0.3-2.8 m west of the foot) and off it (3 m north and south, and past
    # its tip)
    along = [frames.project_world(np.array([[foot[0], foot[1] - d, 0.0]]), cam.K, R_WC, t_WC)[0]
             for d in np.linspace(0.3, 2.8, 11)]
    away = [frames.project_world(np.array([[foot[0] + dn, foot[1] - d, 0.0]]), cam.K, R_WC, t_WC)[0]
            for dn in (-3.0, 3.0) for d in (0.5, 1.5, 2.5)]
    away += [frames.project_world(np.array([[foot[0], foot[1] - d, 0.0]]), cam.K, R_WC, t_WC)[0]
             for d in (3.4, 3.8)]  # past the shadow's tip, 3 m out

    def darkening(shadows: str, pts) -> np.ndarray:
        diff = grey[shadows, False] - grey[shadows, True]  # positive where the pole made it darker
        return np.array([diff[int(round(v)) - 1:int(round(v)) + 2, int(round(u)) - 1:int(round(u)) + 2].mean()
                         for u, v in pts])

    assert (darkening("true", along) > 15).all(), darkening("true", along)
    assert (np.abs(darkening("true", away)) < 3).all() and (np.abs(darkening("false", along)) < 3).all()
