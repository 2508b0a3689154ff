"""harness.paths: the shipped data and the user's own (HARNESS_PATH), looked up by name."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from harness import paths
from harness.camera.site import list_sites, load_site
from harness.cli import main
from harness.dynamics.vehicle import JSBSimVehicle
from harness.errors import HarnessError
from harness.perception.frcnn import default_checkpoint

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture
def user_root(tmp_path, monkeypatch):
    """An empty HARNESS_PATH folder."""
    root = tmp_path / "mine"
    root.mkdir()
    monkeypatch.setenv(paths.ENV_VAR, str(root))
    return root


def test_the_checkout_ships_its_top_level_folders(monkeypatch):
    monkeypatch.delenv(paths.ENV_VAR, raising=False)
    assert paths.CHECKOUT == REPO
    assert paths.SHIPPED_SCENES == REPO / "scenes" and paths.SHIPPED_MODELS == REPO / "models"
    assert paths.search_roots() == [REPO]
    assert {"L1", "L3", "N2"} <= set(list_sites())
    assert paths.campaign_file("quick") == REPO / "scenes" / "campaigns" / "quick.toml"
    assert default_checkpoint("L3") == REPO / "models" / "stage2" / "L3.pt"


def test_a_user_site_is_found_and_shadows_a_shipped_one(user_root):
    (user_root / "scenes").mkdir()
    text = (REPO / "scenes" / "L3.toml").read_text()
    (user_root / "scenes" / "mysite.toml").write_text(text)
    (user_root / "scenes" / "L1.toml").write_text(text)
    assert "mysite" in list_sites() and list_sites().count("L1") == 1
    assert load_site("mysite").name == "mysite"
    assert paths.site_file("L1") == user_root / "scenes" / "L1.toml"
    assert load_site("L1").pad == load_site("L3").pad  # the user's L1 is L3's copy
    assert paths.site_file("L2") == REPO / "scenes" / "L2.toml"


def test_a_user_checkpoint_comes_first_and_a_missing_one_names_the_shipped_path(user_root):
    (user_root / "models" / "stage2").mkdir(parents=True)
    shutil.copy(REPO / "models" / "stage2" / "L3.pt", user_root / "models" / "stage2" / "mysite.pt")
    assert default_checkpoint("mysite") == user_root / "models" / "stage2" / "mysite.pt"
    assert default_checkpoint("L3") == REPO / "models" / "stage2" / "L3.pt"
    assert default_checkpoint("nowhere") == REPO / "models" / "stage2" / "nowhere.pt"
    assert paths.writable_root() == user_root


def test_a_user_aircraft_loads_in_jsbsim(user_root):
    ac = user_root / "aircraft" / "f450b"
    shutil.copytree(REPO / "aircraft" / "f450", ac)
    (ac / "f450.xml").rename(ac / "f450b.xml")
    assert paths.aircraft_names() == ["f450", "f450b"]
    vehicle = JSBSimVehicle("f450b", 240.0, np.array([0.0, 0.0, -5.0]))
    assert vehicle.state().pos_ned_m[2] == pytest.approx(-5.0, abs=0.01)


def test_user_campaigns_and_unknown_names(user_root):
    (user_root / "scenes" / "campaigns").mkdir(parents=True)
    (user_root / "scenes" / "campaigns" / "mine.toml").write_text("[campaign]\n")
    assert paths.campaign_file("mine") == user_root / "scenes" / "campaigns" / "mine.toml"
    assert paths.campaign_file("some/where.toml") == Path("some/where.toml")  # a path is left to the loader
    with pytest.raises(HarnessError, match=r"unknown campaign 'nope'.*known campaigns: .*mine.*quick"):
        paths.campaign_file("nope")


def test_a_harness_path_entry_that_is_no_folder_is_one_error(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv(paths.ENV_VAR, f"{tmp_path}{os.pathsep}{tmp_path / 'typo'}")
    with pytest.raises(HarnessError, match=r"HARNESS_PATH entry '.*typo' is not a folder"):
        paths.search_roots()
    assert main(["scenes", "list"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: HARNESS_PATH entry")


def test_sites_are_known_from_any_folder(tmp_path):
    """The README's failure: run outside the checkout, the harness knew no site."""
    env = {k: v for k, v in os.environ.items() if k != paths.ENV_VAR}
    env["PYTHONPATH"] = str(REPO)  # this checkout's harness, whatever the venv has installed
    proc = subprocess.run([sys.executable, "-P", "-m", "harness.cli", "scenes", "list"], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    names = [line.split()[0] for line in proc.stdout.splitlines()]
    assert {"L1", "L2", "L3", "L4", "L5"} <= set(names)


def test_a_checkout_path_typed_outside_the_checkout_names_the_shipped_campaign(tmp_path, monkeypatch, capsys):
    """The README's `harness campaign --explain scenes/campaigns/quick.toml`, from another folder."""
    monkeypatch.chdir(tmp_path)
    assert main(["campaign", "--explain", "scenes/campaigns/quick.toml"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == ("error: scenes/campaigns/quick.toml: no such file here; 'quick' is a shipped campaign: "
                   "give its name (harness campaign quick)")
    assert main(["campaign", "--explain", "quick"]) == 0  # which works from here
    assert main(["campaign", "--explain", "elsewhere/nothing.toml"]) == 2
    assert "no such file" in capsys.readouterr().err
