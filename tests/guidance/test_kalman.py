import numpy as np
import pytest

from harness.guidance.kalman import KalmanEstimator, PassthroughEstimator
from harness.types import Detection


def box(xc, yc, w=80.0, h=60.0):
    return Detection.from_box([xc - w / 2, yc - h / 2, xc + w / 2, yc + h / 2])


def test_first_detection_initialises_then_hand_computed_step(ctx):
    kf = KalmanEstimator()
    kf.reset(ctx)
    assert not kf.update(0.0, None).valid
    e0 = kf.update(0.05, box(300, 200))
    assert e0.valid and e0.states.xc_px == pytest.approx(300)
    F, H, Q, R = kf.kf.F.copy(), kf.kf.H.copy(), kf.kf.Q.copy(), kf.kf.R.copy()
    x, P = kf.kf.x.copy(), kf.kf.P.copy()
    z = np.array([306.0, 203.0, 0.0, 80.0, 60.0])
    e1 = kf.update(0.10, box(306, 203))
    # independent textbook Kalman step
    xp, Pp = F @ x, F @ P @ F.T + Q
    S = H @ Pp @ H.T + R
    Kg = Pp @ H.T @ np.linalg.inv(S)
    xu = xp + Kg @ (z - H @ xp)
    assert np.allclose(kf.kf.x, xu, atol=1e-9)
    assert e1.accepted and e1.states.xc_px == pytest.approx(xu[0])


def test_tracks_through_a_one_second_dropout(ctx):
    kf = KalmanEstimator()
    kf.reset(ctx)
    v = np.array([40.0, -20.0])  # px/s, steady drift of the pad across the image
    errs = []
    for k in range(80):
        t = k * 0.05
        truth = np.array([200.0, 300.0]) + v * t
        det = None if 40 <= k < 60 else box(*truth)  # 1 s without detections
        e = kf.update(t, det)
        if 40 <= k < 60:
            assert e.valid and not e.accepted
            errs.append(np.hypot(e.states.xc_px - truth[0], e.states.yc_px - truth[1]))
    assert max(errs) < 5.0  # coasts on its rate estimate
    assert e.accepted and e.age_s == 0.0


def test_outlier_is_gated(ctx):
    kf = KalmanEstimator()
    kf.reset(ctx)
    for k in range(30):
        kf.update(k * 0.05, box(320, 240))
    for k in range(30, 36):  # a look-alike pad 200 px away for 0.3 s
        e = kf.update(k * 0.05, box(520, 240))
        assert not e.accepted
        assert abs(e.states.xc_px - 320) < 2.0
    e = kf.update(36 * 0.05, box(321, 240))
    assert e.accepted


def test_reacquires_after_long_loss(ctx):
    kf = KalmanEstimator(KalmanEstimator.Options(reacquire_s=1.0))
    kf.reset(ctx)
    for k in range(10):
        kf.update(k * 0.05, box(320, 240))
    for k in range(10, 40):
        kf.update(k * 0.05, None)
    e = kf.update(2.5, box(100, 100))
    assert e.accepted and e.states.xc_px == pytest.approx(100)


def test_passthrough_holds_last(ctx):
    p = PassthroughEstimator()
    p.reset(ctx)
    assert not p.update(0.0, None).valid
    p.update(0.05, box(10, 20))
    e = p.update(0.10, None)
    assert e.valid and not e.accepted and e.age_s == pytest.approx(0.05)
