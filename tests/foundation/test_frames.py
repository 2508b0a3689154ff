import math

import numpy as np
import pytest

from harness import frames as F


def test_rotation_hand_cases():
    # yaw 90 deg: body forward points east
    R = F.R_WB_from_euler(0.0, 0.0, math.pi / 2)
    assert np.allclose(R @ [1, 0, 0], [0, 1, 0])
    # pitch up 90 deg: body forward points up (-down)
    R = F.R_WB_from_euler(0.0, math.pi / 2, 0.0)
    assert np.allclose(R @ [1, 0, 0], [0, 0, -1])
    # roll right 90 deg: body right points down
    R = F.R_WB_from_euler(math.pi / 2, 0.0, 0.0)
    assert np.allclose(R @ [0, 1, 0], [0, 0, 1])


def test_euler_round_trip():
    rng = np.random.default_rng(0)
    for _ in range(200):
        e = np.array([rng.uniform(-3, 3), rng.uniform(-1.5, 1.5), rng.uniform(-3, 3)])
        R = F.R_WB_from_euler(*e)
        assert np.allclose(R @ R.T, np.eye(3))
        assert np.allclose(F.R_WB_from_euler(*F.euler_from_R_WB(R)), R)


def test_downward_camera_axes():
    # level, yaw 0: camera z (optical axis) = down, image up (-y) = north
    R_WC, t = F.camera_pose_world(np.array([0, 0, -10.0]), np.zeros(3))
    assert np.allclose(R_WC[:, 2], [0, 0, 1])
    assert np.allclose(-R_WC[:, 1], [1, 0, 0])
    assert np.allclose(R_WC[:, 0], [0, 1, 0])  # image right = east
    assert np.allclose(t, [0, 0, -10])


def test_projection_hand_computed():
    K = F.intrinsics(640, 480, math.radians(60))
    f = 320 / math.tan(math.radians(30))
    assert K[0, 0] == pytest.approx(f) and K[0, 2] == pytest.approx(319.5) and K[1, 2] == pytest.approx(239.5)
    R_WC, t = F.camera_pose_world(np.array([0, 0, -10.0]), np.zeros(3))
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 2, 0]], float)  # centre, 1 m north, 2 m east
    px = F.project_world(pts, K, R_WC, t)
    assert np.allclose(px[0], [319.5, 239.5])
    assert np.allclose(px[1], [319.5, 239.5 - f / 10])  # north is image-up
    assert np.allclose(px[2], [319.5 + 2 * f / 10, 239.5])  # east is image-right
    back = F.backproject_to_ground(px, K, R_WC, t)
    assert np.allclose(back, pts, atol=1e-9)


def test_point_behind_camera_is_inf():
    K = F.intrinsics(640, 480, 1.0)
    px = F.project(np.array([[0.0, 0.0, -1.0]]), K)
    assert np.all(np.isinf(px))


def test_unit_round_trips():
    x = np.array([0.0, 1.0, 123.456, -7.0])
    for a, b in [(F.ft_to_m, F.m_to_ft), (F.lbf_to_n, F.n_to_lbf), (F.lbm_to_kg, F.kg_to_lbm),
                 (F.slug_to_kg, F.kg_to_slug), (F.slugft2_to_kgm2, F.kgm2_to_slugft2), (F.lbfft_to_nm, F.nm_to_lbfft)]:
        assert np.allclose(b(a(x)), x, rtol=1e-14)
    assert F.ft_to_m(1.0) == 0.3048
    assert F.slug_to_kg(1.0) == pytest.approx(14.5939029, rel=1e-8)
    assert F.lbf_to_n(1.0) == pytest.approx(F.lbm_to_kg(1.0) * F.G_MPS2, rel=1e-12)


def test_bad_intrinsics():
    with pytest.raises(ValueError):
        F.intrinsics(0, 480, 1.0)
    with pytest.raises(ValueError):
        F.intrinsics(640, 480, 4.0)
