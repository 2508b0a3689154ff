"""The built-in stack's hazard check from the depth image (harness.perception.zone),
on depth images cast from real scenes with the sensor's noise, judged over the
pad's true corners; and the improved controller's abort on its verdicts."""

import numpy as np
import pytest

from harness.camera.depth import depth_camera_for, sensed_depth_m, true_depth_m
from harness.camera.renderer import default_camera
from harness.camera.scene import build_scene
from harness.camera.site import load_site
from harness.dynamics.obstacles import ObstaclePlacement
from harness.guidance.controller import ImprovedController
from harness.perception.zone import zone_clear
from harness.types import Estimate, VehicleState

CAMERA = default_camera()


def _verdicts(site: str, placement, alt_m: float, n: int = 20, pad_height_m: float = 0.0, seed: int = 3) -> list:
    sc = build_scene(load_site(site), obstacle=placement)
    cam, rng = depth_camera_for(CAMERA), np.random.default_rng(seed)
    out = []
    for _ in range(n):
        st = VehicleState(0.0, np.array([rng.uniform(-0.4, 0.4), rng.uniform(-0.4, 0.4), -alt_m]), np.zeros(3),
                          np.array([rng.uniform(-0.08, 0.08), rng.uniform(-0.08, 0.08), rng.uniform(-1, 1)]),
                          np.zeros(3))
        depth = sensed_depth_m(true_depth_m(sc, cam, st), rng)
        out.append(zone_clear(depth, sc.truth(CAMERA, st).corners_px, CAMERA, pad_height_m))
    return out


@pytest.mark.parametrize("placement", [None, ObstaclePlacement(kind="pole", distance_m=0.5),
                                       ObstaclePlacement(kind="person", distance_m=0.5, bearing_deg=120.0)])
@pytest.mark.parametrize("alt_m", [2.5, 6.0])
def test_a_clear_pad_is_judged_clear_beside_obstacles_too(placement, alt_m):
    assert _verdicts("L3", placement, alt_m) == [True] * 20


def test_a_box_on_the_pad_is_found_below_where_the_noise_hides_it():
    assert _verdicts("L3", ObstaclePlacement(kind="box", on_pad=True), 2.5) == [False] * 20
    # 4 sigma of the noise at 8 m is 2.6 m: a 0.4 m box is not seen there, as the module says
    assert set(_verdicts("L3", ObstaclePlacement(kind="box", on_pad=True), 8.0)) == {True}
    assert set(_verdicts("L3", ObstaclePlacement(kind="person", on_pad=True), 5.0)) == {False}


def test_a_raised_pad_is_no_hazard_where_its_height_is_known():
    """box_dirt's pad is the 0.3 m top of a box: with the site's prior it is clear, without it a hazard."""
    assert _verdicts("box_dirt", None, 2.5, pad_height_m=0.30) == [True] * 20
    assert False in _verdicts("box_dirt", None, 2.5, pad_height_m=0.0)


def test_the_improved_controller_aborts_after_blocked_estimates_in_a_row_only():
    c = ImprovedController()
    c.blocked_in_a_row = 0
    blocked, clear = Estimate(None, accepted=True, zone_clear=False), Estimate(None, accepted=True, zone_clear=True)
    seq = [blocked, blocked, clear, blocked, Estimate(None, accepted=False, zone_clear=False), blocked]
    assert [c._blocked(e) for e in seq] == [False, False, False, False, False, False]
    assert c._blocked(blocked) is True  # the third accepted in a row
    off = ImprovedController(ImprovedController.Options(abort_when_blocked=0))
    off.blocked_in_a_row = 0
    assert not any(off._blocked(blocked) for _ in range(5))
