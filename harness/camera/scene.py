"""Landing sites (scenes/*.toml) and the scenes built from them, without OpenGL.

Frames and units: world NED with its origin at the landing-site centre on the
ground (z = 0 is the ground, heights are negative z); metres, degrees in the
site files, radians in code.

A site file is a ``SiteSpec`` in TOML (keys at the top level, ``[pad]``,
``[[distractors]]``, ``[[occluders]]``). ``build_scene`` turns a site into a
``Scene``: meshes with procedural textures (seeded by the Generator it is
given), the light, the pad's exact geometry, and ``Scene.truth`` (projection
plus analytic visible fraction, no rendering).

Pad corner order, everywhere in the harness: in the pad frame (x along the
pad's length, north at yaw 0; y along its width, east at yaw 0) the corners
are (+L/2, -W/2), (+L/2, +W/2), (-L/2, +W/2), (-L/2, -W/2) -- front-left,
front-right, back-right, back-left -- rotated by the pad yaw (clockwise from
north seen from above) and placed at the pad's top face.

Illumination 1 (very dark) .. 10 (full sun) is the light on the site as an
illuminance, lux(L) = 400 * 250 ** ((L - 1) / 9): 400 lx at 1 (a dark
overcast day), 1.85x per step, 100 klx at 10 (full sun) -- chosen here to span
the eight stops a landing camera meets outdoors. The scene's Light is
relative (1.0 on flat ground) and split between sky (ambient) and sun: the
sun's share grows from 30 % at level 1 (overcast, soft light) to 80 % at 10
(clear sky, hard shading and shadows where the site casts them) -- chosen
here. The renderer draws albedo * relative light * the exposure scale that
the camera's auto-exposure chose (harness.camera.sensor), clipped at 1 (a
saturated pixel); the sensor adds blur, noise and gamma. So dim light gives
noisy, low-contrast frames and bright light a well-exposed one, not a white
image.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from harness import paths
from harness.config import ConfigError, from_dict, read_toml, spec_field
from harness.errors import HarnessError
from harness.plugins import PRIOR_NAMES
from harness.types import CameraModel, FrameTruth, VehicleState
from harness.camera import textures
from harness.camera.sensor import CameraSpec
from harness.camera.textures import GROUND_KINDS, OCCLUDER_KINDS, PAD_KINDS
from harness.camera.truth import compute_truth

#: The shipped sites; with the user's (HARNESS_PATH) they are looked up through harness.paths.
SCENES_DIR = paths.SHIPPED_SCENES
OBJECT_KINDS = ("lookalike", "box", "tarp", "drum")
GROUND_HALF_SIZE_M = 150.0
MAT_HEIGHT_M = 0.02
OCCLUDER_THICKNESS_M = 0.01

_RGB = tuple[float, float, float]


@dataclass(frozen=True)
class PadSpec:
    """The landing pad (the target).

    kind: white (a plain white pad), helipad (dark pad with a white "H" in a
    circle), box (a cardboard box whose top is the pad), aruco (a white pad
    with an ArUco DICT_4X4_50 marker filling most of it, for the fiducial
    baseline).
    length_m along the pad's x (north at yaw 0), width_m along its y (east).
    height_m: top of the pad above the ground; None gives 0.02 m for mats and
    0.30 m for a box.
    north_m, east_m: pad centre in the site frame, m.
    """

    kind: str = spec_field("white", choices=PAD_KINDS)
    length_m: float = spec_field(1.0, lo=0.0, hi=20.0, lo_open=True)
    width_m: float = spec_field(1.0, lo=0.0, hi=20.0, lo_open=True)
    yaw_deg: float = spec_field(0.0, lo=-360.0, hi=360.0)
    height_m: float | None = spec_field(None, lo=0.0, hi=2.0, lo_open=True)
    north_m: float = spec_field(0.0, lo=-50.0, hi=50.0)
    east_m: float = spec_field(0.0, lo=-50.0, hi=50.0)
    color_rgb: tuple[float, float, float] | None = spec_field(None, lo=0.0, hi=1.0)
    aruco_id: int = spec_field(0, lo=0, hi=49)

    @property
    def top_m(self) -> float:
        if self.height_m is not None:
            return self.height_m
        return 0.30 if self.kind == "box" else MAT_HEIGHT_M


@dataclass(frozen=True)
class ObjectSpec:
    """Something else on the ground (a distractor).

    kind: lookalike (a pad like the target, of kind ``pad_kind`` or the
    target's own), box, tarp (a flat sheet), drum (an upright cylinder of
    diameter length_m).
    north_m, east_m: centre, m; yaw_deg: clockwise from north.
    """

    kind: str = spec_field("box", choices=OBJECT_KINDS)
    north_m: float = spec_field(0.0, lo=-100.0, hi=100.0)
    east_m: float = spec_field(0.0, lo=-100.0, hi=100.0)
    length_m: float = spec_field(0.5, lo=0.0, hi=20.0, lo_open=True)
    width_m: float = spec_field(0.5, lo=0.0, hi=20.0, lo_open=True)
    height_m: float = spec_field(0.3, lo=0.0, hi=5.0, lo_open=True)
    yaw_deg: float = spec_field(0.0, lo=-360.0, hi=360.0)
    color_rgb: tuple[float, float, float] | None = spec_field(None, lo=0.0, hi=1.0)
    pad_kind: str | None = spec_field(None, choices=PAD_KINDS + (None,))


@dataclass(frozen=True)
class OccluderSpec:
    """A flat object lying on the pad, hiding part of it.

    x_m, y_m: centre in the pad frame (x along the length, y along the width);
    yaw_deg relative to the pad; kind: cloth, plank or leaves.
    """

    kind: str = spec_field("cloth", choices=OCCLUDER_KINDS)
    x_m: float = spec_field(0.0, lo=-20.0, hi=20.0)
    y_m: float = spec_field(0.0, lo=-20.0, hi=20.0)
    length_m: float = spec_field(0.3, lo=0.0, hi=20.0, lo_open=True)
    width_m: float = spec_field(0.3, lo=0.0, hi=20.0, lo_open=True)
    yaw_deg: float = spec_field(0.0, lo=-360.0, hi=360.0)
    color_rgb: tuple[float, float, float] | None = spec_field(None, lo=0.0, hi=1.0)


@dataclass(frozen=True)
class SiteSpec:
    """A landing site: the pad, its ground, the light and what else is in view.

    illumination: 1 (very dark, 400 lx) .. 10 (full sun, 100 klx), see the module docstring.
    ground: grass, road (asphalt with a lane marking), dirt or plain (concrete).
    sun_elevation_deg / sun_azimuth_deg: where the sun is (azimuth clockwise
    from north). shadows: cast shadows from the sun (slower).
    clutter: number of small random objects (stones, boxes, sheets) scattered
    2..clutter_radius_m from the pad, placed by the scene's random stream.
    priors: what a landing stack may know about this site in advance
    (harness.plugins.PRIOR_NAMES); by default the pad's size, kind and height,
    which whoever laid the pad knows. Never its position.
    camera: the site's camera sensor ([camera] table, harness.camera.sensor.
    CameraSpec); a campaign's camera parameters override it.
    """

    name: str = ""
    description: str = ""
    illumination: float = spec_field(6.0, lo=1.0, hi=10.0)
    ground: str = spec_field("grass", choices=GROUND_KINDS)
    pad: PadSpec = field(default_factory=PadSpec)
    distractors: list[ObjectSpec] = field(default_factory=list)
    occluders: list[OccluderSpec] = field(default_factory=list)
    clutter: int = spec_field(0, lo=0, hi=200)
    clutter_radius_m: float = spec_field(6.0, lo=1.0, hi=50.0)
    sun_elevation_deg: float = spec_field(55.0, lo=5.0, hi=90.0)
    sun_azimuth_deg: float = spec_field(135.0, lo=-360.0, hi=360.0)
    shadows: bool = False
    priors: tuple[str, ...] = spec_field(PRIOR_NAMES, choices=PRIOR_NAMES)
    camera: CameraSpec = field(default_factory=CameraSpec)


def list_sites() -> list[str]:
    """Names of the site files in every scenes/ folder (HARNESS_PATH, then the shipped one), sorted."""
    return paths.site_names()


def load_site(name_or_path: str) -> SiteSpec:
    """A site by name (a file in a scenes/ folder, harness.paths) or by path to a .toml file.

    An unknown name is a HarnessError listing the known sites; a bad value in
    the file is a ConfigError naming the file and the key.
    """
    s = str(name_or_path)
    p = Path(s)
    if not (s.endswith(".toml") or "/" in s):
        p = paths.site_file(s)
        if p is None:
            raise HarnessError(f"unknown site {s!r}; known sites: {', '.join(list_sites())}")
    elif not p.is_file():
        raise HarnessError(f"site file not found: {s!r}")
    data = read_toml(p)
    data.setdefault("name", p.stem)
    return from_dict(SiteSpec, data, source=p.name)


# --- meshes ------------------------------------------------------------------
@dataclass
class MeshSpec:
    """One textured triangle mesh in world NED (what the renderer uploads).

    positions_m (N,3), normals (N,3) unit, uv (N,2) texture coordinates,
    faces (M,3) vertex indices, texture (h,w,3) uint8 or a LazyTexture that
    makes it on first use (``image()``), is_pad: the pad's top face (the
    segmentation's target).
    """

    name: str
    positions_m: np.ndarray
    normals: np.ndarray
    uv: np.ndarray
    faces: np.ndarray
    texture: np.ndarray
    is_pad: bool = False
    macro: float = 0.0  # strength of the large-scale brightness variation (breaks up a tiled ground)

    def image(self) -> np.ndarray:
        """The texture as an (h, w, 3) uint8 array (made now if it is lazy)."""
        if isinstance(self.texture, LazyTexture):
            self.texture = self.texture()
        return self.texture


class LazyTexture:
    """A procedural texture made on first use from its own seeded stream.

    Image-free episodes (oracle, GPS) build scenes for their geometry and
    ground truth only; making the textures (about 0.1-0.2 s a scene, mostly
    the ground) only when a renderer uploads them keeps those episodes fast.
    Each texture has its own child SeedSequence, spawned in a fixed order at
    build time, so the image does not depend on when or whether the others
    are made.
    """

    RNG = object()  # placeholder for the texture's generator among the arguments

    def __init__(self, fn, args: tuple, kwargs: dict, seed: np.random.SeedSequence):
        self.fn, self.args, self.kwargs, self.seed = fn, args, kwargs, seed

    def __call__(self) -> np.ndarray:
        rng = np.random.default_rng(self.seed)
        args = [rng if a is LazyTexture.RNG else a for a in self.args]
        return self.fn(*args, **self.kwargs)


def _lane_marking(rng: np.random.Generator, east_m: float = 2.6, width_m: float = 0.12, dash_m: float = 3.0,
                  gap_m: float = 6.0, extent_m: float = 90.0) -> MeshSpec:
    """A dashed white lane line along north at ``east_m`` (road sites), 3 mm above the asphalt."""
    pos, faces = [], []
    n0 = -extent_m + rng.uniform(0.0, dash_m + gap_m)
    while n0 < extent_m:
        k = len(pos)
        w = width_m / 2.0
        pos += [[n0 + dash_m, east_m - w, -0.003], [n0 + dash_m, east_m + w, -0.003],
                [n0, east_m + w, -0.003], [n0, east_m - w, -0.003]]
        faces += [[k, k + 1, k + 2], [k, k + 2, k + 3]]
        n0 += dash_m + gap_m
    n = len(pos)
    uv = np.tile(_TOP_UV, (n // 4, 1))
    return MeshSpec("lane", np.array(pos, np.float32), np.tile(np.float32([0, 0, -1]), (n, 1)),
                    uv.astype(np.float32), np.array(faces, np.uint32),
                    textures.box_side_texture((0.80, 0.78, 0.70), rng, 32))


def _rot2(yaw_rad: float) -> np.ndarray:
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array([[c, -s], [s, c]])


def rect_corners(center_ne, length_m: float, width_m: float, yaw_rad: float) -> np.ndarray:
    """(4, 2) north/east corners in the harness's pad corner order."""
    L2, W2 = length_m / 2.0, width_m / 2.0
    local = np.array([[L2, -W2], [L2, W2], [-L2, W2], [-L2, -W2]])
    return local @ _rot2(yaw_rad).T + np.asarray(center_ne, float)


def _quad(corners_w: np.ndarray, normal, uv, name, texture, is_pad=False) -> MeshSpec:
    return MeshSpec(
        name,
        np.asarray(corners_w, np.float32),
        np.tile(np.asarray(normal, np.float32), (4, 1)),
        np.asarray(uv, np.float32),
        np.array([[0, 1, 2], [0, 2, 3]], np.uint32),
        texture,
        is_pad,
    )


# uv of a top face in corner order: u along +y (width), v = 1 at the +x edge
_TOP_UV = np.array([[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]])


def _box_meshes(name, center_ne, L, W, yaw, z_bottom, z_top, top_tex, side_tex, top_is_pad=False) -> list[MeshSpec]:
    """A box: its top face (own texture) and its four sides (one mesh)."""
    c2 = rect_corners(center_ne, L, W, yaw)
    top = np.column_stack([c2, np.full(4, z_top)])
    out = [_quad(top, (0, 0, -1), _TOP_UV, name + ".top", top_tex, top_is_pad)]
    if z_bottom - z_top > 1e-6:
        pos, nrm, uv, faces = [], [], [], []
        for i in range(4):
            a, b = c2[i], c2[(i + 1) % 4]
            e = b - a
            n = np.array([e[1], -e[0], 0.0]) / (np.linalg.norm(e) + 1e-12)
            if n[:2] @ (a - np.asarray(center_ne)) < 0:
                n = -n
            k = len(pos)
            pos += [[*a, z_top], [*b, z_top], [*b, z_bottom], [*a, z_bottom]]
            nrm += [n] * 4
            uv += [[0, 1], [1, 1], [1, 0], [0, 0]]
            faces += [[k, k + 1, k + 2], [k, k + 2, k + 3]]
        out.append(
            MeshSpec(name + ".sides", np.array(pos, np.float32), np.array(nrm, np.float32),
                     np.array(uv, np.float32), np.array(faces, np.uint32), side_tex)
        )
    return out


def _drum_meshes(name, center_ne, diameter, height, tex, segments: int = 16) -> list[MeshSpec]:
    r = diameter / 2.0
    ang = np.linspace(0.0, 2 * math.pi, segments, endpoint=False)
    ring = np.column_stack([np.cos(ang), np.sin(ang)]) * r + np.asarray(center_ne)
    pos, nrm, uv, faces = [], [], [], []
    for i in range(segments):
        j = (i + 1) % segments
        k = len(pos)
        for p, q in ((ring[i], ring[j]),):
            n_i = np.array([math.cos(ang[i]), math.sin(ang[i]), 0.0])
            n_j = np.array([math.cos(ang[j]), math.sin(ang[j]), 0.0])
            pos += [[*p, -height], [*q, -height], [*q, 0.0], [*p, 0.0]]
            nrm += [n_i, n_j, n_j, n_i]
            uv += [[0, 1], [1, 1], [1, 0], [0, 0]]
            faces += [[k, k + 1, k + 2], [k, k + 2, k + 3]]
    c = len(pos)
    pos.append([*center_ne, -height])
    nrm.append([0, 0, -1])
    uv.append([0.5, 0.5])
    for i in range(segments):
        pos.append([*ring[i], -height])
        nrm.append([0, 0, -1])
        uv.append([0.5 + 0.5 * math.cos(ang[i]), 0.5 + 0.5 * math.sin(ang[i])])
    for i in range(segments):
        faces.append([c, c + 1 + i, c + 1 + (i + 1) % segments])
    return [MeshSpec(name, np.array(pos, np.float32), np.array(nrm, np.float32), np.array(uv, np.float32),
                     np.array(faces, np.uint32), tex)]


# chosen here (module docstring): the illuminance of each level and the sun's share of the light
LUX_LEVEL_1, LUX_LEVEL_10 = 400.0, 100_000.0
SUN_SHARE_LEVEL_1, SUN_SHARE_LEVEL_10 = 0.3, 0.8


def illuminance_lux(illumination: float) -> float:
    """The site's illuminance at an illumination level 1..10, lux."""
    return LUX_LEVEL_1 * (LUX_LEVEL_10 / LUX_LEVEL_1) ** ((float(illumination) - 1.0) / 9.0)


@dataclass
class Light:
    """Scene light, relative: ambient_rgb (sky irradiance per channel) plus the
    sun (direction of travel in NED, unit, pointing down-ish; intensity) sum
    to 1.0 on flat ground. illuminance_lux is the absolute level the camera's
    exposure works against."""

    illumination: float
    ambient_rgb: np.ndarray
    sun_dir_ned: np.ndarray
    sun_intensity: float
    shadows: bool = False
    illuminance_lux: float = 0.0


def light_for(illumination: float, sun_elevation_deg: float, sun_azimuth_deg: float, shadows: bool = False) -> Light:
    """The illumination-level mapping of the module docstring."""
    if not 1.0 <= illumination <= 10.0:
        raise ConfigError("<scene>", "illumination", f"out of range: {illumination!r} (must be in 1..10)")
    sun = SUN_SHARE_LEVEL_1 + (SUN_SHARE_LEVEL_10 - SUN_SHARE_LEVEL_1) * (illumination - 1.0) / 9.0
    el, az = math.radians(sun_elevation_deg), math.radians(sun_azimuth_deg)
    to_sun = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), -math.sin(el)])
    return Light(float(illumination), np.full(3, 1.0 - sun), -to_sun, sun / math.sin(el), shadows,
                 illuminance_lux(illumination))


@dataclass
class Scene:
    """A built landing site: geometry, textures, light and exact pad geometry.

    pad_corners_ned_m: (4, 3) corners of the pad's top face in world NED, in
    the harness corner order (module docstring). pad_size_m: (length, width)
    after pad_scale. occluder_tops_ned_m: (4, 3) top faces of the occluders
    lying on the pad. meshes: what the renderer draws. key: a stable identity
    of how the scene was built (site, overrides and texture seed).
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

    @property
    def illumination(self) -> float:
        return self.light.illumination

    def truth(self, camera: CameraModel, state: VehicleState) -> FrameTruth:
        """Exact ground truth of the pad for a camera on a vehicle in ``state``."""
        return compute_truth(camera, state, self.pad_corners_ned_m, self.occluder_tops_ned_m)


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


_CLUTTER_COLORS = ((0.45, 0.44, 0.42), (0.55, 0.40, 0.25), (0.20, 0.30, 0.55), (0.60, 0.58, 0.20), (0.35, 0.35, 0.38))


def build_scene(
    site: SiteSpec,
    illumination: float | None = None,
    occlusion: float = 0.0,
    pad_scale: float = 1.0,
    rng: np.random.Generator | None = None,
    episode_rng: np.random.Generator | None = None,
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
    """
    if not isinstance(site, SiteSpec):
        raise HarnessError(f"build_scene needs a SiteSpec (use load_site), got {type(site).__name__}")
    illum = site.illumination if illumination is None else float(illumination)
    if not (1.0 <= illum <= 10.0):
        raise ConfigError(site.name or "<site>", "illumination", f"out of range: {illumination!r} (must be in 1..10)")
    if not (0.0 <= occlusion <= 0.9):
        raise ConfigError(site.name or "<site>", "occlusion", f"out of range: {occlusion!r} (must be in 0..0.9)")
    if not (pad_scale > 0.0 and math.isfinite(pad_scale)):
        raise ConfigError(site.name or "<site>", "pad_scale", f"must be > 0, got {pad_scale!r}")
    if rng is None:
        rng = np.random.default_rng(zlib.crc32(site.name.encode()))
    def _state(g) -> int:  # identity of a stream's starting point, for Scene.key
        try:
            return int(g.bit_generator.state["state"]["state"])
        except (KeyError, TypeError, ValueError, AttributeError):
            return 0

    key_seed = _state(rng)
    occ_rng = rng if episode_rng is None else episode_rng
    if episode_rng is not None:
        key_seed = f"{key_seed}/{_state(episode_rng)}"
    pad = site.pad
    L, W = pad.length_m * pad_scale, pad.width_m * pad_scale
    yaw = math.radians(pad.yaw_deg)
    top = pad.top_m
    centre = np.array([pad.north_m, pad.east_m])
    corners2 = rect_corners(centre, L, W, yaw)
    pad_corners = np.column_stack([corners2, np.full(4, -top)])

    tex_seq = np.random.SeedSequence(int(rng.integers(2**63)))
    tex_rng = LazyTexture.RNG

    def lazy(fn, *args, **kwargs) -> LazyTexture:
        return LazyTexture(fn, args, kwargs, tex_seq.spawn(1)[0])
    meshes: list[MeshSpec] = []
    tile = textures.GROUND_TILE_M[site.ground]
    g = GROUND_HALF_SIZE_M
    ground_c = np.array([[g, -g, 0.0], [g, g, 0.0], [-g, g, 0.0], [-g, -g, 0.0]])
    ground_uv = np.column_stack([ground_c[:, 1], ground_c[:, 0]]) / tile
    ground = _quad(ground_c, (0, 0, -1), ground_uv, "ground", lazy(textures.ground_texture, site.ground, tex_rng))
    ground.macro = 1.0
    meshes.append(ground)
    if site.ground == "road":
        meshes.append(_lane_marking(np.random.default_rng(tex_seq.spawn(1)[0])))

    side_rgb = {"white": (0.85, 0.85, 0.83), "helipad": (0.16, 0.22, 0.35), "box": (0.55, 0.41, 0.26),
                "aruco": (0.85, 0.85, 0.83)}
    pad_tex = lazy(textures.pad_texture, pad.kind, L, W, tex_rng, pad.aruco_id, pad.color_rgb)
    meshes += _box_meshes("pad", centre, L, W, yaw, 0.0, -top, pad_tex,
                          lazy(textures.box_side_texture, pad.color_rgb or side_rgb[pad.kind], tex_rng), top_is_pad=True)

    occ_tops: list[np.ndarray] = []
    occ_specs = list(site.occluders)
    if occlusion > 0.0:
        x, y, ln, wd = _occluder_for(occlusion, L, W, occ_rng)
        kind = OCCLUDER_KINDS[int(occ_rng.integers(len(OCCLUDER_KINDS)))]
        occ_specs.append(OccluderSpec(kind=kind, x_m=x, y_m=y, length_m=ln, width_m=wd))
    for i, o in enumerate(occ_specs):
        c_ne = centre + _rot2(yaw) @ np.array([o.x_m, o.y_m]) * (pad_scale if i < len(site.occluders) else 1.0)
        s = pad_scale if i < len(site.occluders) else 1.0
        oyaw = yaw + math.radians(o.yaw_deg)
        z_top = -top - OCCLUDER_THICKNESS_M * (1 + i)  # stacked so they never z-fight
        tex = lazy(textures.occluder_texture, o.kind, o.length_m * s, o.width_m * s, tex_rng, o.color_rgb)
        ms = _box_meshes(f"occluder{i}", c_ne, o.length_m * s, o.width_m * s, oyaw, -top, z_top, tex,
                         lazy(textures.box_side_texture, (0.3, 0.25, 0.2), tex_rng, 16))
        meshes += ms
        occ_tops.append(ms[0].positions_m.astype(float))

    look_pads: list[np.ndarray] = []
    objs = list(site.distractors)
    for _ in range(site.clutter):
        r = rng.uniform(max(2.0, 0.75 * max(L, W)), site.clutter_radius_m)
        a = rng.uniform(0, 2 * math.pi)
        kind = ("box", "tarp", "drum")[int(rng.integers(3))]
        size = rng.uniform(0.15, 0.6, 2)
        objs.append(ObjectSpec(kind=kind, north_m=centre[0] + r * math.cos(a), east_m=centre[1] + r * math.sin(a),
                               length_m=float(size[0]), width_m=float(size[1]),
                               height_m=float(rng.uniform(0.1, 0.5)) if kind != "tarp" else 0.01,
                               yaw_deg=float(rng.uniform(0, 360)),
                               color_rgb=_CLUTTER_COLORS[int(rng.integers(len(_CLUTTER_COLORS)))]))
    for i, o in enumerate(objs):
        c_ne = np.array([o.north_m, o.east_m])
        oyaw = math.radians(o.yaw_deg)
        color = o.color_rgb or (0.55, 0.41, 0.26)
        if o.kind == "lookalike":
            kind = o.pad_kind or pad.kind
            h = top if kind == pad.kind else (0.30 if kind == "box" else MAT_HEIGHT_M)
            tex = lazy(textures.pad_texture, kind, o.length_m, o.width_m, tex_rng, pad.aruco_id, o.color_rgb)
            ms = _box_meshes(f"lookalike{i}", c_ne, o.length_m, o.width_m, oyaw, 0.0, -h, tex,
                             lazy(textures.box_side_texture, o.color_rgb or side_rgb[kind], tex_rng))
            look_pads.append(ms[0].positions_m.astype(float))
        elif o.kind == "box":
            top_tex = lazy(textures.box_side_texture, color, tex_rng, 64)
            ms = _box_meshes(f"box{i}", c_ne, o.length_m, o.width_m, oyaw, 0.0, -o.height_m, top_tex,
                             lazy(textures.box_side_texture, np.asarray(color) * 0.85, tex_rng))
        elif o.kind == "tarp":
            tex = lazy(textures.occluder_texture, "cloth", o.length_m, o.width_m, tex_rng, o.color_rgb or (0.2, 0.3, 0.55))
            ms = _box_meshes(f"tarp{i}", c_ne, o.length_m, o.width_m, oyaw, 0.0, -min(o.height_m, 0.01), tex,
                             lazy(textures.box_side_texture, (0.2, 0.2, 0.2), tex_rng, 16))
        else:
            ms = _drum_meshes(f"drum{i}", c_ne, o.length_m, o.height_m, lazy(textures.box_side_texture, color, tex_rng))
        meshes += ms

    light = light_for(illum, site.sun_elevation_deg, site.sun_azimuth_deg, site.shadows)
    key = f"{site.name}|{illum}|{occlusion}|{pad_scale}|{key_seed}"
    return Scene(site, light, pad_corners, (L, W), yaw, np.array([centre[0], centre[1], -top]), occ_tops,
                 look_pads, meshes, float(occlusion), key)
