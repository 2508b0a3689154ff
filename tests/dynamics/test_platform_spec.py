"""A site's [platform] table and the campaign's platform parameters: what a
kind uses is kept, a ship must have its sea, bad values are one error line."""

import subprocess
import sys

import pytest

from harness.camera.site import load_site
from harness.config import ConfigError
from harness.dynamics.platform_spec import PlatformSpec
from harness.episode.spec import EpisodeSpec, platform_spec


def test_a_kind_keeps_what_it_uses():
    truck = PlatformSpec(kind="truck", speed_mps=4.0, turn_rate_dps=2.0, sea_state=3).in_effect()
    assert (truck.speed_mps, truck.turn_rate_dps, truck.sea_state) == (4.0, 2.0, None)
    ship = PlatformSpec(kind="ship", speed_mps=3.0, turn_rate_dps=2.0, sea_state=3).in_effect()
    assert (ship.speed_mps, ship.turn_rate_dps, ship.sea_state) == (3.0, 0.0, 3)
    assert PlatformSpec(speed_mps=9.0).in_effect() == PlatformSpec()
    # an episode's overrides over the site's table, then what its kind uses: a truck row has no sea
    spec = EpisodeSpec(site="truck", platform={"speed_mps": 10.0, "sea_state": 5})
    p = platform_spec(spec, load_site("truck"))
    assert (p.kind, p.speed_mps, p.sea_state) == ("truck", 10.0, None)


def test_a_ship_needs_its_sea_given_once(tmp_path):
    for body, word in (("", "needs its sea"), ("sea_state = 3\nwave_height_m = 1.0\n", "not both")):
        f = tmp_path / "boat.toml"
        f.write_text(f'ground = "sea"\n[platform]\nkind = "ship"\n{body}')
        with pytest.raises(ConfigError, match=word):
            load_site(str(f))


def test_a_bad_platform_value_is_one_error_line(tmp_path):
    spec = tmp_path / "c.toml"
    spec.write_text('[campaign]\nname = "c"\nsites = ["truck"]\ndetectors = ["oracle"]\ncontrollers = ["improved"]\n'
                    '[campaign.params]\nplatform_speed_mps = 40.0\n')
    res = subprocess.run([sys.executable, "-m", "harness.cli", "campaign", str(spec), "--out", str(tmp_path / "r")],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and "platform_speed_mps" in lines[0], res.stderr
    assert not (tmp_path / "r").exists()
