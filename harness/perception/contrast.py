"""How well a site's pad stands out from its ground in the detector's input.

The paper's detector sees CLAHE grayscale (harness.perception.preprocess),
not colour: an orange mat on brown dirt differs in hue but can have the
dirt's grey level, and is then nearly invisible to it whatever the fine-tune
does. ``pad_contrast`` renders a few views of the site as it is (its own
light, through its camera sensor), takes the pad's visible pixels from the
renderer's mask and a ring of ground around them, and compares the two grey
distributions with the two-sample Kolmogorov-Smirnov statistic (scipy.stats):
0 when the pad's grey levels are the ground's, 1 when no pad pixel shares a
level with the ground. A statistic of distributions rather than a difference
of means, so a patterned pad (the dark helipad with its white H, an ArUco
marker) whose mean grey level is the ground's still counts what it shows.

Each shipped site's figure is in models/MODEL_CARD.md, from its checkpoint.
"""

from __future__ import annotations

import numpy as np

from harness.seeding import Streams

#: chosen here: views rendered for the measure, and their range: the middle
#: of the stage-2 altitudes (the pad 30-150 px across), near nadir
CONTRAST_VIEWS = 6
CONTRAST_ALT_M = (2.5, 8.0)
CONTRAST_TILT_STD_DEG = 3.0
#: chosen here: the ground ring's width, as a share of the pad's size in the image
RING_SHARE = 0.5
#: chosen here: below this KS statistic the pad is called low-contrast. Measured
#: while choosing it (seed 0): the patterned shipped pads, whose detectors
#: find them, at 0.49-0.64 (aruco, helipad, L5), the plain ones at 0.87-1.00;
#: a flat orange mat on dirt at the dirt's median grey level 0.31, 7 levels
#: darker 0.41, 11 brighter 0.52 (a flat pad on a textured ground never
#: reaches 0: the ground's grain alone sets the two apart a little).
LOW_CONTRAST_KS = 0.45


def pad_contrast(site_name: str, seed: int = 0, views: int = CONTRAST_VIEWS, renderer=None) -> dict:
    """The pad's contrast against its ground in CLAHE grayscale: the median
    KS statistic over ``views`` renders (from the ``contrast:<site>`` stream
    of ``seed``) and the median grey levels of pad and ground (0-255)."""
    import cv2
    from scipy import stats

    from harness.camera import renderer as rmod
    from harness.camera import scene as smod
    from harness.camera.site import load_site
    from harness.perception.dataset import SiteViews, render_view
    from harness.perception.preprocess import clahe_gray

    site = load_site(site_name)
    scene = smod.build_scene(site, platform=site.platform)
    renderer = renderer or rmod.get_renderer()
    rng = Streams.from_seed(seed).rng(f"contrast:{site_name}")
    spec = SiteViews(alt_min_m=CONTRAST_ALT_M[0], alt_max_m=CONTRAST_ALT_M[1], tilt_std_deg=CONTRAST_TILT_STD_DEG)
    ks, pad_grey, ground_grey = [], [], []
    for _ in range(views):
        frame = render_view(renderer, scene, rng, renderer.camera, spec)
        mask = (renderer.last_mask > 0).astype(np.uint8)
        if mask.sum() < 50:
            continue
        gray = clahe_gray(frame.image)
        side = max(3, int(RING_SHARE * np.sqrt(mask.sum())))
        ring = cv2.dilate(mask, np.ones((side, side), np.uint8)) & (1 - mask)
        pad, ground = gray[mask > 0], gray[ring > 0]
        ks.append(float(stats.ks_2samp(pad, ground).statistic))
        pad_grey.append(float(np.median(pad)))
        ground_grey.append(float(np.median(ground)))
    if not ks:
        return {"ks": None, "views": 0, "seed": seed, "input": "CLAHE grayscale"}
    return {"ks": round(float(np.median(ks)), 3), "ks_min": round(min(ks), 3),
            "pad_grey": round(float(np.median(pad_grey)), 1), "ground_grey": round(float(np.median(ground_grey)), 1),
            "views": len(ks), "seed": seed, "input": "CLAHE grayscale"}
