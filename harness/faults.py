"""Faults in flight: what goes wrong during an episode, and when.

A fault has a kind, a trigger and a duration. The trigger is a time
(``start_s`` of simulated time) or, for tests posed like PX4's vision-loss
test ("8 s of vision loss at 4 m"), the first moment the vehicle's estimated
height falls below ``start_below_m``. Kinds:

- ``camera_blackout``: no frame reaches the detector (the estimator is told
  nothing new: ``None``) for the duration.
- ``camera_frozen``: the camera repeats its last frame before the fault (new
  time stamps, the old image): stale detections.
- ``detector_dropout``: the detector runs but its results are lost (a burst
  of missed detections).
- ``nav_alt_step``: the navigation's height estimate jumps by ``magnitude``
  metres (positive: it reads higher than the truth).
- ``nav_heading_jump``: the navigation's heading jumps by ``magnitude`` deg.
- ``gnss_jump``: the navigation's horizontal position (what the GPS baseline
  lands on) jumps by ``magnitude`` metres north.

Units: s, m, deg. All randomness of a fault (none today) would come from the
episode's "sensor" stream.
"""

from __future__ import annotations

from dataclasses import dataclass

from harness.config import spec_field

CAMERA_FAULTS = ("camera_blackout", "camera_frozen", "detector_dropout")
NAV_FAULTS = ("nav_alt_step", "nav_heading_jump", "gnss_jump")
FAULT_KINDS = CAMERA_FAULTS + NAV_FAULTS


@dataclass(frozen=True)
class FaultSpec:
    """One fault (see the module docstring).

    kind: one of FAULT_KINDS. start_s: simulated time it starts, s (used when
    start_below_m is None). start_below_m: start when the estimated height
    above ground first falls below this, m. duration_s: how long it lasts, s.
    magnitude: m (nav_alt_step, gnss_jump) or deg (nav_heading_jump); unused
    by the camera faults.
    """

    kind: str = spec_field("camera_blackout", choices=FAULT_KINDS, doc="what goes wrong (harness.faults)")
    start_s: float = spec_field(0.0, lo=0.0, hi=3600.0, doc="simulated time the fault starts, s")
    start_below_m: float | None = spec_field(None, lo=0.0, hi=100.0,
                                             doc="start instead when the estimated height first falls below this, m")
    duration_s: float = spec_field(8.0, lo=0.0, hi=3600.0, doc="how long the fault lasts, s")
    magnitude: float = spec_field(0.0, lo=-1000.0, hi=1000.0,
                                  doc="size of a navigation fault: m (nav_alt_step, gnss_jump) or deg (nav_heading_jump)")


class FaultClock:
    """When a fault is active, from the estimated height it sees each step.

    ``active(t_s, est_alt_m)`` is called once per control step in time order;
    a height trigger fires at the first step below ``start_below_m`` and the
    fault then lasts ``duration_s`` from that step.
    """

    def __init__(self, spec: FaultSpec):
        self.spec = spec
        self.started_s: float | None = None if spec.start_below_m is not None else spec.start_s

    def active(self, t_s: float, est_alt_m: float) -> bool:
        s = self.spec
        if self.started_s is None and est_alt_m < s.start_below_m:
            self.started_s = t_s
        return self.started_s is not None and self.started_s <= t_s < self.started_s + s.duration_s
