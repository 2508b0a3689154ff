"""The ``generalisation-calm`` block: the recorded calm-air run of
``scenes/campaigns/generalisation_calm.toml`` (``reports/baselines/generalisation_calm/``,
kept by ``harness docs record generalisation RUN_DIR`` like the windy one).

It is the generalisation block judging only the per-cell calm-air targets
(the calm run flies no wind above 1 m/s, so the windy target is not its to
judge), with every site x illumination cell's successes beside them.
"""

from __future__ import annotations

from harness.docs.generalisation import (
    GEN_ILLUMINATIONS,
    GEN_TARGET_SITES,
    GEN_TARGETS,
    load_generalisation,
    render_generalisation,
)
from harness.docs.rows import flown_rows, k_of_n


def render_generalisation_calm(rows, measured: dict) -> str:
    """The calm-air block: as the generalisation block, judging only the per-cell calm-air targets
    (the calm run flies no wind above 1 m/s, so the windy target is not its to judge), with every
    site x illumination cell's successes."""
    text = render_generalisation(rows, measured, tuple(t for t in GEN_TARGETS if t.per_cell),
                                 "scenes/campaigns/generalisation_calm.toml", "generalisation_calm/measured.json")
    flown = flown_rows(rows)
    sites = [s for s in GEN_TARGET_SITES if s in set(flown["site"])]
    lines = ["", "Successes per cell (site x illumination):", "",
             "| site | " + " | ".join(f"{i:g}" for i in GEN_ILLUMINATIONS) + " |",
             "|---|" + "---|" * len(GEN_ILLUMINATIONS)]
    for site in sites:
        g = flown[flown["site"] == site]
        lines.append(f"| {site} | " + " | ".join(k_of_n(g[g["illumination"] == i]) for i in GEN_ILLUMINATIONS)
                     + " |")
    return text + "\n".join(lines) + "\n"


#: The block this module renders, name -> renderer of a Sources.
BLOCKS = {"generalisation-calm": lambda s: render_generalisation_calm(*load_generalisation(s.generalisation_calm_dir))}
