"""The perception error model fitted from a frame table (harness.perception.pem.collect).

Three parts, each from scikit-learn where a fit is made:

- **Outcome** of each detector run, none / hit / false: a Markov chain on
  the previous run's outcome whose every row is a multinomial logistic
  regression (``LogisticRegression``) on the frame's features in quantile
  bins (``KBinsDiscretizer``; the view features' bins count only with the
  pad in view), so the transition probabilities depend on the conditions
  and misses and false detections come in runs as they do in flight.
- **Hits**: the box error (detected minus true clipped box, x0 y0 x1 y1, in
  units of the true box's size) per band of (clipped by the image or not) x
  (box size tercile): mean (the bias) and covariance (Ledoit-Wolf, as the
  small bands need), with one AR(1) coefficient per component from
  consecutive hits; the share with oriented corners and their error (mean,
  spread) against the true corners; the score's quantiles.
- **False detections**: the observed false boxes, with the pad in view (kept
  relative to the true box where they overlap it, in its size's units) and
  out of view (image pixels); a run of false detections keeps its box.

The result is a plain dict (JSON): coefficients, bin edges, the bands'
moments and quantiles, never a pickle.
"""

from __future__ import annotations

import numpy as np

from harness.perception.pem import features
from harness.perception.pem.collect import ARRAY_COLUMNS, FALSE, HIT, NONE

#: Quantile bins per binned feature (chosen here: enough for the shapes seen
#: in development frames, few enough that every bin holds hundreds of runs).
N_BINS = 6
#: L2 strength of the outcome model, scikit-learn's C (chosen here: its default).
C_REG = 1.0
#: Score quantiles stored per band (chosen here: every 5 %, enough to redraw the score distribution).
SCORE_QUANTILES = 21
#: At most this many false boxes kept per group (chosen here: a few hundred
#: describe where they fall; the file stays small).
MAX_FALSE_BOXES = 400


def _arrays(table, name: str) -> np.ndarray:
    n = ARRAY_COLUMNS[name]
    return table[[f"{name}_{i}" for i in range(n)]].to_numpy(float)


def bin_edges(table) -> dict[str, list[float]]:
    """Quantile bin edges of each binned feature (view features over in-view runs)."""
    import warnings

    from sklearn.preprocessing import KBinsDiscretizer

    edges = {}
    in_view = table["in_view"].to_numpy() > 0.5
    for name in features.BINNED:
        x = table[name].to_numpy(float)
        x = x[in_view] if name in features.VIEW_FEATURES else x
        kb = KBinsDiscretizer(n_bins=N_BINS, encode="ordinal", strategy="quantile",
                              quantile_method="averaged_inverted_cdf")
        with warnings.catch_warnings():  # a feature mostly at one value (visible share 1) merges bins: expected
            warnings.simplefilter("ignore", UserWarning)
            kb.fit(x.reshape(-1, 1))
        edges[name] = [float(v) for v in kb.bin_edges_[0]]
    return edges


def design(F: np.ndarray, edges: dict) -> np.ndarray:
    """The outcome model's design matrix (N, D) of features F (N, len(NAMES)):
    ``in_view`` and each binned feature's one-hot bin (a view feature's only
    with the pad in view). Bins as KBinsDiscretizer's transform assigns them
    (searchsorted of the inner edges, side right)."""
    n = len(F)
    in_view = F[:, features.INDEX["in_view"]]
    cols = [in_view[:, None]]
    for name in features.BINNED:
        e = np.asarray(edges[name], float)
        idx = np.searchsorted(e[1:-1], F[:, features.INDEX[name]], side="right")
        oh = np.zeros((n, len(e) - 1))
        oh[np.arange(n), idx] = 1.0
        cols.append(oh * in_view[:, None] if name in features.VIEW_FEATURES else oh)
    return np.hstack(cols)


def previous_outcomes(table) -> np.ndarray:
    """Each run's previous run's class in the same episode (NONE for an episode's first)."""
    cls = table["cls"].to_numpy(int)
    ep = table["episode"].to_numpy()
    prev = np.full(len(cls), NONE)
    same = np.zeros(len(cls), bool)
    same[1:] = ep[1:] == ep[:-1]
    prev[1:][same[1:]] = cls[:-1][same[1:]]
    return prev


#: Below this many runs after an outcome (or with one class among them), that
#: outcome's row of the chain is the pooled fit (chosen here: a logistic fit
#: on fewer runs is mostly its regularisation).
MIN_CHAIN_ROWS = 30


def _logistic(X: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(coef (3, D), intercept (3,)) of a multinomial logistic fit; a class not
    among ``y`` keeps an intercept of -50 (never drawn)."""
    from sklearn.linear_model import LogisticRegression

    lr = LogisticRegression(C=C_REG, max_iter=5000).fit(X, y)
    coef, intercept = np.zeros((3, X.shape[1])), np.full(3, -50.0)
    if len(lr.classes_) == 2:  # a binary fit gives one row: its second class against its first
        coef[int(lr.classes_[1])], intercept[int(lr.classes_[1])] = lr.coef_[0], lr.intercept_[0]
        intercept[int(lr.classes_[0])] = 0.0
    else:
        for row, k in enumerate(lr.classes_):
            coef[int(k)], intercept[int(k)] = lr.coef_[row], lr.intercept_[row]
    return coef, intercept


def fit_outcome(table) -> dict:
    """The outcome chain: per previous outcome, a multinomial logistic model of
    this run's outcome on the binned features (the pooled fit where too few
    runs followed that outcome); and the bins."""
    edges = bin_edges(table)
    X = design(table[list(features.NAMES)].to_numpy(float), edges)
    y, prev = table["cls"].to_numpy(int), previous_outcomes(table)
    pooled = _logistic(X, y) if len(set(y.tolist())) > 1 else (np.zeros((3, X.shape[1])), np.eye(3)[y[0]] * 50 - 50)
    coef, intercept, rows = [], [], []
    for k in (NONE, HIT, FALSE):
        m = prev == k
        fit = _logistic(X[m], y[m]) if m.sum() >= MIN_CHAIN_ROWS and len(set(y[m].tolist())) > 1 else pooled
        coef.append(fit[0].tolist())
        intercept.append(fit[1].tolist())
        rows.append(int(m.sum()))
    return {"features": list(features.NAMES), "edges": edges, "coef": coef, "intercept": intercept,
            "runs_after": rows}


def band_of(clipped: np.ndarray, log_size: np.ndarray, size_edges: dict) -> np.ndarray:
    """The hit band index of each run: 3 * clipped + size tercile (edges per clipped group)."""
    out = np.zeros(len(clipped), int)
    for c in (0, 1):
        m = clipped == c
        e = np.asarray(size_edges[str(c)], float)
        out[m] = 3 * c + np.searchsorted(e, log_size[m], side="right")
    return out


def _band_moments(err: np.ndarray, corner_err: np.ndarray, oriented: np.ndarray, score: np.ndarray) -> dict:
    """One band's moments: box error mean and Ledoit-Wolf covariance, the
    oriented share and corner error, the score's quantiles."""
    from sklearn.covariance import LedoitWolf

    n = len(err)
    band = {"n": int(n), "oriented_p": float(oriented.mean()) if n else 0.0}
    if n >= 2:
        band["mean"] = err.mean(axis=0).tolist()
        band["cov"] = LedoitWolf().fit(err).covariance_.tolist()
    else:  # an empty band: no error (the neighbouring bands carry the fit)
        band["mean"], band["cov"] = [0.0] * 4, (np.eye(4) * 1e-4).tolist()
    ce = corner_err[oriented]
    band["corner_mean"] = ce.mean(axis=0).tolist() if len(ce) >= 2 else [0.0] * 8
    band["corner_std"] = ce.std(axis=0).tolist() if len(ce) >= 2 else [0.0] * 8
    q = np.linspace(0.0, 1.0, SCORE_QUANTILES)
    band["score_q"] = np.quantile(score, q).tolist() if n else [1.0] * SCORE_QUANTILES
    return band


def _hit_errors(table) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(box error (N, 4), corner error (N, 8), true box size (N,)) of every run, in size units."""
    tb, db = _arrays(table, "truth_box"), _arrays(table, "det_box")
    size = np.sqrt(np.clip((tb[:, 2] - tb[:, 0]) * (tb[:, 3] - tb[:, 1]), 1.0, None))
    err = (db - tb) / size[:, None]
    cerr = (_arrays(table, "det_corners") - _arrays(table, "truth_corners")) / size[:, None]
    return err, cerr, size


def _lag_corr(a: np.ndarray, b: np.ndarray) -> float:
    """Correlation of consecutive errors, in [0, 0.99] (0 where a component never varies)."""
    if a.std() == 0.0 or b.std() == 0.0:
        return 0.0
    return float(np.clip(np.corrcoef(a, b)[0, 1], 0.0, 0.99))


def fit_hits(table) -> dict:
    """The hit bands (see the module docstring) and the AR(1) coefficients."""
    hits = table[table["cls"] == HIT].reset_index(drop=True)
    clipped = (hits["in_frame_fraction"].to_numpy() < features.CLIPPED_BELOW).astype(int)
    log_size = hits["log_size_px"].to_numpy(float)
    size_edges = {str(c): (np.quantile(log_size[clipped == c], [1 / 3, 2 / 3]).tolist()
                           if (clipped == c).sum() >= 3 else [0.0, 0.0]) for c in (0, 1)}
    band = band_of(clipped, log_size, size_edges)
    err, cerr, _ = _hit_errors(hits)
    oriented, score = hits["oriented"].to_numpy(bool), hits["score"].to_numpy(float)
    bands = [_band_moments(err[band == b], cerr[band == b], oriented[band == b], score[band == b]) for b in range(6)]
    dev = err - np.array([bands[b]["mean"] for b in band])
    ep, run = hits["episode"].to_numpy(), hits["run"].to_numpy()
    pair = (ep[1:] == ep[:-1]) & (run[1:] == run[:-1] + 1)
    rho = [0.0] * 4
    if pair.sum() >= 10:
        rho = [_lag_corr(dev[:-1][pair, k], dev[1:][pair, k]) for k in range(4)]
    return {"size_edges": size_edges, "bands": bands, "rho": rho, "pairs": int(pair.sum())}


def fit_false(table, rng: np.random.Generator) -> dict:
    """The false boxes: with the pad in view, relative to the true box where
    they overlap it ([kind 1, errors in size units, score]) else in pixels
    ([kind 0, x0, y0, x1, y1, score]); out of view, in pixels."""
    from harness.perception.metrics import iou_xyxy

    f = table[table["cls"] == FALSE].reset_index(drop=True)
    err, _, _ = _hit_errors(f)
    tb, db = _arrays(f, "truth_box"), _arrays(f, "det_box")
    in_view = f["in_view"].to_numpy() > 0.5
    kept = {"in_view": [], "out_of_view": []}
    for i in range(len(f)):
        s = float(f["score"].iloc[i])
        if in_view[i] and iou_xyxy(db[i], tb[i]) > 0.0:
            kept["in_view"].append([1.0, *err[i].tolist(), s])
        else:
            kept["in_view" if in_view[i] else "out_of_view"].append([0.0, *db[i].tolist(), s])
    for k, boxes in kept.items():
        if len(boxes) > MAX_FALSE_BOXES:
            pick = np.sort(rng.choice(len(boxes), MAX_FALSE_BOXES, replace=False))
            kept[k] = [boxes[i] for i in pick]
    return kept


def fit_pem(table, seed: int = 0) -> dict:
    """The model's three parts from a frame table (the fit's random draws,
    only a subsample of false boxes, from ``seed``)."""
    table = features.with_derived(table)
    return {"outcome": fit_outcome(table), "hits": fit_hits(table),
            "false": fit_false(table, np.random.default_rng(seed))}
