"""Replay of stored campaign episodes: the same row, for a landed and a failed one."""

import json
import subprocess
import sys

import pytest

from harness.campaign.runner import run_campaign
from harness.campaign.spec import campaign_from_dict
from harness.campaign.store import RunStore


def replay_spec():
    return campaign_from_dict({"campaign": {
        "name": "replay", "root_seed": 9, "episodes": 1, "sites": ["L3"], "detectors": ["oracle"],
        "controllers": ["improved"], "timeout_s": 60.0,
        # one start above the pad (lands), one far off it (never sees it: TARGET_LOST)
        "params": {"start_north_m": {"grid": [0.5, 18.0]}, "start_alt_m": 6.0, "wind_speed_mps": 2.0},
    }}, source="replay.toml")


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("runs") / "replay"
    run_campaign(replay_spec(), d, executor="serial", progress=False)
    return d


def _replay(run_dir, eid, *extra):
    cmd = [sys.executable, "-m", "harness.cli", "run", "--from", str(run_dir), "--episode", eid, *extra]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300)


def test_replay_reproduces_landed_and_failed_rows(run_dir):
    rows = {r["outcome"]: r for r in RunStore(run_dir).rows()}
    assert set(rows) == {"LANDED_ON_PAD", "TARGET_LOST"}
    for stored in rows.values():
        out = _replay(run_dir, stored["episode_id"], "--no-video")
        assert out.returncode == 0, out.stdout + out.stderr
        assert "replay matches the stored row" in out.stdout
        replayed = json.loads((run_dir / "replay" / stored["episode_id"] / "result.json").read_text())
        for k in ("outcome", "reason", "landing_error_m", "landing_time_s", "touchdown_speed_mps", "sim_time_s", "spec_json"):
            assert replayed[k] == stored[k], k


def test_replay_writes_video_and_trajectory(run_dir):
    eid = next(r["episode_id"] for r in RunStore(run_dir).rows() if r["outcome"] == "LANDED_ON_PAD")
    out = _replay(run_dir, eid, "--out", str(run_dir / "media"))
    assert out.returncode == 0, out.stderr
    import cv2

    cap = cv2.VideoCapture(str(run_dir / "media" / "episode.mp4"))
    n = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
    ok, img = cap.read()
    assert ok and img.shape == (480, 640, 3) and n > 100
    assert (run_dir / "media" / "trajectory.png").stat().st_size > 10_000


def test_replay_of_unknown_episode_is_one_line(run_dir):
    out = _replay(run_dir, "nope")
    assert out.returncode == 2
    assert out.stderr.startswith("error:") and len(out.stderr.strip().splitlines()) == 1


def test_the_store_reads_back_the_spec_each_row_was_flown_from(run_dir, tmp_path):
    """RunStore.stored_episode: the EpisodeSpec of a stored row is the sampler's
    for that episode (so a replay flies the same episode); a missing one names
    what is stored."""
    from harness.campaign.sampler import sample_episodes
    from harness.errors import HarnessError

    store = RunStore(run_dir)
    sampled = {f"{e.root_seed}-{e.index:05d}": e for e in sample_episodes(replay_spec())}
    for eid in sorted(store.done_ids()):
        spec, row = store.stored_episode(eid)
        assert spec == sampled[eid] and row["episode_id"] == eid
    with pytest.raises(HarnessError, match=r"no episode 'nope' \(stored: 9-00000, 9-00001\)"):
        store.stored_episode("nope")
    with pytest.raises(HarnessError, match="not a campaign run"):
        RunStore(tmp_path).stored_episode("9-00000")



def test_a_recorded_episode_flies_as_an_unrecorded_one_under_latency():
    """With the paper's latency the detector takes every other frame; the video still shows every step, and
    drawing those frames leaves the camera's exposure control and noise stream alone: the recorded episode's
    row and telemetry are the unrecorded one's (timing aside), and every step has its frame. Before, each
    video frame went through the episode's sensor and a replay with video flew another episode."""
    from harness.episode.loop import run_episode
    from harness.episode.result import comparable
    from harness.episode.spec import EpisodeSpec, StartSpec
    from harness.perception.timing import LatencySpec

    spec = EpisodeSpec(site="L3", detector="frcnn", controller="improved", root_seed=8, timeout_s=5.0,
                       start=StartSpec(alt_m=5.0, north_m=0.8), latency=LatencySpec(device="i3-4010u"))
    plain, recorded = run_episode(spec), run_episode(spec, record_frames=True)
    assert comparable(recorded.row) == comparable(plain.row)
    a, b = (o.telemetry.drop(columns=["frame_ms"]) for o in (plain, recorded))
    assert a.equals(b)
    assert plain.row["frames"] < 0.6 * len(plain.telemetry)  # the detector did skip frames
    assert len(recorded.frames) == len(recorded.telemetry) and not plain.frames
