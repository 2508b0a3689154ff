"""Plug-ins that fail in the ways a user's stack can, for the verdict and
contract tests. They are stacks under test (not reference detectors): they
see only the Frame, so the working part reports a fixed box at the image
centre, as if the pad were always right below."""

import dataclasses
import time

import numpy as np

from harness.guidance.controller import PaperController
from harness.plugins import DetectorBase
from harness.types import Detection


class CentreDetector(DetectorBase):
    """A 100 px box at the image centre every frame (no image needed)."""

    needs_image = False

    def detect(self, frame):
        cx, cy = (frame.camera.width_px - 1) / 2, (frame.camera.height_px - 1) / 2
        return Detection.from_box((cx - 50, cy - 50, cx + 50, cy + 50), 0.9)


class RaisingDetector(CentreDetector):
    """Works until frame 40, then a bug of the stack (ZeroDivisionError)."""

    def reset(self, ctx):
        super().reset(ctx)
        self.n = 0

    def detect(self, frame):
        self.n += 1
        if self.n == 40:
            return 1 / 0
        return super().detect(frame)


class WrongTypeDetector(CentreDetector):
    """Returns a tuple instead of a Detection: a contract error of the stack."""

    def detect(self, frame):
        det = super().detect(frame)
        return (det.corners_px, det.score)


class NanBoxDetector(CentreDetector):
    """A Detection whose box holds NaN: the stack's fault, not the harness's."""

    def detect(self, frame):
        det = super().detect(frame)
        return Detection(det.corners_px, np.array([np.nan, 0.0, 1.0, 1.0]), det.score)


class TruthPeekingDetector(CentreDetector):
    """Reaches for the answer: the pad's true corners."""

    def detect(self, frame):
        return Detection.from_box(frame.truth.bbox_xyxy)


class ScenePeekingController:
    """Reaches for the pad's world position through the context."""

    def reset(self, ctx):
        self.corners = ctx.site.pad_corners_ned_m

    def step(self, t_s, estimate, nav):
        raise AssertionError("never reached")


class ScenarioPeekingDetector(CentreDetector):
    """Draws from the harness's scenario stream, to replay the episode's conditions."""

    def reset(self, ctx):
        super().reset(ctx)
        self.rng = ctx.streams.rng("scenario")


class FakeReferenceDetector(CentreDetector):
    """Declares itself a reference detector to be shown the truth: refused."""

    reference = True


class BrokenConstructorController:
    """A controller whose constructor raises: bad input, found at load."""

    def __init__(self):
        raise RuntimeError("no gains configured")

    def reset(self, ctx):
        pass

    def step(self, t_s, estimate, nav):
        pass


class PlatformPeekingController:
    """Asks the context for the moving carrier's motion (never given)."""

    def reset(self, ctx):
        self.motion = ctx.platform

    def step(self, t_s, estimate, nav):
        raise AssertionError("never reached")


class WavePeekingController:
    """Draws from the harness's "platform" stream, to replay the ship's waves."""

    def reset(self, ctx):
        self.rng = ctx.streams.rng("platform")

    def step(self, t_s, estimate, nav):
        raise AssertionError("never reached")


class GlobalRandomController(PaperController):
    """The paper's controller with a little noise on its commands, drawn from
    numpy's global state instead of the episode's stream: two episodes of one
    seed differ."""

    def step(self, t_s, estimate, nav):
        sp = super().step(t_s, estimate, nav)
        return dataclasses.replace(sp, vel_ned_mps=sp.vel_ned_mps + np.random.normal(0.0, 0.05, 3))


class ForgetfulController(PaperController):
    """The paper's controller with a trim learned over its life that ``reset``
    does not clear: a fresh instance flies as another, a reused one does not."""

    def __init__(self, options=None):
        super().__init__(options)
        self.steps_flown = 0

    def step(self, t_s, estimate, nav):
        self.steps_flown += 1
        sp = super().step(t_s, estimate, nav)
        trim = 0.05 if self.steps_flown > 300 else 0.0  # after 15 s of its life, not of the episode
        return dataclasses.replace(sp, vel_ned_mps=sp.vel_ned_mps + np.array([trim, 0.0, 0.0]))


class ClockReadingController(PaperController):
    """The paper's controller that reads the host's clock without steering by it."""

    def step(self, t_s, estimate, nav):
        self.last_wall_s = time.perf_counter()
        return super().step(t_s, estimate, nav)
