"""The episode loop's telemetry buffer and stage timers, and the exact fast paths of the truth.

Speed itself is measured by ``harness bench episode``, never asserted here:
these tests check that the faster code gives the same numbers and that the
stage timers account for the loop.
"""

import math
import time

import numpy as np
import pandas as pd
import pytest

from harness import frames
from harness.camera.renderer import default_camera
from harness.camera.truth import compute_truth
from harness.episode.bench import _Timed
from harness.episode.loop import STAGES, run_episode
from harness.episode.spec import EpisodeSpec, StartSpec
from harness.episode.telemetry import SCHEMA, TELEMETRY_COLUMNS, TelemetryRecorder
from harness.perception.baselines import as_seen, clipped_box
from harness.perception.timing import Run, StepResult
from harness.types import Detection, Estimate, FrameTruth, ImageStates, NavState, Setpoint, VehicleState


class _Stopwatch:
    """A class's method wrapped (for one test) to add its own wall time to
    ``total_s``: a stopwatch inside the stage that calls it, read apart from
    the loop's own stage timers."""

    def __init__(self, monkeypatch, cls, name: str):
        orig, clock = getattr(cls, name), time.perf_counter
        self.total_s, self.calls = 0.0, 0

        def timed(*args, **kwargs):
            t0 = clock()
            try:
                return orig(*args, **kwargs)
            finally:
                self.total_s += clock() - t0
                self.calls += 1

        monkeypatch.setattr(cls, name, timed)


def test_stage_times_account_for_the_loop_and_stay_out_of_the_row(monkeypatch):
    """Each stage's timer encloses the calls it names, so it is at least their
    own time measured inside them (a stage left uncounted, or counted as
    another, is below it); the stages are disjoint, so the named ones never sum
    past the loop, and "other" is what is left."""
    from harness.camera.scene import Scene
    from harness.dynamics.flight import Flight
    from harness.guidance.controller import PaperController
    from harness.guidance.kalman import KalmanEstimator
    from harness.perception.baselines import OracleDetector

    inner = {"truth": _Stopwatch(monkeypatch, Scene, "truth"), "detect": _Stopwatch(monkeypatch, OracleDetector, "detect"),
             "estimate": _Stopwatch(monkeypatch, KalmanEstimator, "update"),
             "control": _Stopwatch(monkeypatch, PaperController, "step"),
             "telemetry": _Stopwatch(monkeypatch, TelemetryRecorder, "append"),
             "physics": _Stopwatch(monkeypatch, Flight, "step")}
    out = run_episode(EpisodeSpec(site="L3", detector="oracle", root_seed=1, timeout_s=3.0,
                                  start=StartSpec(alt_m=5.0)))
    st = out.stages
    assert st.steps == len(out.telemetry) > 0
    assert set(st.stage_s) == set(STAGES)
    assert all(v >= 0.0 for v in st.stage_s.values())
    assert st.stage_s["render"] == 0.0  # the oracle needs no image
    # one estimate, control and telemetry call a step; a physics step after each but the last
    assert inner["estimate"].calls == inner["control"].calls == inner["telemetry"].calls == st.steps
    assert inner["physics"].calls == st.steps - 1 and inner["detect"].calls > 0 and inner["truth"].calls >= st.steps
    timed = {**st.stage_s, "physics": st.stage_s["physics"] + st.stage_s["nav"]}  # nav is split off physics
    for stage, watch in inner.items():
        assert timed[stage] >= watch.total_s > 0.0, (stage, timed[stage], watch.total_s)
    named = sum(v for k, v in st.stage_s.items() if k != "other")
    assert named <= st.loop_s, (named, st.loop_s)  # disjoint stages: none counted twice
    assert sum(st.stage_s.values()) == pytest.approx(st.loop_s, rel=1e-6)  # "other" is the rest of the loop
    assert st.setup_s + st.loop_s <= out.row["wall_time_s"]
    assert not any(k.startswith("stage") for k in out.row)


def test_telemetry_columns_and_dtypes():
    t = run_episode(EpisodeSpec(site="L3", detector="oracle", root_seed=2, timeout_s=2.0)).telemetry
    assert tuple(t.columns) == TELEMETRY_COLUMNS
    for col in SCHEMA:  # the schema's dtype is the frame's, column by column
        if col.dtype == "str":
            assert pd.api.types.is_string_dtype(t[col.name]) and all(isinstance(v, str) for v in t[col.name]), col.name
        else:
            assert t[col.name].dtype == np.dtype(col.dtype), col.name
    for c in ("on_ground", "detected", "det_ran", "detection_lost", "est_valid", "est_accepted", "sp_land"):
        assert t[c].dtype == bool, c
    assert t["frames_dropped"].dtype == np.int64
    assert pd.api.types.is_string_dtype(t["camera_fault"]) and set(t["camera_fault"]) == {""}
    assert t["t_s"].dtype == np.float64 and np.all(np.diff(t["t_s"]) > 0)


def _step_inputs(i: int, det_ok: bool):
    state = VehicleState(0.05 * i, np.array([0.1 * i, -0.2, -5.0 + 0.01 * i]), np.array([0.1, 0.0, 0.2]),
                         np.array([0.01, -0.02, 0.3]), np.zeros(3))
    nav = NavState.from_truth(state)
    corners = np.array([[300.0, 200.0], [340.0, 202.0], [338.0, 240.0], [299.0, 238.0]]) + i
    truth = FrameTruth(corners, np.array([299.0, 200.0, 340.0, 240.0]) + i, None, 1.0, 0.9)
    det = Detection(corners + 0.5, np.array([299.5, 200.5, 340.5, 240.5]) + i, np.float32(0.75), 0.05 * i) if det_ok else None
    est = Estimate(ImageStates(320.0, 220.0, 0.01, 40.0, 38.0), np.zeros(5), 0.05, True) if i % 3 else Estimate(None)
    sp = Setpoint(np.array([0.1, -0.1, 0.3]), 0.02, land=bool(i % 2))
    run = Run(0.05 * i, 0.05 * i, 0.05 * i, 0.0, 12.5, None, det)
    res = StepResult(0.05 * i, (run,), run, False, i % 2, True, ("camera_frozen",) if i == 4 else ())
    return state, nav, truth, det, est, sp, res


def test_telemetry_grows_past_its_capacity_and_keeps_every_value():
    log = TelemetryRecorder(capacity_steps=1)  # 16 rows preallocated: 40 steps double it twice
    for i in range(40):
        log.append(*_step_inputs(i, det_ok=i % 4 != 0))
    t = log.frame()
    assert len(t) == 40 and tuple(t.columns) == TELEMETRY_COLUMNS
    assert t["t_s"].tolist() == [0.05 * i for i in range(40)]
    assert t["det_score"].iloc[1] == pytest.approx(0.75) and math.isnan(t["det_score"].iloc[0])
    assert math.isnan(t["det_xc_px"].iloc[0]) and t["det_xc_px"].iloc[1] == pytest.approx(0.25 * (300 + 340 + 338 + 299) + 1 + 0.5)
    assert t["est_valid"].tolist() == [bool(i % 3) for i in range(40)]
    assert t["frames_dropped"].tolist() == [i % 2 for i in range(40)]
    assert t["camera_fault"].iloc[4] == "camera_frozen" and t["camera_fault"].iloc[5] == ""
    assert t["frame_ms"].iloc[7] == 12.5


def test_telemetry_schema_names_carry_their_units():
    """Every column has a unit (or is a flag/text/share) and a meaning; names end in their unit."""
    suffix = {"m": "_m", "m/s": "_mps", "rad": "_rad", "rad/s": "_rps", "s": "_s", "ms": "_ms", "px": "_px"}
    assert len({c.name for c in SCHEMA}) == len(SCHEMA) > 40
    for c in SCHEMA:
        assert c.doc and c.dtype in ("float64", "bool", "int64", "str"), c
        if c.unit in suffix:
            assert c.name.endswith(suffix[c.unit]), c
        else:
            assert c.unit in ("", "1", "frames"), c


def test_telemetry_of_no_step_is_an_empty_frame():
    assert TelemetryRecorder(10).frame().equals(pd.DataFrame())


def test_truth_is_not_served_stale_when_the_pad_moves_in_place():
    cam = default_camera()
    st = VehicleState(0.0, np.array([0.0, 0.0, -6.0]), np.zeros(3), np.array([0.0, 0.0, 0.3]), np.zeros(3))
    pad = np.array([[0.5, -0.5, -0.02], [0.5, 0.5, -0.02], [-0.5, 0.5, -0.02], [-0.5, -0.5, -0.02]])
    a = compute_truth(cam, st, pad, [])
    pad[:, 0] += 20.0  # now far out of view
    b = compute_truth(cam, st, pad, [])
    assert a.in_frame_fraction == 1.0 and b.in_frame_fraction == 0.0


def test_truth_box_of_a_pad_wholly_in_frame_is_its_corners_box():
    cam = default_camera()
    st = VehicleState(0.0, np.array([0.2, 0.1, -6.0]), np.zeros(3), np.array([0.03, -0.02, 0.3]), np.zeros(3))
    pad = np.array([[0.5, -0.5, -0.02], [0.5, 0.5, -0.02], [-0.5, 0.5, -0.02], [-0.5, -0.5, -0.02]])
    t = compute_truth(cam, st, pad, [])
    assert t.in_frame_fraction == 1.0
    assert np.array_equal(t.bbox_clipped_xyxy, np.concatenate([t.corners_px.min(0), t.corners_px.max(0)]))


def test_projection_fast_path_is_the_masked_arithmetic_exactly():
    rng = np.random.default_rng(0)
    K = frames.intrinsics(640, 480, math.radians(60))
    p = rng.normal(size=(50, 3)) + np.array([0.0, 0.0, 3.0])
    assert (p[:, 2] > 1e-9).all()
    fast = frames.project(p, K)
    q = p.copy()
    q[0, 2] = -1.0  # one point behind the camera: the masked path
    slow = frames.project(q, K)
    assert np.isinf(slow[0]).all()
    assert np.array_equal(fast[1:], slow[1:])  # bit for bit
    assert np.array_equal(fast[:, 0], K[0, 0] * p[:, 0] / p[:, 2] + K[0, 2])


def test_clipped_box_and_as_seen_as_before():
    cam = default_camera()
    inside = np.array([[100.0, 100.0], [200.0, 110.0], [190.0, 220.0], [90.0, 210.0]])
    d = as_seen(inside, cam)
    assert np.array_equal(d.corners_px, inside) and d.bbox_xyxy.tolist() == [90.0, 100.0, 200.0, 220.0]
    out = inside + np.array([500.0, 0.0])
    d = as_seen(out, cam)
    assert d.bbox_xyxy.tolist() == [590.0, 100.0, 639.5, 220.0] and d.corners_px[1].tolist() == [639.5, 100.0]
    assert clipped_box(inside + 1000.0, 640, 480) is None
    assert clipped_box(np.array([[np.inf, 0.0], [1.0, 1.0]]), 640, 480) is None
    with pytest.raises(ValueError):
        clipped_box(np.zeros((0, 2)), 640, 480)


def test_timed_wrapper_counts_and_puts_the_function_back():
    import harness.perception.frcnn as frcnn

    orig = frcnn.clahe_gray
    with _Timed("harness.perception.frcnn", "clahe_gray") as t:
        assert frcnn.clahe_gray is not orig
        frcnn.clahe_gray(np.zeros((48, 64, 3), np.uint8))
    assert frcnn.clahe_gray is orig and t.calls == 1 and t.total_s > 0.0
    with _Timed("harness.perception.frcnn", "no_such_function") as t:
        pass
    assert not t.available and t.calls == 0


def test_kalman_predict_and_update_are_filterpys_bit_for_bit():
    from filterpy.kalman import KalmanFilter

    from harness.guidance.kalman import _predict, _update

    rng = np.random.default_rng(3)
    a, b = KalmanFilter(dim_x=10, dim_z=5), KalmanFilter(dim_x=10, dim_z=5)
    F = np.eye(10)
    F[:5, 5:] = 0.05 * np.eye(5)
    H = np.hstack([np.eye(5), np.zeros((5, 5))])
    Q = np.diag(rng.uniform(0.1, 2.0, 10))
    R = np.diag(rng.uniform(0.5, 3.0, 5))
    x0 = rng.normal(size=10) * 50
    for kf in (a, b):
        kf.F, kf.H, kf.Q, kf.R, kf.x, kf.P = F.copy(), H.copy(), Q.copy(), R.copy(), x0.copy(), np.diag(rng.uniform(1, 5, 10))
    b.P = a.P.copy()
    for _ in range(30):
        z = rng.normal(size=5) * 50
        a.predict()
        a.update(z)
        _predict(b)
        _update(b, z)
        assert np.array_equal(a.x, b.x) and np.array_equal(a.P, b.P) and np.array_equal(a.K, b.K)


def test_camera_pose_memo_tells_inputs_apart_and_is_read_only():
    R_a, t_a = frames.camera_pose_world(np.array([1.0, 2.0, -5.0]), np.array([0.1, 0.0, 0.2]))
    R_b, t_b = frames.camera_pose_world(np.array([1.0, 2.0, -5.0]), np.array([0.1, 0.0, 0.2000001]))
    R_c, _ = frames.camera_pose_world([1.0, 2.0, -5.0], (0.1, 0.0, 0.2))
    assert not np.array_equal(R_a, R_b) and np.array_equal(R_a, R_c)
    assert np.array_equal(R_a, frames.R_WB_from_euler(0.1, 0.0, 0.2) @ frames.R_BC_DOWN)
    with pytest.raises(ValueError):
        R_c[0, 0] = 2.0


def test_truth_of_a_pad_at_the_image_edge_is_clipped_exactly():
    """A corner within the shortcut's margin of the border takes the exact clipping."""
    cam = default_camera()
    st = VehicleState(0.0, np.array([0.0, 0.0, -6.0]), np.zeros(3), np.zeros(3), np.zeros(3))
    pad = np.array([[0.5, -0.5, -0.02], [0.5, 0.5, -0.02], [-0.5, 0.5, -0.02], [-0.5, -0.5, -0.02]])
    t0 = compute_truth(cam, st, pad, [])
    # slide the pad east until its right edge sits on the image's right border (x = W - 0.5)
    east_m = (cam.width_px - 0.5 - t0.corners_px[:, 0].max()) * (6.0 - 0.02) / cam.K[0, 0]
    t1 = compute_truth(cam, st, pad + np.array([0.0, east_m, 0.0]), [])
    t2 = compute_truth(cam, st, pad + np.array([0.0, east_m + 0.05, 0.0]), [])
    assert t1.in_frame_fraction == pytest.approx(1.0, abs=1e-9)
    assert t1.bbox_clipped_xyxy[2] <= cam.width_px - 0.5
    assert 0.9 < t2.in_frame_fraction < 0.99 and t2.bbox_clipped_xyxy[2] == cam.width_px - 0.5
