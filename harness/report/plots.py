"""Report figures, each returned as PNG bytes (matplotlib, Agg backend, no display).

Frames and units: touchdown points are (east, north) in m in the world NED
frame centred on the pad (x = east, y = north, as on a map); the pad outline is
its length along north and width along east, times the episode's pad_scale.
"""

from __future__ import annotations

import io
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from harness.types import Outcome  # noqa: E402

OUTCOME_MARKERS = {Outcome.LANDED_ON_PAD: "o", Outcome.LANDED_OFF_PAD: "D", Outcome.CRASHED: "x",
                   Outcome.TIMEOUT: "s", Outcome.TARGET_LOST: "^", Outcome.FLEW_AWAY: "v",
                   Outcome.STACK_ERROR: "P", Outcome.HARNESS_ERROR: "*"}
LANDED = tuple(o for o in Outcome if o.landed)


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def pad_outline_en_m(site: str, scale: float = 1.0) -> np.ndarray | None:
    """(5, 2) closed outline of a site's pad as (east, north), m, about the pad's
    centre (landing errors are relative to it); None if the site is unknown.

    The pad's length lies along its own north axis, turned by yaw_deg clockwise
    from north."""
    from harness.camera.site import load_site
    from harness.errors import HarnessError

    try:
        pad = load_site(site).pad
    except HarnessError:
        return None
    hl, hw = pad.length_m * scale / 2, pad.width_m * scale / 2
    n = np.array([hl, hl, -hl, -hl, hl])
    e = np.array([-hw, hw, hw, -hw, -hw])
    c, s_ = math.cos(math.radians(pad.yaw_deg)), math.sin(math.radians(pad.yaw_deg))
    return np.column_stack([n * s_ + e * c, n * c - e * s_])


def _stack(df: pd.DataFrame) -> pd.Series:
    return df["detector"].astype(str) + " / " + df["controller"].astype(str)


def touchdown_scatter(df: pd.DataFrame) -> bytes:
    sites = sorted(df["site"].unique())
    ncol = min(len(sites), 3)
    nrow = math.ceil(len(sites) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 4.0 * nrow), squeeze=False)
    stacks = sorted(_stack(df).unique())
    colors = {s: plt.cm.tab10(i % 10) for i, s in enumerate(stacks)}
    for ax, site in zip(axes.flat, sites):
        d = df[df["site"] == site]
        scale = float(pd.to_numeric(d["pad_scale"], errors="coerce").median() or 1.0)
        outline = pad_outline_en_m(site, scale)
        if outline is not None:
            ax.plot(outline[:, 0], outline[:, 1], lw=2, color="0.3")
        d = d[pd.to_numeric(d["landing_error_north_m"], errors="coerce").notna()]
        for (stack, outcome), g in d.assign(stack=_stack(d)).groupby(["stack", "outcome"]):
            ax.scatter(g["landing_error_east_m"], g["landing_error_north_m"], s=22, alpha=0.8,
                       marker=OUTCOME_MARKERS.get(Outcome(outcome), "o"), color=colors[stack],
                       label=f"{stack} ({outcome.lower()})")
        ax.plot(0, 0, "+", color="k", ms=10)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(f"{site}: touchdown points")
        ax.set_xlabel("east, m")
        ax.set_ylabel("north, m")
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7, loc="upper right")
        else:
            ax.text(0.5, 0.05, "no touchdown", transform=ax.transAxes, ha="center", color="0.4")
    for ax in list(axes.flat)[len(sites):]:
        ax.axis("off")
    return _png(fig)


def error_against(df: pd.DataFrame) -> bytes:
    """Landing error (landed episodes) against illumination, wind speed and occlusion."""
    cols = [("illumination", "illumination (1 dark .. 10 bright)"), ("wind_speed_mps", "wind speed, m/s"),
            ("occlusion", "occlusion (share of pad hidden)")]
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8), squeeze=False)
    landed = df[df["outcome"].isin(LANDED)]
    landed = landed.assign(stack=_stack(landed))
    for ax, (col, label) in zip(axes.flat, cols):
        for i, (stack, g) in enumerate(landed.groupby("stack")):
            x = pd.to_numeric(g[col], errors="coerce")
            ax.scatter(x, g["landing_error_m"], s=16, alpha=0.7, color=plt.cm.tab10(i % 10), label=stack)
        ax.set_xlabel(label)
        ax.set_ylabel("landing error, m")
        ax.grid(alpha=0.3)
    if axes[0, 0].get_legend_handles_labels()[0]:
        axes[0, 0].legend(fontsize=7)
    fig.suptitle("Landing error against conditions (landed episodes)")
    return _png(fig)


def success_heatmap(summary: pd.DataFrame, conditions: tuple[str, ...] = ()) -> bytes:
    """Success rate (the verdict: at rest on the pad) per site (rows) and landing
    stack (columns, one per stack and condition of the campaign's grid); grey:
    no flown episode."""
    label = summary["detector"].astype(str) + " / " + summary["controller"].astype(str)
    for c in conditions:
        # a condition a stack's carrier does not have (a truck's sea state) is a dash, not a float NaN
        label = label + f"\n{c} " + summary[c].map(lambda v: "-" if pd.isna(v) else str(v))
    s = summary.assign(stack=label)
    sites, stacks = sorted(s["site"].unique()), sorted(s["stack"].unique())
    rate = np.full((len(sites), len(stacks)), np.nan)
    text = [["" for _ in stacks] for _ in sites]
    for _, r in s.iterrows():
        i, j = sites.index(r["site"]), stacks.index(r["stack"])
        flown, errors = int(r["flown"]), int(r["errors"])
        if flown:
            rate[i, j] = r["success_rate"]
            text[i][j] = f"{100 * r['success_rate']:.0f}%\nn={flown}, fail<{math.ceil(100 * r['failure_rate_upper95'])}%"
        if errors:
            text[i][j] += f"{chr(10) if text[i][j] else ''}{errors} harness error{'s' if errors > 1 else ''}"
    fig, ax = plt.subplots(figsize=(1.8 + 1.6 * len(stacks), 0.9 + 0.6 * len(sites)))
    ax.imshow(np.zeros_like(rate), cmap="Greys", vmin=0, vmax=5, aspect="auto")
    im = ax.imshow(np.ma.masked_invalid(rate), vmin=0, vmax=1, cmap="RdYlGn", aspect="auto")
    ax.set_xticks(range(len(stacks)), stacks, rotation=20, ha="right", fontsize=8)
    ax.set_yticks(range(len(sites)), sites)
    for i in range(len(sites)):
        for j in range(len(stacks)):
            ax.text(j, i, text[i][j], ha="center", va="center", fontsize=8)
    fig.colorbar(im, ax=ax, label="success rate")
    ax.set_title("Success rate (at rest on the pad)")
    return _png(fig)


#: chosen here: occlusion is binned in steps of 0.1 for the site heatmaps
OCCLUSION_BIN = 0.1


def condition_bins(df: pd.DataFrame, column: str) -> pd.Series | None:
    """The heatmap's column of each row: illumination rounded to its level,
    occlusion in OCCLUSION_BIN steps; None when the runs do not vary it."""
    x = pd.to_numeric(df.get(column), errors="coerce")
    if x is None or x.nunique(dropna=True) < 2:
        return None
    if column == "occlusion":
        lo = np.floor(x / OCCLUSION_BIN + 1e-9) * OCCLUSION_BIN
        return lo.map(lambda v: f"{v:.1f}-{v + OCCLUSION_BIN:.1f}" if np.isfinite(v) else "nan")
    return x.round().astype("Int64").astype(str)


def site_condition_heatmaps(df: pd.DataFrame, column: str) -> bytes | None:
    """Success rate and mean detection accuracy (IoU) per site (rows) and
    binned ``column`` (illumination or occlusion; columns), all stacks of the
    run together; each cell says n. None when ``column`` does not vary."""
    bins = condition_bins(df, column)
    if bins is None:
        return None
    d = df.assign(_bin=bins, _succ=df["success"].astype(float),
                  _acc=pd.to_numeric(df["detection_accuracy"], errors="coerce"))
    sites = sorted(d["site"].astype(str).unique())
    cols = sorted(d["_bin"].unique(), key=lambda v: float(v.split("-")[0]) if v != "nan" else np.inf)
    fig, axes = plt.subplots(1, 2, figsize=(2.0 + 1.3 * len(cols), 1.4 + 0.5 * len(sites)), squeeze=False)
    for ax, (key, title) in zip(axes[0], (("_succ", "success rate"), ("_acc", "detection accuracy (IoU)"))):
        grid = np.full((len(sites), len(cols)), np.nan)
        counts = np.zeros_like(grid, dtype=int)
        for (site, b), g in d.groupby([d["site"].astype(str), "_bin"]):
            i, j = sites.index(site), cols.index(b)
            v = g[key].dropna()
            counts[i, j] = len(g)
            if len(v):
                grid[i, j] = v.mean()
        ax.imshow(np.zeros_like(grid), cmap="Greys", vmin=0, vmax=5, aspect="auto")
        im = ax.imshow(np.ma.masked_invalid(grid), vmin=0, vmax=1, cmap="RdYlGn", aspect="auto")
        for i in range(len(sites)):
            for j in range(len(cols)):
                if counts[i, j]:
                    txt = "-" if np.isnan(grid[i, j]) else f"{100 * grid[i, j]:.0f}%"
                    ax.text(j, i, f"{txt}\nn={counts[i, j]}", ha="center", va="center", fontsize=7)
        ax.set_xticks(range(len(cols)), cols, rotation=30 if column == "occlusion" else 0, fontsize=8)
        ax.set_yticks(range(len(sites)), sites)
        ax.set_xlabel(column)
        ax.set_title(title)
        fig.colorbar(im, ax=ax, fraction=0.04)
    fig.suptitle(f"By site and {column}")
    fig.tight_layout()
    return _png(fig)


def failed_trajectories(items: list[tuple[dict, pd.DataFrame]]) -> bytes:
    """Plan view (east, north) and altitude against time of failed episodes."""
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(12, 4.5))
    for i, (row, tel) in enumerate(items):
        c = plt.cm.tab10(i % 10)
        label = f"{row['episode_id']} {row['outcome'].lower()}"
        ax0.plot(tel["pos_e_m"], tel["pos_n_m"], color=c, lw=1, label=label)
        ax0.plot(tel["pos_e_m"].iloc[-1], tel["pos_n_m"].iloc[-1], "x", color=c)
        ax1.plot(tel["t_s"], tel["alt_m"], color=c, lw=1, label=label)
    ax0.plot(0, 0, "k+", ms=12)
    ax0.set_aspect("equal", adjustable="datalim")
    ax0.set_xlabel("east, m")
    ax0.set_ylabel("north, m")
    ax0.set_title("Failed episodes: track over the pad (+)")
    ax1.set_xlabel("time, s")
    ax1.set_ylabel("altitude, m")
    ax1.set_title("Failed episodes: altitude")
    for ax in (ax0, ax1):
        ax.grid(alpha=0.3)
    ax0.legend(fontsize=7)
    return _png(fig)
