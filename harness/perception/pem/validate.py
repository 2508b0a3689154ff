"""Paired PEM and rendered episodes: where the perception error model holds.

Every Faster R-CNN episode of a campaign is flown twice with the same spec
and seeds: rendered, with the real detector (its detector runs logged), and
on the PEM (``detector = "pem"``, the same checkpoint). Compared:

- outcome agreement (the share of pairs with the same verdict) and
  McNemar's exact test on the discordant pairs (scipy.stats.binomtest);
- success rates with their Wilson intervals, side by side;
- landing errors of the pairs where both landed, two-sample Kolmogorov-
  Smirnov (scipy.stats.ks_2samp);
- per-frame calibration on the rendered runs: the model's predicted hit
  probability (given the frame's conditions and the observed previous
  outcome) against the observed hits, in bins, with the Brier score
  (sklearn.metrics.brier_score_loss); and each class's share of runs,
  rendered against PEM.

The result is a JSON document (``harness pem validate --out``), from which
docs/pem.md's tables are generated.
"""

from __future__ import annotations

import math

import numpy as np

from harness.perception.pem import features
from harness.perception.pem.collect import CLASSES, HIT

#: Calibration bins of the predicted hit probability (chosen here: deciles).
CALIBRATION_BINS = 10


def with_detector(spec_json: str, detector: str) -> str:
    """The same episode with ``detector`` ("pem" or "frcnn") in the other's
    place: the modelled checkpoint kept, nothing else changed."""
    from harness.episode.spec import EpisodeSpec

    spec = EpisodeSpec.from_json(spec_json)
    ckpt = spec.detector_options.get("checkpoint")
    return spec.replace(detector=detector, detector_options={"checkpoint": ckpt} if ckpt else {}).to_json()


def fly_row(spec_json: str) -> dict:
    """A pool task: the episode's result row."""
    from harness.episode.loop import run_episode
    from harness.episode.spec import EpisodeSpec

    return run_episode(EpisodeSpec.from_json(spec_json)).row


def _rates(rows: list[dict]) -> dict:
    from harness.report.metrics import wilson_interval

    n, k = len(rows), sum(bool(r.get("success")) for r in rows)
    lo, hi = wilson_interval(k, n)
    return {"n": n, "successes": k, "rate": k / n if n else math.nan, "wilson_95": [lo, hi]}


def compare_outcomes(rendered: list[dict], pem: list[dict]) -> dict:
    """Agreement, McNemar's exact test, rates and landing errors of paired rows (same order)."""
    from scipy import stats

    from harness.report.metrics import mcnemar_exact_p

    a = np.array([bool(r.get("success")) for r in rendered])
    b = np.array([bool(r.get("success")) for r in pem])
    r_only, p_only = int((a & ~b).sum()), int((~a & b).sum())
    disc = r_only + p_only
    err_a = np.array([r.get("landing_error_m", math.nan) for r in rendered], float)
    err_b = np.array([r.get("landing_error_m", math.nan) for r in pem], float)
    both = np.isfinite(err_a) & np.isfinite(err_b)
    ks = stats.ks_2samp(err_a[both], err_b[both]) if both.sum() >= 2 else None
    return {
        "pairs": int(len(a)), "agree": int((a == b).sum()), "agreement": float((a == b).mean()) if len(a) else math.nan,
        "rendered_only": r_only, "pem_only": p_only,
        "mcnemar_p": mcnemar_exact_p(r_only, disc),
        "rendered": _rates(rendered), "pem": _rates(pem),
        "landing_error_pairs": int(both.sum()),
        "landing_error_median_m": [float(np.median(err_a[both])) if both.any() else math.nan,
                                   float(np.median(err_b[both])) if both.any() else math.nan],
        "landing_error_ks_p": float(ks.pvalue) if ks is not None else math.nan,
    }


def calibration(table, model) -> dict:
    """Predicted against observed hit probability of the rendered runs (in view only)."""
    from sklearn.metrics import brier_score_loss

    from harness.perception.pem.fit import previous_outcomes

    table = features.with_derived(table)
    F = table[list(features.NAMES)].to_numpy(float)
    prev = previous_outcomes(table)
    P = np.array([model.outcome_p(F[i], int(prev[i])) for i in range(len(F))])
    view = F[:, 0] > 0.5
    y = (table["cls"].to_numpy(int) == HIT)[view]
    p = P[view, HIT]
    edges = np.linspace(0.0, 1.0, CALIBRATION_BINS + 1)
    idx = np.clip(np.searchsorted(edges, p, side="right") - 1, 0, CALIBRATION_BINS - 1)
    bins = [{"lo": float(edges[i]), "hi": float(edges[i + 1]), "n": int((idx == i).sum()),
             "predicted": float(p[idx == i].mean()) if (idx == i).any() else math.nan,
             "observed": float(y[idx == i].mean()) if (idx == i).any() else math.nan}
            for i in range(CALIBRATION_BINS)]
    return {"runs_in_view": int(view.sum()), "brier": float(brier_score_loss(y, p)) if len(y) else math.nan,
            "brier_base_rate": float(brier_score_loss(y, np.full(len(y), y.mean()))) if len(y) else math.nan,
            "bins": bins}


def class_shares(table) -> dict:
    """Each outcome class's share of the rendered runs."""
    cls = table["cls"].to_numpy(int)
    return {name: float((cls == k).mean()) if len(cls) else math.nan for k, name in enumerate(CLASSES)}


def episode_stats(rows: list[dict]) -> dict:
    """Per-episode detection figures averaged over the rows: accuracy and false detections per run."""
    acc = [r["detection_accuracy"] for r in rows if r.get("detection_accuracy") is not None]
    fd = [r["false_detections"] / max(1, r["frames"]) for r in rows if r.get("frames")]
    return {"detection_accuracy_mean": float(np.mean(acc)) if acc else math.nan,
            "false_per_run_mean": float(np.mean(fd)) if fd else math.nan}


def fly_pairs(specs: list, workers: int, progress=None) -> tuple[list, list, list]:
    """(rendered rows, PEM rows, rendered runs' records) of ``specs``, paired by order."""
    from concurrent.futures import as_completed

    from harness.campaign.executors import make_pool
    from harness.perception.pem.collect import fly_logged

    n = len(specs)
    rendered, pem, logs = [None] * n, [None] * n, [None] * n
    with make_pool(workers) as pool:
        futs = {pool.submit(fly_logged, s.to_json()): ("r", i) for i, s in enumerate(specs)}
        futs.update({pool.submit(fly_row, with_detector(s.to_json(), "pem")): ("p", i) for i, s in enumerate(specs)})
        for done, fut in enumerate(as_completed(futs), 1):
            kind, i = futs[fut]
            if kind == "r":
                logs[i], rendered[i] = fut.result()
            else:
                pem[i] = fut.result()
            if progress is not None:
                progress(done, 2 * n)
    return rendered, pem, logs


def validate(specs: list, workers: int, progress=None) -> dict:
    """The validation document of the module docstring, per site and over all."""
    from harness.perception.pem.collect import frames_table
    from harness.perception.pem.detector import PemDetector

    specs = [s for s in specs if s.detector == "frcnn"]
    rendered, pem, logs = fly_pairs(specs, workers, progress)
    out = {"episodes": len(specs), "all": compare_outcomes(rendered, pem), "sites": {}}
    for site in sorted({s.site for s in specs}):
        idx = [i for i, s in enumerate(specs) if s.site == site]
        r, p = [rendered[i] for i in idx], [pem[i] for i in idx]
        table = frames_table([rec for i in idx for rec in logs[i]])
        model = PemDetector().model_for(site)
        out["sites"][site] = {**compare_outcomes(r, p), "calibration": calibration(table, model),
                              "rendered_run_shares": class_shares(table),
                              "rendered_episodes": episode_stats(r), "pem_episodes": episode_stats(p),
                              "by_controller": {c: compare_outcomes([rendered[i] for i in idx if specs[i].controller == c],
                                                                    [pem[i] for i in idx if specs[i].controller == c])
                                                for c in sorted({specs[i].controller for i in idx})}}
    out["pairs"] = [{"episode": int(s.index), "site": s.site, "controller": s.controller,
                     "rendered": bool(rendered[i].get("success")), "pem": bool(pem[i].get("success")),
                     "rendered_outcome": str(rendered[i].get("outcome")), "pem_outcome": str(pem[i].get("outcome"))}
                    for i, s in enumerate(specs)]
    return out
