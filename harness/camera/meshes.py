"""Triangle meshes of a site's ground, pad, occluders and objects, textured lazily.

Frames and units: world NED with its origin at the landing-site centre on the
ground (z = 0 is the ground, heights are negative z); metres; yaw in radians,
clockwise from north seen from above.

Pad corner order, everywhere in the harness: in the pad frame (x along the
pad's length, north at yaw 0; y along its width, east at yaw 0) the corners
are (+L/2, -W/2), (+L/2, +W/2), (-L/2, +W/2), (-L/2, -W/2) -- front-left,
front-right, back-right, back-left -- rotated by the pad yaw and placed at
the pad's top face (``rect_corners``).

Textures are procedural (harness.camera.textures) and made on first use:
each mesh builder asks a TextureStream for its textures in a fixed order, and
each texture gets the stream's next child seed, so a scene's images depend
only on the stream's seed, never on which textures a run happens to make.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from harness.camera import textures
from harness.camera.site import ObjectSpec, OccluderSpec, PadSpec, default_top_m
from harness.dynamics.obstacles import Ball, Block, Cylinder, Obstacle

GROUND_HALF_SIZE_M = 150.0
#: Thickness of an occluder lying on the pad, m; occluders are stacked by it so they never z-fight.
OCCLUDER_THICKNESS_M = 0.01
#: Colour of the sides of each pad kind (a box pad's cardboard, a helipad's dark mat).
PAD_SIDE_RGB = {"white": (0.85, 0.85, 0.83), "helipad": (0.16, 0.22, 0.35), "box": (0.55, 0.41, 0.26),
                "aruco": (0.85, 0.85, 0.83)}
#: Colour of an object whose file gives none (cardboard).
DEFAULT_OBJECT_RGB = (0.55, 0.41, 0.26)
#: Height of a tarp above the ground, m (at most; it lies flat).
TARP_MAX_HEIGHT_M = 0.01

# uv of a top face in corner order: u along +y (width), v = 1 at the +x edge
_TOP_UV = np.array([[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]])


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


class TextureStream:
    """The seeds of one scene's textures: every ``lazy`` or ``generator`` call
    takes the next child of one SeedSequence, so the call order fixes them."""

    def __init__(self, seed: np.random.SeedSequence):
        self._seed = seed

    def lazy(self, fn, *args, **kwargs) -> LazyTexture:
        """A texture ``fn(*args, **kwargs)`` made on first use; pass
        ``LazyTexture.RNG`` where ``fn`` takes its generator."""
        return LazyTexture(fn, args, kwargs, self._seed.spawn(1)[0])

    def generator(self) -> np.random.Generator:
        """A generator of its own for a mesh's geometry (the lane marking's dashes)."""
        return np.random.default_rng(self._seed.spawn(1)[0])


def rot2(yaw_rad: float) -> np.ndarray:
    """(2, 2) rotation of north/east vectors by ``yaw_rad`` (clockwise from north)."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array([[c, -s], [s, c]])


def rect_corners(center_ne, length_m: float, width_m: float, yaw_rad: float) -> np.ndarray:
    """(4, 2) north/east corners in the harness's pad corner order."""
    L2, W2 = length_m / 2.0, width_m / 2.0
    local = np.array([[L2, -W2], [L2, W2], [-L2, W2], [-L2, -W2]])
    return local @ rot2(yaw_rad).T + np.asarray(center_ne, float)


def quad(corners_w: np.ndarray, normal, uv, name, texture, is_pad=False) -> MeshSpec:
    """A flat quadrilateral (two triangles) from its (4, 3) corners in NED."""
    return MeshSpec(
        name,
        np.asarray(corners_w, np.float32),
        np.tile(np.asarray(normal, np.float32), (4, 1)),
        np.asarray(uv, np.float32),
        np.array([[0, 1, 2], [0, 2, 3]], np.uint32),
        texture,
        is_pad,
    )


def _box_sides(name, c2: np.ndarray, center_ne, z_bottom, z_top, side_tex) -> MeshSpec:
    """The four sides of a box with top corners ``c2`` (4, 2) as one mesh, normals outward."""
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
    return MeshSpec(name + ".sides", np.array(pos, np.float32), np.array(nrm, np.float32),
                    np.array(uv, np.float32), np.array(faces, np.uint32), side_tex)


def box_meshes(name, center_ne, L, W, yaw, z_bottom, z_top, top_tex, side_tex, top_is_pad=False) -> list[MeshSpec]:
    """A box: its top face (own texture) and its four sides (one mesh; none for a flat box)."""
    c2 = rect_corners(center_ne, L, W, yaw)
    top = np.column_stack([c2, np.full(4, z_top)])
    out = [quad(top, (0, 0, -1), _TOP_UV, name + ".top", top_tex, top_is_pad)]
    if z_bottom - z_top > 1e-6:
        out.append(_box_sides(name, c2, center_ne, z_bottom, z_top, side_tex))
    return out


def drum_meshes(name, center_ne, diameter, height, tex, segments: int = 16, base_m: float = 0.0) -> list[MeshSpec]:
    """An upright cylinder standing on the ground (or on a surface ``base_m``
    above it): its side and its top as one mesh."""
    r = diameter / 2.0
    z0, height = (-base_m if base_m else 0.0), height + base_m
    ang = np.linspace(0.0, 2 * math.pi, segments, endpoint=False)
    ring = np.column_stack([np.cos(ang), np.sin(ang)]) * r + np.asarray(center_ne)
    pos, nrm, uv, faces = [], [], [], []
    for i in range(segments):
        j = (i + 1) % segments
        k = len(pos)
        p, q = ring[i], ring[j]
        n_i = np.array([math.cos(ang[i]), math.sin(ang[i]), 0.0])
        n_j = np.array([math.cos(ang[j]), math.sin(ang[j]), 0.0])
        pos += [[*p, -height], [*q, -height], [*q, z0], [*p, z0]]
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


def lane_marking(rng: np.random.Generator, east_m: float = 2.6, width_m: float = 0.12, dash_m: float = 3.0,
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


# --- the meshes of a site's parts -------------------------------------------------
def ground_meshes(ground: str, tex: TextureStream, half_size_m: float = GROUND_HALF_SIZE_M) -> list[MeshSpec]:
    """The ground, a square ``half_size_m`` (GROUND_HALF_SIZE_M) each way of
    the origin, tiled with its texture; and on a road, the lane marking."""
    tile = textures.GROUND_TILE_M[ground]
    g = half_size_m
    ground_c = np.array([[g, -g, 0.0], [g, g, 0.0], [-g, g, 0.0], [-g, -g, 0.0]])
    ground_uv = np.column_stack([ground_c[:, 1], ground_c[:, 0]]) / tile
    mesh = quad(ground_c, (0, 0, -1), ground_uv, "ground", tex.lazy(textures.ground_texture, ground, LazyTexture.RNG))
    mesh.macro = 1.0
    out = [mesh]
    if ground == "road":
        out.append(lane_marking(tex.generator()))
    return out


def pad_meshes(pad: PadSpec, center_ne, length_m: float, width_m: float, yaw_rad: float,
               tex: TextureStream, base_m: float = 0.0) -> list[MeshSpec]:
    """The pad as a box from what it lies on (the ground, or a carrier's
    surface ``base_m`` above it) to its top (the top face is the target)."""
    top_tex = tex.lazy(textures.pad_texture, pad.kind, length_m, width_m, LazyTexture.RNG, pad.aruco_id, pad.color_rgb)
    side_tex = tex.lazy(textures.box_side_texture, pad.color_rgb or PAD_SIDE_RGB[pad.kind], LazyTexture.RNG)
    return box_meshes("pad", center_ne, length_m, width_m, yaw_rad, -base_m, -base_m - pad.top_m, top_tex, side_tex,
                      top_is_pad=True)


def occluder_meshes(name: str, occ: OccluderSpec, scale: float, pad_center_ne, pad_yaw_rad: float,
                    pad_top_m: float, layer: int, tex: TextureStream) -> list[MeshSpec]:
    """An occluder lying on the pad's top: ``occ`` in the pad frame, its
    offset and size multiplied by ``scale``, ``layer`` thicknesses above the
    pad (1 = lowest)."""
    c_ne = pad_center_ne + rot2(pad_yaw_rad) @ np.array([occ.x_m, occ.y_m]) * scale
    L, W = occ.length_m * scale, occ.width_m * scale
    z_top = -pad_top_m - OCCLUDER_THICKNESS_M * layer
    top_tex = tex.lazy(textures.occluder_texture, occ.kind, L, W, LazyTexture.RNG, occ.color_rgb)
    side_tex = tex.lazy(textures.box_side_texture, (0.3, 0.25, 0.2), LazyTexture.RNG, 16)
    return box_meshes(name, c_ne, L, W, pad_yaw_rad + math.radians(occ.yaw_deg), -pad_top_m, z_top, top_tex, side_tex)


def object_meshes(i: int, obj: ObjectSpec, pad: PadSpec, tex: TextureStream) -> list[MeshSpec]:
    """A distractor standing on the ground (named by its kind and index ``i``);
    a lookalike is a pad like ``pad`` (or of its own ``pad_kind``), whose top
    face comes first."""
    c_ne = np.array([obj.north_m, obj.east_m])
    yaw = math.radians(obj.yaw_deg)
    color = obj.color_rgb or DEFAULT_OBJECT_RGB
    L, W = obj.length_m, obj.width_m
    if obj.kind == "lookalike":
        kind = obj.pad_kind or pad.kind
        h = pad.top_m if kind == pad.kind else default_top_m(kind)
        top_tex = tex.lazy(textures.pad_texture, kind, L, W, LazyTexture.RNG, pad.aruco_id, obj.color_rgb)
        side_tex = tex.lazy(textures.box_side_texture, obj.color_rgb or PAD_SIDE_RGB[kind], LazyTexture.RNG)
        return box_meshes(f"lookalike{i}", c_ne, L, W, yaw, 0.0, -h, top_tex, side_tex)
    if obj.kind == "box":
        top_tex = tex.lazy(textures.box_side_texture, color, LazyTexture.RNG, 64)
        side_tex = tex.lazy(textures.box_side_texture, np.asarray(color) * 0.85, LazyTexture.RNG)
        return box_meshes(f"box{i}", c_ne, L, W, yaw, 0.0, -obj.height_m, top_tex, side_tex)
    if obj.kind == "tarp":
        top_tex = tex.lazy(textures.occluder_texture, "cloth", L, W, LazyTexture.RNG, obj.color_rgb or (0.2, 0.3, 0.55))
        side_tex = tex.lazy(textures.box_side_texture, (0.2, 0.2, 0.2), LazyTexture.RNG, 16)
        return box_meshes(f"tarp{i}", c_ne, L, W, yaw, 0.0, -min(obj.height_m, TARP_MAX_HEIGHT_M), top_tex, side_tex)
    return drum_meshes(f"drum{i}", c_ne, L, obj.height_m, tex.lazy(textures.box_side_texture, color, LazyTexture.RNG))


#: Chosen here: the colours obstacles are drawn in (metal, bark and leaves, paint, clothes, concrete, cardboard).
OBSTACLE_RGB = {"pole": (0.50, 0.50, 0.52), "tree": (0.35, 0.25, 0.15), "car": (0.60, 0.10, 0.10),
                "person": (0.25, 0.30, 0.50), "wall": (0.60, 0.55, 0.50), "box": DEFAULT_OBJECT_RGB}
CANOPY_RGB = (0.18, 0.35, 0.12)


def sphere_meshes(name, centre_ned, radius_m: float, tex, segments: int = 16, rings: int = 8) -> list[MeshSpec]:
    """A sphere as one mesh (latitude rings, normals outward)."""
    lat = np.linspace(0.0, math.pi, rings + 1)
    lon = np.linspace(0.0, 2 * math.pi, segments + 1)
    la, lo = np.meshgrid(lat, lon, indexing="ij")
    nrm = np.stack([np.sin(la) * np.cos(lo), np.sin(la) * np.sin(lo), -np.cos(la)], -1).reshape(-1, 3)
    pos = np.asarray(centre_ned, float) + radius_m * nrm
    uv = np.stack([lo / (2 * math.pi), la / math.pi], -1).reshape(-1, 2)
    faces = []
    w = segments + 1
    for i in range(rings):
        for j in range(segments):
            a, b = i * w + j, (i + 1) * w + j
            faces += [[a, b, b + 1], [a, b + 1, a + 1]]
    return [MeshSpec(name, pos.astype(np.float32), nrm.astype(np.float32), uv.astype(np.float32),
                     np.array(faces, np.uint32), tex)]


def obstacle_meshes(obstacle: Obstacle, tex: TextureStream, color_rgb=None) -> list[MeshSpec]:
    """An obstacle's solids (harness.dynamics.obstacles) as meshes named ``<name>.<k>``."""
    color = color_rgb or OBSTACLE_RGB[obstacle.kind]
    out: list[MeshSpec] = []
    for k, s in enumerate(obstacle.solids):
        name = f"{obstacle.name}.{k}"
        if isinstance(s, Ball):
            t = tex.lazy(textures.box_side_texture, CANOPY_RGB, LazyTexture.RNG)
            out += sphere_meshes(name, (*s.centre_ne, -s.centre_height_m), s.radius_m, t)
        elif isinstance(s, Cylinder):
            t = tex.lazy(textures.box_side_texture, color, LazyTexture.RNG)
            out += drum_meshes(name, np.asarray(s.centre_ne), 2 * s.radius_m, s.top_m - s.base_m, t, base_m=s.base_m)
        elif isinstance(s, Block):
            top = tex.lazy(textures.box_side_texture, color, LazyTexture.RNG, 64)
            side = tex.lazy(textures.box_side_texture, np.asarray(color) * 0.85, LazyTexture.RNG)
            out += box_meshes(name, np.asarray(s.centre_ne), s.length_m, s.width_m, s.yaw_rad, -s.base_m, -s.top_m,
                              top, side)
    return out
