"""The committed checkpoints (models/) find the pad on fresh renders."""

import math

import numpy as np
import pytest

from harness.camera.renderer import get_renderer
from harness.camera.scene import build_scene
from harness.camera.site import load_site
from harness.episode.loop import site_priors
from harness.guidance.states import fold_quarter, states_from_corners
from harness.perception.checkpoint import load_checkpoint, read_checkpoint
from harness.perception.dataset import sample_pose, site_frames
from harness.perception.evaluation import evaluate_frames
from harness.perception.frcnn import MODELS_DIR, FrcnnDetector
from harness.perception.metrics import iou_xyxy
from harness.plugins import EpisodeContext, build
from harness.seeding import Streams


def _frames(site, n, seed):
    r = get_renderer()
    scene = build_scene(load_site(site))
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        st = sample_pose(rng, r.camera, scene.pad_center_ned_m, 3.0, 9.0, 4.0)
        if scene.truth(r.camera, st).in_frame_fraction >= 1.0:
            out.append(r.render(scene, st))
    return scene, r, out


def test_shipped_stage1_checkpoint_finds_the_pad():
    # stage 1 alone is a generic detector; the model card lists where it is
    # weak (L3's low-contrast pad, which stage 2 fixes); L1 is not such a site
    det = build("detector", "frcnn", {"checkpoint": str(MODELS_DIR / "stage1.pt")})
    scene, r, frames = _frames("L1", 12, 7)
    det.reset(EpisodeContext(r.camera, 0.05, Streams.from_seed(0), site_priors(scene.site, scene), site_name=scene.site.name))
    ious = []
    for f in frames:
        d = det.detect(f.frame)
        ious.append(0.0 if d is None else iou_xyxy(d.bbox_xyxy, f.truth.bbox_clipped_xyxy))
    assert sum(i >= 0.5 for i in ious) >= 9, ious  # stage 1's test accuracy is 87 % (the model card)


def test_site_checkpoint_is_the_default_and_theta_is_real():
    scene, r, frames = _frames("L1", 3, 11)
    det = FrcnnDetector()
    det.reset(EpisodeContext(r.camera, 0.05, Streams.from_seed(0), site_priors(scene.site, scene), site_name=scene.site.name))
    assert det.checkpoint_path == MODELS_DIR / "stage2" / "L1.pt"
    plain = FrcnnDetector(FrcnnDetector.Options(oriented=False, checkpoint=str(det.checkpoint_path)))
    errs_o, errs_p = [], []
    for f in frames:
        d, p = det.detect(f.frame), plain.detect(f.frame)
        assert d is not None and iou_xyxy(d.bbox_xyxy, f.truth.bbox_clipped_xyxy) >= 0.5
        t = states_from_corners(f.truth.corners_px).theta_rad
        errs_o.append(abs(fold_quarter(states_from_corners(d.corners_px).theta_rad - t)))
        errs_p.append(abs(fold_quarter(states_from_corners(p.corners_px).theta_rad - t)))
    # L1's pad is yawed 20 deg: the plain box says 0, the oriented corners see it
    assert np.mean(errs_o) < math.radians(6.0) < np.mean(errs_p)


@pytest.mark.parametrize("site", ["L1", "L2", "L3", "L4", "L5"])
def test_each_paper_site_checkpoint_reaches_95_percent_on_held_out_renders(site):
    """The issue's bar, re-measured here: 100 held-out renders of the site
    (the poses stage 2 never saw), the shipped stage-2 checkpoint."""
    path = MODELS_DIR / "stage2" / f"{site}.pt"
    meta = read_checkpoint(path)["meta"]
    assert meta["stage"] == "stage2" and meta["site"] == site
    frames, _ = site_frames(site, 100, meta["train_config"]["seed"], "heldout")
    model, _, _ = load_checkpoint(path)
    acc = evaluate_frames(model, frames)["oriented"]["accuracy"]
    assert acc >= 0.95, f"{site}: {acc:.2f}"
    # the renders are deterministic, so the figure in the model card is this one
    assert abs(acc - meta["heldout"]["oriented"]["accuracy"]) <= 0.02


def test_a_shipped_checkpoints_unseen_accuracy_re_measured_on_a_sample():
    """The model card's unseen-conditions figures (read from the checkpoint's
    metadata, tests/test_docs.py checks the card against it) re-measured for
    L3 on the first 40 of the card's 100 frames: the same seed and stream, so
    the sample is a subset of the card's frames, and its visible frames, hits
    and false detections must lie where drawing 40 of the card's frames puts
    them (hypergeometric, central 99.9 %). A card whose figure was not
    measured on these frames, or a detector that changed, falls outside."""
    from scipy import stats

    from harness.perception.unseen import evaluate_unseen, unseen_frames

    path = MODELS_DIR / "stage2" / "L3.pt"
    card = read_checkpoint(path)["meta"]["unseen"]
    total, n = card["overall"]["frames"], 40
    model, _, _ = load_checkpoint(path)
    got = evaluate_unseen(model, unseen_frames("L3", n, seed=card["seed"]), score_threshold=card["score_threshold"])
    got = got["overall"]
    vis_all, vis = card["overall"]["frames_visible"], got["frames_visible"]
    hits_all, hits = round(card["overall"]["accuracy"] * vis_all), round(got["accuracy"] * vis)

    def within(k, population, successes, draws):
        lo, hi = stats.hypergeom.interval(0.999, population, successes, draws)
        return lo <= k <= hi, (k, lo, hi)

    assert got["frames"] == n
    ok, why = within(vis, total, vis_all, n)
    assert ok, f"visible frames {why}"
    ok, why = within(hits, vis_all, hits_all, vis)
    assert ok, f"hits on visible frames {why} (card accuracy {card['overall']['accuracy']})"
    ok, why = within(got["false_detections"], total, card["overall"]["false_detections"], n)
    assert ok, f"false detections {why}"
