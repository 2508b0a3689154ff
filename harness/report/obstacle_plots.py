"""The report's figure of landings among obstacles: success and the
airframe's smallest clearance against the obstacle's distance from the pad's
edge, per stack, for the clear pads; a blocked pad's episodes are drawn at
distance 0 beside them.

Units: the gap from the pad's edge along the obstacle's bearing, m (the
row's ``obstacle_distance_m``; 0 for a blocked pad), clearance in m (the
row's ``obstacle_clearance_m``, negative where the airframe went in). Success
bars are Wilson 95 % intervals (harness.report.metrics.wilson_interval).
"""

from __future__ import annotations

import pandas as pd

from harness.report.metrics import wilson_interval
from harness.report.plots import _png, _stack, plt

#: Chosen here: the distance bands the success curve is drawn over, m.
DISTANCE_BIN_M = 0.5


def _as_bool(s: pd.Series) -> pd.Series:
    return s.map(lambda v: str(v).strip().lower() == "true")


def obstacle_curves(df: pd.DataFrame) -> bytes | None:
    """Success (Wilson 95 %) against the obstacle's distance binned to
    DISTANCE_BIN_M, and each episode's smallest clearance, a colour per
    stack; None when no episode flew among obstacles."""
    if "obstacle_clearance_m" not in df or df["obstacle_clearance_m"].isna().all():
        return None
    rows = df[df["obstacle_clearance_m"].notna()]
    blocked = _as_bool(rows["pad_blocked"]) if "pad_blocked" in rows else pd.Series(False, index=rows.index)
    x = pd.to_numeric(rows.get("obstacle_distance_m"), errors="coerce").fillna(0.0).where(~blocked, 0.0)
    frame = pd.DataFrame({"x": x.to_numpy(), "bin": ((x / DISTANCE_BIN_M).round() * DISTANCE_BIN_M).to_numpy(),
                          "stack": _stack(rows).to_numpy(), "success": _as_bool(rows["success"]).to_numpy(),
                          "clear": pd.to_numeric(rows["obstacle_clearance_m"], errors="coerce").to_numpy()})
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for i, (stack, g) in enumerate(frame.groupby("stack")):
        color = plt.cm.tab10(i % 10)
        xs, rate, lo, hi = [], [], [], []
        for b, cell in sorted(g.groupby("bin"), key=lambda kv: kv[0]):
            k, n = int(cell["success"].sum()), len(cell)
            a, c = wilson_interval(k, n)
            xs.append(b), rate.append(k / n), lo.append(k / n - a), hi.append(c - k / n)
        axes[0].errorbar(xs, rate, yerr=[lo, hi], marker="o", capsize=3, color=color, label=stack)
        axes[1].scatter(g["x"], g["clear"], s=14, alpha=0.7, color=color, label=stack)
    axes[0].set_ylim(-0.05, 1.05)
    axes[0].set_ylabel("success rate (Wilson 95 %)")
    axes[1].axhline(0.0, color="k", lw=0.8)
    axes[1].set_ylabel("smallest clearance to the obstacle, m")
    for ax in axes:
        ax.set_xlabel("obstacle's gap from the pad's edge, m (0: on the pad)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle("Among obstacles")
    fig.tight_layout()
    return _png(fig)
