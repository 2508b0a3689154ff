"""The onnx runtime gives the torch model's detections (harness/perception/runtime.py, onnx_export.py)."""

import hashlib

import numpy as np
import pytest

from harness.config import ConfigError
from harness.errors import HarnessError
from harness.perception import runtime
from harness.perception.checkpoint import read_checkpoint
from harness.perception.dataset import site_frames
from harness.perception.frcnn import MODELS_DIR, FrcnnDetector, best_box
from harness.perception.metrics import iou_xyxy
from harness.perception.preprocess import clahe_gray
from harness.perception.runtime import TorchRunner, onnx_runner
from harness.plugins import build

STAGE2 = sorted((MODELS_DIR / "stage2").glob("*.pt"))
#: Poses drawn from a stream that no training or evaluation draws from
#: (stage 2 trains on "stage2" and evaluates on "heldout" views of seed 0).
SEED, PURPOSE, FRAMES = 2027, "onnx-equivalence", 6
THRESHOLD = 0.5  # FrcnnDetector.Options.score_threshold's default


@pytest.fixture(autouse=True)
def _own_cache(tmp_path, monkeypatch):
    """Every test exports into its own cache folder and starts with an empty in-process memo."""
    monkeypatch.setenv("HARNESS_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setattr(runtime, "_runners", {})
    monkeypatch.setattr(runtime, "_records", {})


def _accepted(out):
    boxes, scores = out
    keep = scores >= THRESHOLD
    return boxes[keep], scores[keep]


@pytest.mark.parametrize("path", STAGE2, ids=[p.stem for p in STAGE2])
def test_onnx_boxes_match_torch_on_held_out_frames(path):
    """Every shipped stage-2 checkpoint, exported afresh: on renders of its site
    that training never saw, the same accepted set at the score threshold and
    IoU >= 0.99 per accepted box."""
    site = read_checkpoint(path)["meta"]["site"]
    frames, _ = site_frames(site, FRAMES, SEED, PURPOSE)
    onnx = onnx_runner(path, use_cache=False)
    torch_ = TorchRunner(FrcnnDetector(FrcnnDetector.Options(checkpoint=str(path), runtime="torch")).model)
    accepted = 0
    for f in frames:
        gray = clahe_gray(f.image)
        (tb, ts), (ob, os_) = _accepted(torch_(gray)), _accepted(onnx(gray))
        assert len(tb) == len(ob), (site, ts, os_)
        for b, s in zip(tb, ts):  # matched by IoU, not order: only exact score ties may order differently
            j = int(np.argmax([iou_xyxy(b, o) for o in ob]))
            assert iou_xyxy(b, ob[j]) >= 0.99, (site, b, ob)
            assert abs(float(s) - float(os_[j])) <= 1e-3, (site, ts, os_)
        accepted += len(tb)
    assert accepted >= FRAMES // 2, f"{site}: too few detections ({accepted}) for the check to mean anything"


def test_empty_outputs_and_the_detector_path_agree():
    """A featureless frame and noise (no box or a low-scoring one), through the
    whole detector on both runtimes: the same Detection or the same None."""
    path = MODELS_DIR / "stage2" / "L1.pt"
    rng = np.random.default_rng(0)
    images = [np.zeros((480, 640, 3), np.uint8), rng.integers(0, 256, (480, 640, 3)).astype(np.uint8)]
    on = FrcnnDetector(FrcnnDetector.Options(checkpoint=str(path)))
    to = FrcnnDetector(FrcnnDetector.Options(checkpoint=str(path), runtime="torch"))
    assert on.runner.name == "onnx" and to.runner.name == "torch"
    for img in images:
        gray = clahe_gray(img)
        a, b = best_box(on.runner, gray, 0.0), best_box(to.runner, gray, 0.0)
        assert (a is None) == (b is None)
        if a is not None:
            assert iou_xyxy(a[0], b[0]) >= 0.99 and abs(a[1] - b[1]) <= 1e-3


def test_export_is_cached_by_checkpoint_hash(tmp_path):
    path = MODELS_DIR / "stage2" / "L2.pt"
    first = onnx_runner(path)
    assert first.export_s is not None and first.cache_file.is_file()
    assert first.cache_file.parent == tmp_path / "cache" / "onnx"
    assert hashlib.sha256(path.read_bytes()).hexdigest() in first.cache_file.name and "640x480" in first.cache_file.name
    assert onnx_runner(path) is first  # once per process
    runtime._runners.clear()
    again = onnx_runner(path)  # a new process: read from disk, not exported
    assert again is not first and again.export_s is None
    first.cache_file.write_bytes(b"not onnx")  # a damaged cache file is exported again
    runtime._runners.clear()
    fixed = onnx_runner(path)
    assert fixed.export_s is not None and fixed.cache_file.read_bytes()[:8] != b"not onnx"


def test_unwritable_cache_still_runs(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("")
    monkeypatch.setenv("HARNESS_CACHE_DIR", str(blocker))  # a file where the folder would be
    r = onnx_runner(MODELS_DIR / "stage2" / "L2.pt")
    assert r.cache_file is None and r(np.zeros((480, 640), np.uint8))[0].shape[1] == 4


def test_export_failure_is_one_harness_error(monkeypatch, tmp_path):
    import torch

    def broken(*a, **k):
        raise RuntimeError("unsupported operator\nmore lines")

    monkeypatch.setattr(torch.onnx, "export", broken)
    with pytest.raises(HarnessError) as e:
        FrcnnDetector(FrcnnDetector.Options(checkpoint=str(MODELS_DIR / "stage2" / "L2.pt")))
    msg = str(e.value)
    assert "onnx export failed" in msg and "unsupported operator" in msg and "runtime" in msg and "\n" not in msg
    # the torch runtime needs no export
    FrcnnDetector(FrcnnDetector.Options(checkpoint=str(MODELS_DIR / "stage2" / "L2.pt"), runtime="torch"))


def test_corrupt_checkpoint_and_unknown_runtime(tmp_path):
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"\x00" * 100)
    with pytest.raises(HarnessError, match="bad.pt"):
        onnx_runner(bad)
    with pytest.raises(ConfigError):
        build("detector", "frcnn", {"runtime": "tensorrt"})


def test_wrong_frame_size_is_a_clear_error():
    r = onnx_runner(MODELS_DIR / "stage2" / "L2.pt")
    with pytest.raises(HarnessError, match="640x480"):
        r(np.zeros((240, 320), np.uint8))


#: A fresh interpreter that makes the L2 detector, runs it on one frame and prints its box, score and whether
#: torch was imported.
_WARM_CHILD = """
import json, sys
import numpy as np
from harness.perception.frcnn import FrcnnDetector, best_box
from harness.perception.preprocess import clahe_gray
d = FrcnnDetector(FrcnnDetector.Options(checkpoint=sys.argv[1]))
img = np.load(sys.argv[2])
hit = best_box(d.runner, clahe_gray(img), 0.0)
print(json.dumps({"torch": "torch" in sys.modules, "box": hit[0].tolist(), "score": hit[1], "model": d.model is None,
                  "site": d.meta.get("site")}))
"""


def test_a_checkpoint_met_before_runs_on_onnx_without_importing_torch(tmp_path):
    """The first process loads the checkpoint with torch and leaves its load record and graph; the next makes the
    same runner without importing torch and finds the same box; other bytes (a corrupt copy) have no record and
    are still refused by torch, naming the file."""
    import json
    import os
    import subprocess
    import sys

    path = MODELS_DIR / "stage2" / "L2.pt"
    frames, _ = site_frames("L2", 1, SEED, PURPOSE)
    np.save(tmp_path / "img.npy", frames[0].image)
    env = dict(os.environ, HARNESS_CACHE_DIR=str(tmp_path / "cache"))

    def child(ckpt):
        res = subprocess.run([sys.executable, "-c", _WARM_CHILD, str(ckpt), str(tmp_path / "img.npy")], env=env,
                             capture_output=True, text=True, timeout=300)
        assert res.returncode == 0, res.stderr
        return json.loads(res.stdout.splitlines()[-1])

    cold, warm = child(path), child(path)
    assert cold["torch"] and not cold["model"]
    assert not warm["torch"] and warm["model"], warm
    assert warm["box"] == cold["box"] and warm["score"] == cold["score"] and warm["site"] == cold["site"] == "L2"
    assert runtime.checkpoint_record(path) is not None  # this process's view of the same cache
    bad = tmp_path / "L2-cut.pt"
    bad.write_bytes(path.read_bytes()[:-5000])
    assert runtime.checkpoint_record(bad) is None
    with pytest.raises(HarnessError, match="L2-cut.pt"):
        FrcnnDetector(FrcnnDetector.Options(checkpoint=str(bad)))
