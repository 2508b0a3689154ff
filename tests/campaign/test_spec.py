"""Campaign spec parsing and validation: every mistake is one clear ConfigError."""

import math

import pytest

from harness.campaign.params import Distribution
from harness.campaign.sampler import episode_spec, sample_episodes
from harness.campaign.spec import campaign_from_dict, load_campaign
from harness.config import ConfigError
from harness.verdict import SuccessCriteria


def spec(**campaign):
    base = {"name": "t", "root_seed": 5, "episodes": 3, "sites": ["L3"], "detectors": ["oracle"], "controllers": ["paper"]}
    base.update(campaign)
    return {"campaign": base}


def err(data) -> str:
    with pytest.raises(ConfigError) as e:
        campaign_from_dict(data, source="c.toml")
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith("c.toml: ")
    return msg


def test_counts_and_cells():
    s = campaign_from_dict(spec(sites=["L3", "L4"], detectors=["oracle", "gps"],
                                params={"occlusion": {"grid": [0.0, 0.2, 0.4]}}))
    assert s.n_cells == 2 * 2 * 3 and s.n_episodes == 36
    eps = sample_episodes(s)
    assert [e.index for e in eps] == list(range(36))
    assert {(e.site, e.detector, e.occlusion) for e in eps} == {
        (a, b, c) for a in ("L3", "L4") for b in ("oracle", "gps") for c in (0.0, 0.2, 0.4)}
    # 3 consecutive episodes per cell
    assert eps[0].occlusion == eps[2].occlusion == 0.0 and eps[3].occlusion == 0.2


PARAMS = {
    "illumination": {"uniform": [2, 9]},
    "wind_speed_mps": {"choice": [0.5, 2, 4]},  # > 0: turbulence needs a mean wind
    "start_yaw_deg": {"normal": [0, 60], "clip": [-90, 90]},
    "wind_from_deg": 90,
    "turbulence": {"choice": ["none", "light"]},
}


def test_distributions_stay_in_support_and_are_per_episode():
    s = campaign_from_dict(spec(episodes=200, params=PARAMS))
    eps = sample_episodes(s)
    ill = [e.illumination for e in eps]
    assert 2 <= min(ill) and max(ill) <= 9 and max(ill) - min(ill) > 5
    assert {e.wind.speed_mps for e in eps} == {0.5, 2.0, 4.0}
    yaw = [e.start.yaw_deg for e in eps]
    assert min(yaw) >= -90 and max(yaw) <= 90 and (-90 in yaw or 90 in yaw)  # clipped tails reached
    assert all(e.wind.from_deg == 90.0 for e in eps)
    assert {e.wind.turbulence for e in eps} == {"none", "light"}
    # a combination the dynamics cannot fly is a spec error when sampled (before anything runs), not a
    # HARNESS_ERROR row later
    with pytest.raises(ConfigError, match="needs a mean wind"):
        sample_episodes(campaign_from_dict(spec(episodes=50, params={**PARAMS, "wind_speed_mps": {"choice": [0, 2]}})))
    # an episode's draws depend only on (root seed, index): same spec with more episodes agrees
    s2 = campaign_from_dict(spec(episodes=300, params=PARAMS))
    assert episode_spec(s2, 17) == eps[17]
    # a different root seed changes the draws
    s3 = campaign_from_dict(spec(root_seed=6, episodes=200, params={"illumination": {"uniform": [2, 9]}}))
    assert episode_spec(s3, 17).illumination != eps[17].illumination
    assert all(e.root_seed == 5 for e in eps)


def test_plugin_entries_with_options():
    s = campaign_from_dict(spec(detectors=[
        "oracle", {"name": "harness.perception.baselines:GpsDetector", "options": {"sigma_horizontal_m": 2.0}}]))
    assert [d.name for d in s.detectors] == ["oracle", "harness.perception.baselines:GpsDetector"]
    e = sample_episodes(s)[-1]
    assert e.detector == "harness.perception.baselines:GpsDetector"
    assert e.detector_options == {"sigma_horizontal_m": 2.0}


@pytest.mark.parametrize("data, needle", [
    (spec(episods=3), "campaign.episods: unknown key (did you mean 'episodes'?)"),
    (spec(episodes=-1), "campaign.episodes: out of range: -1"),
    (spec(episodes=0), "campaign.episodes: out of range: 0"),
    (spec(params={"ilumination": 3}), "campaign.params.ilumination: unknown key (did you mean 'illumination'?)"),
    (spec(params={"illumination": {"uniformm": [1, 2]}}), "campaign.params.illumination.uniformm: unknown distribution (did you mean 'uniform'?)"),
    (spec(params={"illumination": {"uniform": [5, 2]}}), "lower bound 5.0 is above upper bound 2.0"),
    (spec(params={"illumination": {"uniform": [0, 5]}}), "campaign.params.illumination.uniform: out of range: 0.0 (must be >= 1.0)"),
    (spec(params={"illumination": {"uniform": [1, 2, 3]}}), "expected 2 numbers, got 3"),
    (spec(params={"illumination": {"normal": [5, -1]}}), "sigma must be >= 0"),
    (spec(params={"occlusion": {"choice": [0.1, 0.95]}}), "campaign.params.occlusion.choice: out of range: 0.95"),
    (spec(params={"turbulence": {"choice": ["light", "stormy"]}}), "unknown value 'stormy'"),
    (spec(params={"occlusion": {"grid": []}}), "expected a non-empty list"),
    (spec(params={"occlusion": {"grid": [0.1], "uniform": [0, 1]}}), "expected exactly one of"),
    (spec(params={"occlusion": {"uniform": [0, 0.5], "clip": [0, 1]}}), "clip applies only to a normal"),
    (spec(detectors=["nosuch"]), "campaign.detectors[0]: unknown detector 'nosuch'"),
    (spec(detectors=[{"name": "no_such_pkg.mod:Det"}]), "campaign.detectors[0].name: cannot import 'no_such_pkg.mod:Det': ModuleNotFoundError"),
    (spec(detectors=["harness.perception.baselines:clipped_box"]), "is not a detector: it lacks reset, detect()"),
    (spec(detectors=[{"name": "oracle", "options": {"noise_pxx": 1}}]), "campaign.detectors[0].options.noise_pxx: unknown key"),
    (spec(sites=[]), "campaign.sites: expected at least one site"),
    ({"campaign": {}, "extra": {}}, "extra: unknown key"),
])
def test_malformed_specs(data, needle):
    assert needle in err(data)


@pytest.mark.parametrize("data, message", [
    ({"campaig": {}}, "c.toml: campaig: unknown key (did you mean 'campaign'?)"),
    ({}, "c.toml: campaign: missing required table"),
    (spec(episodes=True), "c.toml: campaign.episodes: expected an integer, got bool True"),
    (spec(timeout_s=math.inf), "c.toml: campaign.timeout_s: must be finite, got inf"),
    (spec(gl="eg"), "c.toml: campaign.gl: unknown value 'eg'; choose from osmesa, egl (did you mean 'egl'?)"),
    (spec(success={"max_eror_m": 1}), "c.toml: campaign.success.max_eror_m: unknown key (did you mean 'max_error_m'?)"),
    (spec(success={"max_error_m": 0}), "c.toml: campaign.success.max_error_m: out of range: 0.0 (must be > 0.0)"),
    (spec(params={"zzzzzzz": 3}), "c.toml: campaign.params.zzzzzzz: unknown key; known: illumination, occlusion,"),
    (spec(params={"blur": 1}), "c.toml: campaign.params.blur: expected true or false, got int 1"),
    (spec(params={"occlusion": 1}), "c.toml: campaign.params.occlusion: out of range: 1.0 (must be <= 0.9)"),
    (spec(params={"illumination": {"uniform": [1, "a"]}}),
     "c.toml: campaign.params.illumination.uniform[1]: expected a number, got str 'a'"),
    (spec(params={"illumination": {"normal": [5, 1], "clip": [0, 2]}}),
     "c.toml: campaign.params.illumination.clip: out of range: 0.0 (must be >= 1.0)"),
    (spec(params={"illumination": {"normal": [5, 1], "clip": [3, 2]}}),
     "c.toml: campaign.params.illumination.clip: lower bound 3.0 is above upper bound 2.0"),
    (spec(params={"gust_start_s": {"normal": [5, 1]}}),
     "c.toml: campaign.params.gust_start_s: a normal distribution of an unbounded parameter needs clip = [lo, hi]"),
    (spec(params={"turbulence": {"uniform": [1, 2]}}),
     "c.toml: campaign.params.turbulence.uniform: a uniform distribution needs a numeric parameter"),
    (spec(params={"occlusion": {"grid": [0.1, 0.1]}}), "c.toml: campaign.params.occlusion.grid: grid values must be distinct"),
    (spec(params={"occlusion": {}}), "c.toml: campaign.params.occlusion: expected exactly one of choice, uniform, normal, "
                                     "grid, got an empty table"),
    (spec(detectors=[3]), "c.toml: campaign.detectors[0]: expected a name or a table {name = ..., options = {...}}, got 3"),
    (spec(detectors=[{"nme": "oracle"}]), "c.toml: campaign.detectors[0].nme: unknown key (did you mean 'name'?)"),
    (spec(detectors=[{"options": {}}]), "c.toml: campaign.detectors[0].name: missing required key"),
    (spec(detectors=["oracle", "oracle"]), "c.toml: campaign.detectors: detector 'oracle' is listed twice"),
    (spec(sites=["L3", "L3"]), "c.toml: campaign.sites: a site is listed twice"),
    (spec(sites=["L3", 2]), "c.toml: campaign.sites[1]: expected a string, got int 2"),
    (spec(groups=[{"zzzzz": []}]), "c.toml: campaign.groups[0].zzzzz: unknown key; a group sets sites, detectors,"),
    (spec(groups={"sites": []}), "c.toml: campaign.groups: expected an array of tables [[campaign.groups]]"),
    (spec(groups=[{"detectors": []}]),
     "c.toml: campaign.groups[0].detectors: expected a non-empty list of detector names or tables"),
])
def test_malformed_specs_name_file_path_and_problem(data, message):
    assert err(data).startswith(message)


def test_defaults_and_single_entries():
    s = campaign_from_dict({"campaign": {"detectors": "oracle"}})
    assert (s.name, s.root_seed, s.episodes, s.sites, s.timeout_s, s.gl) == ("campaign", 0, 1, ("L3",), 120.0, "osmesa")
    assert [i.name for i in s.detectors + s.estimators + s.controllers] == ["oracle", "kalman", "paper"]
    assert s.success == SuccessCriteria() and s.params == {} and s.groups == ()
    # values are the parameter's own type: an integer given for a float is a float
    s = campaign_from_dict(spec(params={"wind_from_deg": 90, "blur": {"choice": [True, False]},
                                        "start_yaw_deg": {"normal": [0, 60]}}))
    assert s.params["wind_from_deg"] == Distribution("fixed", (90.0,))
    assert type(s.params["wind_from_deg"].values[0]) is float
    assert s.params["blur"].values == (True, False)
    assert (s.params["start_yaw_deg"].lo, s.params["start_yaw_deg"].hi) == (-360.0, 360.0)  # clip: the range


def test_load_reports_file_name(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text('[campaign]\nname = "x"\nepisodes = "many"\n')
    with pytest.raises(ConfigError, match=r"^bad.toml: campaign.episodes: expected an integer"):
        load_campaign(p)
    p.write_text("[campaign\n")
    with pytest.raises(ConfigError, match="malformed TOML"):
        load_campaign(p)


def test_groups_add_products():
    s = campaign_from_dict(spec(sites=["L1", "L2"], detectors=["oracle", "gps"], episodes=2,
                                groups=[{"sites": ["aruco"], "detectors": ["aruco"]}]))
    assert s.n_cells == 4 + 1 and s.n_episodes == 10
    eps = sample_episodes(s)
    assert [(e.site, e.detector) for e in eps[-2:]] == [("aruco", "aruco")] * 2
    assert all(e.controller == "paper" for e in eps)
    assert "campaign.groups[0].detector: unknown key (did you mean 'detectors'?)" in err(spec(groups=[{"detector": ["x"]}]))
    assert "campaign.groups[0].sites[0]: unknown site 'L9'" in err(spec(groups=[{"sites": ["L9"]}]))


def test_unknown_site():
    assert "campaign.sites[1]: unknown site 'L9'; known sites:" in err(spec(sites=["L3", "L9"]))


@pytest.mark.parametrize("params, needle", [
    ({"turbulence": "light", "wind_speed_mps": 0.0}, "needs a mean wind"),
    ({"fault_start_s": 3.0}, "fault_* parameters need the fault parameter"),
])
def test_unflyable_combinations_are_one_error_when_sampled(params, needle):
    """Values each in range that no episode can fly together: the spec loads
    (each value is valid), sampling it is one ConfigError of the spec."""
    s = campaign_from_dict(spec(params=params), source="c.toml")
    with pytest.raises(ConfigError) as e:
        sample_episodes(s)
    msg = str(e.value)
    assert msg.startswith("c.toml: campaign.params: a sampled episode is invalid: ") and needle in msg


def test_campaign_command_stops_before_writing_an_unflyable_spec(tmp_path, capsys):
    from harness.cli import main

    p = tmp_path / "bad.toml"
    p.write_text('[campaign]\nname = "x"\nsites = ["L3"]\ndetectors = ["oracle"]\n'
                 '[campaign.params]\nfault_start_s = 3.0\n')
    out = tmp_path / "run"
    assert main(["campaign", str(p), "--out", str(out), "--quiet"]) == 2
    err_lines = capsys.readouterr().err.strip().splitlines()
    assert len(err_lines) == 1 and err_lines[0].startswith("error: bad.toml: campaign.params: a sampled episode is invalid")
    assert not out.exists()
