"""The README's figures and the model card agree with the measurement files they come from.

The first tests run against the repository's own committed files and fail
(never skip) when those files are missing; the rest use small synthetic
measurement files in tmp_path.
"""

from __future__ import annotations

import json
import math
import re
import shutil
from pathlib import Path

import pandas as pd
import pytest

from harness.cli import main
from harness.docs.bench import load_bench, render_bench, stage_table
from harness.docs.calm import render_generalisation_calm
from harness.docs.constants import render_constants
from harness.docs.engine import document_blocks, readme_blocks, render_blocks
from harness.docs.generalisation import (
    GEN_COLUMNS,
    GEN_TARGET_SITES,
    GEN_TARGETS,
    load_generalisation,
    render_generalisation,
)
from harness.docs.moving import MOVING_TARGETS, judge_moving_target
from harness.docs.paper import aggregate_detector, failure_upper95, load_paper, render_paper
from harness.docs.recording import record_generalisation, record_paper
from harness.docs.rows import MIN_TARGET_EPISODES
from harness.docs.sources import Sources
from harness.errors import HarnessError
from harness.measured import machine_text

REPO = Path(__file__).resolve().parents[1]
ALL_BLOCKS = {"bench", "constants", "paper", "paper-gnss-denied", "detector", "generalisation", "generalisation-calm",
              "verify", "moving", "moving-targets", "external", "pem", "obstacles"}
GUIDE_BLOCKS = {"ref-parameters", "ref-cli", "ref-columns", "ref-data", "ref-sea", "ref-camera-json"}
#: read from the source, not a measurement (harness/docs/modules.py)
CODE_BLOCKS = {"modules"}


def _committed_blocks() -> dict[str, str]:
    """Every generated block of the README and the guide's pages, name -> body."""
    out = {}
    for blocks in document_blocks(Sources()).values():
        out.update(blocks)
    return out


# -- the committed documents ---------------------------------------------------------------------------------


def test_the_readme_and_the_guide_have_every_generated_block():
    assert set(_committed_blocks()) == ALL_BLOCKS | GUIDE_BLOCKS | CODE_BLOCKS
    assert {"paper", "detector"} <= set(readme_blocks((REPO / "README.md").read_text()))  # the headline figures


@pytest.mark.parametrize("name", sorted(ALL_BLOCKS - {"constants", "verify"}))
def test_every_measured_block_names_its_machine(name):
    """The CPU model, the CPU count and the SIMD level of the numeric platform, from the measurement's own
    metadata, or in words that the metadata does not record them."""
    body = render_blocks(Sources(), [name])[name]
    m = re.search(r"\(machine: ([^)]*)\)|; machine: ([^)]*)\)", body)
    assert m, f"block {name!r} names no machine"
    text = m.group(1) or m.group(2)
    assert "CPU model not recorded" in text or re.search(r"[A-Za-z]{3}", text.split(",")[0]), text
    assert re.search(r"x86_64|aarch64|numeric platform not recorded", text), text


def test_machine_text_from_a_manifest():
    assert machine_text({"cpu_model": "AMD EPYC 7B13", "cpus": 2, "numeric_platform":
                              "x86_64 avx2+fma [e23db164]; numpy 2.4.6"}) == "AMD EPYC 7B13, 2 CPUs, x86_64 avx2+fma [e23db164]"
    assert machine_text({}) == "CPU model not recorded, numeric platform not recorded"


@pytest.mark.parametrize("name", sorted(ALL_BLOCKS | GUIDE_BLOCKS | CODE_BLOCKS))
def test_every_block_equals_what_the_committed_files_and_the_code_give(name):
    """Fails if reports/baselines/bench.json, reports/baselines/paper/ or a checkpoint is missing."""
    current = _committed_blocks()[name]
    assert current == render_blocks(Sources(), [name])[name], \
        f"block {name!r} is stale: run `harness docs write`"


def test_paper_aggregation_agrees_with_the_runs_own_table_iii():
    """The per-detector figures recomputed from summary.csv equal Table III, which the run pooled from its rows."""
    paper_dir = Sources().paper_dir
    summary, _ = load_paper(paper_dir)
    table = pd.read_csv(paper_dir / "table_iii.csv").dropna(subset=["detector"])
    for _, row in table[table["episodes"] > 0].iterrows():
        a = aggregate_detector(summary[summary["detector"] == row["detector"]])
        assert a["flown"] == row["episodes"]
        for ours, theirs in (("landing_error_mean_m", "accuracy_m"), ("descent_speed_mean_mps", "landing_speed_mps"),
                             ("landing_time_mean_s", "time_s"), ("success_rate", "success_rate")):
            assert a[ours] == pytest.approx(row[theirs], nan_ok=True), (row["detector"], ours)


def test_model_card_equals_what_the_checkpoints_give(tmp_path):
    models = tmp_path / "models"
    models.mkdir()
    shutil.copyfile(REPO / "models" / "stage1.pt", models / "stage1.pt")
    shutil.copytree(REPO / "models" / "stage2", models / "stage2")
    from harness.perception.card import write_card

    assert write_card(models).read_text() == (REPO / "models" / "MODEL_CARD.md").read_text()


def test_model_card_has_no_figure_without_a_source():
    card = (REPO / "models" / "MODEL_CARD.md").read_text()
    assert "measured once" not in card
    assert "97.5 %" not in card and "81 %" not in card


# -- synthetic measurement files -----------------------------------------------------------------------------

MEASURED = {"date": "2027-01-02", "command": "harness bench all --json --out reports/baselines/bench.json",
            "host": "h", "cpus": 2, "version": "0.1.0", "git_commit": "0123456789abcdef", "git_dirty": False}


def _bench_doc() -> dict:
    return {"measured": dict(MEASURED), "benches": {
        "dynamics": {"real_time_factor": 438.2, "steps_per_s": 105123.0, "physics_hz": 240,
                     "baseline_real_time_factor": 745.1},
        "render": {"ms_per_frame": 14.44, "width_px": 640, "height_px": 480,
                   "configs": [{"backend": "osmesa", "shader": "lambert", "ms_per_frame": 14.44},
                               {"backend": "egl", "shader": "lambert", "error": "no EGL"},
                               {"backend": "osmesa", "shader": "pbr", "ms_per_frame": 43.1}]},
        "detector": {"ms_per_frame": 17.8, "threads": 1, "baseline_ms_per_frame": 95.5},
        "episode": {"oracle_real_time_factor": 139.0, "full_real_time_factor": 1.344, "perception_slowdown": 103.4},
        "campaign": {"episodes_per_min_1_worker": 239.0, "episodes_per_min_2_workers": 464.0,
                     "speedup_2_workers": 1.94},
    }}


def _summary_rows() -> list[dict]:
    """Two sites for frcnn (weights differ), one for gps, one aruco cell."""
    base = {"estimator": "kalman", "controller": "paper", "errors": 0, "success_lo95": 0.0, "success_hi95": 1.0,
            "frame_ms_mean": 20.0, "cpu_percent_mean": 99.0}
    return [
        {**base, "site": "L1", "detector": "frcnn", "flown": 6, "landed": 6, "successes": 6, "success_rate": 1.0,
         "failure_rate_upper95": 0.393, "landing_error_mean_m": 0.1, "descent_speed_mean_mps": 0.3,
         "landing_time_mean_s": 30.0, "detection_accuracy_pct": 90.0},
        {**base, "site": "L2", "detector": "frcnn", "flown": 4, "landed": 2, "successes": 1, "errors": 1,
         "success_rate": 0.25, "failure_rate_upper95": 0.98, "landing_error_mean_m": 0.5,
         "descent_speed_mean_mps": 0.2, "landing_time_mean_s": 40.0, "detection_accuracy_pct": 100.0},
        {**base, "site": "L1", "detector": "gps", "flown": 6, "landed": 6, "successes": 0, "success_rate": 0.0,
         "failure_rate_upper95": 1.0, "landing_error_mean_m": 2.2, "descent_speed_mean_mps": 0.5,
         "landing_time_mean_s": 20.0, "detection_accuracy_pct": float("nan")},
        {**base, "site": "aruco", "detector": "aruco", "flown": 6, "landed": 0, "successes": 0, "success_rate": 0.0,
         "failure_rate_upper95": 1.0, "landing_error_mean_m": float("nan"), "descent_speed_mean_mps": float("nan"),
         "landing_time_mean_s": float("nan"), "detection_accuracy_pct": 50.0},
    ]


README = """# x

intro

<!-- generated: bench -->
old
<!-- /generated -->

text between

<!-- generated: paper -->
old
<!-- /generated -->

tail
"""


@pytest.fixture
def sources(tmp_path) -> Sources:
    """A README with bench and paper blocks, and their measurement files, all in tmp_path."""
    baselines = tmp_path / "baselines"
    (baselines / "paper").mkdir(parents=True)
    (baselines / "bench.json").write_text(json.dumps(_bench_doc()))
    pd.DataFrame(_summary_rows()).to_csv(baselines / "paper" / "summary.csv", index=False)
    (baselines / "paper" / "measured.json").write_text(json.dumps(
        {**MEASURED, "command": "harness campaign scenes/campaigns/paper.toml", "spec": "scenes/campaigns/paper.toml"}))
    models = tmp_path / "models"
    models.mkdir()
    shutil.copyfile(REPO / "models" / "stage1.pt", models / "stage1.pt")
    shutil.copytree(REPO / "models" / "stage2", models / "stage2")
    shutil.copyfile(REPO / "models" / "MODEL_CARD.md", models / "MODEL_CARD.md")
    (tmp_path / "README.md").write_text(README)
    return Sources(tmp_path / "README.md", baselines, models, tmp_path / "docs")


def _cli(sources: Sources, *args: str) -> int:
    """``harness docs ARGS`` on ``sources``; its exit status."""
    try:
        return main(["docs", *args, "--readme", str(sources.readme), "--baselines", str(sources.baselines),
                     "--models", str(sources.models), "--guide", str(sources.guide)])
    except SystemExit as e:
        return e.code


def test_bench_block_states_date_command_and_figures():
    text = render_bench(_bench_doc())
    assert "Measured on 2027-01-02 by `harness bench all --json --out reports/baselines/bench.json`" in text
    assert "commit 0123456" in text
    for figure in ("438x real time", "105,123 steps/s", "745x", "14.4 ms per 640x480", "PBR shader: 43.1 ms",
                   "17.8 ms per frame", "1 thread)", "95.5 ms", "oracle loop 139x", "full perception 1.34x",
                   "perception costs 103x", "464 oracle episodes/min", "1 worker: 239/min (speed-up 1.94)"):
        assert figure in text, figure


def test_bench_block_names_both_detector_runtimes_when_measured():
    """A bench of both runtimes (harness/perception/bench.py) names the runtime of the figure and puts
    the other runtime beside the reference; an older file without them renders as before (above)."""
    doc = _bench_doc()
    doc["benches"]["detector"].update({"ms_per_frame": 8.2, "runtime": "onnx", "onnx_ms_per_frame": 8.2,
                                       "torch_ms_per_frame": 22.6, "onnx_speedup_vs_torch": 2.76,
                                       "runtime_accepted_agree": "30/30", "export_s": 1.4})
    text = render_bench(doc)
    for figure in ("8.2 ms per frame (CLAHE + Faster R-CNN on the onnx runtime, 1 thread)", "ONNX export at load 1.4 s",
                   "the torch runtime: 22.6 ms (onnx 2.76x faster, the same boxes on 30/30 frames)", "95.5 ms"):
        assert figure in text, figure


def test_bench_block_judges_the_speed_targets_from_the_file():
    """Each speed target is met or NOT met by the measured figure, on its side of the target; a target whose
    figure the file does not hold (a bench.json measured before the bench reported it) is left out."""
    doc = _bench_doc()  # 1.34x full, 17.8 ms detector, 1.94 with two workers; no warp or JSBSim ratio yet
    text = render_bench(doc)
    assert "full perception 1.34x real time (NOT met, target >= 4x real time)" in text
    assert "detector 17.8 ms per frame (NOT met, target <= 6 ms per frame)" in text
    assert "two workers against one 1.94x (met, target >= 1.9x)" in text
    assert "warpPerspective" not in text and "bare JSBSim" not in text
    ep, det, r = doc["benches"]["episode"], doc["benches"]["detector"], doc["benches"]["render"]
    ep["full_real_time_factor"], det["ms_per_frame"], doc["benches"]["campaign"]["speedup_2_workers"] = 4.0, 6.0, 1.8
    ep["oracle_to_jsbsim_rtf_ratio"], ep["jsbsim_f450_real_time_factor"] = 0.21, 660.0
    r["ratio_to_warp"], r["warp_ms"] = 5.16, 2.8
    r["stages_ms"] = {"gl": 11.0, "rgba_to_image": 0.5, "truth": 0.1, "visible_fraction": 0.2, "develop": 2.6,
                      "other": 0.04}
    text = render_bench(doc)
    assert "full perception 4.00x real time (met" in text and "detector 6.0 ms per frame (met" in text
    assert "two workers against one 1.80x (NOT met, target >= 1.9x)" in text
    assert "render against the ground texture's warpPerspective 5.16x (NOT met, target <= 2x)" in text
    assert "oracle loop on EKF2 against bare JSBSim's F450 0.21x (NOT met, target >= 0.5x)" in text
    assert "the ground texture's cv2.warpPerspective: 2.80 ms" in text and "gl 11.0, rgba to image 0.5" in text
    assert "bare JSBSim's F450 in the same process: 660x" in text


def test_bench_file_missing_a_bench_is_a_clear_error(tmp_path):
    doc = _bench_doc()
    del doc["benches"]["episode"]
    (tmp_path / "bench.json").write_text(json.dumps(doc))
    with pytest.raises(HarnessError, match="no 'episode' bench"):
        load_bench(tmp_path / "bench.json")


def test_aggregate_recomputes_rates_from_counts_and_weights_means():
    summary = pd.DataFrame(_summary_rows())
    a = aggregate_detector(summary[summary["detector"] == "frcnn"])
    assert (a["flown"], a["successes"], a["landed"], a["errors"]) == (10, 7, 8, 1)
    assert a["success_rate"] == pytest.approx(0.7)  # not the mean of 1.0 and 0.25
    assert a["landing_error_mean_m"] == pytest.approx((6 * 0.1 + 2 * 0.5) / 8)  # weighted by landed
    assert a["detection_accuracy_pct"] == pytest.approx((6 * 90 + 4 * 100) / 10)  # weighted by flown
    from scipy.stats import binomtest

    expected = binomtest(3, 10, alternative="less").proportion_ci(method="exact").high
    assert a["failure_rate_upper95"] == pytest.approx(expected)


def test_failure_bound_with_no_failures_is_the_rule_of_three_exact():
    assert failure_upper95(0, 30) == pytest.approx(1 - 0.05 ** (1 / 30))
    assert math.isnan(failure_upper95(0, 0))


def test_aggregate_without_landings_has_no_means():
    summary = pd.DataFrame(_summary_rows())
    a = aggregate_detector(summary[summary["detector"] == "aruco"])
    assert math.isnan(a["landing_error_mean_m"]) and a["detection_accuracy_pct"] == 50.0


def test_paper_block_per_detector_beside_the_paper(sources):
    summary, measured = load_paper(sources.paper_dir)
    text = render_paper(summary, measured)
    assert "Measured on 2027-01-02 by `harness campaign scenes/campaigns/paper.toml`" in text
    lines = text.splitlines()
    frcnn = next(line for line in lines if line.startswith("| `frcnn`"))
    assert frcnn.startswith("| `frcnn` | 10 (1 harness error) | 7 (70 %) |")
    assert "| 0.20 |" in frcnn  # (6 * 0.1 + 2 * 0.5) / 8
    order = [line.split("|")[1].strip() for line in lines if line.startswith("| `")]
    assert order == ["`frcnn`", "`gps`", "`aruco`"]
    paper = next(line for line in lines if line.startswith("| *the paper (Mathur"))
    assert "*0.16*" in paper and "*0.25*" in paper and "*41.7*" in paper
    assert "*Wubben et al.*" in text and "*Araar et al.*" in text


def test_old_summary_without_the_verdict_columns_is_a_clear_error(sources):
    path = sources.paper_dir / "summary.csv"
    pd.read_csv(path).drop(columns=["successes", "failure_rate_upper95"]).to_csv(path, index=False)
    with pytest.raises(HarnessError, match="'successes', 'failure_rate_upper95'.*older harness"):
        load_paper(sources.paper_dir)


def test_missing_measurement_file_fails_not_skips(sources):
    (sources.baselines / "bench.json").unlink()
    with pytest.raises(HarnessError, match="bench.json: missing"):
        render_blocks(sources, ["bench"])


def test_write_then_check_passes_and_keeps_the_rest(sources):
    assert _cli(sources, "check") == 1  # the blocks say "old"
    assert _cli(sources, "write") == 0
    text = sources.readme.read_text()
    assert text.startswith("# x\n\nintro\n\n<!-- generated: bench -->\nMeasured on")
    assert "\ntext between\n" in text and text.endswith("<!-- /generated -->\n\ntail\n")
    assert _cli(sources, "check") == 0
    assert _cli(sources, "write") == 0 and sources.readme.read_text() == text  # idempotent


def test_check_names_a_block_with_one_number_edited_by_hand(sources, capsys):
    _cli(sources, "write")
    text = sources.readme.read_text()
    assert "464 oracle episodes/min" in text
    sources.readme.write_text(text.replace("464 oracle episodes/min", "465 oracle episodes/min"))
    capsys.readouterr()
    assert _cli(sources, "check") == 1
    err = capsys.readouterr().err
    assert "block 'bench'" in err and "block 'paper'" not in err


def test_check_names_a_stale_model_card(sources, capsys):
    _cli(sources, "write")
    card = sources.models / "MODEL_CARD.md"
    text = card.read_text()
    stale = re.sub(r"\| L4 \| (\d+\.\d) \|", lambda m: f"| L4 | {float(m.group(1)) - 1.0:.1f} |", text, count=1)
    assert stale != text
    card.write_text(stale)
    capsys.readouterr()
    assert _cli(sources, "check") == 1
    assert "MODEL_CARD.md" in capsys.readouterr().err


def test_the_old_flags_do_what_their_subcommands_do_after_one_deprecation_line(sources, capsys):
    """--check and --write (the form before the subcommands) still work for one version: the same exit
    status and output as `check` and `write`, after one line on stderr naming the subcommand."""
    assert _cli(sources, "--check") == 1
    err = capsys.readouterr().err.splitlines()
    assert err[0] == "note: `harness docs --check` is deprecated; use `harness docs check`"
    assert len(err) > 1 and all(line.startswith("differs from its measurement: ") for line in err[1:])
    assert _cli(sources, "check") == 1
    assert capsys.readouterr().err.splitlines() == err[1:]
    assert _cli(sources, "--write") == 0
    cap = capsys.readouterr()
    assert cap.err == "note: `harness docs --write` is deprecated; use `harness docs write`\n"
    assert cap.out.startswith("regenerated: README.md block 'bench'")
    assert _cli(sources, "--check") == 0 and _cli(sources, "check") == 0
    cap = capsys.readouterr()
    assert cap.out == "docs agree with their measurements\n" * 2
    assert cap.err == "note: `harness docs --check` is deprecated; use `harness docs check`\n"


def test_an_old_flag_with_a_subcommand_or_another_old_flag_is_one_usage_error(sources, capsys):
    assert _cli(sources, "--check", "--write") == 2
    assert _cli(sources, "--check", "write") == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2 and err[0].startswith("error: harness docs: give one of --check, --write, ")
    assert err[1] == ("error: harness docs: --check goes without a subcommand (it is the old form of "
                      "`harness docs check`)")
    assert sources.readme.read_text() == README  # nothing written


def test_the_source_options_go_before_or_after_the_subcommand(sources, capsys):
    where = ["--readme", str(sources.readme), "--baselines", str(sources.baselines), "--models",
             str(sources.models), "--guide", str(sources.guide)]
    assert main(["docs", *where, "write"]) == 0
    assert "regenerated: README.md block 'bench'" in capsys.readouterr().out
    assert main(["docs", *where, "check"]) == 0 and _cli(sources, "check") == 0
    capsys.readouterr()
    assert main(["docs", "--baselines", str(sources.baselines / "nowhere"), "check", *where[:2], *where[4:]]) == 2
    assert "/nowhere/" in capsys.readouterr().err  # the group's --baselines, where check gave none


def test_docs_alone_prints_the_readme_blocks_as_rendered_now(sources, capsys):
    assert _cli(sources) == 0
    out = capsys.readouterr().out
    assert [m.group(1) for m in re.finditer(r"<!-- generated: (\S+) -->", out)] == ["bench", "paper"]
    assert "464 oracle episodes/min" in out and sources.readme.read_text() == README


def test_unknown_block_is_an_error():
    with pytest.raises(HarnessError, match="unknown"):
        readme_blocks("<!-- generated: nope -->\nx\n<!-- /generated -->\n")


def _finished_run(tmp_path: Path, n: int = 2) -> Path:
    run = tmp_path / "run"
    (run / "rows").mkdir(parents=True)
    (run / "manifest.json").write_text(json.dumps({
        "campaign": "paper", "campaign_hash": "abc", "campaign_source": "paper.toml",
        "n_episodes": n, "version": "0.1.0", "host": "box", "created_unix_s": 1798761600.0}))
    for i in range(n):
        (run / "rows" / f"1-{i:05d}.json").write_text("{}")
    pd.DataFrame(_summary_rows()).to_csv(run / "summary.csv", index=False)
    (run / "table_iii.csv").write_text("method,detector\n")
    return run


def test_record_paper_copies_the_run_and_writes_its_metadata(tmp_path, sources):
    run = _finished_run(tmp_path)
    pd.DataFrame({"episode_id": ["1-00000", "1-00001"], "outcome": ["LANDED_ON_PAD", "CRASHED"],
                  "success": [True, False], "landing_error_m": [0.1, None], "site": ["L1", "L2"]}).to_csv(
        run / "episodes.csv", index=False)
    paper = tmp_path / "out" / "paper"
    measured = json.loads(record_paper(run, paper).read_text())
    # the rows harness docs verify compares with, reduced to the compared columns
    assert list(pd.read_csv(paper / "episodes.csv").columns) == ["episode_id", "outcome", "success", "landing_error_m"]
    assert (paper / "summary.csv").read_bytes() == (run / "summary.csv").read_bytes()
    assert (paper / "table_iii.csv").is_file()
    assert measured["date"] == "2027-01-01"  # the run's own start, from its manifest
    assert measured["command"] == "harness campaign scenes/campaigns/paper.toml"
    assert {"git_commit", "version", "host", "campaign_hash"} <= set(measured)
    summary, m = load_paper(paper)
    assert "Measured on 2027-01-01" in render_paper(summary, m)


def test_record_paper_refuses_an_unfinished_run(tmp_path):
    run = _finished_run(tmp_path)
    (run / "rows" / "1-00000.json").unlink()
    with pytest.raises(HarnessError, match="1 of 2 episodes stored"):
        record_paper(run, tmp_path / "paper")


def test_record_paper_refuses_an_old_summary(tmp_path):
    run = _finished_run(tmp_path)
    pd.read_csv(run / "summary.csv").drop(columns=["successes"]).to_csv(run / "summary.csv", index=False)
    with pytest.raises(HarnessError, match="'successes'"):
        record_paper(run, tmp_path / "paper")
    assert not (tmp_path / "paper").exists()


def test_every_builtin_constant_says_where_it_comes_from():
    """Each option of the built-in filter and controllers is the paper's, ours or chosen here, with a reason."""
    text = render_constants()
    rows = [line for line in text.splitlines() if line.startswith("| `")]
    assert len(rows) > 30
    for row in rows:
        origin = row.split("|")[3].lower()
        assert "chosen here" in origin or "the paper" in origin or "ours" in origin, row
        assert "no reason recorded" not in origin, row


def test_stage_table_appears_only_with_the_stage_figures():
    assert stage_table({"oracle_real_time_factor": 100.0}) == []
    stages = {"render": 0.0, "truth": 0.05, "preprocess": None, "detect": 0.02}
    full = {"render": 15.0, "truth": 0.0, "preprocess": 1.2, "detect": 20.0}
    lines = stage_table({"oracle_stage_ms_per_step": stages, "full_stage_ms_per_step": full,
                              "full_real_time_factor_without_detector": 2.5,
                              "full_real_time_factor_at_detect_10ms": 1.9, "projected_detect_ms": 10.0})
    assert "| preprocess | - | 1.200 |" in lines and "| render | 0.000 | 15.000 |" in lines
    assert any("with a 10 ms detector: 1.90x" in line for line in lines)


# -- the generalisation block --------------------------------------------------------------------------------


def _gen_run(tmp_path: Path, campaign: str = "generalisation") -> Path:
    """A finished run of ``campaign`` made of the committed generalisation rows (with an extra column
    that a recorded run drops)."""
    rows = pd.read_csv(Sources().generalisation_dir / "episodes.csv")
    run = tmp_path / "genrun"
    (run / "rows").mkdir(parents=True)
    (run / "manifest.json").write_text(json.dumps({
        "campaign": campaign, "campaign_hash": "abc", "campaign_source": f"{campaign}.toml",
        "n_episodes": len(rows), "version": "0.1.0", "host": "box", "created_unix_s": 1798761600.0,
        "git_commit": "0123456789abcdef0123456789abcdef01234567", "git_dirty": False}))
    for eid in rows["episode_id"]:
        (run / "rows" / f"{eid}.json").write_text("{}")
    rows.assign(cpu_percent=50.0).to_csv(run / "episodes.csv", index=False)
    pd.DataFrame(_summary_rows()).to_csv(run / "summary.csv", index=False)
    return run


def _gen_rows(wind_mps: float = 0.5, occlusion: float = 0.1) -> pd.DataFrame:
    """Synthetic rows: one episode per L1-L5 site and illumination 1-10, all successes, detection 0.99."""
    rows = []
    for site in GEN_TARGET_SITES:
        for ill in range(1, 11):
            rows.append({"episode_id": f"1-{len(rows):05d}", "site": site, "detector": "frcnn",
                         "estimator": "kalman", "controller": "improved", "illumination": float(ill),
                         "occlusion": occlusion, "wind_speed_mps": wind_mps, "outcome": "LANDED_ON_PAD",
                         "reason": "at rest", "success": True, "verdict_reason": "", "landing_error_m": 0.05,
                         "detection_accuracy": 0.99, "detection_accuracy_paper": 0.99, "false_detections": 0})
    return pd.DataFrame(rows)


def _target_lines(text: str) -> list[str]:
    return [line for line in text.splitlines() if line.startswith("- ")]


def test_record_generalisation_keeps_the_needed_columns_and_the_runs_metadata(tmp_path):
    run = _gen_run(tmp_path)
    out = tmp_path / "out" / "generalisation"
    measured = json.loads(record_generalisation(run, out).read_text())
    rows = pd.read_csv(out / "episodes.csv")
    assert tuple(rows.columns) == GEN_COLUMNS
    assert len(rows) == len(pd.read_csv(run / "episodes.csv"))
    assert measured["date"] == "2027-01-01"
    assert measured["command"] == "harness campaign scenes/campaigns/generalisation.toml"
    assert measured["git_commit"].startswith("0123456") and measured["campaign"] == "generalisation"
    assert "Measured on 2027-01-01" in render_generalisation(*load_generalisation(out))


def test_record_generalisation_refuses_another_campaign_and_an_unfinished_run(tmp_path, sources, capsys):
    paper_run = _gen_run(tmp_path / "a", campaign="paper")
    with pytest.raises(HarnessError, match="campaign 'paper', not 'generalisation'"):
        record_generalisation(paper_run, tmp_path / "gen")
    assert _cli(sources, "record", "generalisation", str(paper_run)) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:")
    run = _gen_run(tmp_path / "b")
    next((run / "rows").glob("*.json")).unlink()
    with pytest.raises(HarnessError, match="episodes stored"):
        record_generalisation(run, tmp_path / "gen")
    assert not (tmp_path / "gen").exists() and not sources.generalisation_dir.exists()


def test_generalisation_block_numbers_equal_a_recomputation_from_the_rows():
    from harness.report.metrics import wilson_interval

    rows, measured = load_generalisation(Sources().generalisation_dir)
    text = render_generalisation(rows, measured)
    flown = rows[rows["outcome"] != "HARNESS_ERROR"]
    ok = flown["success"].astype(str).str.lower() == "true"
    lo, hi = wilson_interval(int(ok.sum()), len(flown))
    assert (f"Overall: {int(ok.sum())}/{len(flown)} successes ({100 * ok.mean():.1f} %, 95 % Wilson interval "
            f"{100 * lo:.1f} %-{100 * hi:.1f} %)") in text
    for site, g in flown.groupby("site"):
        s = ok[g.index]
        off = int((g["outcome"] == "LANDED_OFF_PAD").sum())
        crashed = int((g["outcome"] == "CRASHED").sum())
        acc = 100 * g["detection_accuracy"].mean()
        assert f"| {site} | {len(g)} | {int(s.sum())}/{len(g)} ({100 * s.mean():.0f} %) | {off} | {crashed} |" in text
        assert re.search(rf"^\| {site} \|.*\| {acc:.1f} \|$", text, re.MULTILINE), site
    by_ill = list(flown.groupby("illumination"))
    assert "| illumination | " + " | ".join(f"{ill:g}" for ill, _ in by_ill) + " |" in text
    assert "| success | " + " | ".join(f"{int(ok[g.index].sum())}/{len(g)}" for _, g in by_ill) + " |" in text
    assert "| detection accuracy (%) | " + " | ".join(f"{100 * g['detection_accuracy'].mean():.1f}"
                                                     for _, g in by_ill) + " |" in text
    assert len(_target_lines(text)) == len(GEN_TARGETS)


def test_a_target_line_flips_to_not_met_when_a_row_fails():
    measured = {**MEASURED, "command": "harness campaign scenes/campaigns/generalisation.toml"}
    rows = _gen_rows()
    assert [line.endswith("**met**") for line in _target_lines(render_generalisation(rows, measured))] \
        == [True, True, True]
    rows.loc[rows.index[3], ["outcome", "success"]] = ["LANDED_OFF_PAD", False]
    lines = _target_lines(render_generalisation(rows, measured))
    assert lines[0].endswith("**NOT met**") and "L1 at 4" in lines[0]
    assert lines[1].endswith("**met**")
    rows.loc[rows.index[:10], "detection_accuracy"] = 0.5
    assert _target_lines(render_generalisation(rows, measured))[1].endswith("**NOT met**")


def test_a_target_without_episodes_in_its_condition_says_not_measured():
    measured = {**MEASURED, "command": "harness campaign scenes/campaigns/generalisation.toml"}
    windy = _gen_rows(wind_mps=3.0)
    lines = _target_lines(render_generalisation(windy, measured))
    assert "not measured by this run: no L1-L5 episode with wind <= 1 m/s" in lines[0]
    assert lines[2].endswith("**met**")
    some = _gen_rows()
    some.loc[some["illumination"] == 10.0, "wind_speed_mps"] = 3.0
    line = _target_lines(render_generalisation(some, measured))[0]
    assert "not measured by this run: 5 of 50 cells" in line and "met**" not in line


def test_calm_block_judges_only_the_per_cell_targets_and_shows_every_cell():
    """The calm-air run judges the two per-cell calm-air targets on its own rows (the windy target is not
    its to judge) and lists each site x illumination cell's successes; a failed cell flips its target."""
    measured = {**MEASURED, "command": "harness campaign scenes/campaigns/generalisation_calm.toml"}
    rows = _gen_rows()
    text = render_generalisation_calm(rows, measured)
    assert text.startswith("The calm-air generalisation campaign (`scenes/campaigns/generalisation_calm.toml`")
    lines = _target_lines(text)
    assert len(lines) == 2 and all(line.endswith("**met**") for line in lines)
    assert "| L3 | " + " | ".join(["1/1"] * 10) + " |" in text
    rows.loc[(rows["site"] == "L2") & (rows["illumination"] == 7.0), ["outcome", "success"]] = ["CRASHED", False]
    text = render_generalisation_calm(rows, measured)
    assert _target_lines(text)[0].endswith("**NOT met**") and "L2 at 7" in _target_lines(text)[0]
    assert "| L2 | " + " | ".join(["1/1"] * 6 + ["0/1"] + ["1/1"] * 3) + " |" in text


def test_record_generalisation_puts_a_calm_run_in_its_own_folder(tmp_path, sources):
    run = _gen_run(tmp_path, campaign="generalisation-calm")
    assert _cli(sources, "record", "generalisation", str(run)) == 0
    assert (sources.baselines / "generalisation_calm" / "episodes.csv").is_file()
    assert not sources.generalisation_dir.exists()


def test_the_old_record_flag_records_the_same_after_its_deprecation_line(tmp_path, sources, capsys):
    run = _gen_run(tmp_path)
    assert _cli(sources, "--record-generalisation", str(run), "--command", "harness campaign x.toml") == 0
    cap = capsys.readouterr()
    assert cap.err == ("note: `harness docs --record-generalisation` is deprecated; use "
                       "`harness docs record generalisation RUN_DIR`\n")
    assert cap.out == f"wrote {sources.generalisation_dir / 'measured.json'}\n"
    old = json.loads((sources.generalisation_dir / "measured.json").read_text())
    assert old["command"] == "harness campaign x.toml"
    kept = (sources.generalisation_dir / "episodes.csv").read_bytes()
    assert _cli(sources, "record", "generalisation", str(run), "--command", "harness campaign x.toml") == 0
    assert capsys.readouterr().err == ""
    assert (sources.generalisation_dir / "episodes.csv").read_bytes() == kept
    assert json.loads((sources.generalisation_dir / "measured.json").read_text()) == old


def test_record_names_only_the_recordings_it_has(tmp_path, sources, capsys):
    run = _gen_run(tmp_path)
    assert _cli(sources, "record", "nope", str(run)) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: harness docs record: Invalid value for")
    assert "'paper', 'generalisation', 'moving', 'external', 'obstacles'" in err[0]


def _moving_rows(k: int, n: int, speed: float = 10.0) -> pd.DataFrame:
    return pd.DataFrame({"controller": ["improved"] * n, "platform": ["truck"] * n,
                         "platform_speed_mps": [speed] * n, "success": [i < k for i in range(n)]})


def test_a_moving_target_is_judged_only_on_enough_episodes():
    target = next(t for t in MOVING_TARGETS if t.hi == 10.0)
    few = MIN_TARGET_EPISODES - 1
    measured, verdict = judge_moving_target(_moving_rows(few, few), target)
    assert verdict.startswith("not judged") and measured.startswith(f"{few}/{few} ")
    n = MIN_TARGET_EPISODES
    assert judge_moving_target(_moving_rows(n, n), target)[1] == "met"
    assert judge_moving_target(_moving_rows(int(0.8 * n), n), target)[1] == "NOT met"
    # another speed is another target's episodes
    assert judge_moving_target(_moving_rows(n, n, speed=12.0), target)[1] == "not measured by this run"


def test_the_modules_block_lists_each_module_with_its_docstring_and_leaves_the_vendored_out(tmp_path, monkeypatch):
    from harness.docs import modules

    pkg = tmp_path / "harness"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "_vendor").mkdir()
    (pkg / "a.py").write_text('"""A thing | with a bar,\n    on two lines.\n\nMore that is not listed."""\n')
    (pkg / "sub" / "b.py").write_text("x = 1\n")
    (pkg / "_vendor" / "c.py").write_text('"""vendored"""\n')
    monkeypatch.setattr(modules, "PACKAGE", pkg)
    rows = [line for line in modules.render_modules().splitlines() if line.startswith("| `")]
    assert rows == ["| `harness/a.py` | A thing \\| with a bar, on two lines. |", "| `harness/sub/b.py` | (no docstring) |"]
    real = modules.module_paths(modules.Path(__file__).resolve().parents[1] / "harness")
    assert any(p.name == "determinism.py" for p in real) and not any("_vendor" in p.parts for p in real)
