"""The moving part of a scene whose pad rides a carrier (a truck, a ship):
its meshes, built once in the carrier's frame, and where they are at a time.

Frames and units: the carrier frame C of harness.dynamics.carrier (origin at
the pad's centre on the carrier's surface, the pad's axes, z down), metres.
The pad, the occluders lying on it and the carrier's parts are built in C;
the renderer gives their nodes the pose ``T_WC(t)`` (rigid, 4x4, NED world
from C) every frame, and the truth takes the pad's corners through the same
transform, so image and truth move together. The ground, distractors and
clutter stay where the site put them in the world.
"""

from __future__ import annotations

import numpy as np

from harness import frames
from harness.camera.meshes import LazyTexture, MeshSpec, TextureStream, box_meshes
from harness.camera.textures import box_side_texture

#: Colours of the carrier's parts (chosen here: a grey-blue flatbed and a
#: white cab; a grey hull and deck, a white superstructure), linear RGB.
PART_RGB = {"bed": (0.30, 0.33, 0.38), "cab": (0.80, 0.80, 0.78), "hull": (0.40, 0.42, 0.44),
            "house": (0.82, 0.82, 0.80)}


def carrier_part_meshes(boxes, tex: TextureStream) -> list[MeshSpec]:
    """The carrier's parts (not the pad) as boxes in the carrier frame."""
    out: list[MeshSpec] = []
    for b in boxes:
        if b.is_pad:
            continue
        rgb = PART_RGB.get(b.name, (0.5, 0.5, 0.5))
        top = tex.lazy(box_side_texture, rgb, LazyTexture.RNG)
        side = tex.lazy(box_side_texture, tuple(0.8 * c for c in rgb), LazyTexture.RNG)
        out += box_meshes(f"carrier.{b.name}", np.array([b.x_m, b.y_m]), b.length_m, b.width_m, b.yaw_rad,
                          -b.bottom_m, -b.top_m, top, side)
    return out


def pose_matrix(pose) -> np.ndarray:
    """T_WC of a carrier pose (harness.dynamics.platform_motion.PlatformPose): 4x4, world NED from C."""
    T = np.eye(4)
    T[:3, :3] = frames.R_WB_from_euler(*pose.euler_rad)
    T[:3, 3] = pose.pos_ned_m
    return T


def transform(T: np.ndarray, points_c: np.ndarray) -> np.ndarray:
    """(N, 3) points of the carrier frame in the world through T_WC."""
    return np.asarray(points_c, float) @ T[:3, :3].T + T[:3, 3]
