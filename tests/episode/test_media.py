"""The one overlay drawer (harness.episode.media.overlay) used by episode
videos, the report's frame strips and ``harness scenes render``."""

import numpy as np

from harness.episode.media import DETECTION_RGB, ESTIMATE_RGB, TRUTH_BOX_RGB, TRUTH_RGB, overlay
from harness.types import Detection, Estimate, FrameTruth, ImageStates


def _truth(corners, clipped=None):
    c = np.asarray(corners, float)
    box = np.array([c[:, 0].min(), c[:, 1].min(), c[:, 0].max(), c[:, 1].max()])
    return FrameTruth(c, box, box if clipped is None else clipped, 1.0, 0.8)


def _near(img, rgb, x, y, r=3) -> bool:
    """Some pixel within r of (x, y) has about the colour rgb."""
    patch = img[max(0, y - r):y + r + 1, max(0, x - r):x + r + 1].astype(int)
    return bool((np.abs(patch - np.array(rgb)).max(axis=2) <= 40).any())


SQUARE = [[100, 100], [200, 100], [200, 200], [100, 200]]


def test_each_item_is_drawn_in_its_colour_where_it_lies():
    img = np.zeros((480, 640, 3), np.uint8)
    det = Detection(np.array([[300, 50], [400, 50], [400, 150], [300, 150]], float), np.array([300, 50, 400, 150.0]))
    est = Estimate(ImageStates(500.0, 350.0, 0.0, 80.0, 60.0), accepted=True)
    out = overlay(img, _truth(SQUARE), det, est)
    assert out.shape == img.shape and out.dtype == np.uint8 and not img.any()  # a copy: the input is untouched
    assert _near(out, TRUTH_RGB, 150, 100) and _near(out, TRUTH_RGB, 100, 150)
    assert _near(out, DETECTION_RGB, 350, 50) and not _near(out, DETECTION_RGB, 150, 100)
    assert _near(out, ESTIMATE_RGB, 500, 320) and _near(out, ESTIMATE_RGB, 540, 350)  # box edges of 80 x 60
    assert not _near(out, ESTIMATE_RGB, 150, 100)


def test_detection_as_logged_states_draws_the_box_they_describe():
    img = np.zeros((480, 640, 3), np.uint8)
    out = overlay(img, detection=ImageStates(150.0, 150.0, 0.0, 100.0, 100.0))
    assert _near(out, DETECTION_RGB, 150, 100) and _near(out, DETECTION_RGB, 200, 150)
    assert not _near(out, DETECTION_RGB, 150, 150, r=20)  # an outline, not a filled box


def test_invalid_estimate_and_far_or_missing_corners_draw_nothing():
    img = np.zeros((480, 640, 3), np.uint8)
    far = _truth([[1e12, 0], [2e12, 0], [2e12, 1e12], [1e12, 1e12]])
    out = overlay(img, far, None, Estimate(None))
    nan_states = ImageStates(float("nan"), 1.0, 0.0, 1.0, 1.0)
    out2 = overlay(img, None, nan_states, nan_states)
    for o in (out, out2):  # only the white (grey where antialiased) centre marker: no colour at all
        assert o.any() and not (o.max(axis=2) > o.min(axis=2)).any()


def test_width_px_resizes_first_and_draws_at_the_new_size():
    img = np.zeros((480, 640, 3), np.uint8)
    out = overlay(img, _truth(SQUARE), label="t=1.0s", width_px=320)
    assert out.shape == (240, 320, 3)
    assert _near(out, TRUTH_RGB, 75, 50) and _near(out, TRUTH_RGB, 50, 75)  # the square at half its coordinates
    assert not _near(out, TRUTH_RGB, 150, 150)


def test_truth_details_mark_corner_0_and_the_clipped_box():
    img = np.zeros((480, 640, 3), np.uint8)
    clipped = np.array([50.0, 60.0, 300.0, 400.0])
    plain = overlay(img, _truth(SQUARE, clipped))
    detailed = overlay(img, _truth(SQUARE, clipped), truth_details=True, label="above")
    assert not _near(plain, TRUTH_BOX_RGB, 175, 60, r=1) and _near(detailed, TRUTH_BOX_RGB, 175, 60, r=1)
    filled = np.abs(detailed[98:103, 98:103].astype(int) - np.array(TRUTH_RGB)).max(axis=2) <= 40
    assert filled.sum() >= 9  # corner 0 is a filled dot, not only the outline's corner
    assert (detailed[5:25, 6:200] == 255).all(axis=2).any()  # the label's white text
