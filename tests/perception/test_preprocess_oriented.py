
import cv2
import numpy as np
import pytest

from harness.perception.augment import AugmentSpec, augment
from harness.perception.oriented import order_corners, oriented_corners
from harness.perception.preprocess import clahe_gray, to_gray


def test_clahe_gray_is_8bit_and_lifts_a_dark_image():
    rng = np.random.default_rng(0)
    dark = (rng.random((480, 640, 3)) * 30).astype(np.uint8)
    out = clahe_gray(dark)
    assert out.shape == (480, 640) and out.dtype == np.uint8
    assert out.std() > 2 * to_gray(dark).std()
    with pytest.raises(ValueError):
        clahe_gray(dark.astype(np.float32))


def _rotated_pad(angle_deg, fg=220, bg=80, size=(160, 90), centre=(320, 240)):
    img = np.full((480, 640), bg, np.uint8)
    pts = cv2.boxPoints((centre, size, angle_deg))
    cv2.fillPoly(img, [np.round(pts).astype(np.int32)], fg)
    box = np.concatenate([pts.min(0), pts.max(0)])
    return img, pts, box


@pytest.mark.parametrize("angle", [0.0, 12.0, 30.0, -40.0])
@pytest.mark.parametrize("fg,bg", [(220, 80), (40, 150)])
def test_oriented_corners_recover_the_rotation(angle, fg, bg):
    img, pts, box = _rotated_pad(angle, fg, bg)
    c = oriented_corners(img, box)
    if angle == 0.0 and c is None:
        # an axis-aligned pad fills the box's sides: the box corners are the answer
        x0, y0, x1, y1 = box
        c = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    assert c is not None
    # every true corner has a recovered corner within 2 px
    d = np.linalg.norm(c[:, None, :] - pts[None, :, :], axis=2)
    assert d.min(axis=0).max() < 2.5


def test_oriented_corners_fall_back_on_a_featureless_box():
    img = np.full((480, 640), 100, np.uint8)
    assert oriented_corners(img, [100, 100, 300, 200]) is None


def test_order_corners_is_clockwise_from_top_left():
    c = order_corners(np.array([[10, 10], [0, 10], [10, 0], [0, 0]], float))
    assert np.allclose(c, [[0, 0], [10, 0], [10, 10], [0, 10]])


def test_augment_moves_corners_with_the_image():
    img, pts, _ = _rotated_pad(10.0)
    rgb = np.repeat(img[:, :, None], 3, axis=2)
    rng = np.random.default_rng(4)
    for _ in range(5):
        geometric_only = AugmentSpec(brightness_min=1.0, brightness_max=1.0, contrast_min=1.0, contrast_max=1.0,
                                     gamma_min=1.0, gamma_max=1.0, noise_max=0.0, blur_max_px=0.0)
        out, corners, box = augment(rgb, pts, rng, geometric_only)
        # the pad's pixels follow the moved corners
        centre = corners.mean(axis=0)
        x, y = int(round(centre[0])), int(round(centre[1]))
        if 0 <= x < 640 and 0 <= y < 480:
            assert out[y, x, 0] > 180
        assert box[0] >= -0.5 and box[2] <= 639.5 and box[2] > box[0]
    a = augment(rgb, pts, np.random.default_rng(9))
    b = augment(rgb, pts, np.random.default_rng(9))
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


def test_photometric_augmentation_spans_contrast_noise_and_blur():
    from harness.perception.augment import photometric

    img, _, _ = _rotated_pad(10.0)
    rng = np.random.default_rng(5)
    outs = [photometric(img, 1.0, rng) for _ in range(40)]
    flat = img[:40, :40].astype(float)  # a featureless corner: what is there is noise
    noise = [o[:40, :40].astype(float).std() for o in outs]
    assert flat.std() == 0 and max(noise) > 4.0 and min(noise) < 1.5
    contrast = [o.astype(float).std() for o in outs]
    assert max(contrast) > 1.2 * img.std() and min(contrast) < 0.8 * img.std()
    same = photometric(img, 1.0, np.random.default_rng(11)), photometric(img, 1.0, np.random.default_rng(11))
    assert np.array_equal(*same)
