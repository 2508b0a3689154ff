"""Site files, scene building and the analytic truth (no OpenGL)."""

import math

import numpy as np
import pytest
from camera_helpers import state_at, write_site

from harness.camera.renderer import default_camera
from harness.camera.scene import build_scene
from harness.camera.site import list_sites, load_site
from harness.config import ConfigError
from harness.errors import HarnessError

PAPER_TABLE_I = {  # site: (illumination, ground, length_m, width_m)
    "L1": (2, "road", 1.8, 0.5),
    "L2": (3, "road", 0.7, 0.8),
    "L3": (4, "plain", 1.2, 1.0),
    "L4": (7, "grass", 0.5, 0.5),
    "L5": (9, "road", 1.1, 0.8),
}


def test_paper_sites_match_table_i():
    for name, (illum, ground, L, W) in PAPER_TABLE_I.items():
        s = load_site(name)
        assert (s.illumination, s.ground, s.pad.length_m, s.pad.width_m) == (illum, ground, L, W), name
    l4 = build_scene(load_site("L4"), rng=np.random.default_rng(0))
    # the paper's "multiple visually different objects" in view: none a look-alike pad
    l4_site = load_site("L4")
    assert len(l4_site.distractors) >= 3 and all(d.kind != "lookalike" for d in l4_site.distractors)
    assert len(l4.meshes) >= 2 + 2 * len(l4_site.distractors)


def test_every_site_builds_and_kinds_are_covered():
    names = list_sites()
    assert {"L1", "L2", "L3", "L4", "L5", "distractor", "aruco"} <= set(names)
    kinds, grounds = set(), set()
    for n in names:
        s = load_site(n)
        kinds.add(s.pad.kind)
        grounds.add(s.ground)
        build_scene(s, rng=np.random.default_rng(1))
    assert kinds == {"white", "helipad", "box", "aruco"}
    assert grounds == {"grass", "road", "dirt", "plain", "sea"}
    # every carrier kind has a shipped site, and builds moving
    carriers = {load_site(n).platform.kind for n in names}
    assert carriers == {"static", "truck", "ship"}
    for n in ("truck", "ship"):
        s = load_site(n)
        assert build_scene(s, platform=s.platform, platform_rng=np.random.default_rng(1)).carrier is not None


def test_unknown_site_names_value_and_lists_known():
    with pytest.raises(HarnessError) as e:
        load_site("L9")
    assert "'L9'" in str(e.value) and "L3" in str(e.value)


@pytest.mark.parametrize(
    "text, key, value",
    [
        ('ground = "lava"\n', "ground", "'lava'"),
        ('[pad]\nkind = "disc"\n', "pad.kind", "'disc'"),
        ("illumination = 11\n", "illumination", "11"),
        ("illumination = 0.5\n", "illumination", "0.5"),
        ("[pad]\nlength_m = 0\n", "pad.length_m", "0"),
        ("[pad]\nwidth_m = -1.0\n", "pad.width_m", "-1.0"),
        ("[[distractors]]\nkind = \"lookalike\"\nlength_m = 0.0\n", "distractors[0].length_m", "0.0"),
        ("grund = \"grass\"\n", "grund", "did you mean 'ground'"),
    ],
)
def test_bad_site_values_give_one_clear_error(tmp_path, text, key, value):
    p = write_site(tmp_path, text, "bad.toml")
    with pytest.raises(ConfigError) as e:
        load_site(str(p))
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith("bad.toml: ") and key in msg and value in msg


def test_bad_build_overrides_name_the_value():
    site = load_site("L3")
    for kw, val in (("illumination", 10.5), ("illumination", 0.0), ("occlusion", 0.95), ("pad_scale", 0.0)):
        with pytest.raises(ConfigError) as e:
            build_scene(site, **{kw: val})
        assert kw in str(e.value) and repr(val) in str(e.value)


def test_pad_corner_order_size_and_scale():
    site = load_site("L1")  # 1.8 x 0.5, yaw 20 deg
    sc = build_scene(site, pad_scale=2.0, rng=np.random.default_rng(0))
    assert sc.pad_size_m == pytest.approx((3.6, 1.0))
    yaw = math.radians(20)
    c, s = math.cos(yaw), math.sin(yaw)
    local = np.array([[1.8, -0.5], [1.8, 0.5], [-1.8, 0.5], [-1.8, -0.5]])
    expected = local @ np.array([[c, -s], [s, c]]).T
    assert np.allclose(sc.pad_corners_ned_m[:, :2], expected)
    assert np.allclose(sc.pad_corners_ned_m[:, 2], -0.02)
    assert sc.pad_yaw_rad == pytest.approx(yaw)


def test_scene_is_deterministic_in_its_rng():
    site = load_site("L4")
    a = build_scene(site, occlusion=0.3, rng=np.random.default_rng(5))
    b = build_scene(site, occlusion=0.3, rng=np.random.default_rng(5))
    c = build_scene(site, occlusion=0.3, rng=np.random.default_rng(6))
    assert all(np.array_equal(x.image(), y.image()) and np.array_equal(x.positions_m, y.positions_m)
               for x, y in zip(a.meshes, b.meshes))
    assert not all(np.array_equal(x.positions_m, y.positions_m) for x, y in zip(a.meshes, c.meshes)) or \
        not all(np.array_equal(x.image(), y.image()) for x, y in zip(a.meshes, c.meshes))


def test_truth_corners_project_the_pad_straight_below():
    cam = default_camera()
    sc = build_scene(load_site("L3"), rng=np.random.default_rng(0))  # 1.2 x 1.0 at yaw 0
    tr = sc.truth(cam, state_at(alt_m=5.02))  # 5 m above the pad's top
    f = cam.K[0, 0]
    # image-up = north: the front-left corner (+L/2, -W/2) is up and left of the centre
    cx, cy = cam.K[0, 2], cam.K[1, 2]
    expected = np.array([[cx - 0.5 * f / 5, cy - 0.6 * f / 5], [cx + 0.5 * f / 5, cy - 0.6 * f / 5],
                         [cx + 0.5 * f / 5, cy + 0.6 * f / 5], [cx - 0.5 * f / 5, cy + 0.6 * f / 5]])
    assert np.allclose(tr.corners_px, expected, atol=1e-9)
    assert tr.in_frame_fraction == 1.0 and tr.visible_fraction == 1.0
    assert np.allclose(tr.bbox_xyxy, tr.bbox_clipped_xyxy)


def test_truth_half_out_of_view_and_out_of_view():
    cam = default_camera()
    sc = build_scene(load_site("L3"), rng=np.random.default_rng(0))
    h = 6.0
    edge_east = h * math.tan(math.radians(30.0))  # the right image edge at 6 m above the pad
    tr = sc.truth(cam, state_at(east_m=-edge_east, alt_m=h + 0.02))
    assert tr.in_frame_fraction == pytest.approx(0.5, abs=1e-9)
    assert tr.bbox_clipped_xyxy[2] == pytest.approx(639.5)
    gone = sc.truth(cam, state_at(east_m=-30.0, alt_m=h))
    assert gone.in_frame_fraction == 0.0 and gone.bbox_clipped_xyxy is None and not gone.visible


def test_truth_hand_built_occlusion(tmp_path):
    # a 1 x 1 pad with a plank across its front half (x from 0 to 0.5)
    p = write_site(tmp_path, '[pad]\nlength_m = 1.0\nwidth_m = 1.0\n'
                   '[[occluders]]\nkind = "plank"\nx_m = 0.25\nlength_m = 0.5\nwidth_m = 1.0\n')
    sc = build_scene(load_site(str(p)), rng=np.random.default_rng(0))
    tr = sc.truth(default_camera(), state_at(alt_m=4.0))
    assert tr.visible_fraction == pytest.approx(0.5, abs=0.02)
    assert tr.in_frame_fraction == 1.0


@pytest.mark.parametrize("occ", [0.1, 0.35, 0.6, 0.9])
def test_occlusion_override_hides_that_share(occ):
    sc = build_scene(load_site("L3"), occlusion=occ, rng=np.random.default_rng(int(occ * 10)))
    tr = sc.truth(default_camera(), state_at(alt_m=6.0))
    assert tr.visible_fraction == pytest.approx(1.0 - occ, abs=0.02)
