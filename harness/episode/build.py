"""One episode assembled from its spec alone, not yet flown: the scene, the stack, the camera, the flight.

Everything an episode draws comes from its own streams (harness.seeding:
(root_seed, index) -> named streams), so building the same spec twice gives
the same episode in any process.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from harness import plugins
from harness.camera.sensor import CameraSpec, Sensor
from harness.episode.end_rules import SETTLE_S
from harness.episode.perception_step import Perception
from harness.episode.spec import EpisodeSpec, camera_spec
from harness.episode.stack import PluginStack, stack_under_test
from harness.episode.telemetry import TelemetryRecorder
from harness.episode.timing import LoopClock
from harness.seeding import Streams, episode_seed

if TYPE_CHECKING:
    from harness.camera.scene import Scene
    from harness.camera.site import SiteSpec
    from harness.dynamics.flight import Flight
    from harness.dynamics.platform_spec import PlatformSpec

#: The stack's three places, in the order they are built, reset and called
ROLES = ("detector", "estimator", "controller")


def episode_scene(spec: EpisodeSpec, streams: Streams | None = None):
    """(SiteSpec, Scene) of an episode: the site as it always is (textures and
    clutter from the site's own fixed stream, as its detector saw it when
    fine-tuned) with the episode's conditions (illumination, pad scale, an
    occluder placed from the episode's "occluder" stream)."""
    from harness.camera.scene import build_scene
    from harness.camera.site import load_site
    from harness.episode.spec import platform_spec

    streams = streams or Streams(episode_seed(spec.root_seed, spec.index))
    site = load_site(spec.site)
    platform = platform_spec(spec, site)
    scene = build_scene(site, illumination=spec.illumination, occlusion=spec.occlusion,
                        pad_scale=spec.pad_scale, rng=None, episode_rng=streams.rng("occluder"),
                        platform=platform, platform_rng=streams.rng("platform") if platform.moving else None,
                        duration_s=spec.timeout_s + SETTLE_S,
                        obstacle=spec.obstacle if spec.obstacle.kind != "none" else None)
    return site, scene


def pad_surfaces(scene) -> tuple:
    """The solid surfaces of a scene for the flight: the pad's top (a mat's
    2 cm or a box's height) and the flat tops of its solid obstacles (a car,
    a wall, a box: harness.dynamics.obstacles). Chosen here: the site's
    distractors and clutter (drums, boxes) are pictures, not solids; a
    vehicle over one descends through it (an obstacle is what is solid)."""
    from harness.dynamics.flight import Surface

    top = scene.pad_corners_ned_m
    tops = tuple(Surface(o.top.outline_ne_m(), float(o.top.top_m), o.name) for o in scene.obstacles if o.top)
    return (Surface(np.asarray(top[:, :2], float), float(-top[0, 2])),) + tops


def site_priors(site, scene, platform=None) -> plugins.Priors:
    """The priors a site declares (harness.plugins.PRIOR_NAMES), as flown: the
    pad's size with the episode's pad_scale applied, the carrier in effect
    (``platform``, a PlatformSpec; None: the site's own)."""
    platform = platform if platform is not None else site.platform
    known = {"pad_size_m": tuple(float(v) for v in scene.pad_size_m), "pad_kind": site.pad.kind,
             "pad_height_m": float(site.pad.top_m), "carrier_kind": platform.kind,
             "carrier_surface_height_m": float(platform.surface_m),
             "carrier_max_speed_mps": float(platform.speed_bound_mps)}
    return plugins.Priors(site.name, {k: known[k] for k in site.priors})


@dataclass
class BuiltEpisode:
    """One episode, built and not yet flown: the site and its scene, the
    stack under test (one adapter, harness.episode.stack, whatever the stack
    is), the camera's sensor spec, the flight, the perception step, the
    telemetry recorder, the stack's context and the loop's stage clock."""

    spec: EpisodeSpec
    site: SiteSpec
    scene: Scene
    illumination: float  # the episode's illumination in effect, 1-10 (the site's where the spec sets none)
    stack: PluginStack
    cam_spec: CameraSpec
    flight: Flight
    perception: Perception
    telemetry: TelemetryRecorder
    ctx: plugins.EpisodeContext
    platform: PlatformSpec  # the pad's carrier in effect
    clock: LoopClock  # the host clock of every stage timer of the loop, reads counted (harness.episode.timing)

    @property
    def detector(self):
        return self.stack.detector

    @property
    def estimator(self):
        return self.stack.estimator

    @property
    def controller(self):
        return self.stack.controller

    def close(self) -> None:
        """Close the stack (an external stack's process and sockets) and the flight."""
        try:
            self.stack.close()
        finally:
            self.flight.close()


def _flight(spec: EpisodeSpec, scene, streams: Streams) -> Flight:
    """The flight at the episode's start pose: on a moving carrier the vehicle starts moving with it (its
    approach brought it there), on the ground it stands on the pad's and the obstacles' solid tops."""
    from harness.dynamics.flight import Flight
    from harness.dynamics.navigation import make_navigation

    st = spec.start
    carrier = scene.carrier
    flight = Flight(
        aircraft=spec.aircraft, physics_hz=spec.physics_hz, control_hz=spec.control_hz,
        init_pos_ned_m=np.array([st.north_m, st.east_m, -st.alt_m]),
        init_yaw_rad=math.radians(st.yaw_deg),
        init_vel_ned_mps=np.zeros(3) if carrier is None else np.array([*carrier.pose0.vel_ned_mps[:2], 0.0]),
        wind=spec.wind, streams=streams,
        navigation=make_navigation(spec.nav, streams, faults=spec.faults),
        surfaces=pad_surfaces(scene) if carrier is None else (), carrier=carrier, obstacles=scene.obstacles,
    )
    _check_start(flight, st)
    return flight


def build_episode(spec: EpisodeSpec, record_frames: bool = False) -> BuiltEpisode:
    """Everything one episode needs, from its spec alone (its streams from
    (root_seed, index)): build the stack and run its preflight (a missing
    checkpoint is bad input, not a landing failure), the renderer only where
    the detector needs images or frames are recorded, and the flight at its
    start pose. The caller owns the episode and must close it."""
    from harness.camera.renderer import default_camera, get_renderer
    from harness.episode.spec import platform_spec

    streams = Streams(episode_seed(spec.root_seed, spec.index))
    site, scene = episode_scene(spec, streams)
    platform = platform_spec(spec, site)
    illumination = spec.illumination if spec.illumination is not None else site.illumination
    roles = [plugins.build(role, getattr(spec, role), getattr(spec, f"{role}_options"),
                           source=f"episode {spec.root_seed}-{spec.index:05d}", path=role) for role in ROLES]
    for obj in roles:
        plugins.preflight(obj, site.name or spec.site)
    stack = stack_under_test(spec, roles)
    renderer = get_renderer(backend=spec.gl) if (stack.detector.needs_image or record_frames) else None
    cam_spec = camera_spec(spec, site)
    camera = renderer.camera_for(cam_spec) if renderer is not None else default_camera()
    if renderer is None and cam_spec.distorted:  # the image-free path's truth follows the same lens
        camera = dataclasses.replace(camera, dist_k=(cam_spec.distortion_k1, cam_spec.distortion_k2))
    dt = 1.0 / spec.control_hz
    flight = _flight(spec, scene, streams)
    stack.bind(flight, spec, scene)
    clock = LoopClock()
    try:
        perception = Perception(spec, stack.detector, scene, camera, renderer, streams, dt,
                                Sensor(cam_spec, streams.rng("camera")), illumination, clock)
        telemetry = TelemetryRecorder(math.ceil((spec.timeout_s + SETTLE_S) * spec.control_hz) + 2)
        ctx = plugins.EpisodeContext(
            camera=camera, control_dt_s=dt, streams=plugins.RoleStreams(streams), priors=site_priors(site, scene, platform),
            site_name=site.name or spec.site, cg_height_m=flight.cg_height_on_ground_m,
        )
    except BaseException:
        flight.close()
        raise
    return BuiltEpisode(spec, site, scene, illumination, stack, cam_spec, flight, perception, telemetry, ctx,
                        platform, clock)


def _check_start(flight, st) -> None:
    """Bad input, before anything flies: a start pose whose airframe touches
    or lies inside an obstacle (the flight is closed)."""
    if flight.obstacles is None:
        return
    from harness.dynamics.obstacles import start_problem

    problem = start_problem(flight.obstacles, (st.north_m, st.east_m, -st.alt_m), math.radians(st.yaw_deg))
    if problem:
        flight.close()
        from harness.errors import HarnessError

        raise HarnessError(problem)

