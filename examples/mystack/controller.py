"""A proportional landing controller on the pad's pixel offset.

Velocity (body frame) proportional to the pad centroid's offset from the image
centre, scaled by the height so the gain is the same at every altitude;
constant descent while the offset is small; the autopilot's landing below
``final_alt_m``. Frames and conventions as in harness.guidance.controller.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from harness.config import spec_field
from harness.plugins import ControllerBase, EpisodeContext
from harness.types import Estimate, NavState, Setpoint


class ProportionalController(ControllerBase):
    """Heights, velocity and heading from the navigation estimate (``nav``), as
    on a real vehicle; ControllerBase gives the rest."""

    @dataclass(frozen=True)
    class Options:
        gain_per_s: float = spec_field(0.6, lo=0.0, lo_open=True, doc="(m/s) per m of offset")
        descent_mps: float = spec_field(0.4, lo=0.0, lo_open=True)
        centred_m: float = spec_field(0.3, lo=0.0, lo_open=True)
        final_alt_m: float = spec_field(0.3, lo=0.0)

    def __init__(self, options: ProportionalController.Options | None = None):
        self.opt = options or ProportionalController.Options()

    def reset(self, ctx: EpisodeContext) -> None:
        self.ctx = ctx
        self.f = float(ctx.camera.K[0, 0])
        self.c = ctx.camera.K[:2, 2].astype(float)
        self.landing = False

    def step(self, t_s: float, estimate: Estimate, nav: NavState) -> Setpoint:
        o = self.opt
        h = nav.alt_m - self.ctx.cg_height_m
        if self.landing or (estimate.valid and h < o.final_alt_m):
            self.landing = True
            return Setpoint(np.array([0.0, 0.0, 0.3]), 0.0, land=True)
        if not estimate.valid or estimate.age_s > 0.5:
            return Setpoint(np.zeros(3), 0.0)
        s = estimate.states
        right_m = (s.xc_px - self.c[0]) * nav.alt_m / self.f
        fwd_m = -(s.yc_px - self.c[1]) * nav.alt_m / self.f
        yaw = nav.yaw_rad
        vn = o.gain_per_s * (math.cos(yaw) * fwd_m - math.sin(yaw) * right_m)
        ve = o.gain_per_s * (math.sin(yaw) * fwd_m + math.cos(yaw) * right_m)
        vd = o.descent_mps if math.hypot(fwd_m, right_m) < o.centred_m else 0.0
        return Setpoint(np.array([vn, ve, vd]), 0.5 * s.theta_rad)
