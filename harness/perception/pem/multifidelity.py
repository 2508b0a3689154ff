"""``harness pem estimate``: a failure probability from N PEM episodes, the
first n of them also flown rendered (harness.perception.pem.estimate).

The episodes are those of one Faster R-CNN cell of a campaign (its
conditions' distribution), N of them sampled as the campaign samples its
own (the campaign's ``episodes`` replaced by N), so episode i is the same
whatever N is and the n pairs are the campaign's first n episodes.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from harness.errors import HarnessError


def cell_episodes(camp, n_total: int) -> list:
    """The first ``n_total`` episodes of the campaign's one Faster R-CNN cell."""
    from harness.campaign.sampler import cells, sample_episodes

    table = cells(camp)
    if len(table) != 1 or table[0]["detector"].name != "frcnn":
        raise HarnessError(f"{camp.source}: an estimate is of one condition: give a campaign of one cell with the "
                           f"Faster R-CNN (frcnn) detector (it has {len(table)} cells)")
    return sample_episodes(dataclasses.replace(camp, episodes=int(n_total)))


def _failed(row: dict) -> float:
    return 0.0 if row.get("success") else 1.0


def run_estimate(camp, n_pairs: int, n_pem: int, workers: int, progress=None) -> dict:
    """Fly the pairs and the further PEM episodes; the estimate, the costs and the best split."""
    from harness.campaign.executors import make_pool
    from harness.perception.pem.estimate import estimate, optimal_ratio
    from harness.perception.pem.validate import fly_pairs, fly_row, with_detector

    specs = cell_episodes(camp, n_pem)
    rendered, pem, _ = fly_pairs(specs[:n_pairs], workers, progress)
    with make_pool(workers) as pool:
        more = list(pool.map(fly_row, [with_detector(s.to_json(), "pem") for s in specs[n_pairs:]], chunksize=8))
    est = estimate([_failed(r) for r in rendered], [_failed(r) for r in pem], [_failed(r) for r in more])
    cost_r = float(np.mean([r["wall_time_s"] for r in rendered]))
    cost_p = float(np.mean([r["wall_time_s"] for r in pem + more]))
    return {"estimate": est.as_dict(), "cost_rendered_s": cost_r, "cost_pem_s": cost_p,
            "optimal_pem_per_rendered": optimal_ratio(est.rho, cost_r, cost_p),
            "site": specs[0].site, "controller": specs[0].controller}
