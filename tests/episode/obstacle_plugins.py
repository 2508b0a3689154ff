"""Controllers for the obstacle tests: stacks under test that see what any
plug-in sees (the estimate and the navigation), never the obstacles."""

import numpy as np

from harness.plugins import ControllerBase, DetectorBase
from harness.types import Setpoint


class LandHereController(ControllerBase):
    """Lands straight down wherever it is."""

    def step(self, t_s, estimate, nav):
        return Setpoint(np.zeros(3), 0.0, land=True)


class AbortController(ControllerBase):
    """Holds for a second, then calls the landing off (as a stack that judged the pad blocked would)."""

    def step(self, t_s, estimate, nav):
        return Setpoint(np.zeros(3), 0.0, abort=t_s >= 1.0)


class DepthLogger(DetectorBase):
    """Detects nothing; keeps each frame's depth image (class-wide, for the test that flies it)."""

    needs_image = False
    seen: list = []

    def detect(self, frame):
        DepthLogger.seen.append(frame.depth_m)
        return None
