"""A landing site's scene: its meshes, light and exact pad geometry, without OpenGL.

Frames and units: world NED with its origin at the landing-site centre on the
ground (z = 0 is the ground, heights are negative z); metres, radians.

``build_scene`` assembles a site (harness.camera.site) into a ``Scene``: it
places what the site leaves to chance (clutter, an occluder for a given
occlusion) from its random streams, builds the meshes (harness.camera.meshes,
pad corners in the harness's corner order), lights the site
(harness.camera.light) and keeps the pad's exact geometry, from which
``Scene.truth`` gives the projection and the analytic visible fraction (no
rendering).
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass

import cv2
import numpy as np

from harness.camera.light import Light, light_for
from harness.camera.meshes import (
    MeshSpec,
    TextureStream,
    ground_meshes,
    object_meshes,
    obstacle_meshes,
    occluder_meshes,
    pad_meshes,
    rect_corners,
)
from harness.camera.site import ObjectSpec, OccluderSpec, SiteSpec
from harness.camera.textures import OCCLUDER_KINDS
from harness.camera.truth import compute_truth
from harness.config import ConfigError
from harness.errors import HarnessError
from harness.types import CameraModel, FrameTruth, VehicleState

_CLUTTER_COLORS = ((0.45, 0.44, 0.42), (0.55, 0.40, 0.25), (0.20, 0.30, 0.55), (0.60, 0.58, 0.20), (0.35, 0.35, 0.38))


@dataclass
class Scene:
    """A built landing site: geometry, textures, light and exact pad geometry.

    pad_corners_ned_m: (4, 3) corners of the pad's top face in world NED, in
    the harness corner order (harness.camera.meshes). pad_size_m: (length,
    width) after pad_scale. occluder_tops_ned_m: (4, 3) top faces of the
    occluders lying on the pad. meshes: what the renderer draws. key: a
    stable identity of how the scene was built (site, overrides and texture
    seed).
    """

    site: SiteSpec
    light: Light
    pad_corners_ned_m: np.ndarray
    pad_size_m: tuple[float, float]
    pad_yaw_rad: float
    pad_center_ned_m: np.ndarray
    occluder_tops_ned_m: list[np.ndarray]
    distractor_pads_ned_m: list[np.ndarray]
    meshes: list[MeshSpec]
    occlusion: float = 0.0
    key: str = ""
    #: a moving carrier (harness.dynamics.carrier.Carrier) or None: then the
    #: meshes named in ``moving`` are in the carrier's frame and move with it
    #: (harness.camera.carrier_scene), and the pad's geometry above is at t = 0
    carrier: object = None
    moving: frozenset = frozenset()
    #: solid obstacles (harness.dynamics.obstacles.Obstacle): the site's and the campaign's, in the world
    obstacles: tuple = ()
    _pad_c: tuple = ()  # the pad's corners, centre and occluder tops in the carrier frame
    #: the vertices (N, 3) of each obstacle solid's mesh as drawn, for the truth (what they hide of the pad)
    solid_points: tuple = ()

    @property
    def illumination(self) -> float:
        return self.light.illumination

    def carrier_matrix(self, t_s: float) -> np.ndarray:
        """T_WC at ``t_s``: 4x4, world NED from the carrier's frame."""
        from harness.camera.carrier_scene import pose_matrix

        return pose_matrix(self.carrier.pose(float(t_s)))

    def pad_at(self, t_s: float) -> tuple[np.ndarray, np.ndarray, float, list]:
        """(centre (3,), corners of the top (4, 3), yaw rad, occluder tops) of
        the pad in the world at ``t_s``; on the ground, the built ones."""
        if self.carrier is None:
            return self.pad_center_ned_m, self.pad_corners_ned_m, self.pad_yaw_rad, self.occluder_tops_ned_m
        from harness.camera.carrier_scene import transform

        T = self.carrier_matrix(t_s)
        corners_c, centre_c, occ_c = self._pad_c
        yaw = float(self.carrier.pose(float(t_s)).euler_rad[2])
        return (transform(T, centre_c[None])[0], transform(T, corners_c), yaw, [transform(T, o) for o in occ_c])

    def solid_silhouettes_px(self, camera: CameraModel, state: VehicleState) -> list[np.ndarray]:
        """Each obstacle solid's outline in the image (a convex polygon (K, 2),
        px: the hull of its drawn vertices projected with the pinhole), for the
        solids wholly in front of the camera."""
        from harness import frames

        R_WC, t_WC = frames.camera_pose_world(state.pos_ned_m, state.euler_rad, camera.R_BC, camera.t_BC_m)
        out = []
        for pts in self.solid_points:
            c = frames.world_to_camera(pts, R_WC, t_WC)
            if (c[:, 2] > 1e-3).all():
                px = frames.project(c, camera.K).astype(np.float32)
                out.append(cv2.convexHull(px).reshape(-1, 2).astype(float))
        return out

    def truth(self, camera: CameraModel, state: VehicleState) -> FrameTruth:
        """Exact ground truth of the pad for a camera on a vehicle in ``state``
        (on a carrier, of the pad where it is at the state's time)."""
        if self.carrier is None:
            return compute_truth(camera, state, self.pad_corners_ned_m, self.occluder_tops_ned_m, self.solid_points)
        _, corners, _, occ = self.pad_at(state.t_s)
        return compute_truth(camera, state, corners, occ)


def _occluder_for(occlusion: float, L: float, W: float, rng: np.random.Generator) -> tuple[float, float, float, float]:
    """(x_m, y_m, length_m, width_m) in the pad frame of a rectangle inside the
    pad with area occlusion * L * W: either a strip across the pad from one
    edge, or a patch anywhere inside it."""
    if rng.random() < 0.5:
        if rng.random() < 0.5:  # strip across the width, from the front or back edge
            ln = occlusion * L
            x = (L - ln) / 2.0 * rng.choice([-1.0, 1.0])
            return x, 0.0, ln, W
        wd = occlusion * W
        y = (W - wd) / 2.0 * rng.choice([-1.0, 1.0])
        return 0.0, y, L, wd
    aspect = rng.uniform(0.6, 1.6)
    ln = min(L, math.sqrt(occlusion * L * W * aspect * L / W))
    wd = occlusion * L * W / ln
    if wd > W:
        wd = W
        ln = occlusion * L * W / wd
    x = rng.uniform(-(L - ln) / 2.0, (L - ln) / 2.0)
    y = rng.uniform(-(W - wd) / 2.0, (W - wd) / 2.0)
    return x, y, ln, wd


def _occluders_on_pad(site: SiteSpec, occlusion: float, pad_scale: float, L: float, W: float,
                      rng: np.random.Generator) -> list[tuple[OccluderSpec, float]]:
    """The occluders on the pad with the scale of each: the site's own (scaled
    with the pad), then one hiding ``occlusion`` of the pad's L x W area
    (placed and chosen from ``rng``, unscaled) when occlusion > 0."""
    out = [(o, pad_scale) for o in site.occluders]
    if occlusion > 0.0:
        x, y, ln, wd = _occluder_for(occlusion, L, W, rng)
        kind = OCCLUDER_KINDS[int(rng.integers(len(OCCLUDER_KINDS)))]
        out.append((OccluderSpec(kind=kind, x_m=x, y_m=y, length_m=ln, width_m=wd), 1.0))
    return out


def _clutter(site: SiteSpec, centre_ne: np.ndarray, L: float, W: float, rng: np.random.Generator) -> list[ObjectSpec]:
    """``site.clutter`` small random objects around the pad (centre_ne, size
    L x W), 2..clutter_radius_m away and clear of the pad, drawn from ``rng``."""
    objs = []
    for _ in range(site.clutter):
        r = rng.uniform(max(2.0, 0.75 * max(L, W)), site.clutter_radius_m)
        a = rng.uniform(0, 2 * math.pi)
        kind = ("box", "tarp", "drum")[int(rng.integers(3))]
        size = rng.uniform(0.15, 0.6, 2)
        objs.append(ObjectSpec(kind=kind, north_m=centre_ne[0] + r * math.cos(a), east_m=centre_ne[1] + r * math.sin(a),
                               length_m=float(size[0]), width_m=float(size[1]),
                               height_m=float(rng.uniform(0.1, 0.5)) if kind != "tarp" else 0.01,
                               yaw_deg=float(rng.uniform(0, 360)),
                               color_rgb=_CLUTTER_COLORS[int(rng.integers(len(_CLUTTER_COLORS)))]))
    return objs


def _checked_illumination(site: SiteSpec, illumination: float | None, occlusion: float, pad_scale: float) -> float:
    """The scene's illumination level (the override, else the site's), after
    checking build_scene's arguments; a bad one is a ConfigError."""
    if not isinstance(site, SiteSpec):
        raise HarnessError(f"build_scene needs a SiteSpec (use load_site), got {type(site).__name__}")
    illum = site.illumination if illumination is None else float(illumination)
    if not (1.0 <= illum <= 10.0):
        raise ConfigError(site.name or "<site>", "illumination", f"out of range: {illumination!r} (must be in 1..10)")
    if not (0.0 <= occlusion <= 0.9):
        raise ConfigError(site.name or "<site>", "occlusion", f"out of range: {occlusion!r} (must be in 0..0.9)")
    if not (pad_scale > 0.0 and math.isfinite(pad_scale)):
        raise ConfigError(site.name or "<site>", "pad_scale", f"must be > 0, got {pad_scale!r}")
    return illum


def _stream_state(g) -> int:
    """Identity of a stream's starting point, for Scene.key (0 when it has none)."""
    try:
        return int(g.bit_generator.state["state"]["state"])
    except (KeyError, TypeError, ValueError, AttributeError):
        return 0


def build_scene(
    site: SiteSpec,
    illumination: float | None = None,
    occlusion: float = 0.0,
    pad_scale: float = 1.0,
    rng: np.random.Generator | None = None,
    episode_rng: np.random.Generator | None = None,
    platform=None,
    platform_rng: np.random.Generator | None = None,
    duration_s: float = 120.0,
    obstacle=None,
) -> Scene:
    """Build a site's scene (numpy/OpenCV only, no OpenGL).

    illumination: overrides the site's level (1..10). occlusion: 0..0.9, adds
    an occluder lying on the pad hiding that share of its area (placement from
    ``rng``). pad_scale: multiplies the pad's length and width. rng: the
    scene's random stream (textures, clutter, occluder placement); None uses a
    fixed stream derived from the site name, so a scene is always reproducible.
    episode_rng: where given, the added occluder's placement comes from it
    instead of ``rng``. Episodes pass ``rng=None`` and their own stream here:
    a site is one physical place (its textures and clutter are the same in
    every episode and in the images its detector was fine-tuned on), while
    the occluder is part of the episode's conditions.
    platform: the pad's carrier (a PlatformSpec; None: on the ground); a
    moving one's motion comes from ``platform_rng`` (the episode's
    "platform" stream), its ground is wide enough for ``duration_s`` of its path. obstacle: the
    campaign's obstacles (harness.dynamics.obstacles.ObstaclePlacement; None: the site's only).
    The draws keep one order, on which every scene ever built depends: the texture
    seed from ``rng``, the occluder, the clutter (a carrier's parts, obstacles last).
    """
    illum = _checked_illumination(site, illumination, occlusion, pad_scale)
    if rng is None:
        rng = np.random.default_rng(zlib.crc32(site.name.encode()))
    key_seed = _stream_state(rng) if episode_rng is None else f"{_stream_state(rng)}/{_stream_state(episode_rng)}"
    pad = site.pad
    L, W, yaw, top, centre = _pad_geometry(pad, pad_scale)
    carrier = _carrier(platform, platform_rng, centre, yaw, (L, W), top)
    # the pad and what lies on it: in the world, or in the carrier's frame (centred, unrotated)
    at, at_yaw = (centre, yaw) if carrier is None else (np.zeros(2), 0.0)
    pad_corners = np.column_stack([rect_corners(at, L, W, at_yaw), np.full(4, -top)])

    tex = TextureStream(np.random.SeedSequence(int(rng.integers(2**63))))
    occluders = _occluders_on_pad(site, occlusion, pad_scale, L, W, rng if episode_rng is None else episode_rng)
    objects = list(site.distractors) + _clutter(site, centre, L, W, rng)
    meshes = ground_meshes(site.ground, tex, _ground_half_size_m(carrier, duration_s))
    on_pad, occ_tops = _pad_and_occluders(pad, at, L, W, at_yaw, top, occluders, tex)
    look_pads, ms = _objects(objects, pad, tex)
    meshes += on_pad + ms
    light = light_for(illum, site.sun_elevation_deg, site.sun_azimuth_deg, site.shadows)
    key = f"{site.name}|{illum}|{occlusion}|{pad_scale}|{key_seed}"
    centre3 = np.array([at[0], at[1], -top])
    solids, drawn = _obstacle_parts(site, obstacle, centre, (L, W), yaw, top, pad_corners, tex, carrier)
    meshes += drawn  # last: every texture drawn before them stays what it was
    key += f"|{obstacle}" if solids else ""
    if carrier is None:
        return Scene(site, light, pad_corners, (L, W), yaw, centre3, occ_tops, look_pads, meshes, float(occlusion), key,
                     obstacles=solids, solid_points=_solid_points(drawn))
    return _carrier_scene(site, light, carrier, (L, W), pad_corners, centre3, occ_tops, look_pads, meshes, on_pad,
                          tex, float(occlusion), f"{key}|{platform}")


def _obstacle_parts(site, placement, centre, size, yaw: float, top: float, pad_corners, tex, carrier):
    """(obstacles, their meshes) of a scene: the site's and the campaign's (none beside a moving carrier)."""
    solids = _obstacles(site, placement, centre, size, yaw, top, pad_corners)
    if solids and carrier is not None:
        raise HarnessError(f"site {site.name!r}: obstacles beside a moving carrier are not modelled")
    drawn = []
    for o, color in solids:
        drawn += obstacle_meshes(o, tex, color)
    return tuple(o for o, _ in solids), drawn


def _solid_points(drawn) -> tuple:
    """The vertices of each obstacle solid as drawn (its meshes ``<obstacle>.<k>[.top|.sides]`` together)."""
    groups: dict[str, list] = {}
    for m in drawn:
        groups.setdefault(".".join(m.name.split(".")[:2]), []).append(m.positions_m.astype(float))
    return tuple(np.vstack(v) for v in groups.values())


def scene_obstacles(site: SiteSpec, placement=None, pad_scale: float = 1.0) -> list:
    """The solid obstacles a scene of ``site`` would hold (``build_scene``'s),
    without building it: for checks before anything flies."""
    L, W, yaw, top, centre = _pad_geometry(site.pad, pad_scale)
    corners = np.column_stack([rect_corners(centre, L, W, yaw), np.full(4, -top)])
    return [o for o, _ in _obstacles(site, placement, centre, (L, W), yaw, top, corners)]


def _pad_geometry(pad, pad_scale: float) -> tuple:
    """(length m, width m, yaw rad, top's height m, centre (north, east) m) of a site's pad at ``pad_scale``."""
    return (pad.length_m * pad_scale, pad.width_m * pad_scale, math.radians(pad.yaw_deg), pad.top_m,
            np.array([pad.north_m, pad.east_m]))


def _obstacles(site: SiteSpec, placement, centre, size, yaw: float, top: float, pad_corners) -> list:
    """(Obstacle, colour) of the site's [[obstacles]] (standing on the pad's
    top where the centre is over the pad) and the campaign's placement."""
    from harness.dynamics.obstacles import make_obstacle, placed_obstacles
    from harness.verdict import pad_margin_m

    out = []
    for i, spec in enumerate(site.obstacles):
        c = (spec.north_m, spec.east_m)
        base = top if pad_margin_m(c, pad_corners) >= 0.0 else 0.0
        o = make_obstacle(f"{spec.kind}{i}", spec.kind, c, math.radians(spec.yaw_deg), spec.length_m, spec.width_m,
                          spec.height_m, base)
        out.append((o, spec.color_rgb))
    if placement is not None:
        out += [(o, None) for o in placed_obstacles(placement, centre, size, yaw, top, len(out))]
    return out


def _objects(objects, pad, tex) -> tuple[list[np.ndarray], list[MeshSpec]]:
    """The distractors' and clutter's meshes, and the top faces of the lookalike pads among them."""
    look_pads: list[np.ndarray] = []
    meshes: list[MeshSpec] = []
    for i, obj in enumerate(objects):
        ms = object_meshes(i, obj, pad, tex)
        if obj.kind == "lookalike":
            look_pads.append(ms[0].positions_m.astype(float))
        meshes += ms
    return look_pads, meshes


def _pad_and_occluders(pad, at, L: float, W: float, at_yaw: float, top: float, occluders,
                       tex) -> tuple[list[MeshSpec], list[np.ndarray]]:
    """The pad's meshes and those of the occluders lying on it, with the
    occluders' top faces: centred at ``at`` at yaw ``at_yaw``."""
    on_pad = pad_meshes(pad, at, L, W, at_yaw, tex)
    occ_tops: list[np.ndarray] = []
    for i, (occ, scale) in enumerate(occluders):  # stacked so they never z-fight
        ms = occluder_meshes(f"occluder{i}", occ, scale, at, at_yaw, top, 1 + i, tex)
        on_pad += ms
        occ_tops.append(ms[0].positions_m.astype(float))
    return on_pad, occ_tops


def _carrier(platform, rng, centre, yaw: float, size, top: float):
    """The Carrier of a moving platform (harness.dynamics.carrier), or None."""
    if platform is None or not platform.moving:
        return None
    from harness.dynamics.carrier import make_carrier

    return make_carrier(platform, centre, yaw, size, top, rng if rng is not None else np.random.default_rng(0))


def _ground_half_size_m(carrier, duration_s: float) -> float:
    """The ground's half size: the default, or wide enough for a carrier's path
    (chosen here: the view's 150 m beyond the farthest point of the path)."""
    from harness.camera.meshes import GROUND_HALF_SIZE_M

    if carrier is None:
        return GROUND_HALF_SIZE_M
    from harness.dynamics.carrier import path_extent_m

    return GROUND_HALF_SIZE_M + path_extent_m(carrier, duration_s)


def _carrier_scene(site, light, carrier, size, corners_c, centre_c, occ_c, look_pads, meshes, on_pad, tex,
                   occlusion: float, key: str) -> Scene:
    """The Scene of a pad on a moving carrier: the pad and its occluders (built
    in the carrier's frame) and the carrier's parts move; the geometry the
    Scene holds directly is the pad's at t = 0."""
    from harness.camera.carrier_scene import carrier_part_meshes, pose_matrix, transform

    parts = carrier_part_meshes(carrier.boxes, tex)
    T0 = pose_matrix(carrier.pose0)
    moving = frozenset(m.name for m in on_pad + parts)
    scene = Scene(site, light, transform(T0, corners_c), size, float(carrier.pose0.euler_rad[2]),
                  transform(T0, centre_c[None])[0], [transform(T0, o) for o in occ_c], look_pads,
                  meshes + parts, occlusion, key, carrier=carrier, moving=moving)
    scene._pad_c = (corners_c, centre_c, occ_c)
    return scene
