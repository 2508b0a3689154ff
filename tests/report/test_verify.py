"""``harness docs verify``: a sample of a recorded campaign flown again and
compared with its committed rows (harness/report/verify.py)."""

import dataclasses
import shutil

import pytest

from harness.cli import main
from harness.docs.sources import Sources
from harness.docs.verify import recorded_folders, render_verify
from harness.measured import machine_text
from harness.report.verify import compare_sample, fly_sample, format_verify, load_recorded, sample_ids


@pytest.fixture(scope="module")
def ci_sample():
    """Two episodes of the committed CI baseline (reports/baselines/ci.toml) flown again."""
    rec = load_recorded("ci", Sources().baselines, recorded_folders())
    return rec, fly_sample(rec, 2, workers=1)


def test_a_sample_of_the_ci_baseline_flown_again(ci_sample):
    """On the baseline's numeric platform every re-flown row is the recorded
    one bit for bit; on another, the report still accounts for every episode."""
    rec, flown = ci_sample
    r = compare_sample(rec, flown)
    assert r["sample"] == 2 and sorted(flown) == sample_ids(list(rec.rows.index), 2, 7)
    assert r["recorded_episodes"] == 15 and "landing_error_m" in r["compared"]
    if r["same_platform"]:
        assert r["identical"] == 2 and r["outcome_flips"] == 0 and r["success_flips"] == 0
        assert r["sample_successes_now"] == r["sample_successes_then"]
    else:  # another CPU: the figures may move, and the report says by how much
        assert r["identical"] + sum(not e["identical"] for e in r["episodes"]) == 2
    text = format_verify(r)
    assert f"identical rows ({', '.join(r['compared'])}): {r['identical']}/2" in text


def test_verify_catches_a_row_that_differs_from_its_recording(ci_sample):
    """The comparison the test above relies on: a recording one millimetre or
    one verdict away from what was flown is not identical."""
    rec, flown = ci_sample
    eid = sorted(flown)[0]
    rows = rec.rows.copy()
    rows.loc[eid, "landing_error_m"] = float(flown[eid]["landing_error_m"]) + 0.001
    r = compare_sample(dataclasses.replace(rec, rows=rows), flown)
    e = next(e for e in r["episodes"] if e["episode_id"] == eid)
    assert not e["identical"] and e["changed"] == ["landing_error_m"]
    assert r["largest_moves"]["landing_error_m"] == pytest.approx(0.001, abs=1e-9)
    rows.loc[eid, "success"] = not bool(flown[eid]["success"])
    r = compare_sample(dataclasses.replace(rec, rows=rows), flown)
    assert r["success_flips"] == 1 and r["successes_lost"] + r["successes_gained"] == 1


def test_verify_refuses_what_it_cannot_fly_again(tmp_path, capsys):
    """Bad input is one error line and exit 2, before anything flies."""
    assert main(["docs", "verify", "nope"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: docs verify 'nope': not a recorded campaign (known: ci, generalisation") and \
        "\n" not in err
    base = tmp_path / "baselines"
    shutil.copytree(Sources().baselines, base, ignore=shutil.ignore_patterns("verify"))
    (base / "paper" / "episodes.csv").unlink(missing_ok=True)
    assert main(["docs", "verify", "paper", "--baselines", str(base)]) == 2
    assert "keeps no per-episode rows" in capsys.readouterr().err
    ci = base / "ci.toml"
    text = ci.read_text()
    old = next(line for line in text.splitlines() if line.startswith("campaign_hash = "))
    ci.write_text(text.replace(old, "campaign_hash = 'not-this-one'"))
    assert main(["docs", "verify", "ci", "--baselines", str(base)]) == 2
    err = capsys.readouterr().err.strip()
    assert "has changed since the recording" in err and "\n" not in err


def test_the_old_verify_flag_still_refuses_the_same_way_after_its_deprecation_line(capsys):
    assert main(["docs", "--verify", "nope"]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines[0] == "note: `harness docs --verify` is deprecated; use `harness docs verify NAME`"
    assert len(lines) == 2 and lines[1].startswith("error: docs verify 'nope': not a recorded campaign")


def test_the_verify_block_shows_a_saved_result(ci_sample):
    from harness.bench_all import measurement_metadata

    rec, flown = ci_sample
    r = compare_sample(rec, flown, {"GALLIUM_OVERRIDE_CPU_CAPS": "sse4.1"})  # as if flown under other numerics
    r["measured"] = measurement_metadata("harness docs verify ci --sample 2 --other-numerics")
    body = render_verify([r])
    row = next(x for x in body.splitlines() if x.startswith("| ci "))
    assert row.startswith("| ci | 2 of 15, ") and f"| {r['identical']}/2 |" in row
    assert "under other numerics (`GALLIUM_OVERRIDE_CPU_CAPS=sse4.1`)" in row
    assert machine_text({"cpu_model": r["cpu_model"], "cpus": r["cpus"], "numeric_platform": r["platform"]}) in row
    assert "No recording has been flown again yet" in render_verify([])
