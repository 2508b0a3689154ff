import numpy as np
import pytest

from harness.guidance.kalman import KalmanEstimator, PassthroughEstimator
from harness.types import Detection, NavState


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


def test_on_a_moving_carrier_a_run_of_gated_detections_reinitialises(ctx):
    """A filter that tracks a pad at (320, 240) sees it at (420, 300) from then on: on the ground it gates them
    until reacquire_s; on a carrier (its site's carrier_kind prior) it re-initialises on the sixth in a row."""
    import dataclasses

    from harness.plugins import Priors

    ship = dataclasses.replace(ctx, priors=Priors("ship", {"pad_size_m": (1.2, 1.2), "carrier_kind": "ship"}))
    for c, reinit_at in ((ctx, None), (ship, 5)):
        kf = KalmanEstimator()
        kf.reset(c)
        for k in range(20):
            kf.update(k * 0.05, box(320, 240))
        accepted = [kf.update((20 + k) * 0.05, box(420, 300)).accepted for k in range(10)]
        assert accepted.index(True) == reinit_at if reinit_at is not None else not any(accepted), accepted
        if reinit_at is not None:
            assert kf.update(30 * 0.05, box(420, 300)).states.xc_px == pytest.approx(420, abs=2.0)


def test_passthrough_holds_last(ctx):
    p = PassthroughEstimator()
    p.reset(ctx)
    assert not p.update(0.0, None).valid
    p.update(0.05, box(10, 20))
    e = p.update(0.10, None)
    assert e.valid and not e.accepted and e.age_s == pytest.approx(0.05)


def _pad_views(ctx, pitch_deg):
    """Detections of a 0.5 m pad on the ground 10 m below a vehicle hovering
    still while it pitches through ``pitch_deg`` (one entry per step)."""
    from harness import frames
    from harness.types import VehicleState

    pad = np.array([[0.25, 0.25, 0.0], [0.25, -0.25, 0.0], [-0.25, -0.25, 0.0], [-0.25, 0.25, 0.0]]) + [1.0, 0.5, 0]
    cam, out = ctx.camera, []
    for k, p in enumerate(pitch_deg):
        st = VehicleState(k * 0.05, np.array([0.0, 0.0, -10.0]), np.zeros(3), np.radians([0.0, p, 20.0]), np.zeros(3))
        R_WC, t_WC = frames.camera_pose_world(st.pos_ned_m, st.euler_rad, cam.R_BC, cam.t_BC_m)
        c = frames.project_world(pad, cam.K, R_WC, t_WC)
        out.append((st, Detection(c, np.r_[c.min(axis=0), c.max(axis=0)], 1.0)))
    return out


def test_the_vehicles_own_rotation_is_predicted_not_gated(ctx):
    # hover, then pitch 12 deg in 0.3 s (the pad, 28 px wide, jumps about
    # 110 px in the image), hold, then level again
    pitch = [0.0] * 10 + [2.0 * k for k in range(1, 7)] + [12.0] * 10 + [12.0 - 3.0 * k for k in range(1, 5)] + [0.0] * 5
    views = _pad_views(ctx, pitch)
    with_state, without = KalmanEstimator(), KalmanEstimator()
    with_state.reset(ctx)
    without.reset(ctx)
    acc_with, acc_without, err = [], [], []
    for st, det in views:
        a = with_state.update(st.t_s, det, NavState.from_truth(st))
        b = without.update(st.t_s, det)
        acc_with.append(a.accepted)
        acc_without.append(b.accepted)
        z = det.corners_px.mean(axis=0)
        err.append(np.hypot(a.states.xc_px - z[0], a.states.yc_px - z[1]))
    assert all(acc_with) and max(err) < 3.0
    assert not all(acc_without)  # what the plain constant-velocity model does with the same views
