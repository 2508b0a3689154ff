"""The report's figure of landings on moving carriers: success and landing
error against the truck's speed and the ship's sea state, per stack.

Units: speed in m/s (the carrier's over the ground at the start, the row's
``platform_speed_mps``), sea state as WMO code 3700 (``sea_state``), landing
error in m in the carrier's frame (harness.episode.score.score_flight). Success bars
are Wilson 95 % intervals (harness.report.metrics.wilson_interval).
"""

from __future__ import annotations

import pandas as pd

from harness.report.metrics import wilson_interval
from harness.report.plots import LANDED, _png, _stack, plt

#: Chosen here: truck speeds drawn from a distribution are binned to the
#: nearest 2.5 m/s for the curves; a campaign's grid (at most MAX_UNBINNED
#: values) is plotted at its own values.
SPEED_BIN_MPS = 2.5
MAX_UNBINNED = 8


def _panels(df: pd.DataFrame) -> list[tuple[str, pd.DataFrame, pd.Series]]:
    """(x label, rows, x of each row) for the truck's speed and the ship's sea state, where the run has them."""
    kind = df.get("platform")
    if kind is None:
        return []
    out = []
    truck = df[kind == "truck"]
    if len(truck):
        x = pd.to_numeric(truck["platform_speed_mps"], errors="coerce")
        binned = x if x.nunique() <= MAX_UNBINNED else (x / SPEED_BIN_MPS).round() * SPEED_BIN_MPS
        out.append(("truck speed, m/s", truck, binned))
    ship = df[kind == "ship"]
    if len(ship) and "sea_state" in ship:
        out.append(("ship: sea state (WMO)", ship, pd.to_numeric(ship["sea_state"], errors="coerce")))
    return out


def moving_platform_curves(df: pd.DataFrame) -> bytes | None:
    """Success rate (with its Wilson interval) and the landed episodes'
    landing error against the carrier's speed and sea state, a line per
    stack; None when the run flew no moving carrier."""
    panels = _panels(df)
    if not panels:
        return None
    fig, axes = plt.subplots(2, len(panels), figsize=(5.5 * len(panels), 6.5), squeeze=False)
    for j, (label, rows, x) in enumerate(panels):
        rows = pd.DataFrame({"_x": x.to_numpy(), "stack": _stack(rows).to_numpy(),
                             "success": rows["success"].to_numpy(), "outcome": rows["outcome"].to_numpy(),
                             "landing_error_m": rows["landing_error_m"].to_numpy()})
        for i, (stack, g) in enumerate(rows.groupby("stack")):
            color = plt.cm.tab10(i % 10)
            xs, rate, lo, hi = [], [], [], []
            for xv, cell in sorted(g.groupby("_x"), key=lambda kv: kv[0]):
                k, n = int(cell["success"].astype(bool).sum()), len(cell)
                a, b = wilson_interval(k, n)
                xs.append(xv), rate.append(k / n), lo.append(k / n - a), hi.append(b - k / n)
            axes[0, j].errorbar(xs, rate, yerr=[lo, hi], marker="o", capsize=3, color=color, label=stack)
            landed = g[g["outcome"].isin(LANDED)]
            axes[1, j].scatter(landed["_x"], landed["landing_error_m"], s=16, alpha=0.7, color=color, label=stack)
        axes[0, j].set_ylim(-0.05, 1.05)
        axes[0, j].set_ylabel("success rate (Wilson 95 %)")
        axes[1, j].set_ylabel("landing error on the carrier, m")
        for ax in axes[:, j]:
            ax.set_xlabel(label)
            ax.grid(alpha=0.3)
    if axes[0, 0].get_legend_handles_labels()[0]:
        axes[0, 0].legend(fontsize=7)
    fig.suptitle("On moving platforms")
    fig.tight_layout()
    return _png(fig)
