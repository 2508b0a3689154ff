"""Rendered episodes of the real detector, logged frame by frame, for a fit.

A perception error model is fitted on what the detector did in flight: each
detector run of a rendered episode (the frames the processing latency lets it
take, in order, so runs of misses and false detections are there as they
come) with the frame's conditions (harness.perception.pem.features), the
truth and the detection. The episodes are a campaign's (harness.campaign):
``fit_campaign`` writes the one this module flies by default, over wider
conditions than any shipped campaign sweeps, so the model is asked only
about conditions it saw.

A frame's outcome class: ``NONE`` (no detection), ``HIT`` (IoU with the
truth's clipped box at least harness.perception.metrics.IOU_THRESHOLD) or
``FALSE`` (a detection that is not a hit, the pad in view or not).
"""

from __future__ import annotations

import numpy as np

from harness.perception.pem import features

NONE, HIT, FALSE = 0, 1, 2
CLASSES = ("none", "hit", "false")

#: The fit's conditions (chosen here: the paper's illumination range, wind to
#: 5 m/s, up to 0.3 of the pad occluded, starts 6-12 m up and up to 3 m off,
#: EKF2 on the m8n and the paper's latency, both controllers' approaches).
FIT_PARAMS = {
    "illumination": {"uniform": [1.0, 10.0]},
    "occlusion": {"uniform": [0.0, 0.3]},
    "wind_speed_mps": {"uniform": [0.0, 5.0]},
    "wind_from_deg": {"uniform": [0.0, 360.0]},
    "start_alt_m": {"uniform": [6.0, 12.0]},
    "start_north_m": {"normal": [0.0, 1.5], "clip": [-3.0, 3.0]},
    "start_east_m": {"normal": [0.0, 1.5], "clip": [-3.0, 3.0]},
    "start_yaw_deg": {"uniform": [-180.0, 180.0]},
    "nav": "ekf2",
    "device": "i3-4010u",
}


def fit_campaign(site: str, checkpoint: str, episodes: int, root_seed: int) -> dict:
    """The campaign document (as ``harness.campaign.spec.campaign_from_dict``
    reads it) of a fit: ``episodes`` per controller at ``site``."""
    det = {"name": "frcnn", "options": {"checkpoint": checkpoint}} if checkpoint else "frcnn"
    return {"campaign": {
        "name": f"pem-fit-{site}", "root_seed": int(root_seed), "episodes": int(episodes), "sites": [site],
        "detectors": [det], "controllers": ["paper", "improved"], "timeout_s": 120.0, "params": dict(FIT_PARAMS),
    }}


def _record(rendered, det, illumination: float, episode: int, run: int) -> dict:
    """One detector run as a plain dict (picklable, a row of the fit's frame table)."""
    from harness.perception.metrics import IOU_THRESHOLD, iou_xyxy
    from harness.perception.oriented import order_corners
    from harness.types import Detection

    truth = rendered.truth
    row = features.frame_features(truth, rendered.state, rendered.camera, illumination)
    row.update(episode=episode, run=run, cls=NONE, score=np.nan, oriented=False)
    row["truth_box"] = (np.asarray(truth.bbox_clipped_xyxy, float) if truth.visible else np.full(4, np.nan))
    row["truth_corners"] = features.seen_corners(truth.corners_px, rendered.camera)
    row["det_box"], row["det_corners"] = np.full(4, np.nan), np.full(8, np.nan)
    if det is None:
        return row
    box = np.asarray(det.bbox_xyxy, float)
    hit = truth.visible and iou_xyxy(box, truth.bbox_clipped_xyxy) >= IOU_THRESHOLD
    corners = np.asarray(det.corners_px, float)
    row.update(cls=HIT if hit else FALSE, score=float(det.score), det_box=box,
               oriented=not np.allclose(corners, Detection.from_box(box).corners_px),
               det_corners=order_corners(corners).ravel())
    return row


def fly_logged(spec_json: str) -> tuple[list[dict], dict]:
    """Fly one episode rendered (a pool task: the spec as JSON) and return
    its detector runs' records and its result row."""
    import time

    from harness.episode.loop import StageTimes, build_episode, fly_episode, score_episode
    from harness.episode.spec import EpisodeSpec

    spec = EpisodeSpec.from_json(spec_json)
    wall0 = time.perf_counter()
    ep = build_episode(spec)
    log: list = []
    ep.perception.frame_log = log
    stages = StageTimes()
    try:
        flown = fly_episode(ep, False, stages, wall0)
    finally:
        ep.close()
    rows = [_record(r, d, ep.illumination, spec.index, i) for i, (r, d) in enumerate(log)]
    return rows, score_episode(ep, flown, stages, wall0).row


def outcome_label(row: dict) -> str:
    """"success", else the episode's outcome (the fit's count of how its episodes ended)."""
    return "success" if row.get("success") else str(row.get("outcome", ""))


def collect(campaign: dict, workers: int, progress=None) -> tuple[list[dict], dict]:
    """Every detector run of the campaign's episodes, flown on a process pool
    of ``workers``; and the count of episode outcomes."""
    from concurrent.futures import as_completed

    from harness.campaign.executors import make_pool
    from harness.campaign.sampler import sample_episodes
    from harness.campaign.spec import campaign_from_dict

    specs = sample_episodes(campaign_from_dict(campaign, source="<pem fit>"))
    rows: list[dict] = []
    outcomes: dict[str, int] = {}
    with make_pool(workers) as pool:
        futures = [pool.submit(fly_logged, s.to_json()) for s in specs]
        for fut in as_completed(futures):
            ep_rows, row = fut.result()
            outcome = outcome_label(row)
            rows.extend(ep_rows)
            outcomes[outcome] = outcomes.get(outcome, 0) + 1
            if progress is not None:
                progress(sum(outcomes.values()), len(specs))
    rows.sort(key=lambda r: (r["episode"], r["run"]))
    return rows, outcomes


#: The frame table's array columns and their widths (stored flat: ``truth_box_0`` ...).
ARRAY_COLUMNS = {"truth_box": 4, "truth_corners": 8, "det_box": 4, "det_corners": 8}


def frames_table(rows: list[dict]):
    """The records as a DataFrame, array columns flattened."""
    import pandas as pd

    flat = []
    for r in rows:
        d = {k: v for k, v in r.items() if k not in ARRAY_COLUMNS}
        for k, n in ARRAY_COLUMNS.items():
            d.update({f"{k}_{i}": float(r[k][i]) for i in range(n)})
        flat.append(d)
    return pd.DataFrame(flat)


def save_frames(path, table, campaign: dict, outcomes: dict) -> None:
    """The frame table as Parquet, the campaign that flew it and the episodes'
    outcomes in its metadata (``harness pem fit --frames`` reads it back)."""
    import json

    import pyarrow as pa
    import pyarrow.parquet as pq

    t = pa.Table.from_pandas(table, preserve_index=False)
    meta = dict(t.schema.metadata or {})
    meta[b"harness_pem"] = json.dumps({"campaign": campaign, "outcomes": outcomes}, sort_keys=True).encode()
    pq.write_table(t.replace_schema_metadata(meta), path)


def load_frames(path):
    """(frame table, its metadata dict) of a file ``save_frames`` wrote; a
    file that is not one is a HarnessError."""
    import json

    import pyarrow.parquet as pq

    from harness.errors import HarnessError

    try:
        t = pq.read_table(path)
        meta = json.loads((t.schema.metadata or {})[b"harness_pem"])
    except (OSError, KeyError, ValueError) as e:
        raise HarnessError(f"{path}: not a frame table of `harness pem fit` ({type(e).__name__}: {e})") from None
    return t.to_pandas(), meta
