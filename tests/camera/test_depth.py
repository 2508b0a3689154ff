"""The depth camera (harness.camera.depth): its exact image lies on the
site's solid surfaces, its noise is the stated one, its range is clipped
(a detector's Frame carries it: tests/episode/test_obstacle_episode.py)."""

import numpy as np
import pytest

from harness.camera.depth import (
    MAX_RANGE_M,
    NOISE_PER_M,
    _rays,
    depth_camera_for,
    sensed_depth_m,
    true_depth_m,
)
from harness.camera.renderer import default_camera
from harness.camera.scene import build_scene
from harness.camera.site import load_site
from harness.dynamics.obstacles import Block, ObstaclePlacement
from harness.frames import camera_pose_world
from harness.types import VehicleState


def _state(n=0.0, e=0.0, alt=5.0, euler=(0.0, 0.0, 0.0)):
    return VehicleState(0.0, np.array([n, e, -alt]), np.zeros(3), np.array(euler, float), np.zeros(3))


@pytest.mark.parametrize("placement,state", [
    (ObstaclePlacement(kind="box", on_pad=True), _state()),
    (ObstaclePlacement(kind="tree", distance_m=0.3, bearing_deg=40.0), _state(0.5, 0.5, 7.0, (0.12, -0.08, 0.6))),
    (ObstaclePlacement(kind="pole", count=3, distance_m=0.2, height_m=3.0), _state(-0.5, 0.0, 4.0, (0.0, 0.15, 0.0))),
])
def test_every_depth_pixel_lies_on_a_solid_surface(placement, state):
    sc = build_scene(load_site("L3"), obstacle=placement)
    cam = depth_camera_for(default_camera())
    depth = true_depth_m(sc, cam, state)
    R_WC, t_WC = camera_pose_world(state.pos_ned_m, state.euler_rad, cam.R_BC, cam.t_BC_m)
    pts = t_WC + (_rays(cam) * depth.reshape(-1, 1)) @ np.asarray(R_WC).T  # each pixel's point in the world
    c = sc.pad_corners_ned_m
    pad = Block(tuple(c[:, :2].mean(axis=0)), *sc.pad_size_m, sc.pad_yaw_rad, 0.0, float(-c[0, 2]))
    surfaces = [np.abs(pts[:, 2]), np.abs(pad.distance_m(pts))]
    surfaces += [np.abs(s.distance_m(pts)) for o in sc.obstacles for s in o.solids]
    assert np.isfinite(depth).all() and np.min(surfaces, axis=0).max() < 1e-6
    # and the obstacle is in the image: some pixels lie on its surface, nearer than the ground behind them
    on_obstacle = np.min([np.abs(s.distance_m(pts)) for o in sc.obstacles for s in o.solids], axis=0) < 1e-6
    assert on_obstacle.sum() >= 3


def test_the_noise_is_the_stated_one_and_the_range_is_clipped():
    sc = build_scene(load_site("L3"))
    cam = depth_camera_for(default_camera())
    z = true_depth_m(sc, cam, _state(3.0, 3.0, 3.0))  # plain ground, level: every pixel 3 m
    assert np.allclose(z, 3.0)
    rng = np.random.default_rng(5)
    sensed = sensed_depth_m(z, rng)
    err = (sensed - 3.0) / (NOISE_PER_M * 9.0)
    assert abs(err.mean()) < 0.1 and abs(err.std() - 1.0) < 0.06
    assert (sensed_depth_m(true_depth_m(sc, cam, _state(alt=MAX_RANGE_M + 2.0)), rng) == 0.0).all()  # no return
    assert not np.array_equal(sensed, sensed_depth_m(z, rng))  # each frame its own draws

