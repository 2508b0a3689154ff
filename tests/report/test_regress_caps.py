"""The regression gate cannot be loosened until it passes everything: every
gated metric has a cap on its tolerance, in the direction it is gated, and a
hand-edited baseline past a cap is refused (one error line, exit 2), while a
baseline written from a run never holds one."""

import math
import tomllib

import pytest
from _tasks import seeded_task

from harness.campaign.runner import run_campaign
from harness.campaign.spec import campaign_from_dict
from harness.campaign.store import RunStore
from harness.cli import main
from harness.config import ConfigError
from harness.report.regress import MEAN_TOL_MAX, MEANS, ROW_METRICS, ROW_TOL_MAX, baseline_toml, load_baseline

GROUP = "oracle / kalman / paper"


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A seeded (non-flying) run of 24 episodes and its baseline file."""
    out = tmp_path_factory.mktemp("caps") / "run"
    spec = campaign_from_dict({"campaign": {"name": "caps", "root_seed": 5, "episodes": 24, "sites": ["L3"],
                                            "detectors": ["oracle"], "controllers": ["paper"]}})
    run_campaign(spec, out, executor="serial", task=seeded_task, progress=False)
    base = out.parent / "base.toml"
    assert main(["regress", str(out), "--write-baseline", str(base), "--no-platform-replay"]) == 0
    return out, base


def _edited(base, tmp_path, old: str, new: str):
    text = base.read_text()
    assert text.count(old) == 1, old
    p = tmp_path / "edited.toml"
    p.write_text(text.replace(old, new))
    return p


def test_every_gated_metric_has_a_cap_with_its_reason():
    assert set(MEAN_TOL_MAX) == set(MEANS) and set(ROW_TOL_MAX) == set(ROW_METRICS)
    for cap, why in (*MEAN_TOL_MAX.values(), *ROW_TOL_MAX.values()):
        assert cap > 0 and len(why.split()) >= 4


def test_the_written_baseline_gates_every_mean_below_its_cap(run):
    _, base = run
    g = tomllib.loads(base.read_text())["groups"][GROUP]
    assert set(g["tolerance"]) == set(MEANS)
    for metric, t in g["tolerance"].items():
        (key, v), = t.items()
        assert key == ("max_decrease" if MEANS[metric][3] == "decrease" else "max_increase")
        assert 0 < v <= MEAN_TOL_MAX[metric][0]


@pytest.mark.parametrize("metric", list(MEANS))
def test_a_mean_tolerance_past_its_cap_is_refused(run, tmp_path, capsys, metric):
    """Per gated mean, in its own direction (a rise for errors and times, a
    drop for detection accuracy): just past the cap is refused, at it loads."""
    out, base = run
    key = "max_decrease" if MEANS[metric][3] == "decrease" else "max_increase"
    t = tomllib.loads(base.read_text())["groups"][GROUP]["tolerance"][metric][key]
    old = f"tolerance.{metric} = {{{key} = {t!r}}}"
    cap = MEAN_TOL_MAX[metric][0]
    load_baseline(_edited(base, tmp_path, old, f"tolerance.{metric} = {{{key} = {cap!r}}}"))
    wide = _edited(base, tmp_path, old, f"tolerance.{metric} = {{{key} = {cap * 1.01!r}}}")
    capsys.readouterr()
    assert main(["regress", str(out), "--baseline", str(wide)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"error: edited.toml: groups.{GROUP}.tolerance.{metric}: a gate that cannot fail")
    assert f"past the cap of {cap:g}" in err and "\n" not in err


def test_a_huge_rise_tolerance_is_refused(run, tmp_path, capsys):
    """The issue's case: a hand-edited landing_error_mean_m tolerance of 1000 m."""
    out, base = run
    t = tomllib.loads(base.read_text())["groups"][GROUP]["tolerance"]["landing_error_mean_m"]["max_increase"]
    wide = _edited(base, tmp_path, f"landing_error_mean_m = {{max_increase = {t!r}}}",
                   "landing_error_mean_m = {max_increase = 1000.0}")
    capsys.readouterr()
    assert main(["regress", str(out), "--baseline", str(wide)]) == 2
    assert "a gate that cannot fail: a rise of 1000 is past the cap of 1" in capsys.readouterr().err


@pytest.mark.parametrize("metric", list(MEANS))
def test_a_mean_gated_in_the_wrong_direction_is_refused(run, tmp_path, metric):
    """A drop tolerance on a metric gated on a rise (or the reverse) would never fire."""
    _, base = run
    key, wrong = ("max_decrease", "max_increase") if MEANS[metric][3] == "decrease" else \
        ("max_increase", "max_decrease")
    t = tomllib.loads(base.read_text())["groups"][GROUP]["tolerance"][metric][key]
    p = _edited(base, tmp_path, f"tolerance.{metric} = {{{key} = {t!r}}}", f"tolerance.{metric} = {{{wrong} = {t!r}}}")
    with pytest.raises(ConfigError, match=f"needs {key}"):
        load_baseline(p)
    both = _edited(base, tmp_path, f"tolerance.{metric} = {{{key} = {t!r}}}",
                   f"tolerance.{metric} = {{{key} = {t!r}, {wrong} = {t!r}}}")
    with pytest.raises(ConfigError, match=f"needs {key}"):
        load_baseline(both)


@pytest.mark.parametrize("table", ["row_tolerances", "platform_row_tolerances"])
@pytest.mark.parametrize("metric", list(ROW_METRICS))
def test_a_row_tolerance_past_its_cap_is_refused(run, tmp_path, table, metric):
    _, base = run
    cap = ROW_TOL_MAX[metric][0]
    text = base.read_text() + f'\n[{table}."x / y / z"]\n'
    p = tmp_path / "rows.toml"
    p.write_text(text + f"{metric} = {cap!r}\n")
    load_baseline(p)
    p.write_text(text + f"{metric} = {cap * 1.01!r}\n")
    with pytest.raises(ConfigError, match=f"{table}.x / y / z.{metric}: a gate that cannot fail: a row tolerance "
                                          f"of {cap * 1.01:g} is past the cap"):
        load_baseline(p)


def test_a_spread_that_asks_past_the_cap_is_written_ungated(run):
    """A group so scattered that two standard errors pass a mean's cap is not
    gated on that mean (the file says why), and its row tolerances are held at
    their caps, so a baseline written from a run always loads."""
    out, _ = run
    store = RunStore(out)
    df, manifest = store.merge(), store.manifest()
    wild = df.copy()
    wild["landing_error_m"] = wild["landing_error_m"] * 400.0  # tens of metres of spread
    wild["landing_error_north_m"] = wild["landing_error_north_m"] * 400.0
    text = baseline_toml(wild, manifest)
    data = tomllib.loads(text)
    assert "landing_error_mean_m" not in data["groups"][GROUP]["tolerance"]
    assert f"# {GROUP}: landing_error_mean_m not gated: its spread asks for a tolerance of" in text
    assert "past the cap of 1" in text
    rows = data["row_tolerances"][GROUP]
    assert rows["landing_error_m"] == ROW_TOL_MAX["landing_error_m"][0]
    assert rows["landing_error_north_m"] == ROW_TOL_MAX["landing_error_north_m"][0]
    assert rows["landing_error_east_m"] < ROW_TOL_MAX["landing_error_east_m"][0]


def test_a_replay_that_moves_an_episode_past_the_cap_marks_it_sensitive(run):
    """On other numerics one landing moved by 0.1 m: three times that would pass
    the landing-error cap, so the episode is not compared across platforms
    instead of loosening its stack's tolerance to 0.3 m."""
    out, _ = run
    store = RunStore(out)
    df, manifest = store.merge(), store.manifest()
    other = df.copy()
    a, b = df["episode_id"].iloc[0], df["episode_id"].iloc[1]
    other.loc[other["episode_id"] == a, "landing_error_m"] += 0.1
    other.loc[other["episode_id"] == b, "landing_error_m"] += 0.004
    data = tomllib.loads(baseline_toml(df, manifest, other, {"X": "1"}))
    assert data["baseline"]["platform_sensitive"] == [a]
    assert data["platform_row_tolerances"][GROUP]["landing_error_m"] == pytest.approx(3 * 0.004)
    assert math.isfinite(data["groups"][GROUP]["platform_tolerance"]["landing_error_mean_m"]["max_increase"])
