"""A search on the PEM confirms its failures rendered: each reported failure is
flown again with the real detector and the same spec; a campaign not flying
the PEM is refused before anything flies."""

from harness.campaign.store import RunStore
from harness.episode.loop import run_episode
from harness.episode.spec import EpisodeSpec
from harness.perception.pem.validate import with_detector
from harness.search.confirm import confirm


def test_a_reported_pem_failure_is_flown_rendered_with_the_same_spec(tmp_path):
    spec = EpisodeSpec(site="L3", detector="pem", controller="paper", root_seed=8, timeout_s=20.0)
    out = run_episode(spec)
    store = RunStore(tmp_path / "run")
    store.create({"campaign": "t"})
    store.put(out.row)
    twin = EpisodeSpec.from_json(with_detector(out.row["spec_json"], "frcnn"))
    assert twin.detector == "frcnn" and twin.replace(detector="pem") == spec  # only the detector differs
    res = confirm(tmp_path / "run", {"shrunk": [], "not_shrunk": [out.row["episode_id"]]}, workers=1)
    e = res["episodes"][out.row["episode_id"]]
    assert res["confirmed"] == 1 and e["kept"] == (not e["success"]) and res["kept"] == int(e["kept"])
    assert e["detector"] == "frcnn"  # what the real detector did, not the PEM


def test_confirm_rendered_needs_a_campaign_flying_the_pem(capsys):
    from harness.cli import main

    assert main(["search", "search", "--budget", "2", "--confirm-rendered"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "the campaign flies no detector = \"pem\"" in err[0]
