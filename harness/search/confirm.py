"""A search flown on the perception error model, its failures confirmed rendered.

``harness search SPEC --confirm-rendered`` (SPEC flying ``detector = "pem"``):
the search proposes and shrinks on PEM episodes, at the oracle's cost, and
every failure it reports (each shrunk failure, and each it had no budget to
shrink) is then flown again with the real Faster R-CNN on rendered frames,
with the same spec and seeds (the PEM's checkpoint kept). A failure the
rendered episode repeats is **kept**; one it does not is the PEM's alone,
and the summary says so beside it.
"""

from __future__ import annotations

from pathlib import Path

from harness.errors import HarnessError


def require_pem(cspec) -> None:
    """--confirm-rendered needs a campaign that flies the PEM."""
    from harness.campaign.sampler import cells

    if not any(c["detector"].name == "pem" for c in cells(cspec)):
        raise HarnessError(f"{cspec.source}: --confirm-rendered confirms PEM failures; the campaign flies no "
                           "detector = \"pem\"")


def fly_rendered(spec_json: str) -> dict:
    """A pool task: the outcome of the PEM episode ``spec_json`` flown with the real detector."""
    from harness.perception.pem.validate import fly_row, with_detector

    row = fly_row(with_detector(spec_json, "frcnn"))
    return {"detector": row["detector"], "outcome": row["outcome"], "success": bool(row["success"]),
            "landing_error_m": row.get("landing_error_m")}


def reported_failures(summary: dict) -> list[str]:
    """The episode ids the search reports as failures: each shrunk one's end, and the unshrunk."""
    return [f["shrunk_id"] for f in summary["shrunk"]] + list(summary["not_shrunk"])


def confirm(run_dir: Path, summary: dict, workers: int) -> dict:
    """Fly each reported PEM failure rendered; per id its rendered outcome and whether the failure was kept."""
    from harness.campaign.executors import make_pool
    from harness.campaign.store import RunStore

    store = RunStore(run_dir)
    ids = [i for i in reported_failures(summary) if store.row(i)["detector"] == "pem"]
    with make_pool(max(1, workers)) as pool:
        flown = list(pool.map(fly_rendered, [store.row(i)["spec_json"] for i in ids]))
    per = {i: {**r, "kept": not r["success"]} for i, r in zip(ids, flown)}
    return {"confirmed": len(per), "kept": sum(r["kept"] for r in per.values()), "episodes": per}
