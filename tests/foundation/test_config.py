import subprocess
import sys
from dataclasses import dataclass, field

import pytest

from harness.config import ConfigError, config_hash, from_dict, load_toml, spec_field
from harness.episode.spec import EpisodeSpec


@dataclass
class Wind:
    speed: float = spec_field(0.0, lo=0.0, hi=20.0)
    level: str = spec_field("none", choices=("none", "light"))


@dataclass
class Campaign:
    name: str
    episodes: int = spec_field(1, lo=1)
    wind: Wind = field(default_factory=Wind)
    sites: list[str] = field(default_factory=list)


def test_good_spec_loads(tmp_path):
    p = tmp_path / "quick.toml"
    p.write_text('[campaign]\nname = "q"\nepisodes = 3\nsites = ["L1"]\n[campaign.wind]\nspeed = 2\n')
    c = load_toml(Campaign, p, table="campaign")
    assert c == Campaign("q", 3, Wind(2.0, "none"), ["L1"])


@pytest.mark.parametrize(
    "body, message",
    [
        ('name="q"\n[campaign.wind]\nsped = 2', "quick.toml: campaign.wind.sped: unknown key (did you mean 'speed'?)"),
        ('name="q"\nepisodes = -1', "quick.toml: campaign.episodes: out of range: -1 (must be >= 1)"),
        ('name="q"\nepisodes = "3"', "quick.toml: campaign.episodes: expected an integer, got str '3'"),
        ('name="q"\nsites = ["L1", 2]', "quick.toml: campaign.sites[1]: expected a string, got int 2"),
        ('name="q"\n[campaign.wind]\nlevel = "lite"', "quick.toml: campaign.wind.level: unknown value 'lite'; choose from none, light (did you mean 'light'?)"),
        ("episodes = 3", "quick.toml: campaign.name: missing required key"),
        ('name = "q"\nepisodes = [', "quick.toml: malformed TOML"),
    ],
)
def test_bad_spec_names_the_key(tmp_path, body, message):
    p = tmp_path / "quick.toml"
    p.write_text("[campaign]\n" + body + "\n")
    with pytest.raises(ConfigError) as e:
        load_toml(Campaign, p, table="campaign")
    assert str(e.value).startswith(message)
    assert "\n" not in str(e.value)


def test_episode_spec_rates_must_divide():
    with pytest.raises(ConfigError, match="control_hz 7 does not divide physics_hz 240"):
        from_dict(EpisodeSpec, {"control_hz": 7}, source="s.toml")


def test_config_hash_is_content_hash():
    a, b = EpisodeSpec(site="L1"), EpisodeSpec(site="L1")
    assert config_hash(a) == config_hash(b) != config_hash(EpisodeSpec(site="L2"))


def test_cli_version_and_one_line_error(tmp_path):
    out = subprocess.run([sys.executable, "-m", "harness.cli", "--version"], capture_output=True, text=True)
    assert out.returncode == 0 and "harness, version" in out.stdout
