"""The committed checkpoints (models/) find the pad on fresh renders."""

import math

import numpy as np
import pytest

from harness.camera.renderer import get_renderer
from harness.camera.scene import build_scene, load_site
from harness.guidance.states import fold_quarter, states_from_corners
from harness.perception.checkpoint import read_checkpoint
from harness.perception.dataset import sample_pose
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
    det = build("detector", "frcnn", {"checkpoint": str(MODELS_DIR / "stage1.pt")})
    scene, r, frames = _frames("L3", 3, 7)
    det.reset(EpisodeContext(scene, r.camera, scene.pad_size_m, 0.05, Streams.from_seed(0)))
    ious = []
    for f in frames:
        d = det.detect(f)
        ious.append(0.0 if d is None else iou_xyxy(d.bbox_xyxy, f.truth.bbox_clipped_xyxy))
    assert max(ious) >= 0.5, ious


def test_site_checkpoint_is_the_default_and_theta_is_real():
    scene, r, frames = _frames("L1", 3, 11)
    det = FrcnnDetector()
    det.reset(EpisodeContext(scene, r.camera, scene.pad_size_m, 0.05, Streams.from_seed(0)))
    assert det.checkpoint_path == MODELS_DIR / "stage2" / "L1.pt"
    plain = FrcnnDetector(FrcnnDetector.Options(oriented=False, checkpoint=str(det.checkpoint_path)))
    errs_o, errs_p = [], []
    for f in frames:
        d, p = det.detect(f), plain.detect(f)
        assert d is not None and iou_xyxy(d.bbox_xyxy, f.truth.bbox_clipped_xyxy) >= 0.5
        t = states_from_corners(f.truth.corners_px).theta_rad
        errs_o.append(abs(fold_quarter(states_from_corners(d.corners_px).theta_rad - t)))
        errs_p.append(abs(fold_quarter(states_from_corners(p.corners_px).theta_rad - t)))
    # L1's pad is yawed 20 deg: the plain box says 0, the oriented corners see it
    assert np.mean(errs_o) < math.radians(6.0) < np.mean(errs_p)


L4_SHORT = pytest.mark.xfail(
    strict=True,
    reason="known shortfall (issue 5): the 0.5 m cardboard box on grass is hard to see in grayscale from 8-12 m "
    "(81 % held-out); strict, so this turns red the day L4 reaches 95 %",
)


@pytest.mark.parametrize("site", ["L1", "L2", "L3", pytest.param("L4", marks=L4_SHORT), "L5"])
def test_each_paper_site_ships_a_fine_tuned_checkpoint(site):
    meta = read_checkpoint(MODELS_DIR / "stage2" / f"{site}.pt")["meta"]
    assert meta["stage"] == "stage2" and meta["site"] == site
    assert meta["heldout"]["oriented"]["accuracy"] >= 0.95
