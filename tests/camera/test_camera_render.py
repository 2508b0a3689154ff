"""Rendered frames against the analytic truth (OSMesa, one renderer per process)."""

import math

import cv2
import numpy as np
import pytest
from camera_helpers import edge_distance, rendered_corners, state_at, write_site

from harness.camera.scene import build_scene
from harness.camera.site import load_site


def test_projected_corners_agree_with_rendered_pad(renderer, tmp_path):
    # high-contrast pad: a white 1.2 x 0.8 pad on asphalt, mask from the segmentation code
    p = write_site(tmp_path, 'ground = "road"\n[pad]\nlength_m = 1.2\nwidth_m = 0.8\nyaw_deg = 25\n')
    sc = build_scene(load_site(str(p)), rng=np.random.default_rng(0))
    rng = np.random.default_rng(42)
    for _ in range(12):
        st = state_at(north_m=rng.uniform(-1.5, 1.5), east_m=rng.uniform(-1.5, 1.5), alt_m=rng.uniform(2.5, 12.0),
                      roll=rng.uniform(-0.2, 0.2), pitch=rng.uniform(-0.2, 0.2), yaw=rng.uniform(-math.pi, math.pi))
        frame = renderer.render(sc, st)
        tr, mask = frame.truth, renderer.last_mask
        assert tr.in_frame_fraction == 1.0
        # every pixel where the mask and the analytic polygon disagree lies within 1 px of its edges
        poly = tr.corners_px
        ys, xs = np.mgrid[0:480, 0:640]
        pts = np.column_stack([xs.ravel(), ys.ravel()]).astype(float)
        e1, e2 = poly[1] - poly[0], poly[2] - poly[1]
        ccw = e1[0] * e2[1] - e1[1] * e2[0] >= 0
        inside = np.ones(len(pts), bool)
        for i in range(4):
            a, b = poly[i], poly[(i + 1) % 4]
            cross = (b[0] - a[0]) * (pts[:, 1] - a[1]) - (b[1] - a[1]) * (pts[:, 0] - a[0])
            inside &= (cross >= 0) if ccw else (cross <= 0)
        diff = inside != mask.ravel()
        assert diff.sum() < 0.02 * mask.sum()
        if diff.any():
            assert edge_distance(pts[diff], poly).max() <= 1.0
        # and the rendered pad's own corners (its fitted edges intersected) lie within 1 px
        assert np.abs(rendered_corners(mask, poly) - poly).max() <= 1.0
        assert frame.truth.visible_fraction == pytest.approx(sc.truth(renderer.camera, st).visible_fraction, abs=0.02)


def test_fixed_exposure_brightness_increases_strictly_with_illumination(renderer):
    # one exposure, settled at level 10 and kept: then more light is a brighter frame
    from harness.camera.sensor import CameraSpec, Sensor

    site = load_site("L3")
    sensor = Sensor(CameraSpec(exposure="fixed"))
    st = state_at(alt_m=5.0)
    renderer.render(build_scene(site, illumination=10, rng=np.random.default_rng(0)), st, sensor)
    means = []
    for level in range(1, 11):
        sc = build_scene(site, illumination=level, rng=np.random.default_rng(0))
        means.append(renderer.render(sc, st, sensor).image.mean())
    assert all(b > a for a, b in zip(means, means[1:])), means


@pytest.mark.parametrize("site", ["L1", "L5"])
def test_dark_and_bright_frames_stay_usable(renderer, site):
    # auto-exposure brings both ends of the scale to a usable grey; the pad
    # stands out from its ground in both, through the sensor's noise
    from harness.camera.sensor import CameraSpec, Sensor

    st = state_at(alt_m=4.0)
    for level in (1, 10):
        sc = build_scene(load_site(site), illumination=level, rng=np.random.default_rng(0))
        frame = renderer.render(sc, st, Sensor(CameraSpec(), np.random.default_rng(level)))
        gray = cv2.cvtColor(frame.image, cv2.COLOR_RGB2GRAY)
        mask = renderer.last_mask
        ring = cv2.dilate(mask.astype(np.uint8), np.ones((25, 25), np.uint8)).astype(bool) & ~mask
        assert 50 < gray.mean() < 190, (level, gray.mean())
        assert (gray == 255).mean() < 0.01  # not washed out
        eq = cv2.createCLAHE(clipLimit=2.0, tileGridSize=(8, 8)).apply(gray)
        assert np.percentile(eq[mask], 95) - np.median(eq[ring]) > 20, level  # its marking or its face


def test_visible_fraction_hand_built_occlusion_rendered(renderer, tmp_path):
    p = write_site(tmp_path, '[pad]\nlength_m = 1.0\nwidth_m = 1.0\n'
                   '[[occluders]]\nkind = "plank"\nx_m = 0.25\nlength_m = 0.5\nwidth_m = 1.0\n')
    sc = build_scene(load_site(str(p)), rng=np.random.default_rng(0))
    for st in (state_at(alt_m=4.0), state_at(north_m=0.7, east_m=-0.4, alt_m=3.0, yaw=0.6)):
        frame = renderer.render(sc, st)
        assert frame.truth.visible_fraction == pytest.approx(0.5, abs=0.02)
        assert sc.truth(renderer.camera, st).visible_fraction == pytest.approx(0.5, abs=0.02)


def test_in_frame_fraction_half_out_of_view_rendered(renderer):
    sc = build_scene(load_site("L3"), rng=np.random.default_rng(0))
    h = 6.0
    st = state_at(east_m=-h * math.tan(math.radians(30.0)), alt_m=h + 0.02)
    frame = renderer.render(sc, st)
    assert frame.truth.in_frame_fraction == pytest.approx(0.5, abs=1e-6)
    assert frame.truth.visible_fraction == pytest.approx(0.5, abs=0.02)
    # the pad's mask touches the right image border
    assert renderer.last_mask[:, -1].any() and not renderer.last_mask[:, :300].any()


def test_switching_scenes_does_not_change_frames(renderer):
    a = build_scene(load_site("L2"), rng=np.random.default_rng(1))
    b = build_scene(load_site("helipad"), rng=np.random.default_rng(1))
    st = state_at(north_m=0.3, alt_m=4.0, yaw=0.3)
    first = renderer.render(a, st).image
    built = renderer.scenes_built
    assert np.array_equal(renderer.render(a, st).image, first)
    assert renderer.scenes_built == built  # same scene: no rebuild
    renderer.render(b, st)
    assert np.array_equal(renderer.render(a, st).image, first)
    assert renderer.scenes_built == built + 2


def test_distractor_site_shows_both_pads_from_10m(renderer):
    sc = build_scene(load_site("distractor"), rng=np.random.default_rng(0))
    st = state_at(alt_m=10.0)
    frame = renderer.render(sc, st)
    assert frame.truth.in_frame_fraction == 1.0
    from harness import frames
    R_WC, t_WC = frames.camera_pose_world(st.pos_ned_m, st.euler_rad)
    (look,) = sc.distractor_pads_ned_m
    px = frames.project_world(look, renderer.camera.K, R_WC, t_WC)
    assert (px >= 0).all() and (px[:, 0] < 640).all() and (px[:, 1] < 480).all()
    centre = np.round(px.mean(axis=0)).astype(int)
    # the look-alike is as bright as the target, and not part of the target's mask
    gray = frame.image.mean(axis=2)
    tgt = frame.truth.corners_px.mean(axis=0).round().astype(int)
    assert abs(gray[centre[1], centre[0]] - gray[tgt[1], tgt[0]]) < 20
    assert not renderer.last_mask[centre[1], centre[0]]
    assert np.linalg.norm(look.mean(axis=0)[:2]) > 3.0


def test_aruco_pad_is_detected_with_id_0(renderer):
    sc = build_scene(load_site("aruco"), rng=np.random.default_rng(0))
    frame = renderer.render(sc, state_at(north_m=0.3, alt_m=4.0, yaw=0.4))
    gray = cv2.cvtColor(frame.image, cv2.COLOR_RGB2GRAY)
    det = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50))
    corners, ids, _ = det.detectMarkers(gray)
    assert ids is not None and list(ids.ravel()) == [0]
