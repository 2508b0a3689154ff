"""A fine-tune is a function of its inputs.

Real `harness train stage2` processes on real renders, with a small budget
(2 epochs of 6 images: the code path of the full recipe, in seconds): the
same command gives bit-identical weights alone, beside two other trainings
(a busy machine), and in a pool of workers; a checkpoint of other inputs is
not overwritten; a low-contrast site's fine-tune, the doctor and a
campaign's preflight say so, with the measured contrast.
"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from harness.perception.contrast import LOW_CONTRAST_KS
from harness.perception.provenance import file_sha256
from harness.perception.readiness import BAND_ACCURACY_MIN, assess

REPO = Path(__file__).resolve().parents[2]
LOW_CONTRAST_ROOT = REPO / "examples" / "low_contrast"
TINY = ["--epochs", "2", "--images", "6", "--base-views", "2", "--quiet"]


def _env(**extra) -> dict:
    return {**os.environ, "PYOPENGL_PLATFORM": "osmesa", **extra}


def _train(args: list[str], env: dict | None = None) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "harness.cli", "train", "stage2", *args], env=env or _env(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _done(p: subprocess.Popen) -> tuple[int, str, str]:
    out, err = p.communicate(timeout=600)
    return p.returncode, out, err


def _weights(path: Path) -> dict:
    return torch.load(path, map_location="cpu", weights_only=True)["state_dict"]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """A alone; then, at once, B (into a copy of A: the same inputs), a
    two-worker pool fine-tuning L3 and L5, and a run of another seed into A
    (refused): four processes on the machine's cores."""
    d = tmp_path_factory.mktemp("repro")
    rc, out, err = _done(_train(["--site", "L3", "--out", str(d / "A.pt"), "--eval-frames", "0", *TINY]))
    assert rc == 0, err
    shutil.copy(d / "A.pt", d / "B.pt")
    a_sha = file_sha256(d / "A.pt")
    procs = {
        "B": _train(["--site", "L3", "--out", str(d / "B.pt"), "--eval-frames", "0", *TINY]),
        "pool": _train(["--site", "L3", "--site", "L5", "--workers", "2", "--out", str(d / "pool_{site}.pt"),
                        "--eval-frames", "0", *TINY]),
        "refused": _train(["--site", "L3", "--out", str(d / "A.pt"), "--seed", "1", "--eval-frames", "0", *TINY]),
    }
    done = {k: _done(p) for k, p in procs.items()}
    assert done["B"][0] == 0 and done["pool"][0] == 0, (done["B"][2], done["pool"][2])
    return d, {"A": out, **{k: v[1] for k, v in done.items()}}, done["refused"], a_sha


def test_the_same_command_gives_the_same_weights_alone_busy_and_in_a_pool(runs):
    d = runs[0]
    a = _weights(d / "A.pt")
    for other in ("B.pt", "pool_L3.pt"):
        b = _weights(d / other)
        assert a.keys() == b.keys()
        assert all(torch.equal(a[k], b[k]) for k in a), other
    l5 = _weights(d / "pool_L5.pt")
    assert any(not torch.equal(a[k], l5[k]) for k in a if a[k].is_floating_point())  # another site, other weights
    metas = {n: torch.load(d / f"{n}.pt", weights_only=True)["meta"] for n in ("A", "B", "pool_L3", "pool_L5")}
    assert len({m["weights_sha256"] for m in metas.values()}) == 2
    assert metas["A"]["inputs_sha256"] == metas["pool_L3"]["inputs_sha256"] != metas["pool_L5"]["inputs_sha256"]


def test_a_replaced_checkpoint_of_the_same_inputs_is_said_identical(runs):
    out = runs[1]
    assert "the same inputs as the checkpoint it replaced, and the same weights" in out["B"]
    assert "replaced" not in out["A"]
    assert out["pool"].count("weights sha256") == 2  # one report per site


def test_the_checkpoint_records_its_inputs_and_its_budget(runs):
    from harness.numerics import numeric_platform

    d = runs[0]
    meta = torch.load(d / "A.pt", weights_only=True)["meta"]
    inputs = meta["inputs"]
    assert inputs["stage1_sha256"] == file_sha256(REPO / "models" / "stage1.pt")
    assert inputs["site"]["name"] == "L3" and len(inputs["site"]["sha256"]) == 64
    assert inputs["numeric_platform"] == numeric_platform()
    assert inputs["recipe"]["train"]["epochs"] == 2 and inputs["recipe"]["images"] == 6
    h = meta["train"]
    # 6 images in batches of 5: 2 steps an epoch; the schedule spans the budget run
    assert h["stop"] == "budget" and h["iterations"] == 4 and h["schedule_iterations"] == 4
    assert h["train_s"] > 0 and "time" not in h["stop"]


def test_a_checkpoint_of_other_inputs_is_not_overwritten(runs):
    d, _, (rc, out, err), before = runs
    assert rc == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:")
    assert "recipe.train.seed" in lines[0] and "--force" in lines[0]
    assert file_sha256(d / "A.pt") == before


@pytest.fixture(scope="module")
def low_contrast(tmp_path_factory):
    """The shipped example of a low-contrast site, fine-tuned (small budget) into a user folder."""
    root = tmp_path_factory.mktemp("lowroot")
    shutil.copytree(LOW_CONTRAST_ROOT / "scenes", root / "scenes")
    rc, out, err = _done(_train(["--site", "orange_mat", "--eval-frames", "10", *TINY],
                                env=_env(HARNESS_PATH=str(root))))
    assert rc == 0, err
    return root, out


def test_a_low_contrast_fine_tune_warns_with_its_contrast_and_bands(low_contrast):
    root, out = low_contrast
    assert (root / "models" / "stage2" / "orange_mat.pt").is_file()  # the first HARNESS_PATH folder
    assert "unseen conditions: all" in out and "illumination 1-4" in out and "occlusion 0.25-0.5" in out
    warn = [ln for ln in out.splitlines() if "warning: orange_mat: low pad contrast" in ln]
    assert len(warn) == 1
    meta = torch.load(root / "models" / "stage2" / "orange_mat.pt", weights_only=True)["meta"]
    assert meta["contrast"]["ks"] < LOW_CONTRAST_KS and f"KS {meta['contrast']['ks']:.2f}" in warn[0]


def test_the_shipped_sites_are_not_low_contrast_but_the_example_is(monkeypatch):
    from harness.perception.contrast import pad_contrast

    monkeypatch.setenv("HARNESS_PATH", str(LOW_CONTRAST_ROOT))
    low, plain = pad_contrast("orange_mat"), pad_contrast("L3")
    assert low["ks"] < LOW_CONTRAST_KS < plain["ks"]
    assert abs(low["pad_grey"] - low["ground_grey"]) < abs(plain["pad_grey"] - plain["ground_grey"])


def test_doctor_and_a_campaign_preflight_repeat_the_warning(low_contrast, monkeypatch, tmp_path, capsys):
    from harness.campaign.cli import _warn_checkpoints
    from harness.campaign.spec import load_campaign
    from harness.doctor import check_readiness

    root, _ = low_contrast
    monkeypatch.setenv("HARNESS_PATH", str(root))
    checks = [c for c in check_readiness() if c.name == "detector orange_mat"]
    assert checks and all(c.level == "warn" for c in checks)
    assert any("low pad contrast" in c.detail for c in checks)
    spec = tmp_path / "c.toml"
    spec.write_text('[campaign]\nname = "c"\nepisodes = 1\nsites = ["orange_mat", "L3"]\n'
                    'detectors = [{name = "frcnn", options = {runtime = "torch"}}]\ncontrollers = ["paper"]\n')
    cspec = load_campaign(spec)
    assert ("orange_mat", str(root / "models" / "stage2" / "orange_mat.pt")) in cspec.checkpoints
    _warn_checkpoints(cspec)
    err = capsys.readouterr().err
    assert "(orange_mat): low pad contrast" in err
    assert "low pad contrast" not in "".join(ln for ln in err.splitlines() if "(L3)" in ln)


def _meta(bands: dict, false: int = 0, ks: float = 0.9) -> dict:
    row = lambda acc, n: {"accuracy": acc, "accuracy_paper": acc, "false_detections": 0, "frames": n,  # noqa: E731
                          "frames_visible": n}
    illum = {k: row(v, 30) for k, v in bands.items()}
    return {"stage": "stage2", "unseen": {"overall": {**row(0.95, 100), "false_detections": false},
                                          "illumination": illum, "occlusion": {"0": row(1.0, 30)}},
            "contrast": {"ks": ks, "pad_grey": 150, "ground_grey": 100, "input": "CLAHE grayscale"}}


def test_readiness_warns_below_each_bar_and_only_there():
    assert assess(_meta({"1-4": 0.95, "4-7": 1.0})).warnings == []
    w = assess(_meta({"1-4": BAND_ACCURACY_MIN - 0.1, "4-7": 1.0})).warnings
    assert len(w) == 1 and w[0].startswith("illumination 1-4: accuracy 80.0 % (24 of 30 frames")
    assert "95 % interval" in w[0]
    w = assess(_meta({"1-4": 0.95}, false=6)).warnings
    assert len(w) == 1 and "6 of 100 unseen frames (6.0 %)" in w[0]
    assert len(assess(_meta({"1-4": 0.95}, false=5)).warnings) == 0  # 5 % is not above 5 %
    w = assess(_meta({"1-4": 0.95}, ks=LOW_CONTRAST_KS - 0.01)).warnings
    assert len(w) == 1 and "low pad contrast" in w[0]
    assert "never evaluated" in assess({"stage": "stage2", "contrast": {"ks": 1.0, "pad_grey": 1, "ground_grey": 2,
                                                                       "input": "x"}}).warnings[0]


def test_bench_train_measures_the_recipe_and_quotes_the_paper():
    import json

    res = subprocess.run([sys.executable, "-m", "harness.cli", "bench", "train", "--epochs", "1", "--images", "10",
                          "--json"], env=_env(), capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    r = json.loads(res.stdout)
    assert r["images"] == 10 and r["iterations_timed"] == 2 and r["threads"] == 1  # 10 images, batches of 5
    assert r["s_per_epoch"] == pytest.approx(2 * r["s_per_iteration"], rel=0.01)
    assert r["recipe_images"] == 50 and r["recipe_iterations"] == 10 * r["recipe_epochs"]
    assert r["recipe_projected_s"] == pytest.approx(r["render_augment_s"] + r["recipe_iterations"]
                                                    * r["s_per_iteration"], rel=0.02)
    assert r["paper_s_per_image_epoch"] == pytest.approx(623 / (50 * 25), abs=1e-4)
    assert r["speedup_vs_paper"] == pytest.approx(r["paper_s_per_image_epoch"] / r["s_per_image_epoch"], rel=0.02)
