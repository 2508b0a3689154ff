"""A downward depth camera beside the colour camera: a small depth image of
the site's solid world, cast exactly and given the noise of a stereo sensor.

Frames and units: the depth camera shares the colour camera's optical centre
and axes (OpenCV: x right, y down, z along the optical axis) and its
horizontal field of view; a pixel's value is its depth along the optical
axis (camera z), m, or 0 where nothing lies within the sensor's range (what
depth cameras and PX4's depth topics report for no return).

What it sees is what the harness holds solid: the ground plane, the pad (a
box from the ground to its top) and the obstacles (harness.dynamics.
obstacles), each intersected analytically per pixel ray. The site's
distractors and clutter are pictures, not solids (harness.episode.build.
pad_surfaces), so the depth image does not show them.

The figures, chosen here after two real sensors: 64 x 48 px and a range of
0.5-18 m as PX4 SITL's downward depth camera (the one its safe landing
planner read), and a noise whose standard deviation grows with the square of
the depth as a stereo camera's does, 1 % of z^2 per metre (2 % of range at
2 m, the bound of the Intel RealSense D435 data sheet), from the episode's
"depth" stream.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from harness import frames
from harness.dynamics.obstacles import Ball, Block, Cylinder
from harness.types import CameraModel, VehicleState

WIDTH_PX, HEIGHT_PX = 64, 48
MIN_RANGE_M, MAX_RANGE_M = 0.5, 18.0
#: sigma = NOISE_PER_M * z^2: 2 % of range at 2 m (RealSense D435 data sheet)
NOISE_PER_M = 0.01


@dataclass(frozen=True)
class DepthCamera:
    """The depth camera's pinhole: intrinsics K (3, 3) for width x height px and the colour camera's mount."""

    width_px: int
    height_px: int
    K: np.ndarray
    R_BC: np.ndarray
    t_BC_m: np.ndarray


def depth_camera_for(camera: CameraModel, width_px: int = WIDTH_PX, height_px: int = HEIGHT_PX) -> DepthCamera:
    """The depth camera beside ``camera``: the same mount and horizontal field of view, ``width_px`` wide."""
    s = width_px / camera.width_px
    fx, fy = float(camera.K[0, 0]) * s, float(camera.K[1, 1]) * s
    K = np.array([[fx, 0.0, (width_px - 1) / 2.0], [0.0, fy, (height_px - 1) / 2.0], [0.0, 0.0, 1.0]])
    return DepthCamera(width_px, height_px, K, np.asarray(camera.R_BC, float), np.asarray(camera.t_BC_m, float))


def _rays(cam: DepthCamera) -> np.ndarray:
    """Each pixel's ray in camera axes, scaled to z = 1 (so a ray's parameter is its depth), (H*W, 3)."""
    v, u = np.mgrid[0:cam.height_px, 0:cam.width_px]
    pix = np.stack([u.ravel(), v.ravel(), np.ones(u.size)], 1).astype(float)
    return pix @ np.linalg.inv(cam.K).T


def _hit_slab(o: np.ndarray, d: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The nearest positive parameter at which rays o + t d (local axes) enter the box [lo, hi]; inf for a miss."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (lo - o) / d, (hi - o) / d
    t1 = np.where(np.isnan(t1), -np.inf, t1)
    t2 = np.where(np.isnan(t2), np.inf, t2)
    near = np.minimum(t1, t2).max(axis=1)
    far = np.maximum(t1, t2).min(axis=1)
    return np.where((far >= near) & (far > 0.0), np.where(near > 0.0, near, np.inf), np.inf)


def _hit_block(b: Block, o: np.ndarray, d: np.ndarray) -> np.ndarray:
    c, s = math.cos(b.yaw_rad), math.sin(b.yaw_rad)
    R = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])  # world NED to the block's axes
    ol = R @ (o - np.array([b.centre_ne[0], b.centre_ne[1], 0.0]))
    dl = d @ R.T
    lo = np.array([-0.5 * b.length_m, -0.5 * b.width_m, -b.top_m])
    hi = np.array([0.5 * b.length_m, 0.5 * b.width_m, -b.base_m])
    return _hit_slab(np.broadcast_to(ol, dl.shape), dl, lo, hi)


def _hit_cylinder(cy: Cylinder, o: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Rays against an upright cylinder: its side (a quadratic in the horizontal) and its top and bottom caps."""
    px, py = o[0] - cy.centre_ne[0], o[1] - cy.centre_ne[1]
    a = d[:, 0] ** 2 + d[:, 1] ** 2
    b = 2.0 * (px * d[:, 0] + py * d[:, 1])
    cc = px * px + py * py - cy.radius_m ** 2
    disc = b * b - 4.0 * a * cc
    with np.errstate(divide="ignore", invalid="ignore"):
        t_side = np.where((disc >= 0.0) & (a > 1e-12), (-b - np.sqrt(np.maximum(disc, 0.0))) / (2.0 * a), np.inf)
        h = -(o[2] + t_side * d[:, 2])
        t_side = np.where((t_side > 0.0) & (h >= cy.base_m) & (h <= cy.top_m), t_side, np.inf)
        best = t_side
        for cap in (cy.top_m, cy.base_m):
            t = (-cap - o[2]) / d[:, 2]
            x, y = o[0] + t * d[:, 0] - cy.centre_ne[0], o[1] + t * d[:, 1] - cy.centre_ne[1]
            best = np.minimum(best, np.where((t > 0.0) & (x * x + y * y <= cy.radius_m ** 2), t, np.inf))
    return best


def _hit_ball(ball: Ball, o: np.ndarray, d: np.ndarray) -> np.ndarray:
    p = o - np.array([ball.centre_ne[0], ball.centre_ne[1], -ball.centre_height_m])
    a = np.einsum("ij,ij->i", d, d)
    b = 2.0 * d @ p
    disc = b * b - 4.0 * a * (p @ p - ball.radius_m ** 2)
    t = (-b - np.sqrt(np.maximum(disc, 0.0))) / (2.0 * a)
    return np.where((disc >= 0.0) & (t > 0.0), t, np.inf)


_HIT = {Block: _hit_block, Cylinder: _hit_cylinder, Ball: _hit_ball}


def true_depth_m(scene, cam: DepthCamera, state: VehicleState) -> np.ndarray:
    """The exact depth image (H, W) of a static scene's solids from a vehicle in ``state``, m (inf: no hit)."""
    R_WC, t_WC = frames.camera_pose_world(state.pos_ned_m, state.euler_rad, cam.R_BC, cam.t_BC_m)
    d = _rays(cam) @ np.asarray(R_WC).T
    o = np.asarray(t_WC, float)
    with np.errstate(divide="ignore"):
        t = np.where(d[:, 2] > 1e-12, -o[2] / d[:, 2], np.inf)  # the ground, z = 0
    c = scene.pad_corners_ned_m
    (L, W), top = scene.pad_size_m, float(-c[0, 2])
    centre = c[:, :2].mean(axis=0)
    t = np.minimum(t, _hit_block(Block((centre[0], centre[1]), L, W, scene.pad_yaw_rad, 0.0, top), o, d))
    for ob in scene.obstacles:
        for s in ob.solids:
            t = np.minimum(t, _HIT[type(s)](s, o, d))
    return t.reshape(cam.height_px, cam.width_px)


def sensed_depth_m(depth_m: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """What the sensor reports for the exact ``depth_m``: stereo noise (NOISE_PER_M z^2); 0 (no return)
    where the surface lies outside MIN_RANGE_M..MAX_RANGE_M or the noisy value does; float32."""
    z = np.where(np.isfinite(depth_m), depth_m, 0.0)
    noisy = z + rng.normal(0.0, 1.0, z.shape) * NOISE_PER_M * z * z
    ok = (z >= MIN_RANGE_M) & (z <= MAX_RANGE_M) & (noisy >= MIN_RANGE_M) & (noisy <= MAX_RANGE_M)
    return np.where(ok, noisy, 0.0).astype(np.float32)
