"""The episode spec: everything that defines one landing, and nothing else.

An episode is fully determined by its EpisodeSpec: the campaign sampler writes
one per episode and stores it (as JSON) with the result row, so any row can be
replayed. Random streams come from ``Streams(episode_seed(root_seed, index))``.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from harness.config import from_dict, spec_field, to_dict
from harness.dynamics.navigation import NavSpec
from harness.dynamics.obstacles import ObstaclePlacement
from harness.dynamics.wind import WindSpec
from harness.faults import FaultSpec
from harness.perception.timing import LatencySpec
from harness.verdict import SuccessCriteria

if TYPE_CHECKING:  # the camera package is imported only where a camera is built
    from harness.camera.sensor import CameraSpec


@dataclass(frozen=True)
class StartSpec:
    """Initial pose of the vehicle relative to the pad centre (NED world frame).

    alt_m: height above ground, m. north_m, east_m: horizontal offset of the
    vehicle from the pad centre, m. yaw_deg: heading, deg clockwise from north.
    """

    alt_m: float = spec_field(10.0, lo=1.0, hi=50.0)
    north_m: float = spec_field(0.0, lo=-20.0, hi=20.0)
    east_m: float = spec_field(0.0, lo=-20.0, hi=20.0)
    yaw_deg: float = spec_field(0.0, lo=-360.0, hi=360.0)


@dataclass(frozen=True)
class EpisodeSpec:
    """One landing.

    site: a site name from scenes/ (L1..L5, ...) or a path to a site TOML.
    detector / estimator / controller: built-in name or 'module:Class'
    (harness.plugins); *_options: that implementation's options table.
    illumination: 1 (dark) .. 10 (bright); None keeps the site's own.
    occlusion: share of the pad hidden by an extra occluder, 0..0.9.
    pad_scale: multiplies the pad's length and width.
    root_seed, index: the episode's seed is SeedSequence(root_seed, spawn_key=(index,)).
    timeout_s: simulated time limit, s.
    success: the criteria of a successful landing (harness.verdict), judged
    into the row's ``success`` column.
    nav: the navigation's quality (harness.dynamics.navigation): what the
    stack is given instead of the truth; "ideal" gives the truth exactly.
    latency: the detector's processing latency (harness.perception.timing).
    faults: faults in flight (harness.faults): camera blackout or frozen
    frames, detector dropouts, navigation glitches, a GNSS jump.
    camera: overrides of the site's camera sensor (field -> value of
    harness.camera.sensor.CameraSpec); see ``camera_spec``.
    platform: overrides of the site's carrier (field -> value of
    harness.dynamics.platform_spec.PlatformSpec); see ``platform_spec``.
    obstacle: solid obstacles placed around the pad, beside the site's own
    (harness.dynamics.obstacles.ObstaclePlacement).
    depth_camera: the detector's Frames carry a downward depth image
    (harness.camera.depth) captured with each colour frame.
    """

    site: str = "L3"
    detector: str = "frcnn"
    detector_options: dict = field(default_factory=dict)
    estimator: str = "kalman"
    estimator_options: dict = field(default_factory=dict)
    controller: str = "paper"
    controller_options: dict = field(default_factory=dict)
    illumination: float | None = spec_field(None, lo=1.0, hi=10.0)
    occlusion: float = spec_field(0.0, lo=0.0, hi=0.9)
    pad_scale: float = spec_field(1.0, lo=0.2, hi=5.0)
    wind: WindSpec = field(default_factory=WindSpec)
    start: StartSpec = field(default_factory=StartSpec)
    timeout_s: float = spec_field(120.0, lo=1.0, hi=3600.0)
    success: SuccessCriteria = field(default_factory=SuccessCriteria)
    nav: NavSpec = field(default_factory=NavSpec)
    latency: LatencySpec = field(default_factory=LatencySpec)
    faults: tuple[FaultSpec, ...] = ()
    camera: dict = field(default_factory=dict)
    platform: dict = spec_field(default_factory=dict, since="moving platforms")
    obstacle: ObstaclePlacement = spec_field(default_factory=ObstaclePlacement, since="obstacles")
    depth_camera: bool = spec_field(False, since="obstacles")
    root_seed: int = spec_field(0, lo=0)
    index: int = spec_field(0, lo=0)
    physics_hz: int = spec_field(240, lo=1, hi=10000)
    control_hz: int = spec_field(20, lo=1, hi=1000)
    aircraft: str = "f450"
    gl: str = spec_field("osmesa", choices=("osmesa", "egl"))

    def __post_init__(self):
        if self.physics_hz % self.control_hz:
            raise ValueError(
                f"control_hz {self.control_hz} does not divide physics_hz {self.physics_hz}"
            )

    def to_json(self) -> str:
        return json.dumps(to_dict(self), sort_keys=True)

    @staticmethod
    def from_json(text: str, source: str = "<stored spec>") -> EpisodeSpec:
        return from_dict(EpisodeSpec, json.loads(text), source=source)

    def replace(self, **changes) -> EpisodeSpec:
        return dataclasses.replace(self, **changes)


def camera_spec(spec: EpisodeSpec, site) -> CameraSpec:
    """The camera sensor in effect: the site's [camera] with the episode's
    overrides; a bad override is a ConfigError naming it."""
    from harness.camera.sensor import CameraSpec

    values = {**to_dict(site.camera), **dict(spec.camera)}
    return from_dict(CameraSpec, values, source=site.name or spec.site, path="camera")


def platform_spec(spec: EpisodeSpec, site):
    """The pad's carrier in effect: the site's [platform] with the episode's
    overrides, less what its kind does not use (PlatformSpec.in_effect); a
    bad override is a ConfigError naming it."""
    from harness.dynamics.platform_spec import PlatformSpec

    values = {**to_dict(site.platform), **dict(spec.platform)}
    return from_dict(PlatformSpec, values, source=site.name or spec.site, path="platform").in_effect()
