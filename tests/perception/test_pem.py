"""The perception error model: its fit recovers a planted detector's behaviour
(outcome chain, box bias, AR(1) error), its bins are scikit-learn's, its file
is refused when it does not match, and a PEM episode flies without rendering."""

import json

import numpy as np
import pandas as pd
import pytest
from perception_helpers import camera, frame_for, state

from harness.errors import HarnessError
from harness.perception.pem import features
from harness.perception.pem.collect import FALSE, HIT, NONE, frames_table
from harness.perception.pem.fit import bin_edges, design, fit_pem
from harness.perception.pem.model import PemModel, check_provenance, read_pem
from harness.perception.pem.sampler import PemSampler

TRUTH = frame_for(state(pos=(0.0, 0.0, -5.0))).truth


def _planted_table(n_eps=40, runs=300, seed=0) -> pd.DataFrame:
    """Runs of a planted detector: a hit chain P(hit | hit) 0.9, P(hit | miss) 0.4
    at good visibility, P(hit) 0.05 below visibility 0.3; hits' x0 biased by
    +0.05 box sizes with an AR(1) error (rho 0.8, sd 0.02); no false boxes."""
    rng = np.random.default_rng(seed)
    cam = camera()
    rows = []
    tb = np.asarray(TRUTH.bbox_clipped_xyxy, float)
    size = features.box_size_px(tb)
    for ep in range(n_eps):
        prev, dev = NONE, 0.0
        for k in range(runs):
            vis = float(rng.uniform(0.0, 1.0))
            f = features.frame_features(TRUTH, state(), cam, float(rng.uniform(1, 10)))
            f["visible_fraction"] = vis
            p_hit = 0.05 if vis < 0.3 else (0.9 if prev == HIT else 0.4)
            cls = HIT if rng.random() < p_hit else NONE
            dev = 0.8 * dev + 0.6 * 0.02 * rng.standard_normal() if prev == HIT else 0.02 * rng.standard_normal()
            det = tb + np.array([0.05 + dev, 0.0, 0.0, 0.0]) * size
            rows.append({**f, "episode": ep, "run": k, "cls": cls, "score": 0.9 if cls == HIT else np.nan,
                         "oriented": False, "truth_box": tb, "truth_corners": np.asarray(TRUTH.corners_px).ravel(),
                         "det_box": det if cls == HIT else np.full(4, np.nan), "det_corners": np.full(8, np.nan)})
            prev = cls
    return frames_table(rows)


@pytest.fixture(scope="module")
def planted():
    table = _planted_table()
    return table, PemModel({"outcome": (doc := fit_pem(table))["outcome"], "hits": doc["hits"], "false": doc["false"]})


def test_design_bins_are_scikit_learns():
    from sklearn.preprocessing import KBinsDiscretizer

    rng = np.random.default_rng(3)
    table = pd.DataFrame({n: rng.uniform(0, 1, 500) for n in features.NAMES}).assign(in_view=1.0)
    edges = bin_edges(table)
    X = design(table[list(features.NAMES)].to_numpy(), edges)
    col = 1  # after in_view: the first binned feature's one-hot
    kb = KBinsDiscretizer(n_bins=len(edges["visible_fraction"]) - 1, encode="ordinal", strategy="quantile",
                          quantile_method="averaged_inverted_cdf").fit(table[["visible_fraction"]].to_numpy())
    ours = X[:, col:col + len(edges["visible_fraction"]) - 1].argmax(axis=1)
    assert np.array_equal(ours, kb.transform(table[["visible_fraction"]].to_numpy())[:, 0].astype(int))


def _simulate(model, vis: float, n: int, seed: int = 1):
    s = PemSampler(model, np.random.default_rng(seed), camera())
    f = features.frame_features(TRUTH, state(), camera(), 5.0)
    f["visible_fraction"] = vis
    fa = np.array([f[k] for k in features.NAMES])
    return [s.draw(TRUTH, fa) for _ in range(n)]


def test_fit_recovers_the_planted_chain(planted):
    _, model = planted
    dets = _simulate(model, 0.8, 20000)
    hit = np.array([d is not None for d in dets])
    # stationary hit share of the planted chain: 0.4 / (0.4 + 0.1) = 0.8; a miss run lasts 1 / 0.4 = 2.5 runs
    assert hit.mean() == pytest.approx(0.8, abs=0.03)
    starts = np.flatnonzero(~hit[1:] & hit[:-1]) + 1
    lengths = [np.argmax(hit[s:]) for s in starts[:-5]]
    assert np.mean(lengths) == pytest.approx(2.5, abs=0.3)
    dark = np.array([d is not None for d in _simulate(model, 0.1, 5000)])
    assert dark.mean() == pytest.approx(0.05, abs=0.03)


def test_fit_recovers_bias_and_ar1_error(planted):
    _, model = planted
    dets = _simulate(model, 0.8, 20000)
    tb = np.asarray(TRUTH.bbox_clipped_xyxy, float)
    size = features.box_size_px(tb)
    e = np.array([(d.bbox_xyxy[0] - tb[0]) / size if d is not None else np.nan for d in dets])
    assert np.nanmean(e) == pytest.approx(0.05, abs=0.004)
    pair = np.isfinite(e[1:]) & np.isfinite(e[:-1])
    assert np.corrcoef(e[:-1][pair], e[1:][pair])[0, 1] == pytest.approx(0.8, abs=0.08)
    assert all(d.score == pytest.approx(0.9) for d in dets if d is not None)


def test_draws_are_the_streams_and_fixed_per_run(planted):
    _, model = planted
    a = _simulate(model, 0.8, 200, seed=5)
    b = _simulate(model, 0.8, 200, seed=5)
    assert [None if d is None else d.bbox_xyxy.tolist() for d in a] == [None if d is None else d.bbox_xyxy.tolist() for d in b]
    rng = np.random.default_rng(5)
    s = PemSampler(model, rng, camera())
    f = np.array([features.frame_features(TRUTH, state(), camera(), 5.0)[k] for k in features.NAMES])
    s.draw(TRUTH, f)
    ref = np.random.default_rng(5)
    ref.random(4), ref.standard_normal(12)
    assert rng.random() == ref.random()  # 16 numbers a run, whatever came out


def test_no_hit_out_of_view_and_no_false_without_false_boxes(planted):
    _, model = planted
    out = frame_for(state(pos=(40.0, 0.0, -5.0))).truth
    assert not out.visible
    f = np.array([features.frame_features(out, state(), camera(), 5.0)[k] for k in features.NAMES])
    p = model.outcome_p(f, NONE)
    assert p[HIT] == 0.0 and p[FALSE] == 0.0 and p[NONE] == pytest.approx(1.0)


def test_a_model_for_another_checkpoint_or_site_or_damaged_is_refused(tmp_path):
    doc = {"provenance": {"checkpoint_sha256": "a" * 64, "site_sha256": "b" * 64}}
    with pytest.raises(HarnessError, match="another checkpoint.*harness pem fit --site L3"):
        check_provenance(doc, tmp_path / "x.pem.json", "L3", "b" * 64, "c" * 64)
    with pytest.raises(HarnessError, match="another version of site"):
        check_provenance(doc, tmp_path / "x.pem.json", "L3", "d" * 64, "a" * 64)
    bad = tmp_path / "bad.pem.json"
    bad.write_bytes(b"\x00\xff not json")
    with pytest.raises(HarnessError, match="not JSON"):
        read_pem(bad, "L3")
    bad.write_text(json.dumps({"format": "harness-pem", "format_version": 1}))
    with pytest.raises(HarnessError, match="missing 'provenance'"):
        read_pem(bad, "L3")
    parts = dict.fromkeys(("provenance", "hits", "false"), {})
    bad.write_text(json.dumps({"format": "harness-pem", "format_version": 1, **parts, "outcome": {"features": ["x"]}}))
    with pytest.raises(HarnessError, match="other frame features"):
        read_pem(bad, "L3")
    with pytest.raises(HarnessError, match="no such file.*harness pem fit --site L3"):
        read_pem(tmp_path / "none.pem.json", "L3")


def test_false_boxes_are_drawn_at_their_rate_and_where_they_fell():
    """A planted detector with 10 % false detections, each a box shifted by 0.8 of the pad's size (overlapping
    it, so kept relative to the pad), and hits otherwise: the model draws false ones at that rate, there."""
    rng = np.random.default_rng(4)
    cam = camera()
    tb = np.asarray(TRUTH.bbox_clipped_xyxy, float)
    size = features.box_size_px(tb)
    shift = np.array([0.8, 0.0, 0.8, 0.0]) * size
    rows = []
    for ep in range(20):
        for k in range(300):
            f = features.frame_features(TRUTH, state(), cam, float(rng.uniform(1, 10)))
            cls = FALSE if rng.random() < 0.1 else HIT
            det = tb + shift if cls == FALSE else tb
            rows.append({**f, "episode": ep, "run": k, "cls": cls, "score": 0.7 if cls == FALSE else 0.95,
                         "oriented": False, "truth_box": tb, "truth_corners": features.seen_corners(TRUTH.corners_px, cam),
                         "det_box": det, "det_corners": np.full(8, np.nan)})
    doc = fit_pem(frames_table(rows))
    assert len(doc["false"]["in_view"]) == 400 and all(b[0] == 1.0 for b in doc["false"]["in_view"])
    model = PemModel(doc)
    dets = _simulate(model, 0.9, 10000)
    false = [d for d in dets if d is not None and d.score == pytest.approx(0.7)]
    assert len(false) / len(dets) == pytest.approx(0.1, abs=0.015)
    assert all(np.allclose(d.bbox_xyxy, np.minimum(tb + shift, [639.5, 479.5, 639.5, 479.5])) for d in false)


def test_the_check_says_where_the_pem_departs_from_rendered_flight():
    from harness.perception.pem.report import render_doc, verdict
    from harness.perception.pem.validate import compare_outcomes

    rendered = [{"success": True, "landing_error_m": 0.1 + 0.01 * i, "detection_accuracy": 0.99, "frames": 300,
                 "false_detections": 1} for i in range(20)]
    pem = [dict(r, false_detections=16, success=i != 3) for i, r in enumerate(rendered)]
    c = compare_outcomes(rendered, pem)
    assert (c["agree"], c["rendered_only"], c["pem_only"]) == (19, 1, 0) and c["mcnemar_p"] == 1.0
    assert "**met**" in verdict(c) and "NOT met" in verdict(dict(c, agreement=0.85))
    cal = {"runs_in_view": 10, "brier": 0.02, "brier_base_rate": 0.01,
           "bins": [{"lo": 0.9, "hi": 1.0, "n": 10, "predicted": 0.95, "observed": 0.9}]}
    site = dict(c, calibration=cal, rendered_run_shares={"hit": 0.9, "none": 0.05, "false": 0.05},
                rendered_episodes={"detection_accuracy_mean": 0.99, "false_per_run_mean": 1 / 300},
                pem_episodes={"detection_accuracy_mean": 0.98, "false_per_run_mean": 16 / 300},
                by_controller={"paper": c})
    doc = {"campaign": {"name": "x", "root_seed": 1}, "all": c, "sites": {"L3": site},
           "measured": {"date": "2026-12-25", "command": "harness pem validate x", "cpu_model": "AMD EPYC", "cpus": 2,
                        "numeric_platform": "x86_64 avx2 [00]"},
           "pairs": [{"site": "L3", "episode": 3, "controller": "paper", "rendered": True, "pem": False,
                      "rendered_outcome": "LANDED_ON_PAD", "pem_outcome": "LANDED_OFF_PAD"}]}
    text = "\n".join(render_doc("x.pem-check.json", doc))
    assert "16.0 times the rendered detector's false detections per run here: pessimistic" in text
    assert "scores worse than a constant" in text
    assert "episode 3 (paper): rendered LANDED_ON_PAD, PEM LANDED_OFF_PAD" in text
