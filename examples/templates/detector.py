"""Template: a landing-pad detector. Copy this file into your package and fill
in ``detect``; every other method has a null default in DetectorBase.

Name it in a campaign by import path, e.g. ``"mypkg.detector:MyDetector"``,
and check it with ``harness check-plugin mypkg.detector:MyDetector``.

What you are given (harness.plugins): ``reset(ctx)`` gets the camera model,
the loop period, your random streams (``ctx.streams.rng("detector")``), the
site's name and the priors its site file declares (``ctx.priors.pad_size_m``,
``ctx.priors.pad_kind``); ``detect(frame)`` gets the image, its capture time
and the camera. Never the truth: a real camera has none.
"""

from __future__ import annotations

from dataclasses import dataclass

from harness.config import spec_field
from harness.plugins import DetectorBase, EpisodeContext
from harness.types import Detection, Frame


class MyDetector(DetectorBase):
    needs_image = True        # False if you use no image (the episode then skips rendering)
    frame_policy = "drop"     # or "latest": what to do with frames that arrive while you are busy

    @dataclass(frozen=True)
    class Options:            # every field is a validated option of the campaign's options table
        threshold: float = spec_field(0.5, lo=0.0, hi=1.0, doc="lowest score reported")

    def __init__(self, options: MyDetector.Options | None = None):
        self.options = options or MyDetector.Options()

    def preflight(self, site_name: str) -> None:
        """Load and check what you need for this site (a model file); raise
        harness.errors.HarnessError with a clear message if it is missing."""

    def reset(self, ctx: EpisodeContext) -> None:
        super().reset(ctx)    # keeps ctx as self.ctx

    def detect(self, frame: Frame) -> Detection | None:
        # frame.image: (H, W, 3) uint8 RGB; return the pad's corners in pixels
        # (Detection(corners_px (4, 2), bbox_xyxy (4,), score)) or None
        return None
