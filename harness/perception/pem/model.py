"""A fitted perception error model: its file, its checks, and the detections
drawn from it (harness.perception.pem.fit says what the parts are).

The file is JSON beside its checkpoint (``models/stage2/L3.pt`` ->
``models/stage2/L3.pem.json``), one per checkpoint and site, with its
provenance: the checkpoint file's hash and the site's hash (harness.
perception.provenance), the fit's campaign and the hash of its frame table.
A model for another checkpoint or another site is refused (HarnessError: one
``error:`` line naming the fit command), as is a file that is not one.

Drawing: ``PemSampler`` holds one episode's chain (the previous outcome, the
previous hit's box error, the current false box) and takes the same count of
random numbers every frame from the generator it is given (the detector's
named stream), so one frame's outcome never shifts the next frame's draws.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from harness.errors import HarnessError
from harness.perception.pem import features
from harness.perception.pem.collect import FALSE, HIT
from harness.perception.pem.fit import band_of, design

FORMAT, FORMAT_VERSION = "harness-pem", 1


def pem_path(checkpoint: str | Path) -> Path:
    """Where the PEM of ``checkpoint`` lives: beside it, ``<stem>.pem.json``."""
    p = Path(checkpoint)
    return p.with_name(p.stem + ".pem.json")


def fit_command(site: str) -> str:
    return f"harness pem fit --site {site}"


def read_pem(path: Path, site: str) -> dict:
    """The PEM document at ``path``, its format checked; HarnessError otherwise."""
    if not path.is_file():
        raise HarnessError(f"perception error model {path}: no such file (fit one with `{fit_command(site)}`)")
    try:
        doc = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise HarnessError(f"perception error model {path}: not JSON ({type(e).__name__}); refit with "
                           f"`{fit_command(site)}`") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT or doc.get("format_version") != FORMAT_VERSION:
        raise HarnessError(f"perception error model {path}: not a {FORMAT} v{FORMAT_VERSION} file; refit with "
                           f"`{fit_command(site)}`")
    for key in ("provenance", "outcome", "hits", "false"):
        if not isinstance(doc.get(key), dict):
            raise HarnessError(f"perception error model {path}: missing {key!r}; refit with `{fit_command(site)}`")
    if doc["outcome"].get("features") != list(features.NAMES):
        raise HarnessError(f"perception error model {path}: fitted on other frame features than this harness "
                           f"computes; refit with `{fit_command(site)}`")
    return doc


def check_provenance(doc: dict, path: Path, site: str, site_sha: str, checkpoint_sha: str) -> None:
    """Refuse a model fitted for another checkpoint (its file's bytes: weights and
    meta, so no torch is needed to check) or another version of the site."""
    prov = doc["provenance"]
    if prov.get("checkpoint_sha256") != checkpoint_sha:
        raise HarnessError(f"perception error model {path} was fitted for another checkpoint "
                           f"({str(prov.get('checkpoint_sha256'))[:16]}, this one is {checkpoint_sha[:16]}); "
                           f"refit with `{fit_command(site)}`")
    if prov.get("site_sha256") != site_sha:
        raise HarnessError(f"perception error model {path} was fitted on another version of site {site!r}; "
                           f"refit with `{fit_command(site)}`")


class PemModel:
    """The arrays of a PEM document, ready to draw from."""

    def __init__(self, doc: dict):
        o, h = doc["outcome"], doc["hits"]
        self.edges = {k: np.asarray(v, float) for k, v in o["edges"].items()}
        self.coef, self.intercept = np.asarray(o["coef"], float), np.asarray(o["intercept"], float)
        self.size_edges = h["size_edges"]
        self.rho = np.asarray(h["rho"], float)
        self.bands = []
        for b in h["bands"]:
            cov = np.asarray(b["cov"], float)
            self.bands.append({
                "mean": np.asarray(b["mean"], float), "chol": np.linalg.cholesky(cov + 1e-12 * np.eye(4)),
                "oriented_p": float(b["oriented_p"]), "corner_mean": np.asarray(b["corner_mean"], float),
                "corner_std": np.asarray(b["corner_std"], float), "score_q": np.asarray(b["score_q"], float),
            })
        self.false = {k: [np.asarray(v, float) for v in boxes] for k, boxes in doc["false"].items()}
        self.doc = doc

    def outcome_p(self, f: np.ndarray, prev: int) -> np.ndarray:
        """P(none, hit, false) of a run with features ``f`` after outcome ``prev``."""
        logits = self.coef[prev] @ design(f[None, :], self.edges)[0] + self.intercept[prev]
        p = np.exp(logits - logits.max())
        if f[0] < 0.5:  # pad out of view: no hit
            p[HIT] = 0.0
        if not (self.false["in_view"] or self.false["out_of_view"]):
            p[FALSE] = 0.0  # never seen: nothing to draw a false box from
        total = p.sum()
        return p / total if total > 0.0 else np.array([1.0, 0.0, 0.0])  # every class ruled out: nothing detected

    def band(self, f: np.ndarray) -> dict:
        clipped = np.array([int(f[features.INDEX["in_frame_fraction"]] < features.CLIPPED_BELOW)])
        return self.bands[int(band_of(clipped, f[None, features.INDEX["log_size_px"]], self.size_edges)[0])]
