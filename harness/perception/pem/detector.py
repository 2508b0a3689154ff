"""``detector = "pem"``: the Faster R-CNN's fitted perception error model
flown in its place, with no rendering and no inference.

A reference detector (harness.plugins): the harness shows it the frame's
truth and the episode's illumination, from which it draws what the real
detector would have given (harness.perception.pem.sampler); the stack under
test sees only that detection, as with the real one. Its random numbers come
from the episode's ``detector`` stream. The row's ``detector`` column says
``pem``, so a report never pools its episodes with rendered ones.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from harness.config import spec_field
from harness.errors import HarnessError
from harness.perception.pem import features
from harness.perception.pem.model import PemModel, check_provenance, pem_path, read_pem
from harness.perception.pem.sampler import PemSampler
from harness.plugins import EpisodeContext, ReferenceView
from harness.types import Detection, Frame


@lru_cache(maxsize=16)
def load_checked(checkpoint: str, pem_file: str, site: str, mtime_ns: int) -> PemModel:
    """The PEM of ``checkpoint`` at ``site`` read and checked (cached per file version)."""
    from harness.camera.site import load_site
    from harness.perception.provenance import file_sha256, site_sha256

    path = Path(pem_file)
    doc = read_pem(path, site)
    check_provenance(doc, path, site, site_sha256(load_site(site)), file_sha256(checkpoint))
    try:
        return PemModel(doc)
    except (KeyError, TypeError, ValueError, np.linalg.LinAlgError) as e:
        raise HarnessError(f"perception error model {path}: damaged ({type(e).__name__}: {e}); refit with "
                           f"`harness pem fit --site {site}`") from None


class PemDetector:
    """The perception error model of a Faster R-CNN checkpoint at a site."""

    needs_image = False
    reference = True
    frame_policy = "drop"  # the Faster R-CNN's own

    @dataclass(frozen=True)
    class Options:
        checkpoint: str = spec_field("", doc="the modelled checkpoint; empty: models/stage2/<site>.pt")
        pem: str = spec_field("", doc="the model file; empty: beside the checkpoint, <stem>.pem.json")

    def __init__(self, options: PemDetector.Options | None = None):
        self.options = options or PemDetector.Options()
        self.sampler: PemSampler | None = None

    def _paths(self, site: str) -> tuple[Path, Path]:
        from harness.perception.frcnn import default_checkpoint

        ckpt = Path(self.options.checkpoint) if self.options.checkpoint else default_checkpoint(site)
        if not ckpt.is_file():
            raise HarnessError(f"pem: checkpoint {ckpt}: no such file")
        return ckpt, Path(self.options.pem) if self.options.pem else pem_path(ckpt)

    def model_for(self, site: str) -> PemModel:
        if not site:
            raise HarnessError("pem: the site has no name, so no default model; set detector_options.pem")
        ckpt, pem = self._paths(site)
        mtime = pem.stat().st_mtime_ns if pem.is_file() else 0
        return load_checked(str(ckpt.resolve()), str(pem.resolve()), site, mtime)

    def preflight(self, site_name: str) -> None:
        """Read and check the model this detector will fly at ``site_name``."""
        self.model_for(site_name)

    def checkpoint_for(self, site_name: str) -> Path:
        return self._paths(site_name)[0]

    def reset(self, ctx: EpisodeContext) -> None:
        self.sampler = PemSampler(self.model_for(ctx.site_name), ctx.streams.rng("detector"), ctx.camera)

    def detect(self, frame: Frame, view: ReferenceView) -> Detection | None:
        if self.sampler is None:
            raise HarnessError("pem detector used before reset(ctx)")
        f = features.frame_features(view.truth, view.state, frame.camera, view.illumination)
        return self.sampler.draw(view.truth, np.array([f[n] for n in features.NAMES]))
