"""A campaign over moving carriers: its rows carry the carrier's columns,
its report plots success and landing error against the truck's speed and
the sea state, and the failure search's space spans the platform parameters."""

import subprocess
import sys

import pandas as pd

from harness.campaign.spec import load_campaign
from harness.report.moving_plots import moving_platform_curves
from harness.search.space import SearchSpace

SPEC = """[campaign]
name = "moving-small"
root_seed = 7
episodes = 1
sites = ["truck", "ship"]
detectors = ["oracle"]
controllers = ["improved"]
timeout_s = 60.0

[campaign.params]
platform_speed_mps = {choice = [2.0, 8.0]}
sea_state = {grid = [0, 3]}   # a grid condition a truck does not have (its summary rows hold none)
nav = "ideal"
start_alt_m = 5.0
"""


def test_a_moving_campaign_reports_against_speed_and_sea_state(tmp_path):
    spec = tmp_path / "moving_small.toml"
    spec.write_text(SPEC)
    out = tmp_path / "run"
    res = subprocess.run([sys.executable, "-m", "harness.cli", "campaign", str(spec), "--out", str(out), "--workers",
                          "2", "--quiet"], capture_output=True, text=True, timeout=600)
    assert res.returncode in (0, 1), res.stderr
    rows = pd.read_csv(out / "episodes.csv")
    assert set(rows["platform"]) == {"truck", "ship"} and len(rows) == 4
    truck, ship = rows[rows["platform"] == "truck"], rows[rows["platform"] == "ship"]
    assert truck["sea_state"].isna().all() and ship["sea_state"].notna().all()  # a truck has no sea
    landed = rows[rows["outcome"].str.startswith("LANDED")]
    assert landed["carrier_speed_mps"].notna().all() and landed["relative_touchdown_mps"].notna().all()
    html = (out / "report.html").read_text()
    assert "On moving platforms" in html
    # the figure is drawn only for a run with a moving carrier
    assert moving_platform_curves(rows) is not None
    assert moving_platform_curves(rows.assign(platform="static")) is None


def test_the_failure_search_spans_the_platform_parameters(tmp_path):
    spec = tmp_path / "moving_small.toml"
    spec.write_text(SPEC.replace('{choice = [2.0, 8.0]}', '{uniform = [0.0, 12.0]}'))
    space = SearchSpace(load_campaign(str(spec)))
    assert {"platform_speed_mps", "sea_state"} <= set(space.names)
    # a searched episode of a chosen platform speed and sea state is an ordinary one of those
    ep = space.episode({**space.nominal(), "platform_speed_mps": 11.0, "sea_state": 3}, 5)
    assert ep.platform == {"speed_mps": 11.0, "sea_state": 3}
