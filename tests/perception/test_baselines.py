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


# The pinhole of perception_helpers.camera(), by hand: 640 x 480 px, 60 deg across, square pixels,
# the principal point at the image centre with pixel centres at integers (docs/architecture.md).
F_PX = 320.0 / math.tan(math.radians(30.0))
CX, CY = 319.5, 239.5


def _seen_by_hand(points_w, pos, roll=0.0, pitch=0.0, yaw=0.0):
    """Pixels of world points (NED, m) in the downward camera of a vehicle at
    ``pos`` with ZYX Euler angles (roll right wing down, pitch nose up), worked
    out one rotation at a time from the textbook conventions, not with
    harness.frames: the offset is turned by -yaw about down, then by -pitch
    about the new right axis, then by -roll about forward, giving
    (forward, right, down) in the body; the camera looks down with image up
    along forward and image right along right, so x = cx + f right / down and
    y = cy - f forward / down."""
    out = []
    for n, e, d in np.asarray(points_w, float) - np.asarray(pos, float):
        f1, r1 = math.cos(yaw) * n + math.sin(yaw) * e, -math.sin(yaw) * n + math.cos(yaw) * e
        f2, d2 = math.cos(pitch) * f1 - math.sin(pitch) * d, math.sin(pitch) * f1 + math.cos(pitch) * d
        r3, d3 = math.cos(roll) * r1 + math.sin(roll) * d2, -math.sin(roll) * r1 + math.cos(roll) * d2
        out.append((CX + F_PX * r3 / d3, CY - F_PX * f2 / d3))
    return np.array(out)


@pytest.mark.parametrize("pos, euler", [
    ((0.0, 0.0, -5.0), (0.0, 0.0, 0.0)),
    ((0.5, 0.2, -6.0), (0.0, 0.0, -0.3)),  # yawed, off the pad
    ((0.0, 0.0, -5.0), (0.15, 0.0, 0.0)),  # rolled right: the pad below moves right in the image
    ((0.0, 0.0, -5.0), (0.0, 0.12, 0.0)),  # nose up: the pad below moves down in the image
    ((0.5, 0.2, -6.0), (0.1, 0.05, -0.3)),
])
def test_gps_with_zero_error_projects_the_pad_exactly(pos, euler):
    det = GpsDetector(GpsDetector.Options(sigma_horizontal_m=0.0))
    det.reset(context())
    f = frame_for(state(pos=pos, euler=euler))
    d = detect(det, f)
    assert np.allclose(d.corners_px, _seen_by_hand(pad_corners(), pos, *euler), atol=1e-9)


def test_hand_projection_sees_what_a_rotation_is():
    """The hand-worked oracle above, checked on points whose pixels need no
    arithmetic: the point below a level vehicle is the principal point; one
    f / 5 m east of it, f px right; rolled by atan(1/2), the point below lies
    f / 2 px right of centre; pitched up by the same, f / 2 px down."""
    below = np.array([[0.0, 0.0, 0.0]])
    assert np.allclose(_seen_by_hand(below, (0.0, 0.0, -5.0)), [[CX, CY]])
    assert np.allclose(_seen_by_hand([[0.0, 5.0, 0.0]], (0.0, 0.0, -5.0)), [[CX + F_PX, CY]])
    assert np.allclose(_seen_by_hand([[5.0, 0.0, 0.0]], (0.0, 0.0, -5.0), yaw=math.pi / 2), [[CX - F_PX, CY]])
    assert np.allclose(_seen_by_hand(below, (0.0, 0.0, -5.0), roll=math.atan(0.5)), [[CX + F_PX / 2, CY]])
    assert np.allclose(_seen_by_hand(below, (0.0, 0.0, -5.0), pitch=math.atan(0.5)), [[CX, CY + F_PX / 2]])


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
    got = detect(det, f, yawed).corners_px
    assert np.allclose(got, _seen_by_hand(yawed, (0.0, 0.0, -5.0)), atol=1e-9)
    # the pad turned a quarter: its 1.8 m length now runs across the image (east), 0.5 m up it
    assert np.ptp(got[:, 0]) == pytest.approx(F_PX * 1.8 / 5.0) and np.ptp(got[:, 1]) == pytest.approx(F_PX * 0.5 / 5.0)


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
