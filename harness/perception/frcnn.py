"""The system under test: CLAHE grayscale -> Faster R-CNN -> best box ->
Detection, with the pad's oriented corners recovered inside the box.

Checkpoints: by default ``models/stage2/<site name>.pt`` (the site's
fine-tuned detector, ``harness train stage2 --site NAME``);
``Options.checkpoint`` names another file. Each file is loaded once per
process. Inference runs on ``Options.runtime``: ``onnx`` (default; the
checkpoint exported to ONNX Runtime at load, harness/perception/runtime.py)
or ``torch``; both give the same boxes. With the onnx runtime and a
checkpoint version met before, nothing here imports torch
(runtime.warm_onnx_runner). Pixels: image frame, x right, y down, pixel
centres at integers.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from harness import paths
from harness.config import spec_field
from harness.errors import HarnessError
from harness.perception.oriented import oriented_corners
from harness.perception.preprocess import CLIP_LIMIT, TILES, clahe_gray
from harness.perception.runtime import RUNTIMES, TorchRunner, make_runner, warm_onnx_runner
from harness.plugins import EpisodeContext
from harness.types import Detection, Frame

#: The shipped checkpoints; with the user's (HARNESS_PATH) they are looked up through harness.paths.
MODELS_DIR = paths.SHIPPED_MODELS


def default_checkpoint(site_name: str) -> Path:
    """models/stage2/<site>.pt, first on the search path (harness.paths)."""
    return paths.checkpoint(f"stage2/{site_name}.pt")


def best_box(model, gray: np.ndarray, score_threshold: float) -> tuple[np.ndarray, float] | None:
    """The highest-scoring pad box (x0, y0, x1, y1) and its score, or None.
    ``model``: a torch model (run by torch) or a runner of runtime.py."""
    torch = sys.modules.get("torch")  # a torch model implies torch is imported; a runner needs no import
    runner = TorchRunner(model) if torch is not None and isinstance(model, torch.nn.Module) else model
    boxes, scores = runner(gray)
    if len(scores) == 0:
        return None
    i = int(np.argmax(scores))
    s = float(scores[i])
    if s < score_threshold:
        return None
    return np.asarray(boxes[i], dtype=float), s


class FrcnnDetector:
    """The paper's Faster R-CNN landing-site detector."""

    needs_image = True
    frame_policy = "drop"

    @dataclass(frozen=True)
    class Options:
        checkpoint: str = spec_field("", doc="checkpoint file; empty: models/stage2/<site>.pt")
        score_threshold: float = spec_field(0.5, lo=0.0, hi=1.0, doc="lowest score accepted as a detection")
        oriented: bool = spec_field(True, doc="recover the pad's oriented corners inside the box; False: box corners (the paper)")
        clahe_clip: float = spec_field(CLIP_LIMIT, lo=0.1, hi=40.0, doc="CLAHE clip limit")
        clahe_tiles: int = spec_field(TILES, lo=1, hi=64, doc="CLAHE tiles per side")
        runtime: str = spec_field("onnx", choices=RUNTIMES,
                                  doc="inference runtime: onnx (ONNX Runtime, the same boxes faster: `harness bench "
                                      "detector` times both) or torch (torchvision's model as trained)")
        torch_threads: int = spec_field(1, lo=0, hi=256, doc="intra-op threads of the runtime, torch or onnx (a worker "
                                        "is one core; the name is kept for existing specs); 0 leaves the runtime's own")
        zone_check: bool = spec_field(True, doc="with a depth image (depth_camera): judge whether the detected pad's "
                                               "area is clear (harness.perception.zone)")

    def __init__(self, options: FrcnnDetector.Options | None = None):
        self.options = options or FrcnnDetector.Options()
        self.model = None
        self.runner = None
        self.checkpoint_path: Path | None = None
        self.meta: dict = {}
        if self.options.checkpoint:
            self._load(Path(self.options.checkpoint))

    def _load(self, path: Path, height: int | None = None, width: int | None = None) -> None:
        """Load the checkpoint and make its runner: for the onnx runtime the
        graph is exported here (or read from the cache), so a failing export
        is reported at load, before anything flies. The default size is the
        one the model was built for (its transform's min and max size:
        640x480, the fixed camera). ``model`` is the torch model, None where
        the onnx runner came from the cache without torch."""
        o = self.options
        self.checkpoint_path = path
        warm = warm_onnx_runner(path, height, width, o.torch_threads) if o.runtime == "onnx" else None
        if warm is not None:
            (self.runner, record), self.model = warm, None
            self.meta = record["meta"]
            return
        from harness.perception.checkpoint import cached_model

        self.model, cfg, self.meta = cached_model(path)
        h, w = height or cfg.min_size_px, width or cfg.max_size_px
        self.runner = make_runner(o.runtime, path, h, w, o.torch_threads)

    def preflight(self, site_name: str) -> None:
        """Load (and so check) the checkpoint this detector will use at
        ``site_name``: its own file, or the site's fine-tuned one."""
        if not self.options.checkpoint:
            self._load(self._site_checkpoint(site_name))

    def checkpoint_for(self, site_name: str) -> Path:
        """The checkpoint this detector flies at ``site_name`` (a campaign's
        preflight repeats its readiness warnings: harness.perception.readiness)."""
        return self.checkpoint_path if self.options.checkpoint else self._site_checkpoint(site_name)

    @staticmethod
    def _site_checkpoint(name: str | None) -> Path:
        if not name:
            raise HarnessError("frcnn: the site has no name, so no default checkpoint; set detector_options.checkpoint")
        path = default_checkpoint(name)
        if not path.is_file():
            raise HarnessError(
                f"checkpoint {path}: no such file (fine-tune one with `harness train stage2 --site {name}`"
                " or set detector_options.checkpoint)"
            )
        return path

    def reset(self, ctx: EpisodeContext) -> None:
        if self.options.torch_threads and self.options.runtime == "torch":
            import torch

            torch.set_num_threads(self.options.torch_threads)
        cam = ctx.camera
        self.pad_height_m = float(ctx.priors.pad_height_m) if "pad_height_m" in ctx.priors else 0.0
        path = self.checkpoint_path if self.options.checkpoint else self._site_checkpoint(ctx.site_name)
        self._load(path, cam.height_px, cam.width_px)

    def detect(self, frame: Frame) -> Detection | None:
        if self.runner is None:
            raise HarnessError("frcnn detector used before reset(ctx)")
        if frame.image is None:
            raise HarnessError("frcnn detector needs a rendered image (frame.image is None)")
        o = self.options
        gray = clahe_gray(frame.image, o.clahe_clip, o.clahe_tiles)
        hit = best_box(self.runner, gray, o.score_threshold)
        if hit is None:
            return None
        box, score = hit
        corners = oriented_corners(gray, box) if o.oriented else None
        det = Detection(corners, box, score) if corners is not None else Detection.from_box(box, score)
        if frame.depth_m is not None and o.zone_check:
            from harness.perception.zone import zone_clear

            det = Detection(det.corners_px, det.bbox_xyxy, det.score,
                            zone_clear=zone_clear(frame.depth_m, det.corners_px, frame.camera, self.pad_height_m))
        return det
