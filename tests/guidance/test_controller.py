import math

import numpy as np
import pytest

from harness.guidance.controller import ImprovedController, PaperController
from harness.types import Estimate, ImageStates, VehicleState


def state(alt=5.0, yaw=0.0):
    return VehicleState(0.0, np.array([0, 0, -alt]), np.zeros(3), np.array([0, 0, yaw]), np.zeros(3))


def est(xc, yc, theta=0.0, w=100.0, h=80.0):
    return Estimate(ImageStates(xc, yc, theta, w, h), np.zeros(5), 0.0, True)


@pytest.mark.parametrize("cls", [PaperController, ImprovedController])
def test_moves_towards_pad_and_aligns_yaw(ctx, cls):
    c = cls()
    c.reset(ctx)
    sp = c.step(0.0, est(419.5, 239.5), state())  # pad right of centre -> east at yaw 0
    assert sp.vel_ned_mps[1] > 0 and abs(sp.vel_ned_mps[0]) < 1e-9
    c.reset(ctx)
    sp = c.step(0.0, est(319.5, 139.5), state(yaw=math.pi / 2))  # pad above centre = ahead = east at yaw 90
    assert sp.vel_ned_mps[1] > 0 and abs(sp.vel_ned_mps[0]) < 1e-9
    c.reset(ctx)
    sp = c.step(0.0, est(319.5, 239.5, theta=0.2), state())
    assert sp.yaw_rate_rps > 0


@pytest.mark.parametrize("cls", [PaperController, ImprovedController])
def test_final_landing_sequence_below_0_3_m(ctx, cls):
    c = cls()
    c.reset(ctx)
    sp = c.step(0.0, est(319.5, 239.5, w=1700.0, h=1700.0), state(alt=0.1 + 0.25))  # the pad fills the view
    assert sp.land and sp.vel_ned_mps[2] > 0
    # latched: keeps landing whatever the estimate says next
    assert c.step(0.05, Estimate(None), state(alt=0.3)).land


@pytest.mark.parametrize("cls", [PaperController, ImprovedController])
def test_holds_without_estimate(ctx, cls):
    c = cls()
    c.reset(ctx)
    sp = c.step(0.0, Estimate(None), state(alt=5.0))
    assert np.allclose(sp.vel_ned_mps, 0.0) and not sp.land


def test_paper_descends_stepwise_only_when_aligned(ctx):
    c = PaperController()
    c.reset(ctx)
    off = c.step(0.0, est(500, 239.5), state(alt=5.1))
    assert off.vel_ned_mps[2] == pytest.approx(0.0)  # not aligned: hold altitude
    on = c.step(0.05, est(319.5, 239.5), state(alt=5.1))
    assert c.z_target_m == pytest.approx(5.0 - 0.5)  # Z_pos = Z_i - Z_f
    assert on.vel_ned_mps[2] > 0


def test_improved_measures_the_offset_from_the_pads_top(ctx):
    """Over a box (the site declares pad_height_m) the ray meets the box's top,
    not the ground: 100 px right of centre from 1.3 m above ground and 1.0 m
    above a 0.3 m box is 100 / f * 1.0 m east, not 100 / f * 1.3."""
    from harness.plugins import EpisodeContext, Priors

    box = EpisodeContext(camera=ctx.camera, control_dt_s=0.05, streams=ctx.streams, cg_height_m=0.1,
                         priors=Priors("box", {"pad_size_m": (0.5, 0.5), "pad_height_m": 0.3}))
    f = float(ctx.camera.K[0, 0])
    for c, top, area in ((box, 0.3, 0.25), (ctx, 0.0, 1.2)):
        ctl = ImprovedController()
        ctl.reset(c)
        side = f * math.sqrt(area) / 2.0  # a box that says 2 m, more than 30 % off: the navigation's height is used
        ctl.step(0.0, Estimate(ImageStates(419.5, 239.5, 0.0, side, side), np.zeros(5), 0.0, True), state(alt=1.3))
        assert ctl.tracker.offset_m == pytest.approx([0.0, 100.0 / f * (1.3 - top)], abs=1e-6)


def test_improved_adds_the_cameras_mounting_offset(ctx):
    """A camera 0.2 m ahead of the CG, heading east: a pad at the image centre
    is 0.2 m east of the CG."""
    from harness.plugins import EpisodeContext
    from harness.types import CameraModel

    cam = ctx.camera
    ahead = CameraModel(cam.width_px, cam.height_px, cam.K, cam.R_BC, np.array([0.2, 0.0, 0.0]))
    c = EpisodeContext(camera=ahead, control_dt_s=0.05, streams=ctx.streams, priors=ctx.priors, cg_height_m=0.1)
    ctl = ImprovedController()
    ctl.reset(c)
    side = float(cam.K[0, 0]) * math.sqrt(1.2) / 5.0  # the 1.2 m^2 pad from 5 m: not averaged with the 3 m
    ctl.step(0.0, est(cam.K[0, 2], cam.K[1, 2], w=side, h=side), state(alt=3.0, yaw=math.pi / 2))
    assert ctl.tracker.offset_m == pytest.approx([0.0, 0.2], abs=1e-9)


def test_improved_does_not_fuse_a_box_the_wrong_size_for_the_height(ctx):
    """3 m above a 1.2 m^2 pad its box is about 200 px; a 40 px box is a
    false detection (the size says 16 m), and is not fused."""
    side = float(ctx.camera.K[0, 0]) * math.sqrt(1.2) / 3.0
    ctl = ImprovedController()
    ctl.reset(ctx)
    ctl.step(0.0, est(319.5, 239.5, w=side, h=side), state(alt=3.1))
    before = ctl.tracker.offset_m
    ctl.step(0.05, est(100.0, 100.0, w=40.0, h=34.0), state(alt=3.1))
    assert ctl.tracker.offset_m == pytest.approx(before, abs=1e-9)
    ctl.step(0.1, est(400.0, 239.5, w=side, h=side), state(alt=3.1))  # the right size: fused
    assert ctl.tracker.offset_m[1] > before[1] + 0.1


def test_improved_fuses_a_long_pad_only_across_its_long_axis_once_landing(ctx):
    """A 1.8 x 0.5 m pad from 3 m, its long side along image x (east at yaw
    0): the whole box commits the landing; then a box on one end of the pad
    (its centre 100 px along the long axis) moves the tracked pad only across
    it with long_pad_aspect set, and along it without."""
    from harness.plugins import EpisodeContext, Priors

    long_pad = EpisodeContext(camera=ctx.camera, control_dt_s=0.05, streams=ctx.streams, cg_height_m=0.1,
                              priors=Priors("long", {"pad_size_m": (1.8, 0.5)}))
    f = float(ctx.camera.K[0, 0])
    w, h = f * 1.8 / 3.0, f * 0.5 / 3.0
    moved = {}
    for aspect in (2.5, 0.0):
        ctl = ImprovedController(ImprovedController.Options(long_pad_aspect=aspect))
        ctl.reset(long_pad)
        assert ctl.step(0.0, est(319.5, 239.5, w=w, h=h), state(alt=3.1)).land  # the box spans 0.69 of the view
        before = np.array(ctl.tracker.offset_m)
        ctl.step(0.05, est(419.5, 249.5, w=0.6 * w, h=h), state(alt=3.1))  # an end of the pad, a little south
        moved[aspect] = np.array(ctl.tracker.offset_m) - before
    assert moved[2.5][1] == pytest.approx(0.0, abs=1e-9) and moved[2.5][0] < -0.005  # across only: north-south
    assert moved[0.0][1] > 0.05  # the end's centre pulled the tracked pad east, along the pad


def test_a_box_a_few_pixels_short_of_the_edge_counts_as_cut_on_a_carrier_only():
    """The filtered box of a pad outgrowing the view stops a few pixels short of the image edge: on a moving
    carrier the improved stack reads it as cut (carrier_edge_margin_px), elsewhere by EDGE_MARGIN_PX as before."""
    from harness.camera.renderer import default_camera
    from harness.guidance.controller import EDGE_MARGIN_PX, _axes_in_view

    cam = default_camera()
    s = ImageStates(480.0, 240.0, 0.0, 300.0, 200.0)  # x from 330 to 630: 9 px short of the right edge
    assert _axes_in_view(s, cam) == (True, True)
    margin = ImprovedController.Options().carrier_edge_margin_px
    assert margin > 9.0 > EDGE_MARGIN_PX
    assert _axes_in_view(s, cam, margin) == (False, True)


def test_on_a_carrier_a_box_cut_at_one_end_is_read_from_its_other_end(ctx):
    """A pad that outgrows the view at the image's top: the filtered box's top edge stops 8 px inside the border
    (within carrier_edge_margin_px, so the box counts as cut there) while its bottom edge is the pad's. The pad's
    centre is half its length up from the bottom edge, not half its length down from the edge at the border."""
    from harness.plugins import EpisodeContext, Priors

    truck = EpisodeContext(camera=ctx.camera, control_dt_s=0.05, streams=ctx.streams, cg_height_m=0.1,
                           priors=Priors("truck", {"pad_size_m": (1.2, 1.0), "carrier_kind": "truck",
                                                   "carrier_max_speed_mps": 12.0}))
    c = ImprovedController()
    c.reset(truck)
    h = 1.2  # m above the pad: its 1.2 m length spans f * 1.2 / 1.2 = f px, more than the image's 480
    f = float(ctx.camera.K[0, 0])
    across_px = f * 1.0 / h  # its 1.0 m width across the image, inside it
    top_px, bottom_px = 8.0, 400.0
    s = ImageStates(320.0, 0.5 * (top_px + bottom_px), 0.0, across_px, bottom_px - top_px)
    nav = state(alt=h)
    c._measure(Estimate(s, np.zeros(5), 0.0, True), nav, h)
    centre_px = bottom_px - 0.5 * f * 1.2 / h
    want = c.pad_offset_ned_m(320.0, centre_px, nav, h)
    wrong = c.pad_offset_ned_m(320.0, top_px + 0.5 * f * 1.2 / h, nav, h)
    assert np.linalg.norm(c.tracker.offset_m - want) < 0.01, (c.tracker.offset_m, want)
    assert np.linalg.norm(want - wrong) > 0.3  # the wrong end would put it a third of a metre off
