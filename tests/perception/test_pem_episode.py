"""A PEM episode: flies the committed L3 model with no renderer, the same rows
on a replay, and bad input is one error line before anything flies."""

import json
import shutil

from harness.episode.loop import build_episode, run_episode
from harness.episode.result import comparable
from harness.episode.spec import EpisodeSpec
from harness.perception.frcnn import default_checkpoint
from harness.perception.pem.model import pem_path

SPEC = EpisodeSpec(site="L3", detector="pem", controller="improved", root_seed=4, timeout_s=60.0)


def test_a_pem_episode_renders_nothing_and_replays_exactly():
    ep = build_episode(SPEC)
    try:
        assert ep.perception.renderer is None and not ep.detector.needs_image
    finally:
        ep.close()
    a, b = run_episode(SPEC), run_episode(SPEC)
    assert a.row["detector"] == "pem" and a.row["frames"] > 100
    assert comparable(a.row) == comparable(b.row)
    assert a.telemetry.drop(columns=["frame_ms"]).equals(b.telemetry.drop(columns=["frame_ms"]))  # less host time
    # detections come from the model, not the truth: some frames are missed or off
    assert a.row["detection_accuracy"] is not None and 0.0 < a.row["detection_accuracy"] <= 1.0
    other = run_episode(SPEC.replace(root_seed=5))
    assert comparable(other.row) != comparable(a.row)


def test_bad_input_is_one_error_line(tmp_path, capsys):
    from harness.cli import main

    assert main(["pem", "fit", "--site", "nowhere"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and "nowhere" in err[0]
    ckpt = tmp_path / "L3.pt"
    shutil.copy(default_checkpoint("L3"), ckpt)
    ckpt.write_bytes(ckpt.read_bytes() + b"\0")  # another checkpoint's bytes
    shutil.copy(pem_path(default_checkpoint("L3")), pem_path(ckpt))
    spec = tmp_path / "s.toml"
    spec.write_text(f'[campaign]\nname = "p"\nsites = ["L3"]\n'
                    f'detectors = [{{name = "pem", options = {{checkpoint = "{ckpt}"}}}}]\n')
    out = tmp_path / "run"
    assert main(["campaign", str(spec), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "fitted for another checkpoint" in err[0] and "harness pem fit --site L3" in err[0]
    assert not out.exists()
    pem_path(ckpt).write_text(json.dumps({"format": "harness-pem"}))
    assert main(["campaign", str(spec), "--out", str(out), "--quiet"]) == 2
    assert "not a harness-pem v1 file" in capsys.readouterr().err


def test_validate_refuses_a_campaign_without_frcnn(tmp_path, capsys):
    from harness.cli import main

    spec = tmp_path / "o.toml"
    spec.write_text('[campaign]\nname = "o"\nsites = ["L3"]\ndetectors = ["oracle"]\n')
    assert main(["pem", "validate", str(spec), "--out", str(tmp_path / "v.json")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no Faster R-CNN (frcnn) episodes" in err[0]


def test_a_frame_table_of_another_site_is_refused(tmp_path, capsys):
    from harness.cli import main
    from harness.perception.pem.collect import fit_campaign, frames_table, save_frames

    frames = tmp_path / "f.parquet"
    save_frames(frames, frames_table([]), fit_campaign("L3", "", 1, 0), {})
    assert main(["pem", "fit", "--site", "L4", "--frames", str(frames), "--out", str(tmp_path / "m.json")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "flown at ['L3']" in err[0] and not (tmp_path / "m.json").exists()
    frames.write_bytes(b"not parquet")
    assert main(["pem", "fit", "--site", "L4", "--frames", str(frames), "--out", str(tmp_path / "m.json")]) == 2
    assert "not a frame table of `harness pem fit`" in capsys.readouterr().err
