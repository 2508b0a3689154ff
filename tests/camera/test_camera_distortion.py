"""Radial lens distortion: the rendered frame and its ground truth distorted alike."""

import cv2
import numpy as np
import pytest
from camera_helpers import state_at

from harness import frames
from harness.camera.distortion import distort_px, undistort_px
from harness.camera.scene import build_scene
from harness.camera.sensor import CameraSpec, Sensor
from harness.camera.site import load_site


def _boundary_px(mask: np.ndarray) -> np.ndarray:
    inner = mask & ~cv2.erode(mask.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    ys, xs = np.nonzero(inner)
    return np.column_stack([xs, ys]).astype(float)


def _to_pixels(points: np.ndarray, centres: np.ndarray) -> np.ndarray:
    """Distance of each point to the nearest of the pixel squares (side 1)
    around ``centres``: 0 inside one."""
    d = np.abs(points[:, None, :] - centres[None, :, :]) - 0.5
    return np.sqrt((np.maximum(d, 0.0) ** 2).sum(-1)).min(1)


@pytest.mark.parametrize("k1, k2", [(-0.2, 0.05), (0.12, 0.0)])
def test_distorted_truth_lies_on_the_rendered_pad_edges(renderer, k1, k2):
    sc = build_scene(load_site("L1"), rng=np.random.default_rng(0))
    st = state_at(north_m=0.6, east_m=-0.8, alt_m=3.5, roll=0.05, pitch=-0.03, yaw=0.5)
    f = renderer.render(sc, st, Sensor(CameraSpec(distortion_k1=k1, distortion_k2=k2, noise=0.0, blur=False)))
    assert f.camera.dist_k == (k1, k2)
    mask = renderer.last_mask
    corners = f.truth.corners_px
    assert np.all((corners >= 0) & (corners < [640, 480]))  # the pad wholly in view, near a corner of the image
    # the distorted outline (dense) runs along the mask's boundary, within 1 px
    R_WC, t_WC = frames.camera_pose_world(st.pos_ned_m, st.euler_rad, f.camera.R_BC, f.camera.t_BC_m)
    c = sc.pad_corners_ned_m
    t = np.linspace(0.0, 1.0, 40, endpoint=False)
    outline_w = np.concatenate([c[i] + t[:, None] * (c[(i + 1) % 4] - c[i]) for i in range(4)])
    outline = distort_px(frames.project_world(outline_w, f.camera.K, R_WC, t_WC), f.camera)
    b = _boundary_px(mask)
    d = _to_pixels(outline, b)
    assert d.max() <= 1.0, d.max()
    # and so do the corners; the pinhole corners would be several pixels off
    dc = _to_pixels(corners, b)
    assert dc.max() <= 1.0, dc
    pinhole = frames.project_world(c, f.camera.K, R_WC, t_WC)
    assert np.abs(pinhole - corners).max() > 3.0
    ys, xs = np.nonzero(mask)
    # the box against the mask's pixel squares (centres +- 0.5), within 1 px
    assert np.abs(f.truth.bbox_clipped_xyxy - [xs.min() - 0.5, ys.min() - 0.5, xs.max() + 0.5, ys.max() + 0.5]).max() <= 1.0
    assert f.truth.visible_fraction == pytest.approx(1.0, abs=0.02)


def test_undistort_inverts_distort():
    import dataclasses

    from harness.camera.renderer import default_camera

    cam = dataclasses.replace(default_camera(), dist_k=(-0.25, 0.08))
    px = np.array([[0.0, 0.0], [639.0, 479.0], [320.0, 10.0], [319.5, 239.5]])
    assert np.abs(distort_px(undistort_px(px, cam), cam) - px).max() < 1e-6
