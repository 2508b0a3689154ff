"""Perception on real OSMesa renders of the harness's scenes."""

import json

import numpy as np
import pytest
from perception_helpers import detect

from harness.camera.renderer import get_renderer
from harness.camera.scene import build_scene
from harness.camera.site import load_site
from harness.cli import main
from harness.episode.loop import site_priors
from harness.perception.baselines import ArucoDetector, GpsDetector
from harness.perception.dataset import (
    DatasetSpec,
    load_dataset,
    render_dataset,
    sample_pose,
    site_frames,
    split_samples,
)
from harness.perception.metrics import iou_xyxy
from harness.perception.model import ModelConfig
from harness.perception.train import TrainConfig, new_model, train
from harness.plugins import EpisodeContext
from harness.seeding import Streams


def _ctx(scene, renderer, seed=0):
    return EpisodeContext(renderer.camera, 0.05, Streams.from_seed(seed), site_priors(scene.site, scene),
                          site_name=scene.site.name)


def test_dataset_format_splits_and_labels(tmp_path):
    info = render_dataset(DatasetSpec(images=12, seed=3, views_per_scene=2, sites=("L3", "distractor")), tmp_path,
                          progress=False)
    assert info["images"] == 12 and sum(info["counts"].values()) == 12
    doc = load_dataset(tmp_path)
    assert {im["split"] for im in doc["images"]} <= {"train", "val", "test"}
    by_scene = {}
    for im in doc["images"]:
        by_scene.setdefault(im["scene"], set()).add(im["split"])
        assert (tmp_path / im["file_name"]).is_file()
        assert 0.5 < im["alt_m"] < 12.6
    assert all(len(s) == 1 for s in by_scene.values())  # a scene never straddles splits
    targets = [a for a in doc["annotations"] if a["target"]]
    for a in targets:
        im = doc["images"][a["image_id"]]
        x, y, w, h = a["bbox"]
        assert np.allclose([x, y, x + w, y + h], im["truth"]["bbox_clipped_xyxy"], atol=1e-2)
    # the distractor site's look-alike pad is labelled as a pad too, when in view
    assert any(not a["target"] for a in doc["annotations"]) or all(im["site"] != "distractor" for im in doc["images"])
    samples, items = split_samples(tmp_path, "train")
    assert samples and samples[0][0].shape == (480, 640) and samples[0][0].dtype == np.uint8


def test_stage2_views_are_stratified_in_log_altitude():
    import math

    frames, _ = site_frames("L3", 5, 0, "unit-test", stratify_alt=True)
    edges = np.exp(np.linspace(math.log(1.0), math.log(12.0), 6))
    for i, f in enumerate(frames):
        alt = -float(f.state.pos_ned_m[2])  # the pad lies on flat ground at 0
        assert edges[i] - 1e-9 <= alt <= edges[i + 1] + 1e-9, (i, alt, edges)


def test_training_on_renders_lowers_the_loss():
    frames, _ = site_frames("L3", 4, 0, "unit-test")
    from harness.perception.preprocess import clahe_gray

    samples = [(clahe_gray(f.image), np.asarray(f.truth.bbox_clipped_xyxy, np.float32)[None]) for f in frames]
    model = new_model(ModelConfig(), 0)
    cfg = TrainConfig(epochs=10, lr=2e-3, batch_size=4, warmup_iters=2, flips=False, threads=1)
    h = train(model, samples, cfg, progress=False)
    assert h["iterations"] == 10
    assert min(h["epoch_losses"][-3:]) < 0.7 * h["epoch_losses"][0]


def test_aruco_finds_the_rendered_marker_and_stretches_it_to_the_pad():
    r = get_renderer()
    scene = build_scene(load_site("aruco"))
    rng = np.random.default_rng(1)
    det = ArucoDetector()
    det.reset(_ctx(scene, r))
    found = shown = 0
    for _ in range(30):
        if shown == 10:
            break
        st = sample_pose(rng, r.camera, scene.pad_center_ned_m, 2.0, 5.0, 3.0)
        if scene.truth(r.camera, st).in_frame_fraction < 1.0:
            continue
        shown += 1
        f = r.render(scene, st)
        d = detect(det, f)
        if d is None:
            continue
        found += 1
        assert iou_xyxy(d.bbox_xyxy, f.truth.bbox_clipped_xyxy) > 0.8
        # corners match the pad's corners up to the corner order
        dist = np.linalg.norm(d.corners_px[:, None] - f.truth.corners_px[None], axis=2)
        assert dist.min(axis=1).max() < 0.06 * np.ptp(f.truth.corners_px[:, 0]) + 2.0
    assert shown == 10 and found >= 7  # ArUco misses some oblique views


def _inside(poly: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Which points lie inside the convex polygon ``poly`` (either winding)."""
    sides = []
    for i in range(len(poly)):
        a, b = poly[i], poly[(i + 1) % len(poly)]
        sides.append((b[0] - a[0]) * (pts[:, 1] - a[1]) - (b[1] - a[1]) * (pts[:, 0] - a[0]))
    sides = np.array(sides)
    return (sides >= 0).all(axis=0) | (sides <= 0).all(axis=0)


def _edge_distance(pts: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Each point's distance to the nearest edge of ``poly``, px."""
    d = np.full(len(pts), np.inf)
    for i in range(len(poly)):
        a, b = poly[i], poly[(i + 1) % len(poly)]
        t = np.clip(((pts - a) @ (b - a)) / ((b - a) @ (b - a)), 0.0, 1.0)
        d = np.minimum(d, np.linalg.norm(pts - (a + t[:, None] * (b - a)), axis=1))
    return d


def test_gps_without_error_matches_the_rendered_pad():
    """The GPS baseline's corners against what OpenGL drew (the pad's
    segmentation mask), not against a projection of the harness's own: the
    quad they span covers the mask's pixels, its area and centroid are the
    mask's, and every pixel where quad and mask disagree lies on an edge."""
    r = get_renderer()
    scene = build_scene(load_site("L1"))
    det = GpsDetector(GpsDetector.Options(sigma_horizontal_m=0.0))
    det.reset(_ctx(scene, r))
    st = sample_pose(np.random.default_rng(0), r.camera, scene.pad_center_ned_m, 3.0, 8.0, 5.0)
    frame = r.render(scene, st)
    mask = r.last_mask
    assert frame.truth.in_frame_fraction == 1.0 and mask.sum() > 1000  # the whole pad in view
    quad = detect(det, frame, scene.pad_corners_ned_m).corners_px
    ys, xs = np.mgrid[0:mask.shape[0], 0:mask.shape[1]]
    pts = np.column_stack([xs.ravel(), ys.ravel()]).astype(float)
    x, y = quad[:, 0], quad[:, 1]
    cross = x * np.roll(y, -1) - np.roll(x, -1) * y
    area = abs(cross.sum()) / 2.0
    centroid = np.array([((x + np.roll(x, -1)) * cross).sum(), ((y + np.roll(y, -1)) * cross).sum()]) / (3.0 * cross.sum())
    on = np.column_stack(np.nonzero(mask)[::-1]).astype(float)
    assert mask.sum() == pytest.approx(area, rel=0.01)
    assert np.abs(on.mean(axis=0) - centroid).max() < 0.2, (on.mean(axis=0), centroid)
    diff = _inside(quad, pts) != mask.ravel()
    assert diff.sum() < 0.02 * mask.sum()
    assert _edge_distance(pts[diff], quad).max(initial=0.0) <= 1.0


def test_cli_missing_checkpoint_is_one_line_error(tmp_path, capsys):
    rc = main(["train", "stage2", "--site", "L3", "--stage1", str(tmp_path / "none.pt"), "--eval-frames", "0",
               "--quiet", "--out", str(tmp_path / "x.pt")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and err[0].startswith("error: checkpoint") and "none.pt" in err[0]
    rc = main(["train", "stage2", "--site", "L9", "--quiet"])
    assert rc == 2 and "unknown site" in capsys.readouterr().err


def test_bench_detector_json_is_one_object(capsys):
    rc = main(["bench", "detector", "--json", "--frames", "4", "--no-baseline"])
    out = capsys.readouterr().out.strip().splitlines()
    assert rc == 0 and len(out) == 1
    r = json.loads(out[0])
    assert r["ms_per_frame"] > 0 and r["frames"] == 4 and r["threads"] == 1 and r["image"] == "640x480"
    # both runtimes in the same run, on the same frames (what the README's bench row and bench all carry)
    assert r["runtime"] == "onnx" and r["ms_per_frame"] == r["onnx_ms_per_frame"]
    assert r["onnx_speedup_vs_torch"] == round(r["torch_ms_per_frame"] / r["onnx_ms_per_frame"], 2)
    assert r["export_s"] > 0 and r["runtime_accepted_agree"] == "4/4" and r["runtime_box_iou_min"] >= 0.99
