"""Metrics, the HTML report (checked in headless chromium) and the regression gate."""

import math
import shutil
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pandas as pd
import pytest
from _tasks import seeded_task
from PIL import Image
from scipy import stats

from harness.campaign.runner import run_campaign
from harness.campaign.spec import campaign_from_dict
from harness.campaign.store import RunStore
from harness.cli import main
from harness.errors import HarnessError
from harness.report.build import MAX_FAILED_STRIPS, _fmt, strip_rows, write_report
from harness.report.metrics import (
    cep50_m,
    failure_sentence,
    failure_upper_bound,
    summarize,
    two_proportion_test,
    wilson_interval,
)


def test_wilson_interval_known_values():
    # Wilson 95% for 8/10: (0.4902, 0.9433), a textbook value
    lo, hi = wilson_interval(8, 10)
    assert lo == pytest.approx(0.4902, abs=1e-4) and hi == pytest.approx(0.9433, abs=1e-4)
    lo, hi = wilson_interval(10, 10)
    assert hi == pytest.approx(1.0) and lo == pytest.approx(0.7225, abs=1e-4)
    assert all(math.isnan(v) for v in wilson_interval(0, 0))


def test_cep50_and_summary():
    # four points on a circle of radius 1 about (2, 0): CEP50 about the mean point is 1
    assert cep50_m(np.array([3.0, 1.0, 2.0, 2.0]), np.array([0.0, 0.0, 1.0, -1.0])) == pytest.approx(1.0)
    df = pd.DataFrame({
        "outcome": ["LANDED_ON_PAD", "LANDED_OFF_PAD", "CRASHED", "STACK_ERROR", "HARNESS_ERROR"],
        "success": [True, False, False, False, None],
        "landing_error_m": [0.1, 0.3, 2.0, None, None], "landing_error_north_m": [0.1, 0.3, 2.0, None, None],
        "landing_error_east_m": [0.0, 0.0, 0.0, None, None], "heading_error_rad": [0.0, 0.1, 0.0, None, None],
        "touchdown_speed_mps": [0.2, 0.4, 3.0, None, None], "mean_descent_speed_mps": [0.25, 0.25, 1.0, None, None],
        "landing_time_s": [40.0, 44.0, 10.0, None, None], "detection_accuracy": [1.0, 0.9, 0.5, 0.2, None],
        "detection_accuracy_paper": [0.9, 0.8, 0.5, 0.2, None],
        "mean_frame_ms": [60.0, 70.0, 65.0, 65.0, None], "cpu_percent": [70.0, 80.0, 75.0, 75.0, None],
    })
    m = summarize(df)
    # the stack's own exception is a flown failure; only the harness error is left out
    assert (m["flown"], m["successes"], m["landed"], m["errors"], m["crashed"], m["stack_error"]) == (4, 1, 2, 1, 1, 1)
    assert m["success_rate"] == pytest.approx(1 / 4) and m["landed_rate"] == pytest.approx(2 / 4)
    assert m["failure_rate_upper95"] == pytest.approx(stats.binomtest(3, 4, alternative="less")
                                                      .proportion_ci(method="exact").high)
    assert m["landing_error_mean_m"] == pytest.approx(0.2) and m["landing_error_median_m"] == pytest.approx(0.2)
    assert m["touchdown_speed_mean_mps"] == pytest.approx(0.3) and m["landing_time_mean_s"] == pytest.approx(42.0)
    assert m["detection_accuracy_pct"] == pytest.approx(65.0) and m["frame_ms_mean"] == pytest.approx(65.0)
    assert m["detection_accuracy_paper_pct"] == pytest.approx(60.0)
    assert m["cep50_m"] == pytest.approx(0.1)


def test_failure_bound_known_values():
    # 0 failures in 60: the exact one-sided 95% bound is 1 - 0.05 ** (1 / 60) = 4.87 %
    assert failure_upper_bound(0, 60) == pytest.approx(1 - 0.05 ** (1 / 60), rel=1e-9)
    assert failure_sentence(0, 60) == "with 0 failures in 60 episodes, failure probability is below 4.9 % at 95 % confidence"
    assert failure_upper_bound(3, 10) > 0.3 > failure_upper_bound(0, 10)
    # rounded up, never down: 0 in 30 is 9.503 %, so "below 9.6 %"
    assert "below 9.6 %" in failure_sentence(0, 30)
    assert failure_sentence(5, 5).startswith("all 5 episodes failed")
    assert math.isnan(failure_upper_bound(0, 0))


def test_rows_without_a_verdict_are_refused():
    with pytest.raises(HarnessError, match="outcome 'LANDED' .*older harness"):
        summarize(pd.DataFrame({"outcome": ["LANDED"], "success": [None], "landing_error_m": [0.1]}))
    with pytest.raises(HarnessError, match="no 'success' verdict"):
        summarize(pd.DataFrame({"outcome": ["LANDED_ON_PAD"], "landing_error_m": [0.1]}))


def test_fisher_drop():
    assert two_proportion_test(48, 50, 30, 50) < 0.001
    assert two_proportion_test(48, 50, 47, 50) > 0.3


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("rep") / "run"
    spec = campaign_from_dict({"campaign": {
        "name": "rep", "root_seed": 2, "episodes": 8, "sites": ["L3", "L4"], "detectors": ["frcnn", "gps", "aruco"],
        "controllers": ["paper"], "params": {"illumination": {"uniform": [2, 9]}, "wind_speed_mps": {"choice": [0, 4]},
                                             "start_east_m": {"uniform": [-2, 2]}}}})
    run_campaign(spec, out, executor="serial", task=seeded_task, progress=False)
    return out


def test_report_files_and_content(run_dir):
    assert main(["report", str(run_dir)]) == 0
    summary = pd.read_csv(run_dir / "summary.csv")
    assert len(summary) == 6  # 2 sites x 3 detectors
    for c in ("success_rate", "success_lo95", "success_hi95", "landing_error_mean_m", "landing_error_median_m",
              "landing_error_p95_m", "cep50_m", "touchdown_speed_mean_mps", "landing_time_mean_s",
              "detection_accuracy_pct", "frame_ms_mean", "cpu_percent_mean"):
        assert summary[c].notna().all(), c
    assert (summary.success_lo95 <= summary.success_rate).all() and (summary.success_rate <= summary.success_hi95).all()
    assert len(pd.read_csv(run_dir / "episodes.csv")) == 48
    page = (run_dir / "report.html").read_text()
    assert "http://" not in page and "https://" not in page  # opens offline
    assert page.count("data:image/png;base64,") >= 5
    # illumination varies in this run, occlusion does not: one site heatmap
    assert "by site and illumination" in page and "by site and occlusion" not in page
    # the paper's figures sit beside ours (for the sites flown: L3 96.8 %, L4 74.12 ms)
    for figure in ("96.8", "74.1", "0.16", "41.7", "1-3", "Wubben et al.", "Araar et al."):
        assert figure in page, figure
    # Table II: ours (frcnn) beside the paper, per site; Table III: per method
    t2 = pd.read_csv(run_dir / "table_ii.csv").set_index("site")
    assert list(t2.index) == ["L1", "L2", "L3", "L4", "L5"]
    assert t2.loc["L3", "paper_accuracy_pct"] == 96.8 and t2.loc["L4", "paper_frame_ms"] == 74.12
    rows = pd.read_csv(run_dir / "episodes.csv")
    l3 = rows[(rows.detector == "frcnn") & (rows.site == "L3")]
    assert t2.loc["L3", "episodes"] == 8
    assert t2.loc["L3", "accuracy_pct"] == pytest.approx(100 * l3["detection_accuracy"].mean())
    assert t2.loc["L3", "accuracy_paper_def_pct"] == pytest.approx(100 * l3["detection_accuracy_paper"].mean())
    assert t2.loc["L1", "episodes"] == 0 and math.isnan(t2.loc["L1", "accuracy_pct"])
    t3 = pd.read_csv(run_dir / "table_iii.csv")
    assert list(t3["paper_source"]) == ["Ours", "GPS-based", "Wubben et al.", "Araar et al."]
    ours = t3.iloc[0]
    rows = pd.read_csv(run_dir / "episodes.csv")
    landed = rows[(rows.detector == "frcnn") & rows.outcome.isin(["LANDED_ON_PAD", "LANDED_OFF_PAD"])]
    assert ours["accuracy_m"] == pytest.approx(landed["landing_error_m"].mean())
    assert ours["time_s"] == pytest.approx(landed["landing_time_s"].mean())
    assert str(ours["paper_accuracy_m"]) == "0.16" and str(ours["paper_time_s"]) == "41.7"
    failed = [r for r in RunStore(run_dir).rows() if not r["success"]]
    assert any(r["outcome"] == "LANDED_OFF_PAD" for r in failed)  # an off-pad landing is a failure
    for r in failed:
        assert f"harness run --from {run_dir} --episode {r['episode_id']}" in page
    # the headline is the verdict, with its bound in words
    n_ok = sum(bool(r["success"]) for r in RunStore(run_dir).rows())
    assert f"{n_ok} succeeded, {48 - n_ok} failed" in page
    # success and its bound per landing stack, never pooled over unlike stacks
    assert "overall success" not in page and f"With {48 - n_ok} failures in 48 episodes" not in page
    for det in ("aruco", "frcnn", "gps"):
        k = int(rows[(rows.detector == det)]["success"].sum())
        assert f"<tr><td>{det} / kalman / paper</td><td>16</td><td>{k}/16 (" in page, det  # its verdict row
        assert f"{det} / kalman / paper: With {16 - k} failures in 16 episodes, failure probability is below" in page
    # the verdict comes first, and links each stack's failed episodes to their rows (with the replay command)
    assert page.index('id="verdict"') < page.index("run directory") < page.index("Summary per site")
    for r in failed[:3]:
        assert f'id="ep-{r["episode_id"]}"' in page
    assert any(f'href="#ep-{r["episode_id"]}"' in page for r in failed)
    # the paper's tables show what this campaign flew: frcnn at L3 and L4 only; errors named as harness errors
    assert "<th>harness errors</th>" in page and "<th>errors</th>" not in page
    assert "left out here" in page and "sites L1, L2, L5" in page
    summary_ok = summary.set_index(["site", "detector"])["successes"].sum()
    assert summary_ok == n_ok
    # camera frames of failed episodes, re-rendered from their telemetry: every failing site's first
    assert 1 <= page.count("data:image/jpeg;base64,") <= MAX_FAILED_STRIPS
    for site in {r["site"] for r in failed if r["detector"] != "gps"}:
        assert f"</b> at {site} (" in page, site
    # each failed episode's line names the conditions the campaign varied
    for r in failed:
        assert f"illumination {_fmt(r['illumination'])}, start_east_m {_fmt(r['start_east_m'])}, " \
               f"wind_speed_mps {_fmt(r['wind_speed_mps'])}" in page


def test_strip_rows_take_every_sites_first_failure_before_any_second():
    failed = pd.DataFrame({"episode_id": [f"e{i}" for i in range(9)],
                           "site": ["L1", "L1", "L1", "L1", "L2", "L3", "L3", "L3", "N1"]},
                          index=range(10, 19))
    assert list(strip_rows(failed, per_site=2, total=8)["episode_id"]) == ["e0", "e1", "e4", "e5", "e6", "e8"]
    assert list(strip_rows(failed, per_site=2, total=5)["episode_id"]) == ["e0", "e1", "e4", "e5", "e8"]
    assert list(strip_rows(failed, per_site=1, total=8)["site"]) == ["L1", "L2", "L3", "N1"]
    assert strip_rows(failed.iloc[:0]).empty


def test_report_renders_in_chromium(run_dir, tmp_path):
    exe = shutil.which("chromium")
    assert exe, "chromium is required (Makefile SYSTEM_PKGS installs it)"
    write_report(run_dir)
    shot = tmp_path / "shot.png"
    res = subprocess.run([exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                          "--disable-component-update", "--disable-sync", "--no-first-run",
                          f"--user-data-dir={tmp_path / 'profile'}", "--window-size=1300,2600",
                          f"--screenshot={shot}", (run_dir / "report.html").as_uri()],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0 and shot.is_file(), res.stderr[-2000:]
    img = np.asarray(Image.open(shot).convert("RGB"), dtype=float)
    assert img.shape[:2] == (2600, 1300)
    # not blank: a page of text, tables and plots has many non-white pixels and colour
    nonwhite = (img.min(axis=2) < 200).mean()
    assert 0.03 < nonwhite < 0.7
    assert (img.max(axis=2) - img.min(axis=2) > 60).mean() > 0.002  # coloured plot pixels


def test_the_report_never_scrolls_sideways_at_1280_px(run_dir, tmp_path):
    """The page's own width at a 1280 px window, measured by the browser: a
    wide table scrolls in its own box, the page does not; and the verdict
    per stack is on the first screen."""
    exe = shutil.which("chromium")
    assert exe, "chromium is required (Makefile SYSTEM_PKGS installs it)"
    write_report(run_dir)
    probe = run_dir / "report_probe.html"
    probe.write_text((run_dir / "report.html").read_text().replace(
        "</body>", "<script>document.body.setAttribute('data-page-width', document.documentElement.scrollWidth);"
                   "document.body.setAttribute('data-widest-table', Math.max(...Array.from("
                   "document.querySelectorAll('table')).map(t => t.scrollWidth)));"
                   "document.body.setAttribute('data-verdict-bottom', "
                   "Math.ceil(document.querySelector('table.verdict').getBoundingClientRect().bottom));</script></body>"))
    res = subprocess.run([exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                          "--disable-component-update", "--disable-sync", "--no-first-run",
                          f"--user-data-dir={tmp_path / 'profile'}", "--window-size=1280,900", "--dump-dom",
                          probe.as_uri()], capture_output=True, text=True, timeout=120)
    probe.unlink()
    import re
    page = re.search(r'data-page-width="(\d+)"', res.stdout)
    widest = re.search(r'data-widest-table="(\d+)"', res.stdout)
    assert page and widest, res.stderr[-2000:]
    assert int(page.group(1)) <= 1280, f"the page is {page.group(1)} px wide at a 1280 px window"
    assert int(widest.group(1)) > 0
    bottom = re.search(r'data-verdict-bottom="(\d+)"', res.stdout)
    assert bottom and int(bottom.group(1)) <= 900, "the verdict is not on the first screen of a 1280x900 window"


def _verdicts(out: str) -> dict:
    import re
    cells = [re.split(r"\s{2,}", line) for line in out.split("\n\n")[0].splitlines()[2:] if line.strip()]
    return {(c[0], c[1]): c[-1] for c in cells}


def test_regress_row_by_row(run_dir, tmp_path, capsys):
    """Same spec and seeds: every episode is compared; one landing moved by 0.1 m fails the gate by its id."""
    base = tmp_path / "base.toml"
    assert main(["regress", str(run_dir), "--write-baseline", str(base), "--no-platform-replay"]) == 0
    import tomllib
    data = tomllib.loads(base.read_text())
    assert len(data["episodes"]) == 48 and data["baseline"]["campaign_hash"]
    # tolerances come from the run's spread: tight for rows, a couple of standard errors for means
    for g in ("frcnn / kalman / paper", "gps / kalman / paper", "aruco / kalman / paper"):
        assert 0.001 <= data["row_tolerances"][g]["landing_error_m"] < 0.01
    tol = data["groups"]["frcnn / kalman / paper"]["tolerance"]["landing_error_mean_m"]["max_increase"]
    g = data["groups"]["frcnn / kalman / paper"]
    assert tol == pytest.approx(2 * g["landing_error_std_m"] / math.sqrt(g["landed"]))
    capsys.readouterr()
    assert main(["regress", str(run_dir), "--baseline", str(base)]) == 0
    out = capsys.readouterr().out
    assert "0 regression(s)" in out and "48 episodes compared row by row" in out

    moved = tmp_path / "moved"
    shutil.copytree(run_dir, moved)
    store = RunStore(moved)
    row = next(r for r in store.rows() if r["detector"] == "frcnn" and r["success"])
    row["landing_error_north_m"] += 0.1
    row["landing_error_m"] = math.hypot(row["landing_error_north_m"], row["landing_error_east_m"])
    store.put(row)
    junit = tmp_path / "r.xml"
    assert main(["regress", str(moved), "--baseline", str(base), "--junit", str(junit)]) == 1
    cap = capsys.readouterr()
    assert "error: 1 regression(s)" in cap.err
    assert f"harness run --from {moved} --episode {row['episode_id']}" in cap.out
    changed = [k for k, v in _verdicts(cap.out).items() if v == "CHANGED"]
    assert [k[0] for k in changed] == [row["episode_id"]] and "landing_error_north_m" in changed[0][1]
    fails = ET.parse(junit).getroot().findall(".//failure")
    assert len(fails) == 1 and row["episode_id"] in fails[0].text


def test_regress_statistical(run_dir, tmp_path, capsys):
    """Other seeds: only the statistical comparison, against a better baseline."""
    base = tmp_path / "base.toml"
    assert main(["regress", str(run_dir), "--write-baseline", str(base), "--no-platform-replay"]) == 0
    import tomllib
    text = base.read_text()
    data = tomllib.loads(text)
    text = text.replace(f'campaign_hash = {data["baseline"]["campaign_hash"]!r}', 'campaign_hash = "other seeds"')
    fr = data["groups"]["frcnn / kalman / paper"]
    text = text.replace(f"landing_error_mean_m = {fr['landing_error_mean_m']!r}",
                        f"landing_error_mean_m = {fr['landing_error_mean_m'] / 2 - 0.06!r}", 1)
    al = data["groups"]["all"]
    text = text.replace(f"successes = {al['successes']}", f"successes = {al['flown']}", 1)
    better = tmp_path / "better.toml"
    better.write_text(text)
    capsys.readouterr()
    assert main(["regress", str(run_dir), "--baseline", str(better)]) == 1
    cap = capsys.readouterr()
    assert "statistical only" in cap.err
    v = _verdicts(cap.out)
    assert not any(val == "CHANGED" for val in v.values())
    assert v[("frcnn / kalman / paper", "landing_error_mean_m")] == "REGRESSED"
    assert v[("all", "success_rate")] == "REGRESSED"  # all 48 -> the run's share is a significant drop
    assert v[("gps / kalman / paper", "landing_time_mean_s")] == "ok"


def test_regress_refuses_a_gate_that_cannot_fail(run_dir, tmp_path, capsys):
    base = tmp_path / "base.toml"
    assert main(["regress", str(run_dir), "--write-baseline", str(base), "--no-platform-replay"]) == 0
    import tomllib
    data = tomllib.loads(base.read_text())
    acc = data["groups"]["gps / kalman / paper"]["tolerance"]["detection_accuracy_pct"]["max_decrease"]
    wide = tmp_path / "wide.toml"
    wide.write_text(base.read_text().replace(f"max_decrease = {acc!r}", "max_decrease = 200.0", 1))
    capsys.readouterr()
    assert main(["regress", str(run_dir), "--baseline", str(wide)]) == 2
    err = capsys.readouterr().err.strip()
    assert "a gate that cannot fail" in err and "\n" not in err
    tiny = tmp_path / "tiny.toml"
    tiny.write_text(base.read_text().replace("success_rate = {alpha = 0.05}", "success_rate = {alpha = 1e-30}", 1))
    assert main(["regress", str(run_dir), "--baseline", str(tiny)]) == 2
    assert "tolerances.success_rate: a gate that cannot fail" in capsys.readouterr().err
    # a group too small for Fisher's test to show a drop is not gated on it, and the file says why
    small = campaign_from_dict({"campaign": {"name": "s", "root_seed": 3, "episodes": 3, "sites": ["L3"],
                                             "detectors": ["oracle"], "controllers": ["paper"]}})
    run_campaign(small, tmp_path / "small", executor="serial", task=seeded_task, progress=False)
    sb = tmp_path / "small.toml"
    assert main(["regress", str(tmp_path / "small"), "--write-baseline", str(sb), "--no-platform-replay"]) == 0
    assert "success_rate not gated statistically:" in sb.read_text()
    assert "in 3 episodes cannot show a drop" in sb.read_text()


def test_regress_bad_baseline(run_dir, tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[row_tolerances."oracle / kalman / paper"]\nlanding_eror_m = 0.1\n[groups."all"]\nflown = 3\n')
    assert main(["regress", str(run_dir), "--baseline", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: bad.toml: row_tolerances.oracle / kalman / paper.landing_eror_m: unknown metric")
    assert "\n" not in err


def test_pad_outline_follows_site_yaw():
    from harness.camera.site import load_site
    from harness.report.plots import pad_outline_en_m

    pad = load_site("L1").pad  # 1.8 m x 0.5 m, yaw 20 deg
    o = pad_outline_en_m("L1")
    # turned back by the pad's yaw, every corner sits at (+-L/2, +-W/2) about the pad centre
    yaw = math.radians(pad.yaw_deg)
    n_local = o[:, 1] * math.cos(yaw) + o[:, 0] * math.sin(yaw)
    e_local = -o[:, 1] * math.sin(yaw) + o[:, 0] * math.cos(yaw)
    assert np.allclose(np.abs(n_local), pad.length_m / 2) and np.allclose(np.abs(e_local), pad.width_m / 2)
    assert pad_outline_en_m("no_such_site") is None


def test_site_condition_bins():
    from harness.report.plots import condition_bins, site_condition_heatmaps

    df = pd.DataFrame({"site": ["L1", "L1", "L2", "L2"], "illumination": [1.2, 9.6, 3.0, 3.4],
                       "occlusion": [0.0, 0.05, 0.31, 0.5], "success": [True, False, True, True],
                       "detection_accuracy": [1.0, 0.2, 0.9, None]})
    assert list(condition_bins(df, "illumination")) == ["1", "10", "3", "3"]
    assert list(condition_bins(df, "occlusion")) == ["0.0-0.1", "0.0-0.1", "0.3-0.4", "0.5-0.6"]
    assert condition_bins(df.assign(occlusion=0.0), "occlusion") is None
    png = site_condition_heatmaps(df, "illumination")
    assert png[:8] == b"\x89PNG\r\n\x1a\n"


def test_regress_across_numeric_platforms(run_dir, tmp_path):
    """A run on another numeric platform is compared with the tolerances of the
    replay on other numerics: the replay's own change passes there and not on
    the baseline's platform; a 0.1 m move fails on both; an episode whose
    outcome the replay changed is not compared across platforms."""
    from harness.report.regress import PLATFORM_FACTOR, baseline_toml, compare

    store = RunStore(run_dir)
    df, manifest = store.merge(), store.manifest()
    assert manifest["numeric_platform"]
    frcnn = df[(df["detector"] == "frcnn") & df["landing_error_m"].notna()]
    a, b = frcnn["episode_id"].iloc[0], frcnn["episode_id"].iloc[1]
    other = df.copy()
    other.loc[other["episode_id"] == a, "landing_error_m"] += 0.004  # the replay moved one landing by 4 mm
    flip = other["episode_id"] == b
    other.loc[flip, "outcome"] = "CRASHED" if df.loc[flip, "outcome"].iloc[0] != "CRASHED" else "LANDED_ON_PAD"
    base = tmp_path / "base.toml"
    base.write_text(baseline_toml(df, manifest, other, {"GALLIUM_OVERRIDE_CPU_CAPS": "sse4.1"}))
    import tomllib
    data = tomllib.loads(base.read_text())
    assert data["baseline"]["platform_sensitive"] == [b]
    g = "frcnn / kalman / paper"
    assert data["platform_row_tolerances"][g]["landing_error_m"] == pytest.approx(PLATFORM_FACTOR * 0.004)
    assert data["platform_row_tolerances"][g]["landing_error_north_m"] == data["row_tolerances"][g]["landing_error_north_m"]

    def verdicts(run: pd.DataFrame, platform: str) -> dict:
        return {(c.group, c.metric.split(" ")[0]): c.verdict
                for c in compare(run, base, dict(manifest, numeric_platform=platform))}

    now = df.copy()
    now.loc[now["episode_id"] == a, "landing_error_m"] += 0.008  # within 3 x 4 mm
    now.loc[now["episode_id"] == b, "landing_error_m"] += 0.5
    same, cross = verdicts(now, manifest["numeric_platform"]), verdicts(now, "another cpu")
    assert same[(a, "landing_error_m")] == "CHANGED" and same[(b, "landing_error_m")] == "CHANGED"
    assert cross[(a, "episode")] == "ok" and cross[(b, "not")] == "skipped"
    assert cross[("all", "numeric")] == "other platform"
    now.loc[now["episode_id"] == a, "landing_error_m"] += 0.1
    assert verdicts(now, "another cpu")[(a, "landing_error_m")] == "CHANGED"
    bad = tmp_path / "bad.toml"
    bad.write_text(base.read_text().replace(f"platform_sensitive = ['{b}']", "platform_sensitive = 'x'"))
    from harness.config import ConfigError
    with pytest.raises(ConfigError, match="baseline.platform_sensitive: expected a list of episode ids"):
        compare(now, bad, manifest)


def _cpu_above_sse41() -> bool:
    """Whether this CPU has AVX: only then does llvmpipe held at SSE4.1 run
    other machine code than it runs by default."""
    from harness.numerics import simd_level

    return simd_level().startswith("avx")


@pytest.mark.skipif(not _cpu_above_sse41(), reason="this CPU has no AVX: llvmpipe at SSE4.1 (the replay's "
                    "other numerics) is its default code path, so no other pixels can be expected")
def test_other_numerics_render_other_pixels(tmp_path):
    """The replay's environment (harness.numerics.other_numerics_env) really
    runs other machine code: the same frames, rendered in a fresh process
    with and without it, differ in a few pixels (and only a few)."""
    import json
    import os
    import sys

    from harness.numerics import other_numerics_env

    code = ("import sys, numpy as np\n"
            "from harness.camera.renderer import get_renderer\n"
            "from harness.camera.scene import build_scene\n"
            "from harness.camera.site import load_site\n"
            "from harness.camera.bench import _bench_poses\n"
            "r = get_renderer('osmesa'); s = build_scene(load_site('L4'), rng=np.random.default_rng(0))\n"
            "np.save(sys.argv[1], np.stack([r.render(s, st).image for st in _bench_poses(4)]))\n")
    frames = []
    for name, extra in (("base", {}), ("other", other_numerics_env())):
        env = {k: v for k, v in os.environ.items() if k not in other_numerics_env()}
        env.update(PYOPENGL_PLATFORM="osmesa", **extra)
        out = tmp_path / f"{name}.npy"
        res = subprocess.run([sys.executable, "-c", code, str(out)], env=env, capture_output=True, text=True,
                             timeout=300)
        assert res.returncode == 0, res.stderr
        frames.append(np.load(out).astype(int))
    differ = np.abs(frames[0] - frames[1]).max(axis=-1) > 0
    assert 0 < differ.mean() < 0.01, json.dumps({"share": float(differ.mean())})


def test_the_obstacle_figure_is_drawn_for_runs_among_obstacles_only():
    """Rows flown among obstacles give the report's obstacle figure; rows without any give none."""
    import pandas as pd

    from harness.dynamics.obstacles import ObstaclePlacement
    from harness.episode.loop import run_episode
    from harness.episode.spec import EpisodeSpec, StartSpec
    from harness.report.obstacle_plots import obstacle_curves

    base = EpisodeSpec(site="L3", detector="oracle", start=StartSpec(alt_m=4.0), root_seed=9)
    rows = [run_episode(base.replace(index=i, obstacle=ObstaclePlacement(kind="pole", distance_m=0.5 + i))).row
            for i in range(2)]
    png = obstacle_curves(pd.DataFrame(rows))
    assert png is not None and png.startswith(b"\x89PNG")
    assert obstacle_curves(pd.DataFrame([run_episode(base).row])) is None
