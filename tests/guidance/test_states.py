import math

import numpy as np
import pytest

from harness.guidance.states import fold_quarter, states_from_corners


def rect(xc, yc, w, h, ang):
    c, s = math.cos(ang), math.sin(ang)
    local = np.array([[-w / 2, -h / 2], [w / 2, -h / 2], [w / 2, h / 2], [-w / 2, h / 2]])
    return local @ np.array([[c, s], [-s, c]]) + [xc, yc]


def test_axis_aligned_box():
    s = states_from_corners(np.array([[100, 50], [300, 50], [300, 150], [100, 150]]))
    assert (s.xc_px, s.yc_px, s.theta_rad, s.w_px, s.h_px) == pytest.approx((200, 100, 0, 200, 100))


@pytest.mark.parametrize("ang_deg", [-40, -10, 0, 5, 30, 44])
def test_rotated_rectangle(ang_deg):
    s = states_from_corners(rect(320, 240, 120, 80, math.radians(ang_deg)))
    assert s.theta_rad == pytest.approx(math.radians(ang_deg))
    assert (s.w_px, s.h_px, s.xc_px, s.yc_px) == pytest.approx((120, 80, 320, 240))


def test_theta_folds_by_quarter_turn():
    a = states_from_corners(rect(0, 0, 50, 50, math.radians(10)))
    b = states_from_corners(rect(0, 0, 50, 50, math.radians(100)))
    assert a.theta_rad == pytest.approx(b.theta_rad)
    assert fold_quarter(math.radians(50)) == pytest.approx(math.radians(-40))
    assert fold_quarter(math.radians(-45)) == pytest.approx(math.radians(-45))


def test_bad_corners():
    with pytest.raises(ValueError):
        states_from_corners(np.zeros((3, 2)))
    with pytest.raises(ValueError):
        states_from_corners(np.full((4, 2), np.nan))
