"""Metrics, the HTML report (checked in headless chromium) and the regression gate."""

import json
import math
import shutil
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pandas as pd
import pytest
from PIL import Image

from _tasks import seeded_task
from harness.campaign.runner import run_campaign
from harness.campaign.spec import campaign_from_dict
from harness.campaign.store import RunStore
from harness.cli import main
from harness.report.build import write_report
from harness.report.metrics import cep50_m, summarize, two_proportion_test, wilson_interval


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
        "outcome": ["LANDED", "LANDED", "CRASHED", "ERROR"],
        "landing_error_m": [0.1, 0.3, 2.0, None], "landing_error_north_m": [0.1, 0.3, 2.0, None],
        "landing_error_east_m": [0.0, 0.0, 0.0, None], "heading_error_rad": [0.0, 0.1, 0.0, None],
        "touchdown_speed_mps": [0.2, 0.4, 3.0, None], "mean_descent_speed_mps": [0.25, 0.25, 1.0, None],
        "landing_time_s": [40.0, 44.0, 10.0, None], "detection_accuracy": [1.0, 0.9, 0.5, None],
        "mean_frame_ms": [60.0, 70.0, 65.0, None], "cpu_percent": [70.0, 80.0, 75.0, None],
    })
    m = summarize(df)
    assert (m["flown"], m["landed"], m["errors"], m["crashed"]) == (3, 2, 1, 1)
    assert m["success_rate"] == pytest.approx(2 / 3)
    assert m["landing_error_mean_m"] == pytest.approx(0.2) and m["landing_error_median_m"] == pytest.approx(0.2)
    assert m["touchdown_speed_mean_mps"] == pytest.approx(0.3) and m["landing_time_mean_s"] == pytest.approx(42.0)
    assert m["detection_accuracy_pct"] == pytest.approx(80.0) and m["frame_ms_mean"] == pytest.approx(65.0)
    assert m["cep50_m"] == pytest.approx(0.1)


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
    assert page.count("data:image/png;base64,") >= 4
    # the paper's figures sit beside ours
    for figure in ("92.1", "98.4", "74.1", "0.16", "41.7", "1-3", "Wubben et al.", "Araar et al."):
        assert figure in page, figure
    # Table II: ours (frcnn) beside the paper, per site; Table III: per method
    t2 = pd.read_csv(run_dir / "table_ii.csv").set_index("site")
    assert list(t2.index) == ["L1", "L2", "L3", "L4", "L5"]
    assert t2.loc["L3", "paper_accuracy_pct"] == 96.8 and t2.loc["L4", "paper_frame_ms"] == 74.12
    assert t2.loc["L3", "episodes"] == 8 and 85 <= t2.loc["L3", "accuracy_pct"] <= 100
    assert t2.loc["L1", "episodes"] == 0 and math.isnan(t2.loc["L1", "accuracy_pct"])
    t3 = pd.read_csv(run_dir / "table_iii.csv")
    assert list(t3["paper_source"]) == ["Ours", "GPS-based", "Wubben et al.", "Araar et al."]
    ours = t3.iloc[0]
    rows = pd.read_csv(run_dir / "episodes.csv")
    landed = rows[(rows.detector == "frcnn") & (rows.outcome == "LANDED")]
    assert ours["accuracy_m"] == pytest.approx(landed["landing_error_m"].mean())
    assert ours["time_s"] == pytest.approx(landed["landing_time_s"].mean())
    assert str(ours["paper_accuracy_m"]) == "0.16" and str(ours["paper_time_s"]) == "41.7"
    failed = [r for r in RunStore(run_dir).rows() if r["outcome"] not in ("LANDED", "ERROR")]
    assert failed
    for r in failed:
        assert f"harness run --from {run_dir} --episode {r['episode_id']}" in page
    # camera frames of failed episodes, re-rendered from their telemetry
    assert 1 <= page.count("data:image/jpeg;base64,") <= 4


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


def test_regress_gate(run_dir, tmp_path, capsys):
    base = tmp_path / "base.toml"
    assert main(["regress", str(run_dir), "--write-baseline", str(base)]) == 0
    assert main(["regress", str(run_dir), "--baseline", str(base)]) == 0
    out = capsys.readouterr().out
    assert "0 regression(s)" in out
    # make the baseline better than this run: lower error, every episode landed
    text = base.read_text()
    worse = tmp_path / "better_baseline.toml"
    import tomllib
    data = tomllib.loads(text)
    assert set(data["groups"]["all"]) == {"flown", "landed", "success_rate"}
    le = data["groups"]["frcnn / kalman / paper"]["landing_error_mean_m"]
    text = text.replace(f"landing_error_mean_m = {le!r}", f"landing_error_mean_m = {le / 2 - 0.06!r}", 1)
    # gps: past the tolerance, but with a huge spread the move is not significant
    g = data["groups"]["gps / kalman / paper"]
    text = text.replace(f"landing_error_mean_m = {g['landing_error_mean_m']!r}",
                        f"landing_error_mean_m = {g['landing_error_mean_m'] - 0.07!r}", 1)
    text = text.replace(f"landing_error_std_m = {g['landing_error_std_m']!r}", "landing_error_std_m = 5.0", 1)
    text = text.replace(f'landed = {data["groups"]["all"]["landed"]}', f'landed = {data["groups"]["all"]["flown"]}', 1)
    text = text.replace(f'success_rate = {data["groups"]["all"]["success_rate"]!r}', "success_rate = 1.0", 1)
    worse.write_text(text)
    junit = tmp_path / "r.xml"
    assert main(["regress", str(run_dir), "--baseline", str(worse), "--junit", str(junit)]) == 1
    cap = capsys.readouterr()
    out = cap.out
    assert "error: 2 regression(s)" in cap.err
    import re
    cells = [re.split(r"\s{2,}", l) for l in out.splitlines()[2:] if l.strip()]
    verdict = {(c[0], c[1]): c[-1] for c in cells}
    assert verdict[("frcnn / kalman / paper", "landing_error_mean_m")] == "REGRESSED"
    assert verdict[("all", "success_rate")] == "REGRESSED"  # 48/48 -> ~41/48 is significant one-sided
    assert verdict[("gps / kalman / paper", "landing_error_mean_m")] == "moved (n.s.)"
    assert verdict[("gps / kalman / paper", "landing_time_mean_s")] == "ok"
    root = ET.parse(junit).getroot()
    fails = root.findall(".//failure")
    assert len(fails) == 2 and root.get("failures") == "2"
    assert "landing_error_mean_m REGRESSED" in " ".join(f.get("message") for f in fails)


def test_regress_bad_baseline(run_dir, tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[tolerances]\nlanding_eror_mean_m = {max_increase = 0.1}\n[groups."all"]\nflown = 3\n')
    assert main(["regress", str(run_dir), "--baseline", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: bad.toml: tolerances.landing_eror_mean_m: unknown metric") and "\n" not in err


def test_pad_outline_follows_site_yaw():
    from harness.camera.scene import load_site
    from harness.report.plots import pad_outline_en_m

    pad = load_site("L1").pad  # 1.8 m x 0.5 m, yaw 20 deg
    o = pad_outline_en_m("L1")
    # turned back by the pad's yaw, every corner sits at (+-L/2, +-W/2) about the pad centre
    yaw = math.radians(pad.yaw_deg)
    n_local = o[:, 1] * math.cos(yaw) + o[:, 0] * math.sin(yaw)
    e_local = -o[:, 1] * math.sin(yaw) + o[:, 0] * math.cos(yaw)
    assert np.allclose(np.abs(n_local), pad.length_m / 2) and np.allclose(np.abs(e_local), pad.width_m / 2)
    assert pad_outline_en_m("no_such_site") is None
