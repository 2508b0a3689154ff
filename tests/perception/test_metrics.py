import math

import numpy as np
import pytest

from harness.perception.metrics import DetectionStats, iou_xyxy
from harness.types import Detection, FrameTruth


def test_iou_known_values():
    assert iou_xyxy([0, 0, 10, 10], [0, 0, 10, 10]) == pytest.approx(1.0)
    assert iou_xyxy([0, 0, 10, 10], [5, 0, 15, 10]) == pytest.approx(50 / 150)
    assert iou_xyxy([0, 0, 10, 10], [10, 10, 20, 20]) == 0.0
    assert iou_xyxy([0, 0, 10, 10], [2, 2, 4, 4]) == pytest.approx(4 / 100)
    assert iou_xyxy([0, 0, 0, 0], [0, 0, 0, 0]) == 0.0


def _truth(box, vis=1.0):
    box = np.array(box, float)
    return FrameTruth(np.zeros((4, 2)), box, box if vis > 0 else None, 1.0 if vis > 0 else 0.0, vis)


def test_stats_count_hits_misses_and_false_detections():
    s = DetectionStats()
    s.add(_truth([100, 100, 200, 200]), Detection.from_box([105, 100, 205, 200]), 10.0)  # hit
    s.add(_truth([100, 100, 200, 200]), Detection.from_box([300, 300, 400, 400]), 20.0)  # false
    s.add(_truth([100, 100, 200, 200]), None, 30.0)  # miss
    s.add(_truth([100, 100, 200, 200], vis=0.0), Detection.from_box([0, 0, 5, 5]), 40.0)  # false, not counted
    s.add(_truth([100, 100, 200, 200], vis=0.1), None, 0.0)  # barely visible: not counted
    assert s.frames == 5
    assert s.frames_visible == 3
    assert s.accuracy == pytest.approx(1 / 3)
    assert s.false_detections == 2
    assert s.misses == 1
    assert s.mean_ms == pytest.approx(20.0)
    assert math.isnan(s.cpu_percent)
    row = s.as_dict()
    assert row["frames"] == 5 and row["detection_accuracy"] == pytest.approx(1 / 3)


def test_empty_stats_are_nan_not_zero():
    s = DetectionStats()
    assert math.isnan(s.accuracy) and math.isnan(s.mean_ms)


def test_cpu_percent_from_cpu_time():
    s = DetectionStats()
    s.add(_truth([0, 0, 10, 10]), None, 10.0, cpu_ms=5.0)
    s.add(_truth([0, 0, 10, 10]), None, 10.0, cpu_ms=5.0)
    assert s.cpu_percent == pytest.approx(50.0)
