"""The light model (harness.camera.light) and the site lookup (harness.camera.site), no OpenGL."""

import math

import numpy as np
import pytest

from harness import paths
from harness.camera import textures
from harness.camera.light import illuminance_lux, light_for, sun_share
from harness.camera.meshes import LazyTexture, TextureStream
from harness.camera.scene import build_scene
from harness.camera.site import list_sites, load_site
from harness.config import ConfigError


def test_illuminance_spans_eight_stops_in_equal_steps():
    assert illuminance_lux(1) == pytest.approx(400.0)
    assert illuminance_lux(10) == pytest.approx(100_000.0)
    steps = [illuminance_lux(k + 1) / illuminance_lux(k) for k in range(1, 10)]
    assert steps == pytest.approx([250 ** (1 / 9)] * 9)
    assert steps[0] == pytest.approx(1.85, abs=0.01)
    assert math.log2(illuminance_lux(10) / illuminance_lux(1)) == pytest.approx(7.97, abs=0.01)


@pytest.mark.parametrize("level, elevation_deg", [(1.0, 30.0), (5.5, 55.0), (10.0, 80.0)])
def test_sky_and_sun_sum_to_one_on_flat_ground(level, elevation_deg):
    light = light_for(level, elevation_deg, 135.0)
    down = np.array([0.0, 0.0, 1.0])
    flat = light.ambient_rgb + light.sun_intensity * float(light.sun_dir_ned @ down)
    assert flat == pytest.approx(np.ones(3))
    assert light.illuminance_lux == pytest.approx(illuminance_lux(level))
    assert (sun_share(1.0), sun_share(10.0)) == pytest.approx((0.3, 0.8))


def test_sun_light_travels_away_from_the_sun():
    # sun in the south-east, low: its light travels north-west and down
    d = light_for(6.0, 20.0, 135.0).sun_dir_ned
    assert np.linalg.norm(d) == pytest.approx(1.0)
    assert d[0] > 0 and d[1] < 0 and d[2] > 0
    assert math.degrees(math.asin(d[2])) == pytest.approx(20.0)


def test_light_out_of_range_is_a_config_error():
    with pytest.raises(ConfigError, match="illumination"):
        light_for(10.5, 45.0, 0.0)


def test_sites_are_listed_and_loaded_through_the_path_lookup():
    names = list_sites()
    assert names and all(paths.site_file(n).is_file() for n in names)
    assert load_site(str(paths.site_file("L3"))) == load_site("L3")


def test_a_lazy_texture_does_not_depend_on_the_others_being_made():
    a = build_scene(load_site("L3"))
    b = build_scene(load_site("L3"))
    pad_a = next(m for m in a.meshes if m.is_pad)
    pad_b = next(m for m in b.meshes if m.is_pad)
    for m in a.meshes:  # make every texture of one scene, none but the pad's of the other
        m.image()
    assert isinstance(pad_b.texture, LazyTexture)
    assert np.array_equal(pad_a.image(), pad_b.image())


def test_texture_stream_seeds_follow_the_call_order():
    s1 = TextureStream(np.random.SeedSequence(7))
    s2 = TextureStream(np.random.SeedSequence(7))
    first = s1.lazy(textures.box_side_texture, (0.5, 0.5, 0.5), LazyTexture.RNG)
    s2.lazy(textures.box_side_texture, (0.5, 0.5, 0.5), LazyTexture.RNG)
    second = s2.lazy(textures.box_side_texture, (0.5, 0.5, 0.5), LazyTexture.RNG)  # the stream's second seed
    assert not np.array_equal(first(), second())
    again = TextureStream(np.random.SeedSequence(7)).lazy(textures.box_side_texture, (0.5, 0.5, 0.5), LazyTexture.RNG)
    assert np.array_equal(first(), again())
