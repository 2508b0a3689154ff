"""harness.perception.timing: latency, frame policies and camera faults, with
stand-in frames and a fake detector (no rendering)."""

import statistics
import time
from dataclasses import dataclass

import numpy as np
import pytest

from harness.config import ConfigError, from_dict
from harness.faults import FaultSpec
from harness.perception.timing import (
    DEVICE_LATENCY_MS,
    PAPER_I3_4010U_FRAME_MS,
    DetectionPipeline,
    LatencySpec,
    frame_policy,
)
from harness.types import Detection

DT = 0.05


@dataclass(frozen=True, slots=True)
class F:
    """A stand-in frame: its time stamp and the step whose pose its image shows."""
    t_s: float
    k: int


class NoRng:
    """A generator that fails the test if anything draws from it."""

    def __getattr__(self, name):
        raise AssertionError(f"drew from the sensor stream ({name})")


def fly(pipe, n, alt=lambda k: 10.0, sleep_s=0.0, accumulate=False):
    """Run n steps; returns (results, captured step indices, detect() inputs as (k, t_s))."""
    captures, detected, results = [], [], []
    t = 0.0
    for k in range(n):
        tk = t if accumulate else k * DT

        def capture(k=k, tk=tk):
            captures.append(k)
            return F(tk, k)

        def detect(frame):
            detected.append((frame.k, frame.t_s))
            if sleep_s:
                time.sleep(sleep_s)
            return Detection.from_box((frame.k, 0, frame.k + 1, 1))

        results.append(pipe.step(tk, alt(k), capture, detect))
        t += DT
    return results, captures, detected


def released(results):
    """{step: step index of the frame whose detection is released there}."""
    return {k: int(r.detection.bbox_xyxy[0]) for k, r in enumerate(results) if r.detection is not None}


def pipe(latency_ms=0.0, policy="drop", faults=(), rng=None, jitter_ms=0.0):
    spec = LatencySpec(latency_ms=latency_ms, jitter_ms=jitter_ms)
    return DetectionPipeline(spec, rng if rng is not None else NoRng(), DT, policy, faults)


# -- latency 0: the loop as it is today --------------------------------------

@pytest.mark.parametrize("policy", ["drop", "latest"])
def test_zero_latency_releases_every_frame_at_capture_and_draws_nothing(policy):
    p = pipe(0.0, policy)
    res, captures, detected = fly(p, 40)
    assert captures == list(range(40))
    assert [k for k, _ in detected] == list(range(40))
    assert released(res) == {k: k for k in range(40)}
    for k, r in enumerate(res):
        assert r.ran and r.captured and r.age_s == 0.0 and r.capture_t_s == k * DT and r.dropped == 0
        assert len(r.runs) == 1 and r.runs[0].latency_ms == 0.0 and r.wall_ms >= 0.0
    assert (p.n_runs, p.n_released, p.n_dropped, p.n_lost) == (40, 40, 0, 0)


def test_fixed_latency_draws_nothing_from_a_real_generator():
    g = np.random.default_rng(3)
    before = g.bit_generator.state
    fly(DetectionPipeline(LatencySpec(latency_ms=70.0), g, DT, "latest"), 30)
    fly(DetectionPipeline(LatencySpec(), g, DT, "drop"), 30)
    assert g.bit_generator.state == before


# -- latency below, at and above the frame period ----------------------------

@pytest.mark.parametrize("policy", ["drop", "latest"])
@pytest.mark.parametrize("latency_ms", [30.0, 50.0])
def test_latency_up_to_one_period_processes_every_frame_one_step_late(policy, latency_ms):
    res, captures, _ = fly(pipe(latency_ms, policy), 30)
    assert captures == list(range(30))
    assert released(res) == {k: k - 1 for k in range(1, 30)}
    assert all(r.age_s == pytest.approx(DT) for r in res[1:])
    assert sum(r.dropped for r in res) == 0


@pytest.mark.parametrize("accumulate", [False, True])
def test_70ms_drop_processes_every_other_frame(accumulate):
    p = pipe(70.0, "drop")
    res, captures, detected = fly(p, 21, accumulate=accumulate)
    evens = list(range(0, 21, 2))
    assert captures == evens  # dropped frames are never rendered
    assert [k for k, _ in detected] == evens
    assert [k for k, r in enumerate(res) if r.ran] == evens
    assert released(res) == {k: k - 2 for k in range(2, 21, 2)}  # released at the next even step
    for k, r in enumerate(res):
        assert r.dropped == k % 2  # odd frames arrive while the detector is busy
        if r.released is not None:
            assert r.age_s == pytest.approx(0.1)
            assert r.released.start_t_s == pytest.approx(r.capture_t_s)
            assert r.released.release_t_s == pytest.approx(r.capture_t_s + 0.07)
    assert (p.n_runs, p.n_released, p.n_dropped) == (11, 10, 10)


def test_100ms_latest_equals_drop_since_a_new_frame_arrives_as_it_frees():
    a, ca, _ = fly(pipe(100.0, "drop"), 21)
    b, cb, _ = fly(pipe(100.0, "latest"), 21)
    assert released(a) == released(b) == {k: k - 2 for k in range(2, 21, 2)}
    assert ca == cb == list(range(0, 21, 2))


def test_70ms_latest_takes_the_newest_frame_when_free():
    # Worked by hand: frame 0 runs 0-70 ms; frame 1 (50 ms) waits and runs 70-140 (released at 150);
    # frame 2 (100) runs 140-210 (released 250); frame 3 (150) is replaced by frame 4 (200), which
    # runs 210-280 (released 300); frame 5 (250) runs 280-350 (released 350); frame 6 (300) is replaced
    # by frame 7, captured at 350 just as the detector frees. Period: 7 steps, 5 frames.
    p = pipe(70.0, "latest")
    res, captures, detected = fly(p, 21)
    processed = [0, 1, 2, 4, 5, 7, 8, 9, 11, 12, 14, 15, 16, 18, 19]
    assert [k for k, _ in detected] == processed
    assert captures == processed  # only frames that are processed get rendered here
    assert released(res) == {2: 0, 3: 1, 5: 2, 6: 4, 7: 5, 9: 7, 10: 8, 12: 9, 13: 11, 14: 12,
                             16: 14, 17: 15, 19: 16, 20: 18}
    starts = {r.capture_t_s: r.start_t_s for res_k in res for r in res_k.runs}
    assert [round(starts[k * DT], 6) for k in (0, 1, 2, 4, 5, 7)] == [0.0, 0.07, 0.14, 0.21, 0.28, 0.35]
    ages = {k: round(r.age_s, 6) for k, r in enumerate(res) if r.released is not None}
    assert [ages[k] for k in (2, 3, 5, 6, 7)] == [0.1, 0.1, 0.15, 0.1, 0.1]
    assert [k for k, r in enumerate(res) if r.dropped] == [3, 6, 10, 13, 17, 20]
    assert p.n_dropped == 6 and p.n_runs == 15


# -- jitter -----------------------------------------------------------------

def _schedule(seed, mean=70.0, jitter=30.0, policy="drop"):
    g = np.random.default_rng(seed)
    p = DetectionPipeline(LatencySpec(latency_ms=mean, jitter_ms=jitter), g, DT, policy)
    res, _, _ = fly(p, 60)
    # every frame ends released or dropped, but for what is still in flight or queued at the end
    assert 60 - (p.n_released + p.n_dropped) in (0, 1, 2)
    return res, [(r.capture_t_s, r.latency_ms) for x in res for r in x.runs], released(res)


@pytest.mark.parametrize("policy", ["drop", "latest"])
def test_jitter_is_deterministic_per_seed_and_one_draw_per_job(policy):
    res, runs, rel = _schedule(5, policy=policy)
    res2, runs2, rel2 = _schedule(5, policy=policy)
    assert runs == runs2 and rel == rel2
    assert _schedule(6, policy=policy)[1] != runs
    expected = np.maximum(0.0, np.random.default_rng(5).normal(70.0, 30.0, size=len(runs)))
    assert np.allclose([lat for _, lat in runs], expected)
    for r in res:  # each release is at the first step at or after start + latency
        if r.released is not None:
            assert r.released.release_t_s <= r.t_s + 1e-6 < r.released.release_t_s + DT + 1e-6


def test_jitter_is_clipped_at_zero():
    res, runs, rel = _schedule(1, mean=0.0, jitter=50.0)
    lats = [lat for _, lat in runs]
    assert min(lats) == 0.0 and any(lat > 0 for lat in lats)
    for x in res:
        for r in x.runs:
            if r.latency_ms == 0.0:
                assert x.released is r and x.age_s == 0.0  # released at capture


def test_jitter_needs_a_generator():
    with pytest.raises(ValueError, match="generator"):
        DetectionPipeline(LatencySpec(jitter_ms=5.0), None, DT)


# -- camera faults -----------------------------------------------------------

def _fault(kind, **kw):
    return FaultSpec(kind=kind, **kw)


def test_blackout_no_frame_no_detection():
    res, captures, detected = fly(pipe(0.0, faults=[_fault("camera_blackout", start_s=0.98, duration_s=0.5)]), 40)
    window = range(20, 30)  # 1.00 .. 1.45 s
    assert [k for k in range(40) if k not in captures] == list(window)
    assert [k for k, _ in detected] == [k for k in range(40) if k not in window]
    assert released(res) == {k: k for k in range(40) if k not in window}
    assert all(res[k].faults == ("camera_blackout",) and not res[k].captured for k in window)
    assert res[19].faults == res[30].faults == ()


def test_blackout_lets_a_job_from_before_it_finish():
    res, captures, _ = fly(pipe(70.0, "drop", faults=[_fault("camera_blackout", start_s=0.98, duration_s=0.5)]), 36)
    assert released(res) == {**{k: k - 2 for k in range(2, 21, 2)}, 32: 30, 34: 32}
    assert res[20].capture_t_s == pytest.approx(0.9)  # released inside the blackout, captured before it
    assert captures == list(range(0, 19, 2)) + [30, 32, 34]
    assert sum(r.dropped for r in res[20:30]) == 0  # blacked-out frames are not counted as dropped


def test_height_triggered_blackout():
    alt = lambda k: 10.0 - 0.125 * k  # first below 4 m at step 49
    res, captures, _ = fly(pipe(0.0, faults=[_fault("camera_blackout", start_below_m=4.0, duration_s=0.48)]), 70,
                           alt=alt)
    window = list(range(49, 59))
    assert [k for k in range(70) if k not in captures] == window
    assert [k for k, r in enumerate(res) if r.detection is None] == window


def test_a_pending_blackout_keeps_latest_rendering_its_queue():
    # without faults frame 3 is never rendered (frame 4 surely replaces it); a blackout that may start
    # at the next step could leave frame 3 the newest, so it is rendered while the trigger is pending
    _, captures, _ = fly(pipe(70.0, "latest", faults=[_fault("camera_blackout", start_below_m=4.0,
                                                             duration_s=1.0)]), 20)
    assert captures == list(range(20))
    res, captures, _ = fly(pipe(70.0, "latest", faults=[_fault("camera_blackout", start_s=1.0, duration_s=1.0)]), 20)
    assert 3 not in captures and 18 in captures  # a timed one only matters around its window


def test_frozen_repeats_the_last_frame_with_new_time_stamps():
    res, captures, detected = fly(pipe(0.0, faults=[_fault("camera_frozen", start_s=0.98, duration_s=0.5)]), 40)
    window = range(20, 30)
    assert [k for k in range(40) if k not in captures] == list(window)
    for k in window:
        assert detected[k] == (19, pytest.approx(k * DT))  # frame 19's image, stamped now
        r = res[k]
        assert r.released.frozen and r.capture_t_s == pytest.approx(k * DT) and r.age_s == pytest.approx(0)
        assert int(r.detection.bbox_xyxy[0]) == 19 and r.faults == ("camera_frozen",)
    assert detected[30] == (30, pytest.approx(1.5)) and not res[30].released.frozen


def test_frozen_renders_the_frame_before_it_even_when_dropped():
    res, captures, detected = fly(pipe(70.0, "drop", faults=[_fault("camera_frozen", start_s=0.98,
                                                                   duration_s=0.5)]), 34)
    # frame 19 arrives while busy (dropped) but is rendered: it is the image the fault repeats
    assert captures == list(range(0, 19, 2)) + [19, 30, 32]
    assert res[19].dropped == 1
    frozen_runs = [(k, r.frame.k, round(r.capture_t_s, 6)) for k, x in enumerate(res) for r in x.runs if r.frozen]
    assert frozen_runs == [(k, 19, round(k * DT, 6)) for k in range(20, 30, 2)]
    assert released(res)[22] == 19 and res[22].capture_t_s == pytest.approx(1.0) and res[22].age_s == pytest.approx(0.1)


def test_height_triggered_frozen():
    alt = lambda k: 10.0 - 0.125 * k  # first below 4 m at step 49
    res, captures, detected = fly(pipe(70.0, "drop", faults=[_fault("camera_frozen", start_below_m=4.0,
                                                                   duration_s=0.48)]), 70, alt=alt)
    assert captures[:49] == list(range(49))  # every frame rendered while the trigger is pending
    assert [k for k in captures if k >= 49] == list(range(60, 70, 2))
    frozen = [(k, r.frame.k) for k, x in enumerate(res) for r in x.runs if r.frozen]
    assert frozen and all(src == 48 for _, src in frozen) and {k for k, _ in frozen} <= set(range(49, 59))
    assert all(res[k].faults == ("camera_frozen",) for k in range(49, 59))


def test_frozen_with_no_earlier_frame_gives_nothing():
    res, captures, detected = fly(pipe(0.0, faults=[_fault("camera_frozen", start_s=0.0, duration_s=0.48)]), 15)
    assert captures == [k for k, _ in detected] == list(range(10, 15))
    assert not any(r.ran for r in res[:10])
    assert released(res) == {k: k for k in range(10, 15)}


def test_dropout_runs_the_detector_but_loses_results():
    p = pipe(0.0, faults=[_fault("detector_dropout", start_s=0.98, duration_s=0.5)])
    res, captures, detected = fly(p, 40)
    window = range(20, 30)
    assert captures == list(range(40)) and len(detected) == 40  # the detector still runs
    assert released(res) == {k: k for k in range(40) if k not in window}
    assert [k for k, r in enumerate(res) if r.lost] == list(window)
    assert p.n_lost == 10 and p.n_released == 30


def test_dropout_loses_what_falls_due_in_the_window():
    res, _, _ = fly(pipe(70.0, "drop", faults=[_fault("detector_dropout", start_s=0.98, duration_s=0.5)]), 34)
    # frame 18 falls due at step 20 (in the window): lost; frame 28, run in the window, falls due at 30: kept
    assert [k for k, r in enumerate(res) if r.lost] == [20, 22, 24, 26, 28]
    assert released(res) == {**{k: k - 2 for k in range(2, 20, 2)}, 30: 28, 32: 30}


def test_only_camera_faults():
    with pytest.raises(ValueError, match="not a camera fault: nav_alt_step"):
        pipe(0.0, faults=[_fault("nav_alt_step")])


# -- the spec, the policy and the wall time ----------------------------------

def test_device_preset_is_the_mean_of_the_papers_table_ii():
    from harness.report.paper import PAPER_TABLE_II

    assert PAPER_I3_4010U_FRAME_MS == tuple(PAPER_TABLE_II[s][1] for s in ("L1", "L2", "L3", "L4", "L5"))
    spec = LatencySpec(device="i3-4010u")
    assert spec.effective_latency_ms == pytest.approx(statistics.mean([62.11, 62.64, 66.56, 74.12, 70.62]))
    assert spec.effective_latency_ms == pytest.approx(67.21)
    assert list(DEVICE_LATENCY_MS) == ["i3-4010u"]
    assert LatencySpec(latency_ms=12.5).effective_latency_ms == 12.5 and LatencySpec().effective_latency_ms == 0.0


def test_spec_validation():
    assert from_dict(LatencySpec, {"device": "i3-4010u", "jitter_ms": 4.0}).jitter_ms == 4.0
    with pytest.raises(ConfigError, match="give latency_ms or device, not both"):
        from_dict(LatencySpec, {"device": "i3-4010u", "latency_ms": 70.0}, path="latency")
    with pytest.raises(ValueError, match="not both"):
        LatencySpec(latency_ms=70.0, device="i3-4010u")
    with pytest.raises(ConfigError, match="unknown value 'jetson'"):
        from_dict(LatencySpec, {"device": "jetson"})
    with pytest.raises(ConfigError, match="out of range"):
        from_dict(LatencySpec, {"latency_ms": -1.0})
    with pytest.raises(ValueError, match="unknown device"):
        LatencySpec(device="jetson")


def test_frame_policy_is_declared_by_the_detector():
    class Plain:
        pass

    class Keeps:
        frame_policy = "latest"

    class Bad:
        frame_policy = "queue"

    assert frame_policy(Plain()) == "drop" and frame_policy(Keeps()) == "latest"
    with pytest.raises(ValueError, match="frame_policy"):
        frame_policy(Bad())
    with pytest.raises(ValueError, match="frame_policy"):
        DetectionPipeline(LatencySpec(), None, DT, "queue")


def test_measured_wall_time_is_reported_never_used():
    res, _, _ = fly(pipe(0.0), 5, sleep_s=0.005)
    assert released(res) == {k: k for k in range(5)}
    assert all(r.wall_ms >= 4.0 and r.age_s == 0.0 for r in res)
    assert fly(pipe(30.0), 1)[0][0].wall_ms is not None and fly(pipe(30.0), 1)[0][0].detection is None


class Scripted:
    """A generator whose normal() returns the given latencies, ms, in turn."""

    def __init__(self, values):
        self.values = list(values)

    def normal(self, loc, scale):
        return self.values.pop(0)


def test_a_result_overtaken_at_its_release_step_counts_as_dropped():
    # frame 0 takes 60 ms (due at 0.1 s); frame 1 (queued at 0.05) starts at 0.06 and takes 10 ms:
    # both fall due at step 2; the newer one is released, the older counted as dropped
    p = DetectionPipeline(LatencySpec(latency_ms=30.0, jitter_ms=1.0), Scripted([60.0, 10.0, 30.0, 20.0]), DT, "latest")
    res, captures, _ = fly(p, 4)
    assert released(res) == {2: 1, 3: 2}
    assert res[2].dropped == 1 and res[2].age_s == pytest.approx(0.05) and len(res[2].runs) == 2
    assert [r.capture_t_s for r in res[2].runs] == [pytest.approx(0.05), pytest.approx(0.1)]
    assert captures == [0, 1, 2, 3]
