"""A site's detector measured on conditions its fine-tune never saw.

Stage 2 fine-tunes on a few images of the site as it is at one time (its own
illumination, no extra occluder). The question a user asks is whether it
will find the pad tomorrow in other light, partly covered: so these frames
are drawn across illumination 1-10 and occlusion 0-0.5, from poses of a
stream no training run draws from (``UNSEEN_SEED``), with a
share of frames showing no pad at all (a detection there is a false one).
Accuracy is reported overall, per illumination band and per occlusion band,
in both definitions (harness.perception.metrics: the IoU one over frames
with the pad visible, the paper's over all frames).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from harness.seeding import Streams

#: chosen here: the seed of the unseen frames. It is used by nothing else, and
#: no training choice was made on it (it was run once, on the checkpoint these
#: replaced, to test this module; the augmentation was fixed before).
UNSEEN_SEED = 7919
#: chosen here: bands that split the illumination scale into dim, middle and
#: bright thirds, and occlusion into none, light and heavy
ILLUMINATION_BANDS = ((1.0, 4.0), (4.0, 7.0), (7.0, 10.0))
OCCLUSION_BANDS = ((0.0, 0.0), (0.0, 0.25), (0.25, 0.5))
#: chosen here: a third of the frames without an occluder, a tenth with no pad in view
NO_OCCLUDER_SHARE, NEGATIVE_SHARE = 1.0 / 3.0, 0.1
#: chosen here: the share of the pad an added occluder hides (the issue's "up to 50 %")
OCCLUDER_MIN, OCCLUDER_MAX = 0.05, 0.5


@dataclasses.dataclass(frozen=True)
class UnseenFrame:
    frame: object  # RenderedFrame
    illumination: float
    occlusion: float


def unseen_frames(site_name: str, n: int, seed: int = UNSEEN_SEED, renderer=None) -> list[UnseenFrame]:
    """``n`` frames of the site (its own textures and layout) in conditions
    drawn from ``seed``'s ``unseen:<site>`` stream."""
    from harness.camera import renderer as rmod
    from harness.camera import scene as smod
    from harness.camera.site import load_site
    from harness.perception.dataset import SiteViews, render_view

    site = load_site(site_name)
    renderer = renderer or rmod.get_renderer()
    rng = Streams.from_seed(seed).rng(f"unseen:{site_name}")
    views = SiteViews()
    out = []
    for _ in range(n):
        illum = float(rng.uniform(1.0, 10.0))
        occ = 0.0 if rng.random() < NO_OCCLUDER_SHARE else float(rng.uniform(OCCLUDER_MIN, OCCLUDER_MAX))
        negative = bool(rng.random() < NEGATIVE_SHARE)
        scene = smod.build_scene(site, illumination=illum, occlusion=occ,
                                 episode_rng=np.random.default_rng(rng.integers(2**63)), platform=site.platform)
        frame = render_view(renderer, scene, rng, renderer.camera, views, negative)
        out.append(UnseenFrame(frame, illum, occ))
    return out


def _band_name(lo: float, hi: float) -> str:
    return f"{lo:g}" if lo == hi else f"{lo:g}-{hi:g}"


def evaluate_unseen(model, frames: list[UnseenFrame], score_threshold: float = 0.5, threads: int = 1,
                    seed: int = UNSEEN_SEED) -> dict:
    """Accuracy of ``model`` (the plain best box, as the landing stack's
    detector takes it) on unseen frames: overall and per band."""
    import torch

    from harness.perception.frcnn import best_box
    from harness.perception.metrics import DetectionStats
    from harness.perception.preprocess import clahe_gray
    from harness.types import Detection

    overall = DetectionStats()
    by_illum = {_band_name(*b): DetectionStats() for b in ILLUMINATION_BANDS}
    by_occ = {_band_name(*b): DetectionStats() for b in OCCLUSION_BANDS}
    old = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        for u in frames:
            hit = best_box(model, clahe_gray(u.frame.image), score_threshold)
            det = Detection.from_box(*hit) if hit is not None else None
            truth = u.frame.truth
            overall.add(truth, det, 0.0)
            for i, b in enumerate(ILLUMINATION_BANDS):
                if b[0] <= u.illumination < b[1] or (i == len(ILLUMINATION_BANDS) - 1 and u.illumination == b[1]):
                    by_illum[_band_name(*b)].add(truth, det, 0.0)
                    break
            for b in OCCLUSION_BANDS:
                if (b[0] == b[1] == u.occlusion) or (b[0] < u.occlusion <= b[1]):
                    by_occ[_band_name(*b)].add(truth, det, 0.0)
                    break
    finally:
        torch.set_num_threads(old)

    def row(s: DetectionStats) -> dict:
        return {
            "accuracy": round(s.accuracy, 4) if s.frames_visible else None,
            "accuracy_paper": round(s.paper_accuracy, 4) if s.frames else None,
            "false_detections": s.false_detections,
            "frames": s.frames,
            "frames_visible": s.frames_visible,
        }

    return {"seed": seed, "score_threshold": score_threshold, "overall": row(overall),
            "illumination": {k: row(v) for k, v in by_illum.items()},
            "occlusion": {k: row(v) for k, v in by_occ.items()}}
