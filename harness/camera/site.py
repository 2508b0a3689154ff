"""Landing sites: the schema of a site file (scenes/*.toml) and where sites are found.

Frames and units: the site frame is world NED with its origin at the
landing-site centre on the ground (z = 0 is the ground, heights are negative
z); metres; angles in degrees in the site files (yaw clockwise from north
seen from above), radians in code.

A site file is a ``SiteSpec`` in TOML (keys at the top level, ``[pad]``,
``[[distractors]]``, ``[[occluders]]``, ``[[obstacles]]``, ``[camera]``). ``load_site`` reads and
validates one; harness.camera.scene.build_scene turns it into a Scene. Sites
are found by name through harness.paths: the scenes/ folders of
HARNESS_PATH first, then the shipped sites.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from pathlib import Path

from harness import paths
from harness.camera.sensor import CameraSpec
from harness.camera.textures import GROUND_KINDS, OCCLUDER_KINDS, PAD_KINDS, SEA_KINDS
from harness.config import from_dict, read_toml, spec_field
from harness.dynamics.obstacles import OBSTACLE_KINDS
from harness.dynamics.platform_spec import PlatformSpec
from harness.errors import HarnessError
from harness.plugins import PRIOR_NAMES

#: The shipped sites; with the user's (HARNESS_PATH) they are looked up through harness.paths.
SCENES_DIR = paths.SHIPPED_SCENES
OBJECT_KINDS = ("lookalike", "box", "tarp", "drum")
#: Height of a mat pad's top above the ground, m (the default of every kind but a box).
MAT_HEIGHT_M = 0.02
#: Height of a box pad's top above the ground, m (its default).
BOX_HEIGHT_M = 0.30


def default_top_m(kind: str) -> float:
    """Height of a pad's top above the ground when its file gives none, m."""
    return BOX_HEIGHT_M if kind == "box" else MAT_HEIGHT_M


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
        return default_top_m(self.kind)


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
class ObstacleSpec:
    """A solid obstacle standing in the site (harness.dynamics.obstacles):
    rendered, in the truth, and something the vehicle can hit.

    kind: pole (a mast or lamp post), tree (trunk and canopy), car, person,
    wall (a fence or low wall) or box (debris). north_m, east_m: its centre in
    the site frame, m; yaw_deg: clockwise from north (a block's length axis).
    length_m, width_m, height_m: its size, m (None: the kind's own,
    harness.dynamics.obstacles.DEFAULT_SIZE_M; a pole's, a person's and a
    tree's canopy's diameter is the larger of length and width). It stands on
    the pad's top where its centre is over the pad, else on the ground.
    """

    kind: str = spec_field("pole", choices=OBSTACLE_KINDS)
    north_m: float = spec_field(0.0, lo=-100.0, hi=100.0)
    east_m: float = spec_field(0.0, lo=-100.0, hi=100.0)
    yaw_deg: float = spec_field(0.0, lo=-360.0, hi=360.0)
    length_m: float | None = spec_field(None, lo=0.0, hi=30.0, lo_open=True)
    width_m: float | None = spec_field(None, lo=0.0, hi=30.0, lo_open=True)
    height_m: float | None = spec_field(None, lo=0.0, hi=30.0, lo_open=True)
    color_rgb: tuple[float, float, float] | None = spec_field(None, lo=0.0, hi=1.0)


@dataclass(frozen=True)
class SiteSpec:
    """A landing site: the pad, its ground, the light and what else is in view.

    illumination: 1 (very dark, 400 lx) .. 10 (full sun, 100 klx), see
    harness.camera.light.
    ground: grass, road (asphalt with a lane marking), dirt, plain (concrete)
    or sea (open water, for a ship's site).
    sun_elevation_deg / sun_azimuth_deg: where the sun is (azimuth clockwise
    from north). shadows: cast shadows from the sun (slower).
    clutter: number of small random objects (stones, boxes, sheets) scattered
    2..clutter_radius_m from the pad, placed by the scene's random stream.
    priors: what a landing stack may know about this site in advance
    (harness.plugins.PRIOR_NAMES); by default the pad's size, kind and height,
    which whoever laid the pad knows. Never its position.
    camera: the site's camera sensor ([camera] table, harness.camera.sensor.
    CameraSpec); a campaign's camera parameters override it.
    platform: the pad's carrier ([platform] table, harness.dynamics.
    platform_spec.PlatformSpec): static (on the ground), a truck or a ship; a
    campaign's platform parameters override it.
    obstacles: solid obstacles ([[obstacles]], ObstacleSpec); a campaign's
    obstacle parameters add more (harness.dynamics.obstacles.ObstaclePlacement).
    """

    name: str = ""
    description: str = ""
    illumination: float = spec_field(6.0, lo=1.0, hi=10.0)
    ground: str = spec_field("grass", choices=GROUND_KINDS + SEA_KINDS)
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
    platform: PlatformSpec = field(default_factory=PlatformSpec)
    obstacles: list[ObstacleSpec] = spec_field(default_factory=list, since="obstacles")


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
    st = p.stat()
    return _parsed_site(str(p.resolve()), st.st_mtime_ns, st.st_size)


@functools.lru_cache(maxsize=64)
def _parsed_site(path: str, mtime_ns: int, size: int) -> SiteSpec:
    """The site of a file, parsed once per version of it (a SiteSpec is
    frozen; keyed by the file's mtime and size, so an edited file is read
    again): a campaign builds every episode's scene from its site."""
    p = Path(path)
    data = read_toml(p)
    data.setdefault("name", p.stem)
    return from_dict(SiteSpec, data, source=p.name)
