"""``harness campaign --explain SPEC``: every parameter with its unit, range,
default and doc, from the table validation uses; a bad SPEC is one error line."""

import math
import os
import subprocess
import sys
from pathlib import Path

import pytest
from pydantic import ValidationError

from harness.campaign.explain import explain
from harness.campaign.params import PARAMS, UNIT_SUFFIXES, params_table
from harness.campaign.spec import CampaignFields, campaign_from_dict

ROOT = Path(__file__).parents[2]
HARNESS = [sys.executable, "-m", "harness.cli"]
SPEC = {"campaign": {"name": "x", "sites": ["L3"], "detectors": ["oracle"], "episodes": 2, "params": {
    "illumination": {"uniform": [2, 9]}, "turbulence": {"choice": ["light", "none"]}, "wind_speed_mps": 3,
    "start_yaw_deg": {"normal": [10, 30], "clip": [-45, 45]}, "occlusion": {"grid": [0.0, 0.3]}}}}


def test_every_parameter_is_explained_with_unit_range_default_and_doc():
    lines = explain(campaign_from_dict(SPEC, source="x.toml"))
    for name, p in PARAMS.items():
        head = [i for i, line in enumerate(lines) if line.startswith(f"{name} [")]
        assert len(head) == 1, name
        line, doc = lines[head[0]], lines[head[0] + 1]
        assert p.unit and line.startswith(f"{name} [{p.unit}]: {p.range_text}; default {p.default_text};"), line
        assert p.doc and doc.startswith(f"    {p.doc}"), (name, doc)
    # the campaign's own keys, with their descriptions
    for key, info in CampaignFields.model_fields.items():
        assert info.description and any(line.startswith(key + " ") and info.description in line for line in lines), key


def test_explain_shows_how_the_spec_varies_each_parameter():
    text = "\n".join(explain(campaign_from_dict(SPEC, source="x.toml")))
    assert text.startswith("x.toml: campaign 'x', 4 episodes (2 per cell x 2 cells), root seed 0")
    assert 'illumination [1]: [1, 10]; default the site\'s; this campaign: uniform [2, 9], nominal 5.5' in text
    assert 'turbulence [-]: "none" | "light" | "moderate" | "severe"; default "none"; ' \
           'this campaign: choice ["light", "none"], nominal "light"' in text
    assert "wind_speed_mps [m/s]: [0, 15]; default 0; this campaign: 3\n" in text
    assert "start_yaw_deg [deg]: [-360, 360]; default 0; this campaign: normal [10, 30] clip [-45, 45], nominal 10" in text
    assert "gust_start_s [s]: [0, inf); default 10; this campaign: not set" in text
    assert "nav_baro_drift_tau_s [s]: (0, 1e+06]; default the nav level's" in text


def test_explained_ranges_are_the_validated_ones():
    """What --explain says a parameter admits is what loading admits: a closed
    end of its range loads, a step beyond either end does not; every choice loads."""
    model = params_table()
    for name, p in PARAMS.items():
        if not p.numeric:
            for choice in p.choices:
                model.model_validate({name: {"choice": [choice]}})
            continue
        (lo, hi), text = p.range, p.range_text
        for end, closed, outside in ((lo, text[0] == "[", lo - 1.0), (hi, text[-1] == "]", hi + 1.0)):
            if math.isfinite(end):
                if closed:
                    model.model_validate({name: end})
                with pytest.raises(ValidationError):
                    model.model_validate({name: outside})


def test_units_follow_the_names():
    """Names carry units: a parameter whose name ends in a unit suffix has that unit."""
    for name, p in PARAMS.items():
        for suffix, unit in UNIT_SUFFIXES:
            if name.endswith(suffix):
                assert p.unit == unit, name
                break


def test_cli_explain_runs_nothing_and_a_bad_spec_is_one_error_line(tmp_path):
    env = dict(os.environ, PYOPENGL_PLATFORM="osmesa")
    out = tmp_path / "out"
    res = subprocess.run(HARNESS + ["campaign", "--explain", "scenes/campaigns/quick.toml", "--out", str(out)],
                         capture_output=True, text=True, env=env, timeout=300, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    assert res.stdout.startswith("quick.toml: campaign 'quick', ")
    assert all(f"\n{name} [" in res.stdout for name in PARAMS)
    assert not out.exists()  # no run folder, no report
    bad = tmp_path / "bad.toml"
    bad.write_text('[campaign]\nsites = ["L3"]\ndetectors = ["oracle"]\n[campaign.params]\nilumination = 3\n')
    res = subprocess.run(HARNESS + ["campaign", "--explain", str(bad)], capture_output=True, text=True, env=env,
                         timeout=300, cwd=ROOT)
    assert res.returncode == 2 and res.stdout == ""
    assert res.stderr.strip().splitlines() == [
        "error: bad.toml: campaign.params.ilumination: unknown key (did you mean 'illumination'?)"]


def test_two_names_of_one_field_are_said_and_never_both_given(tmp_path, capsys):
    """noise and camera_noise set one field: --explain says so beside each, and a campaign or a
    `harness run --set` giving both is one error line (neither would win silently)."""
    from harness.cli import main

    assert main(["campaign", "--explain", "quick"]) == 0
    out = capsys.readouterr().out.splitlines()
    doc = out[next(i for i, line in enumerate(out) if line.startswith("noise [")) + 1]
    assert doc.endswith("(the same field as camera_noise: a campaign gives one of them)")
    spec = tmp_path / "dup.toml"
    spec.write_text('[campaign]\nname = "d"\nsites = ["L3"]\n[campaign.params]\nblur = true\ncamera_blur = false\n')
    assert main(["campaign", "--explain", str(spec)]) == 2
    assert capsys.readouterr().err.strip() == ("error: dup.toml: campaign.params.camera_blur: sets the same field as "
                                               "'blur' (camera.blur): give one of them")
    assert main(["run", "L3", "--set", "exposure=fixed", "--set", "camera_exposure=auto"]) == 2
    assert "sets the same field as 'exposure'" in capsys.readouterr().err
