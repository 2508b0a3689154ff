"""A pad on a moving carrier, rendered: the pad and its carrier move in the
scene (the ground stays), and the rendered pad's corners lie within 1 px of
the per-frame truth of the moving pad, a tilted, heaving deck included."""

import math

import numpy as np
import pytest
from camera_helpers import rendered_corners

from harness.camera.scene import build_scene
from harness.camera.site import load_site
from harness.dynamics.platform_spec import PlatformSpec
from harness.types import VehicleState

CASES = [
    ("truck", PlatformSpec(kind="truck", speed_mps=10.0, heading_deg=30.0, turn_rate_dps=4.0, accel_mps2=0.5)),
    # beam seas at sea state 5: the deck rolls and pitches by degrees and heaves
    ("ship", PlatformSpec(kind="ship", speed_mps=3.0, heading_deg=-60.0, sea_state=5, wave_heading_deg=90.0)),
]


def _above(scene, t_s: float, rng) -> VehicleState:
    """A vehicle above the moving pad at ``t_s``, a little off its centre, tilted."""
    centre = scene.pad_at(t_s)[0]
    off = np.array([rng.uniform(-0.6, 0.6), rng.uniform(-0.6, 0.6), -rng.uniform(3.0, 8.0)])
    att = np.array([rng.uniform(-0.15, 0.15), rng.uniform(-0.15, 0.15), rng.uniform(-math.pi, math.pi)])
    return VehicleState(t_s, centre + off, np.zeros(3), att, np.zeros(3))


@pytest.mark.parametrize("site, platform", CASES, ids=[c[0] for c in CASES])
def test_moving_pad_rendered_corners_within_1px_of_its_truth(renderer, site, platform):
    scene = build_scene(load_site(site), platform=platform, platform_rng=np.random.default_rng(5), duration_s=60.0)
    assert scene.carrier is not None and "pad.top" in scene.moving and "ground" not in scene.moving
    rng = np.random.default_rng(11)
    tilts = []
    for t in (0.0, 7.3, 21.9, 40.05):
        st = _above(scene, t, rng)
        frame = renderer.render(scene, st)
        tr, mask = frame.truth, renderer.last_mask
        assert tr.in_frame_fraction == 1.0 and mask.sum() > 500
        assert np.abs(rendered_corners(mask, tr.corners_px) - tr.corners_px).max() <= 1.0
        tilts.append(max(abs(a) for a in scene.carrier.pose(t).euler_rad[:2]))
    # the pad really moved: 40 s on it is tens of metres from where it started
    assert np.linalg.norm(scene.pad_at(40.05)[0][:2] - scene.pad_at(0.0)[0][:2]) > 40.0
    if site == "ship":
        assert max(tilts) > math.radians(1.0)  # the deck's roll and pitch were in the test


def test_the_ground_stays_while_the_carrier_moves(renderer):
    """A camera riding with the pad sees the pad in the same place and the road move under it."""
    platform = PlatformSpec(kind="truck", speed_mps=8.0)
    scene = build_scene(load_site("truck"), platform=platform, duration_s=30.0)
    frames = []
    for t in (0.0, 0.5):
        c = scene.pad_at(t)[0]
        frames.append(renderer.render(scene, VehicleState(t, c + np.array([0.0, 0.0, -6.0]), np.zeros(3),
                                                          np.zeros(3), np.zeros(3))))
    a, b = frames
    np.testing.assert_allclose(a.truth.corners_px, b.truth.corners_px, atol=1e-6)
    pad = renderer.last_mask
    ground = ~pad
    ground[160:320, 200:440] = False  # the bed around the pad rides along too
    assert np.abs(a.image.astype(int) - b.image.astype(int))[ground].mean() > 3.0
