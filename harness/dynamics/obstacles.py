"""Solid obstacles: their shapes, the airframe that can touch them, and the clearance between the two.

Frames and units: world NED with its origin at the site centre on the ground
(heights above the ground are -z); metres; yaw in radians clockwise from
north. Sizes in the specs are metres, angles in degrees.

An obstacle is one or more convex solids (``Cylinder`` upright, ``Block`` a
yawed box, ``Ball``), each with an exact signed distance (negative inside).
The airframe is the vehicle's four rotor disks and its centre body, sampled
as points in body axes (``airframe_points_frd_m``); its clearance to an
obstacle is the smallest signed distance of those points, so a touch is a
clearance of zero or less. The sampling puts points on each disk's rim every
15 degrees, so the clearance is exact to within 1.1 mm of the rim's chord
(0.127 m x (1 - cos 7.5 deg)) and no point of the airframe reaches further
than the disks and the body do.

``ObstacleField`` is what the flight checks at the physics rate: a bound in
plain floats first (the horizontal and vertical gap between the CG and each
solid's bounding cylinder, less the airframe's reach), and the exact test
only where that bound could be the new minimum. The skids are not part of
the airframe: they stand on an obstacle's flat top (its ``Surface``,
harness.dynamics.flight), which is how a vehicle comes to rest on one.

``ObstaclePlacement`` is the campaign's obstacle (``obstacle*`` parameters):
its kind, how many, how far from the pad's edge, at what bearing and height,
or one standing on the pad (a blocked pad).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from harness.config import spec_field
from harness.frames import R_WB_from_euler

OBSTACLE_KINDS = ("pole", "tree", "car", "person", "wall", "box")
#: Chosen here (length, width, height, m) where a site gives none: a lamp post
#: or mast 15 cm across and 6 m tall; a small tree with a 3 m canopy, 5 m tall;
#: a mid-size car; a standing adult; a garden wall or fence 3 m long; a parcel
#: or piece of debris.
DEFAULT_SIZE_M = {
    "pole": (0.15, 0.15, 6.0), "tree": (3.0, 3.0, 5.0), "car": (4.5, 1.8, 1.5),
    "person": (0.5, 0.5, 1.75), "wall": (3.0, 0.2, 1.2), "box": (0.5, 0.5, 0.4),
}
#: Kinds with a flat top the skids can stand on (a Surface of the flight).
SOLID_TOP_KINDS = ("car", "wall", "box")
#: Chosen here: a tree's trunk, 0.3 m across, up to its canopy's centre.
TREE_TRUNK_DIAMETER_M = 0.3
#: The F450's 10-inch propellers (aircraft/f450/f450.xml): each rotor disk's radius, m.
ROTOR_RADIUS_M = 0.127
#: The F450's centre body, 0.15 x 0.15 x 0.10 m (aircraft/f450/f450.xml), half sizes along F, R, D, m.
BODY_HALF_M = (0.075, 0.075, 0.05)
#: Chosen here: points on each rotor disk's rim (every 15 degrees: the chord error is under 1.1 mm) and on
#: a ring at half its radius.
RIM_POINTS = 24
INNER_POINTS = 8


@dataclass(frozen=True)
class Cylinder:
    """An upright cylinder: centre (north, east) m, radius m, base and top heights above the ground, m."""

    centre_ne: tuple[float, float]
    radius_m: float
    base_m: float
    top_m: float

    def distance_m(self, p: np.ndarray) -> np.ndarray:
        """Signed distance of world points (N, 3) NED, m: negative inside."""
        dr = np.hypot(p[:, 0] - self.centre_ne[0], p[:, 1] - self.centre_ne[1]) - self.radius_m
        h = -p[:, 2]
        dz = np.maximum(self.base_m - h, h - self.top_m)
        return _outside_inside(np.stack([dr, dz], axis=1))

    @property
    def bound(self) -> tuple[float, float, float, float, float]:
        """(north, east, radius, base, top) of a vertical cylinder holding the solid."""
        return (*self.centre_ne, self.radius_m, self.base_m, self.top_m)


@dataclass(frozen=True)
class Block:
    """A box standing upright: centre (north, east) m, length along its yaw, width across, yaw rad,
    base and top heights above the ground, m."""

    centre_ne: tuple[float, float]
    length_m: float
    width_m: float
    yaw_rad: float
    base_m: float
    top_m: float

    def distance_m(self, p: np.ndarray) -> np.ndarray:
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        dn, de = p[:, 0] - self.centre_ne[0], p[:, 1] - self.centre_ne[1]
        x = np.abs(c * dn + s * de) - 0.5 * self.length_m
        y = np.abs(-s * dn + c * de) - 0.5 * self.width_m
        h = -p[:, 2]
        z = np.maximum(self.base_m - h, h - self.top_m)
        return _outside_inside(np.stack([x, y, z], axis=1))

    @property
    def bound(self) -> tuple[float, float, float, float, float]:
        return (*self.centre_ne, 0.5 * math.hypot(self.length_m, self.width_m), self.base_m, self.top_m)

    def outline_ne_m(self) -> np.ndarray:
        """The top's corners (4, 2), north-east, m."""
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        hl, hw = 0.5 * self.length_m, 0.5 * self.width_m
        local = np.array([[hl, -hw], [hl, hw], [-hl, hw], [-hl, -hw]])
        return local @ np.array([[c, s], [-s, c]]) + np.asarray(self.centre_ne)


@dataclass(frozen=True)
class Ball:
    """A sphere: centre (north, east) m, centre height above the ground m, radius m."""

    centre_ne: tuple[float, float]
    centre_height_m: float
    radius_m: float

    def distance_m(self, p: np.ndarray) -> np.ndarray:
        c = np.array([self.centre_ne[0], self.centre_ne[1], -self.centre_height_m])
        return np.linalg.norm(p - c, axis=1) - self.radius_m

    @property
    def bound(self) -> tuple[float, float, float, float, float]:
        h, r = self.centre_height_m, self.radius_m
        return (*self.centre_ne, r, h - r, h + r)


def _outside_inside(d: np.ndarray) -> np.ndarray:
    """The signed distance of a convex solid from its per-axis gaps (N, k): the
    length of the positive gaps outside, the largest (negative) gap inside."""
    return np.linalg.norm(np.maximum(d, 0.0), axis=1) + np.minimum(d.max(axis=1), 0.0)


@dataclass(frozen=True)
class Obstacle:
    """One obstacle: its name (``pole0``, unique in a scene), kind, the solids it is made of, and its
    flat top the skids can stand on (a Block; None for a pole, a tree or a person)."""

    name: str
    kind: str
    solids: tuple
    top: Block | None = None


def make_obstacle(name: str, kind: str, centre_ne, yaw_rad: float = 0.0, length_m: float | None = None,
                  width_m: float | None = None, height_m: float | None = None, base_m: float = 0.0) -> Obstacle:
    """The solids of an obstacle of ``kind`` standing at ``centre_ne`` on a
    surface ``base_m`` above the ground; sizes None take DEFAULT_SIZE_M."""
    dl, dw, dh = DEFAULT_SIZE_M[kind]
    L, W, H = length_m or dl, width_m or dw, height_m or dh
    c = (float(centre_ne[0]), float(centre_ne[1]))
    top = base_m + H
    if kind in ("pole", "person"):
        return Obstacle(name, kind, (Cylinder(c, 0.5 * max(L, W), base_m, top),))
    if kind == "tree":
        r = 0.5 * max(L, W)
        centre_h = max(top - r, base_m + r)
        trunk = Cylinder(c, 0.5 * min(TREE_TRUNK_DIAMETER_M, max(L, W)), base_m, centre_h)
        return Obstacle(name, kind, (trunk, Ball(c, centre_h, r)))
    block = Block(c, L, W, float(yaw_rad), base_m, top)
    return Obstacle(name, kind, (block,), block if kind in SOLID_TOP_KINDS else None)


def airframe_points_frd_m(hubs_frd_m: np.ndarray) -> np.ndarray:
    """Points of the airframe in body axes (FRD, m): each rotor disk (in the
    body's x-y plane at its hub: the hub, a ring at half the radius, the rim)
    and the centre body's corners and face centres."""
    hubs = np.asarray(hubs_frd_m, float)
    pts = [hubs]
    for n, frac in ((INNER_POINTS, 0.5), (RIM_POINTS, 1.0)):
        a = np.arange(n) * (2.0 * math.pi / n)
        ring = np.column_stack([np.cos(a), np.sin(a), np.zeros(n)]) * (ROTOR_RADIUS_M * frac)
        pts += [hub + ring for hub in hubs]
    hx, hy, hz = BODY_HALF_M
    corners = np.array([[sx * hx, sy * hy, sz * hz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    faces = np.array([[hx, 0, 0], [-hx, 0, 0], [0, hy, 0], [0, -hy, 0], [0, 0, hz], [0, 0, -hz]])
    return np.vstack(pts + [corners, faces])


class ObstacleField:
    """The obstacles of a scene against one airframe (``airframe_points_frd_m``)."""

    def __init__(self, obstacles, airframe_frd_m: np.ndarray):
        self.obstacles = tuple(obstacles)
        self.points_frd_m = np.asarray(airframe_frd_m, float)
        self.reach_m = float(np.linalg.norm(self.points_frd_m, axis=1).max())
        self._bounds = [(o, s, s.bound) for o in self.obstacles for s in o.solids]

    def lower_bound_m(self, pos_ned_m) -> float:
        """A bound below the clearance at CG position ``pos_ned_m`` whatever the attitude, m."""
        n, e, d = float(pos_ned_m[0]), float(pos_ned_m[1]), float(pos_ned_m[2])
        h = -d
        best = math.inf
        for _, _, (cn, ce, r, base, top) in self._bounds:
            gap_h = math.hypot(n - cn, e - ce) - r
            gap_v = base - h if h < base else (h - top if h > top else 0.0)
            g = math.hypot(max(gap_h, 0.0), max(gap_v, 0.0)) - self.reach_m
            best = min(best, g)
        return best

    def clearance_m(self, pos_ned_m, R_WB: np.ndarray) -> tuple[float, str]:
        """(clearance m, the nearest obstacle's name): the smallest signed
        distance of the airframe's points at CG position ``pos_ned_m`` with
        attitude ``R_WB`` (world from body) to any obstacle."""
        pts = self.points_frd_m @ np.asarray(R_WB, float).T + np.asarray(pos_ned_m, float)
        best, name = math.inf, ""
        for o in self.obstacles:
            d = min(float(s.distance_m(pts).min()) for s in o.solids)
            if d < best:
                best, name = d, o.name
        return best, name

    def kind_of(self, name: str) -> str:
        return next(o.kind for o in self.obstacles if o.name == name)


@dataclass(frozen=True)
class ObstaclePlacement:
    """The campaign's obstacle (the ``obstacle*`` parameters), placed around the pad.

    kind: none (no obstacle) or one of OBSTACLE_KINDS. count: how many, at
    bearings spread evenly from bearing_deg. distance_m: the gap between the
    pad's edge and the obstacle's footprint along its bearing from the pad's
    centre, m. bearing_deg: clockwise from north. height_m: its height (None:
    the kind's DEFAULT_SIZE_M). on_pad: the first one stands on the pad's
    centre instead (a blocked pad).
    """

    kind: str = spec_field("none", choices=("none",) + OBSTACLE_KINDS, doc="the obstacle's kind, or none")
    count: int = spec_field(1, lo=1, hi=8, doc="how many obstacles, at bearings spread evenly")
    distance_m: float = spec_field(1.0, lo=0.0, hi=30.0, doc="gap from the pad's edge to the obstacle, m")
    bearing_deg: float = spec_field(0.0, lo=-360.0, hi=360.0, doc="bearing from the pad's centre, deg from north")
    height_m: float | None = spec_field(None, lo=0.05, hi=30.0, doc="the obstacle's height, m")
    on_pad: bool = spec_field(False, doc="the first obstacle stands on the pad's centre (a blocked pad)")


def radial_half_m(kind: str, length_m: float, width_m: float) -> float:
    """How far an obstacle reaches from its centre toward the pad, m: the
    radius of a round one; a block faces the pad with its length across the
    bearing, so half its width."""
    if kind in ("pole", "person", "tree"):
        return 0.5 * max(length_m, width_m)
    return 0.5 * width_m


def _edge_along_m(direction_ne: np.ndarray, size_m: tuple[float, float], yaw_rad: float) -> float:
    """Distance from a rectangle's centre to its edge along a unit direction (north, east), m."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    ux, uy = abs(c * direction_ne[0] + s * direction_ne[1]), abs(-s * direction_ne[0] + c * direction_ne[1])
    hl, hw = 0.5 * size_m[0], 0.5 * size_m[1]
    return min(hl / ux if ux > 1e-12 else math.inf, hw / uy if uy > 1e-12 else math.inf)


def placed_obstacles(p: ObstaclePlacement, pad_centre_ne, pad_size_m: tuple[float, float], pad_yaw_rad: float,
                     pad_top_m: float, first_index: int = 0) -> list[Obstacle]:
    """The campaign's obstacles around (or on) a pad: ``p.count`` of kind
    ``p.kind`` at bearings ``p.bearing_deg + 360 k / count``, each ``p.distance_m``
    beyond the pad's edge along its bearing (the first on the pad's centre,
    standing on its top, where ``p.on_pad``); named ``<kind><index>`` from ``first_index``."""
    if p.kind == "none":
        return []
    L, W, H = DEFAULT_SIZE_M[p.kind]
    H = p.height_m or H
    c0 = np.asarray(pad_centre_ne, float)
    out = []
    for k in range(p.count):
        name = f"{p.kind}{first_index + k}"
        bearing = math.radians(p.bearing_deg + 360.0 * k / p.count)
        if k == 0 and p.on_pad:
            out.append(make_obstacle(name, p.kind, c0, pad_yaw_rad, height_m=H, base_m=pad_top_m))
            continue
        u = np.array([math.cos(bearing), math.sin(bearing)])
        r = _edge_along_m(u, pad_size_m, pad_yaw_rad) + p.distance_m + radial_half_m(p.kind, L, W)
        out.append(make_obstacle(name, p.kind, c0 + r * u, bearing + 0.5 * math.pi, height_m=H))
    return out


def footprint_overlaps(obstacle: Obstacle, outline_ne_m: np.ndarray, samples: int = 41) -> bool:
    """Whether an obstacle's footprint (its solids seen from straight above:
    a canopy overhanging the pad counts, as nothing could descend through it)
    covers any point of a convex outline (N, 2), the pad's top: tested on a
    ``samples`` x ``samples`` grid over the outline's box and on its corners
    (chosen here: 41 x 41 puts points 3 cm apart on a 1.2 m pad)."""
    pts = np.asarray(outline_ne_m, float)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    g = np.stack(np.meshgrid(np.linspace(lo[0], hi[0], samples), np.linspace(lo[1], hi[1], samples)), -1).reshape(-1, 2)
    g = np.vstack([g, pts])
    n = len(pts)
    cross = [(pts[(i + 1) % n, 0] - pts[i, 0]) * (g[:, 1] - pts[i, 1])
             - (pts[(i + 1) % n, 1] - pts[i, 1]) * (g[:, 0] - pts[i, 0]) for i in range(n)]
    cross = np.array(cross)
    inside = (cross >= -1e-9).all(axis=0) | (cross <= 1e-9).all(axis=0)
    g = g[inside]
    for s in obstacle.solids:
        lo_h = s.bound[3]
        p3 = np.column_stack([g, np.full(len(g), -lo_h - 1e-6)])
        if isinstance(s, Ball):
            p3[:, 2] = -s.centre_height_m
        if (s.distance_m(p3) < -1e-6).any():  # inside, not touching the edge
            return True
    return False


def start_problem(field: ObstacleField | None, pos_ned_m, yaw_rad: float) -> str:
    """Why a vehicle cannot start at ``pos_ned_m`` (level, heading ``yaw_rad``)
    among the obstacles of ``field`` -- its airframe touches or lies inside one -- or ''."""
    if field is None or not field.obstacles:
        return ""
    clearance, name = field.clearance_m(pos_ned_m, R_WB_from_euler(0.0, 0.0, yaw_rad))
    if clearance > 0.0:
        return ""
    return (f"the vehicle's start pose is inside {name} (a {field.kind_of(name)}; clearance {clearance:.2f} m): "
            "move the start or the obstacle")
