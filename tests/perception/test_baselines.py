import math

import cv2
import numpy as np
import pytest
from perception_helpers import H, W, camera, context, detect, frame_for, pad_corners, state

from harness.config import ConfigError
from harness.perception.baselines import ArucoDetector, GpsDetector, OracleDetector, clipped_box
from harness.perception.metrics import iou_xyxy
from harness.plugins import build


def _run(det, frames):
    return [detect(det, f) for f in frames]


def test_builtin_names_build_with_validated_options():
    assert isinstance(build("detector", "oracle", {"noise_px": 2.0}), OracleDetector)
    assert isinstance(build("detector", "gps", {}), GpsDetector)
    assert isinstance(build("detector", "aruco", {}), ArucoDetector)
    with pytest.raises(ConfigError, match="dropout"):
        build("detector", "oracle", {"dropout": 1.5})
    with pytest.raises(ConfigError, match="noise_pz"):
        build("detector", "oracle", {"noise_pz": 1.0})


def test_oracle_without_noise_is_truth():
    det = OracleDetector(OracleDetector.Options(noise_px=0.0))
    det.reset(context())
    f = frame_for(state(pos=(0.3, -0.2, -5.0), euler=(0.05, -0.03, 0.4)))
    d = detect(det, f)
    assert np.allclose(d.corners_px, f.truth.corners_px)
    assert iou_xyxy(d.bbox_xyxy, f.truth.bbox_clipped_xyxy) == pytest.approx(1.0)
    assert not det.needs_image


def test_oracle_noise_dropout_and_visibility():
    frames = [frame_for(state(t_s=0.05 * k)) for k in range(400)]
    det = OracleDetector(OracleDetector.Options(noise_px=2.0, dropout=0.25))
    det.reset(context(seed=3))
    out = _run(det, frames)
    got = [d for d in out if d is not None]
    assert 0.18 < 1 - len(got) / len(out) < 0.32
    err = np.concatenate([(d.corners_px - frames[0].truth.corners_px).ravel() for d in got])
    assert abs(err.std() - 2.0) < 0.2
    # not visible -> None; barely visible -> None
    far = frame_for(state(pos=(40.0, 0.0, -5.0)))
    assert not far.truth.visible and detect(det, far) is None
    dim = frame_for(state(), visible_fraction=0.01)
    assert detect(det, dim) is None


def test_oracle_is_deterministic_per_seed():
    frames = [frame_for(state(t_s=0.05 * k)) for k in range(20)]

    def run(seed):
        det = OracleDetector(OracleDetector.Options(noise_px=1.0, dropout=0.2))
        det.reset(context(seed=seed))
        return [None if d is None else d.corners_px.tobytes() for d in _run(det, frames)]

    assert run(5) == run(5)
    assert run(5) != run(6)


def test_gps_with_zero_error_projects_the_pad_exactly():
    det = GpsDetector(GpsDetector.Options(sigma_horizontal_m=0.0))
    det.reset(context())
    f = frame_for(state(pos=(0.5, 0.2, -6.0), euler=(0.1, 0.05, -0.3)))
    d = detect(det, f)
    assert np.allclose(d.corners_px, f.truth.corners_px, atol=1e-9)


def test_gps_error_is_gauss_markov_with_documented_sigma():
    sigma, tau, dt = 1.5, 2.0, 0.05
    det = GpsDetector(GpsDetector.Options(sigma_horizontal_m=sigma, tau_s=tau, smoothing_s=0.0))
    det.reset(context(seed=11))
    errs = []
    for k in range(20000):
        detect(det, frame_for(state(t_s=k * dt)))
        errs.append(det.error_ned_m)
    e = np.array(errs)
    assert np.allclose(e[:, 2], 0.0)
    assert abs(e[:, 0].std() - sigma) < 0.3 and abs(e[:, 1].std() - sigma) < 0.3
    # lag-one autocorrelation is exp(-dt / tau)
    r = np.corrcoef(e[:-1, 0], e[1:, 0])[0, 1]
    assert r == pytest.approx(math.exp(-dt / tau), abs=0.01)


def test_gps_offsets_the_box_by_the_error_and_is_seeded():
    f = frame_for(state(pos=(0.0, 0.0, -8.0)))
    det = GpsDetector()
    det.reset(context(seed=2))
    d = detect(det, f)
    e = det.error_ned_m  # first frame: the smoothed error starts at the raw one
    # believed north error moves the pad south in the world seen from the
    # camera, i.e. towards image bottom (image up = body forward = north)
    shift_px = d.corners_px.mean(0) - f.truth.corners_px.mean(0)
    fx = camera().K[0, 0]
    assert shift_px[1] == pytest.approx(e[0] * fx / 8.0, rel=1e-6)
    assert shift_px[0] == pytest.approx(-e[1] * fx / 8.0, rel=1e-6)
    det2 = GpsDetector()
    det2.reset(context(seed=2))
    assert np.array_equal(detect(det2, f).corners_px, d.corners_px)


def test_gps_uses_the_site_pad_corners():
    yawed = pad_corners(1.8, 0.5) @ np.array([[0, 1, 0], [-1, 0, 0], [0, 0, 1]]).T
    det = GpsDetector(GpsDetector.Options(sigma_horizontal_m=0.0))
    det.reset(context())
    f = frame_for(state(), corners_w=yawed)
    assert np.allclose(detect(det, f, yawed).corners_px, f.truth.corners_px)


def _marker_image(side_px=160, x0=200, y0=150, marker_id=7):
    marker = cv2.aruco.generateImageMarker(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50), marker_id, side_px)
    img = np.full((H, W), 90, np.uint8)
    border = side_px // 6  # white quiet zone around the marker
    img[y0 - border:y0 + side_px + border, x0 - border:x0 + side_px + border] = 255
    img[y0:y0 + side_px, x0:x0 + side_px] = marker
    return np.repeat(img[:, :, None], 3, axis=2)


def test_aruco_finds_the_marker_corners():
    img = _marker_image()
    det = ArucoDetector()
    det.reset(context())
    d = detect(det, frame_for(state(), image=img))
    assert d is not None
    expect = np.array([[200, 150], [359, 150], [359, 309], [200, 309]], float)
    assert np.abs(d.corners_px - expect).max() < 1.5
    assert det.needs_image


def test_aruco_rotated_marker_keeps_orientation():
    img = _marker_image()
    M = cv2.getRotationMatrix2D((280.0, 230.0), 30.0, 1.0)
    rot = cv2.warpAffine(img, M, (W, H), borderValue=(90, 90, 90))
    det = ArucoDetector()
    det.reset(context())
    d = detect(det, frame_for(state(), image=rot))
    edge = d.corners_px[1] - d.corners_px[0]
    assert math.degrees(math.atan2(edge[1], edge[0])) == pytest.approx(-30.0, abs=1.0)


def test_aruco_none_without_marker_or_with_other_id():
    det = ArucoDetector(ArucoDetector.Options(marker_id=3))
    det.reset(context())
    assert detect(det, frame_for(state(), image=_marker_image(marker_id=7))) is None
    blank = np.full((H, W, 3), 120, np.uint8)
    assert detect(ArucoDetector(), frame_for(state(), image=blank)) is None


def test_clipped_box():
    assert np.allclose(clipped_box(np.array([[-10, 5], [20, 5], [20, 30], [-10, 30]]), W, H), [-0.5, 5, 20, 30])
    assert clipped_box(np.array([[-50, -50], [-20, -50], [-20, -20], [-50, -20]]), W, H) is None


def test_stretch_quad_scales_along_marker_axes():
    from harness.perception.baselines import stretch_quad

    sq = np.array([[0, 0], [10, 0], [10, 10], [0, 10]], float)
    assert np.allclose(stretch_quad(sq, 1.0, 1.0), sq)
    assert np.allclose(stretch_quad(sq, 2.0, 1.0), [[-5, 0], [15, 0], [15, 10], [-5, 10]])
