"""PadTracker: the pad's offset from the vehicle in NED and the navigation's
velocity error, learnt from vision while the pad is in view and dead-reckoned
through a blind stretch."""

import numpy as np
import pytest

from harness.guidance.pad_track import PadTracker

DT = 0.05


def _fly(tracker, bias, steps, rng, seen=True, pos=None, v_true=np.array([0.2, -0.1])):
    """A vehicle at a constant true velocity over a pad at the origin; the
    navigation reports the velocity plus ``bias``; vision measures the offset
    with 3 cm of noise while ``seen``. Returns the true position."""
    pos = np.array([-1.0, 0.5]) if pos is None else pos
    for _ in range(steps):
        pos = pos + v_true * DT
        tracker.predict(v_true + bias)
        if seen:
            tracker.update(-pos + rng.normal(0.0, 0.03, 2), 0.03)
    return pos


def test_learns_the_velocity_error_and_holds_the_pad_through_3_s_blind():
    rng = np.random.default_rng(3)
    bias = np.array([0.12, -0.08])
    t = PadTracker(dt_s=DT)
    pos = _fly(t, bias, 200, rng)  # 10 s in view
    assert t.vel_error_mps == pytest.approx(bias, abs=0.02)
    pos = _fly(t, bias, 60, rng, seen=False, pos=pos)  # 3 s blind
    # dead reckoning on the navigation's velocity alone would be 0.43 m off by now
    assert np.hypot(*(t.offset_m - (-pos))) < 0.08


def test_an_outlier_is_gated_and_a_moved_pad_is_taken_after_a_run_of_them():
    rng = np.random.default_rng(4)
    t = PadTracker(dt_s=DT)
    pos = _fly(t, np.zeros(2), 100, rng, v_true=np.zeros(2))
    before = t.offset_m
    t.predict(np.zeros(2))
    assert not t.update(before + np.array([3.0, 0.0]), 0.03)  # a false detection 3 m away
    assert t.offset_m == pytest.approx(before, abs=0.01)
    b = t.vel_error_mps
    for _ in range(t.opt.reinit_after - 2):  # the outlier above was the first of the run
        t.predict(np.zeros(2))
        assert not t.update(-pos + np.array([3.0, 0.0]), 0.03)
    t.predict(np.zeros(2))
    assert t.update(-pos + np.array([3.0, 0.0]), 0.03)  # the last of the run
    assert t.offset_m == pytest.approx(-pos + np.array([3.0, 0.0]), abs=1e-9)  # re-initialised there
    assert t.vel_error_mps == pytest.approx(b)  # the velocity error is kept


def test_nothing_before_the_first_measurement():
    t = PadTracker(dt_s=DT)
    t.predict(np.array([1.0, 0.0]))
    assert not t.ready
    t.update(np.array([0.5, -0.2]), 0.1)
    assert t.ready and t.offset_m == pytest.approx([0.5, -0.2]) and t.vel_error_mps == pytest.approx([0.0, 0.0])


def test_one_component_moves_only_along_its_direction():
    t = PadTracker(dt_s=DT)
    assert not t.update_along(1.0, np.array([1.0, 0.0]), 0.05)  # nothing to update yet
    t.update(np.array([0.0, 0.0]), 0.5)
    for _ in range(20):
        t.predict(np.zeros(2))
        assert t.update_along(0.4, np.array([0.0, 1.0]), 0.02)  # east only: the box is cut north-south
    assert t.offset_m[1] == pytest.approx(0.4, abs=0.02) and abs(t.offset_m[0]) < 0.01
    t.predict(np.zeros(2))
    assert not t.update_along(5.0, np.array([0.0, 1.0]), 0.02)  # gated


def test_a_frozen_velocity_error_is_kept_while_the_offset_still_follows_measurements():
    """After freeze_vel_error, measurements that drift across the pad (a detector's boxes on part of a pad
    that fills the view) move r only: the learned b stays; unfrozen, the same drift moves b."""
    rng = np.random.default_rng(5)
    bias = np.array([0.12, -0.08])
    runs = []
    for freeze in (False, True):
        t = PadTracker(dt_s=DT)
        pos = _fly(t, bias, 200, np.random.default_rng(3))
        b0 = t.vel_error_mps
        if freeze:
            t.freeze_vel_error()
        for k in range(40):  # 2 s of measurements drifting 0.3 m/s north of the truth
            pos = pos + np.array([0.2, -0.1]) * DT
            t.predict(np.array([0.2, -0.1]) + bias)
            t.update(-pos + np.array([0.3 * k * DT, 0.0]) + rng.normal(0.0, 0.03, 2), 0.03)
            t.update_along(float(-pos[1]), np.array([0.0, 1.0]), 0.03)
        runs.append((b0, t.vel_error_mps, t.offset_m, -pos))
    (b0, b_free, *_), (b0f, b_frozen, r_frozen, truth) = runs
    assert np.abs(b_free - b0).max() > 0.1  # unfrozen, the drift is learned as velocity error
    assert b_frozen == pytest.approx(b0f, abs=1e-12)  # frozen, b does not move at all
    assert r_frozen[0] - truth[0] == pytest.approx(0.3 * 39 * DT, abs=0.2)  # r follows what it is shown
